"""Outcome of one optimizer run: :class:`Status` and :class:`OptimizeResult` (plain data)."""

from __future__ import annotations

import dataclasses
import enum

import numpy as np

from flexarm.io import to_jsonable

__all__ = ["MESSAGES", "OptimizeResult", "Status"]


class Status(enum.IntEnum):
    """Why a run ended."""

    MAX_NFEV = 0
    """The evaluation budget was used up."""
    TARGET_REACHED = 1
    """The best feasible value reached ``Budget.target``."""
    CONVERGED = 2
    """The optimizer's own stopping rule fired (e.g. DE tolerance, all SLSQP starts done)."""
    MAX_TIME = 3
    """The wall-time budget was used up."""
    CALLBACK = 4
    """The callback asked to stop."""
    INTERRUPTED = 5
    """KeyboardInterrupt (Ctrl-C); the best point found so far is returned."""


MESSAGES = {
    Status.MAX_NFEV: "evaluation budget exhausted",
    Status.TARGET_REACHED: "target value reached",
    Status.CONVERGED: "optimizer converged",
    Status.MAX_TIME: "wall-time budget exhausted",
    Status.CALLBACK: "stopped by callback",
    Status.INTERRUPTED: "interrupted (KeyboardInterrupt); best point so far returned",
}



@dataclasses.dataclass(frozen=True)
class OptimizeResult:
    """Outcome of :func:`minimize` (plain data).

    Attributes
    ----------
    x : ndarray, shape (n_var,)
        Best point by Deb's rules (repaired if the problem repairs).
    fun : float
        Objective at ``x``.
    feasible : bool
        Whether ``x`` satisfies all constraints.
    cv : float
        Total constraint violation of ``x``.
    nfev, nit : int
        Evaluations and optimizer iterations used.
    status : Status
        Why the run ended.
    message : str
        Human-readable status.
    history_nfev : ndarray, shape (k,)
        Evaluation counts ``1..nfev``.
    history_best : ndarray, shape (k,)
        Best feasible objective after each evaluation (``inf`` before the first feasible one).
    history_time : ndarray, shape (k,)
        Wall time in seconds since the start of the run at each evaluation.
    wall_s : float
        Total wall time of the run (including time before a resume).
    optimizer : str
        Registry name of the optimizer.
    settings : dict
        Optimizer settings as plain values.
    seed : int or None
        Seed the Generator was made from (None if a Generator was passed).
    """

    x: np.ndarray
    fun: float
    feasible: bool
    cv: float
    nfev: int
    nit: int
    status: Status
    message: str
    history_nfev: np.ndarray
    history_best: np.ndarray
    history_time: np.ndarray
    wall_s: float
    optimizer: str
    settings: dict
    seed: int | None = None

    # -- the result family (flexarm.results) ---------------------------------------------
    @property
    def value(self) -> float:
        """The best objective value found (``fun``: minimized, the optimizer's sign)."""
        return self.fun

    @property
    def margins(self) -> tuple:
        """None: the optimizer layer knows no robots (its constraint values are ``cv``)."""
        return ()

    @classmethod
    def from_dict(cls, data: dict) -> OptimizeResult:
        """The inverse of :meth:`to_dict` (None numbers back to nan)."""
        def num(v):
            return np.nan if v is None else float(v)

        def arr(v):
            return np.array([num(a) for a in (v or [])], dtype=float)

        return cls(x=arr(data["x"]), fun=num(data["fun"]), feasible=bool(data["feasible"]),
                   cv=num(data["cv"]), nfev=int(data["nfev"]), nit=int(data["nit"]),
                   status=Status[data["status"]], message=data["message"],
                   history_nfev=np.array(data["history_nfev"], dtype=int),
                   history_best=arr(data["history_best"]), history_time=arr(data["history_time"]),
                   wall_s=num(data["wall_s"]), optimizer=data["optimizer"],
                   settings=dict(data["settings"]), seed=data.get("seed"))

    @property
    def success(self) -> bool:
        """True unless the run was interrupted or stopped early by the callback."""
        return self.status not in (Status.INTERRUPTED, Status.CALLBACK)

    def summary(self) -> str:
        """Multi-line human-readable summary."""
        xs = np.array2string(np.asarray(self.x), precision=6, separator=", ", max_line_width=90)
        lines = [
            f"optimizer : {self.optimizer}",
            f"status    : {self.status.name} ({self.message})",
            f"fun       : {self.fun:.10g}",
            f"feasible  : {self.feasible} (cv = {self.cv:.3g})",
            f"x         : {xs}",
            f"nfev / nit: {self.nfev} / {self.nit}",
            f"wall time : {self.wall_s:.3f} s",
            "settings  : " + ", ".join(f"{k}={v}" for k, v in to_jsonable(self.settings).items()),
        ]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-able dict (non-finite floats become None, arrays become lists)."""
        d = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        d["status"] = self.status.name
        return to_jsonable(d)
