"""The arm's nodal shapes over time (``shapes.npz``) and the deformed centre line from them.

A run directory of ``simulate``, ``plan`` and ``bound`` holds ``shapes.npz`` beside
``timeseries.csv``: the joint angles and the flexible coordinates of every output sample,
enough to redraw the deformed links (the report's animation, ``flexarm animate``).

The centre line is that of the model (:mod:`flexarm.dynamics.flexible`, eq. 2.4, ERRATA
item 7): node k of link i (k = 0..n_e, node 0 clamped to its joint) is at

.. math:: p_{ik} = r_i + R(\\phi_i) [x_k, K w_{ik}]^T, \\qquad x_k = k l_i / n_e,
          \\qquad r_{i+1} = p_{i n_e},

with ``phi_i = theta_1 + ... + theta_i`` plus, under ``model.kinematics = "complete"``,
``K psi`` of the upstream links' tip sections. The elements interpolate w linearly
(:mod:`flexarm.dynamics._kernels`), so the polyline through the nodes *is* the model's
centre line. ``K`` magnifies the deformation (K = 1: the true shape, whose last node is the
deformed tip ``tip_x, tip_z``; K = 0: the rigid chain).
"""

from __future__ import annotations

import io as _io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["SHAPES_NAME", "Shapes", "node_positions", "read_shapes", "shapes_of",
           "write_shapes"]

#: File name of the nodal shapes in a run directory.
SHAPES_NAME = "shapes.npz"


@dataclass(frozen=True)
class Shapes:
    """Joint angles and flexible coordinates of one motion.

    Attributes
    ----------
    t : array, shape (N,)
        Times, s.
    q : array, shape (N, m)
        Joint angles, rad.
    qf : array, shape (N, n_f)
        Nodal (w, psi) of nodes 1..n_e of every link, link by link (m, rad); n_f = 0 for
        the rigid model.
    lengths : array, shape (m,)
        Link lengths, m.
    elements : array of int, shape (m,)
        Finite elements per link (0 for the rigid model: straight links).
    complete : bool
        ``model.kinematics == "complete"``: the tip section rotations of the upstream links
        turn the downstream links.
    """

    t: np.ndarray
    q: np.ndarray
    qf: np.ndarray
    lengths: np.ndarray
    elements: np.ndarray
    complete: bool

    def __post_init__(self) -> None:
        n, m = self.q.shape
        if self.t.shape != (n,) or self.lengths.shape != (m,) or self.elements.shape != (m,):
            raise ValueError("shapes: t (N,), q (N, m), lengths (m,), elements (m,) disagree")
        if self.qf.shape != (n, 2 * int(self.elements.sum())):
            raise ValueError(f"shapes: qf has shape {self.qf.shape}, expected "
                             f"({n}, {2 * int(self.elements.sum())})")

    @property
    def n_nodes(self) -> int:
        """Points of the drawn centre line: the base plus n_e (or 1) per link."""
        return 1 + int(np.maximum(self.elements, 1).sum())

    def joint_nodes(self) -> np.ndarray:
        """Index of each joint (and of the tip, last) in the drawn points, shape (m + 1,)."""
        return np.concatenate([[0], np.cumsum(np.maximum(self.elements, 1))])

    def to_dict(self, frames: np.ndarray | None = None) -> dict:
        """Plain lists (for the report's JavaScript), at the sample indices ``frames``."""
        idx = np.arange(len(self.t)) if frames is None else np.asarray(frames)
        return {"t": self.t[idx].tolist(), "q": self.q[idx].tolist(),
                "qf": self.qf[idx].tolist(), "lengths": self.lengths.tolist(),
                "elements": self.elements.tolist(), "complete": bool(self.complete)}


def shapes_of(scenario, resp) -> Shapes:
    """The :class:`Shapes` of a model Response (``resp.qf`` empty: rigid links)."""
    # elastic joints: the links are drawn where they are, at the link-side angles
    q = np.asarray(resp.q if getattr(resp, "qlink", None) is None else resp.qlink, float)
    qf = np.asarray(resp.qf, float).reshape(len(q), -1)
    if qf.shape[1] == 0:
        elements = np.zeros(q.shape[1], dtype=np.int64)
    else:
        elements = np.asarray(resp.info.get("elements")
                              or [lk.elements for lk in scenario.arm.links], dtype=np.int64)
    return Shapes(t=np.asarray(resp.t, float), q=q, qf=qf,
                  lengths=np.asarray(scenario.arm.lengths, float), elements=elements,
                  complete=scenario.model.kinematics == "complete")


def write_shapes(path: str | Path, scenario, resp) -> None:
    """Write ``shapes.npz`` (compressed; flexible coordinates in float32, ~1e-7 relative)."""
    from flexarm import io

    s = shapes_of(scenario, resp)
    buf = _io.BytesIO()
    np.savez_compressed(buf, t=s.t, q=s.q, qf=s.qf.astype(np.float32), lengths=s.lengths,
                        elements=s.elements, complete=np.array(s.complete))
    io.atomic_write_text(path, buf.getvalue())


def read_shapes(path: str | Path) -> Shapes:
    """Read ``shapes.npz``; a missing or damaged file is a ConfigError naming it."""
    from flexarm.errors import ConfigError

    try:
        with np.load(path, allow_pickle=False) as z:
            return Shapes(t=np.asarray(z["t"], float), q=np.asarray(z["q"], float),
                          qf=np.asarray(z["qf"], float), lengths=np.asarray(z["lengths"], float),
                          elements=np.asarray(z["elements"], np.int64),
                          complete=bool(z["complete"]))
    except (OSError, KeyError, ValueError, EOFError) as exc:
        raise ConfigError(str(path), "<file>", f"cannot be read as nodal shapes: {exc}") \
            from None


def node_positions(shapes: Shapes, magnify: float = 1.0) -> np.ndarray:
    """Points of the deformed centre line, shape (N, :attr:`Shapes.n_nodes`, 2), m.

    Parameters
    ----------
    shapes : Shapes
    magnify : float
        Deformation magnification K (1: the model's shape; 0: the rigid chain).
    """
    N, m = shapes.q.shape
    pts = [np.zeros((N, 1, 2))]
    r = np.zeros((N, 2))
    phi = np.zeros(N)
    off = 0
    for i in range(m):
        phi = phi + shapes.q[:, i]
        ne = int(shapes.elements[i])
        n = max(ne, 1)
        x = np.arange(1, n + 1) * shapes.lengths[i] / n                          # (n,)
        w = magnify * shapes.qf[:, off:off + 2 * ne:2] if ne else np.zeros((N, 1))  # (N, n)
        c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
        px = r[:, :1] + c * x - s * w
        pz = r[:, 1:] + s * x + c * w
        pts.append(np.stack([px, pz], axis=-1).reshape(N, n, 2))
        r = pts[-1][:, -1]
        if ne and shapes.complete:
            phi = phi + magnify * shapes.qf[:, off + 2 * ne - 1]
        off += 2 * ne
    return np.concatenate(pts, axis=1)
