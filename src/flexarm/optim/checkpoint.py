"""Checkpoints of an optimizer run: write, load, check the fingerprint, restore.

A checkpoint is one ``.npz`` file (:data:`CHECKPOINT_NAME`) holding the arrays
of the run and a JSON ``meta`` record.  Two flavours exist
(``Optimizer.checkpoint_mode``):

``"state"``
    Iterative optimizers (HS, IHS, GHS, random search) hand their full state
    (plain arrays) to the run context after every step; the checkpoint holds
    that state, the Generator's ``bit_generator.state`` and the run record.
``"replay"``
    Wrapped scipy solvers cannot be frozen mid-run.  Their checkpoint holds
    the Generator state at the start of the run and the log of every
    evaluated ``(X, F, G)``.  On resume the solver is rerun from the same
    Generator state and the logged evaluations are served from the log
    (checked row by row), so the problem is not evaluated again and the run
    continues to exactly the result of an uninterrupted one.

What may be resumed
-------------------
The checkpoint records a *fingerprint* of the run: the optimizer and its
settings, the seed, the problem's size and bounds, and an opaque, JSON-able
mapping given by the caller that describes the problem (the planning layer
puts the scenario, objective, profile, grid, ... there; this module knows
nothing of them).  Resuming with any difference in the fingerprint raises
:class:`CheckpointError` naming the first differing entry.  The *budget* is
not part of the fingerprint: resuming with a larger budget continues the run
(that is what resume is for); with a budget at or below the evaluations
already made the run ends at once with the checkpoint's best point (a replay
checkpoint is replayed to its end: its evaluations are served from the log).

A missing, empty, truncated, foreign or corrupted file raises
:class:`CheckpointError` as well, never another exception.
"""

from __future__ import annotations

import dataclasses
import io as _bytes_io
import json
import math
import os
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from flexarm.errors import ConfigError
from flexarm.io import atomic_write_text, to_jsonable

if TYPE_CHECKING:
    from .base import Optimizer
    from .context import RunContext

__all__ = [
    "CHECKPOINT_NAME",
    "RESULT_NAME",
    "CheckpointError",
    "fingerprint_difference",
    "load_checkpoint",
    "restore_checkpoint",
    "write_checkpoint",
]

CHECKPOINT_NAME = "checkpoint.npz"
RESULT_NAME = "result.json"
CHECKPOINT_FORMAT = "flexarm.optim checkpoint"
CHECKPOINT_VERSION = 2

_REQUIRED_META = {"format": str, "version": int, "optimizer": str, "settings": dict,
                  "mode": str, "problem": dict, "nfev": int, "rng_state": dict}


class CheckpointError(ConfigError):
    """A checkpoint cannot be used: unreadable, foreign, or made for a different run.

    Attributes
    ----------
    path : str
        The checkpoint file.
    reason : str
        One line saying what is wrong (e.g. "the checkpoint is for seed 0,
        this run asks seed 1").
    """

    def __init__(self, path: str | os.PathLike, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__("resume", self.path, reason)


def _short(value: Any, limit: int = 60) -> str:
    text = json.dumps(value) if not isinstance(value, str) else value
    return text if len(text) <= limit else text[: limit - 3] + "..."


def fingerprint_difference(old: Any, new: Any, path: str = "") -> tuple[str, Any, Any] | None:
    """First difference between two JSON-able fingerprints, or None if equal.

    Parameters
    ----------
    old, new : JSON-able values (dicts, lists, numbers, strings, None)
    path : str
        Dotted prefix of the entry (used in the recursion).

    Returns
    -------
    (key, old_value, new_value) or None
        ``key`` is the dotted path of the first differing leaf (list items by
        index), e.g. ``"scenario.limits.torque"``; a key present on one side
        only has the value ``"<absent>"`` on the other.
    """
    if isinstance(old, dict) and isinstance(new, dict):
        for key in list(new) + [k for k in old if k not in new]:
            sub = f"{path}.{key}" if path else str(key)
            if key not in old:
                return sub, "<absent>", new[key]
            if key not in new:
                return sub, old[key], "<absent>"
            diff = fingerprint_difference(old[key], new[key], sub)
            if diff is not None:
                return diff
        return None
    if isinstance(old, list) and isinstance(new, list) and len(old) == len(new):
        if all(not isinstance(v, dict | list) for v in old + new):
            return None if old == new else (path, old, new)
        for i, (a, b) in enumerate(zip(old, new, strict=True)):
            diff = fingerprint_difference(a, b, f"{path}.{i}" if path else str(i))
            if diff is not None:
                return diff
        return None
    return None if old == new else (path, old, new)


def _run_fingerprint(opt: Optimizer, ctx: RunContext, seed: int | None,
                     problem_fingerprint: Mapping[str, Any] | None) -> dict[str, Any]:
    """Everything that defines the run except the budget, as plain JSON values."""
    return to_jsonable({
        "problem": dict(problem_fingerprint or {}),
        "optimizer": opt.name,
        "settings": opt.settings_dict(),
        "seed": seed,
        "bounds": {"n_var": ctx.n_var, "n_con": ctx.n_con, "xl": ctx.xl, "xu": ctx.xu},
    })


def write_checkpoint(path: Path, opt: Optimizer, ctx: RunContext, meta_extra: dict) -> None:
    """Write the run's checkpoint atomically (nothing if no consistent state exists yet).

    ``meta_extra`` holds ``seed``, ``fingerprint`` (the caller's problem
    description) and, for replay mode, ``rng_state0``.
    """
    fp = _run_fingerprint(opt, ctx, meta_extra.get("seed"), meta_extra.get("fingerprint"))
    meta: dict[str, Any] = {
        "format": CHECKPOINT_FORMAT,
        "version": CHECKPOINT_VERSION,
        "optimizer": opt.name,
        "settings": opt.settings_dict(),
        "mode": opt.checkpoint_mode,
        "problem": fp,
        "budget": dataclasses.asdict(ctx.budget),
    }
    arrays: dict[str, np.ndarray] = {}
    if opt.checkpoint_mode == "state":
        snap = ctx.snapshot
        if snap is None:
            return
        meta.update(nfev=snap.nfev, nit=snap.nit, rng_state=snap.rng_state,
                    best_f=snap.best_f, best_cv=snap.best_cv)
        hb, ht = ctx.history(snap.nfev)
        if snap.best_x is not None:
            arrays["best_x"] = snap.best_x
        for k, v in snap.state.items():
            arrays[f"state__{k}"] = v
    else:
        hb, ht = ctx.history()
        LX, LF, LG = ctx.log_arrays()
        meta.update(nfev=ctx.nfev, rng_state=meta_extra["rng_state0"])
        arrays.update(log_X=LX, log_F=LF, log_G=LG)
    meta["elapsed"] = float(ht[-1]) if ht.size else 0.0
    arrays["hist_best"] = hb
    arrays["hist_time"] = ht
    arrays["meta"] = np.array(json.dumps(to_jsonable(meta)))
    buf = _bytes_io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_text(path, buf.getvalue())


def load_checkpoint(path: str | os.PathLike) -> tuple[dict, dict[str, np.ndarray]]:
    """Read a checkpoint file: ``(meta, arrays)``.

    Raises
    ------
    CheckpointError
        The file is missing, empty, truncated, corrupted, or not a flexarm
        checkpoint of this version.
    """
    path = Path(path)
    try:
        if path.stat().st_size == 0:
            raise CheckpointError(path, "the checkpoint file is empty")
        data = np.load(path, allow_pickle=False)
        if not isinstance(data, np.lib.npyio.NpzFile):  # a bare .npy array
            raise CheckpointError(path, "the file is not a flexarm checkpoint (not an .npz)")
        with data:
            arrays = {k: data[k] for k in data.files}
    except CheckpointError:
        raise
    except FileNotFoundError:
        raise CheckpointError(path, "there is no checkpoint file") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise CheckpointError(path, "the checkpoint file is truncated or corrupted "
                              f"({type(exc).__name__})") from None
    if "meta" not in arrays:
        raise CheckpointError(path, "the file is not a flexarm checkpoint (no meta record)")
    try:
        meta = json.loads(str(arrays.pop("meta")))
    except (ValueError, TypeError):
        raise CheckpointError(path, "the checkpoint's meta record is corrupted") from None
    if not isinstance(meta, dict) or meta.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(path, "the file is not a flexarm checkpoint")
    if meta.get("version") != CHECKPOINT_VERSION:
        raise CheckpointError(path, f"the checkpoint has version {meta.get('version')!r}, "
                              f"this flexarm reads version {CHECKPOINT_VERSION}")
    for key, typ in _REQUIRED_META.items():
        if not isinstance(meta.get(key), typ):
            raise CheckpointError(path, f"the checkpoint's meta record lacks a valid {key!r}")
    need = ["hist_best", "hist_time"] + (["log_X", "log_F", "log_G"]
                                         if meta["mode"] == "replay" else [])
    missing = [k for k in need if k not in arrays]
    if missing:
        raise CheckpointError(path, "the checkpoint lacks the arrays " + ", ".join(missing))
    return meta, arrays


def _check_fingerprint(path: Path, meta: dict, fp: dict) -> None:
    old = meta["problem"]
    # a seed the caller did not fix (Generator given) cannot be compared
    if old.get("seed") is None or fp.get("seed") is None:
        old = {**old, "seed": None}
        fp = {**fp, "seed": None}
    diff = fingerprint_difference(old, fp)
    if diff is None:
        return
    key, a, b = diff
    if key.startswith("problem."):
        key = key[len("problem."):]
    if key.startswith("bounds"):
        raise CheckpointError(path, "the checkpoint is for a problem of other size or bounds "
                              f"({key} {_short(a)}, this run {_short(b)})")
    raise CheckpointError(path, f"the checkpoint is for {key} {_short(a)}, "
                          f"this run asks {key} {_short(b)}")


def restore_checkpoint(path: Path, opt: Optimizer, ctx: RunContext, meta_extra: dict
                       ) -> dict[str, np.ndarray] | None:
    """Check the fingerprint and load the checkpoint into ``ctx``.

    Returns the optimizer state of a ``"state"`` checkpoint (None for replay).

    Raises
    ------
    CheckpointError
        Unreadable checkpoint, or one made for a different run (see the module
        docstring for what must agree).
    """
    meta, arrays = load_checkpoint(path)
    fp = _run_fingerprint(opt, ctx, meta_extra.get("seed"), meta_extra.get("fingerprint"))
    _check_fingerprint(path, meta, fp)
    if meta["mode"] != opt.checkpoint_mode:
        raise CheckpointError(path, f"the checkpoint has mode {meta['mode']!r}, "
                              f"{opt.name} writes {opt.checkpoint_mode!r}")
    try:
        ctx.rng.bit_generator.state = meta["rng_state"]
        if meta["mode"] == "replay":
            LX, LF, LG, LT = (np.asarray(arrays[k], dtype=float)
                              for k in ("log_X", "log_F", "log_G", "hist_time"))
            n = LX.shape[0]
            if (LX.shape != (n, ctx.n_var) or LF.shape != (n,) or LG.shape != (n, ctx.n_con)
                    or LT.shape != (n,)):
                raise ValueError("log shapes")
            ctx._replay = (LX, LF, LG, LT)
            if n > ctx.budget.max_nfev:
                # a budget below the logged evaluations ends with the checkpoint's best
                # point: replay the whole log (no new evaluation), do not stop inside it at
                # a worse best-so-far
                ctx.budget = dataclasses.replace(ctx.budget, max_nfev=n)
            return None
        nfev = int(meta["nfev"])
        hb, ht = np.asarray(arrays["hist_best"], float), np.asarray(arrays["hist_time"], float)
        if hb.shape != (nfev,) or ht.shape != (nfev,):
            raise ValueError("history shapes")
        best_x = arrays.get("best_x")
        if best_x is not None and best_x.shape != (ctx.n_var,):
            raise ValueError("best_x shape")
        ctx.elapsed_before = float(meta["elapsed"])
        ctx.nfev = nfev
        ctx.nit = int(meta["nit"])
        ctx.best_f = float(meta["best_f"]) if meta["best_f"] is not None else math.inf
        ctx.best_cv = float(meta["best_cv"]) if meta["best_cv"] is not None else math.inf
    except (KeyError, ValueError, TypeError) as exc:
        raise CheckpointError(path, f"the checkpoint is inconsistent ({exc})") from None
    ctx.best_x = best_x
    ctx._hist_best = [hb]
    ctx._hist_time = [ht]
    ctx._best_feasible = float(hb[-1]) if hb.size else math.inf
    ctx._last_ckpt_nfev = ctx.nfev
    return {k[len("state__"):]: v for k, v in arrays.items() if k.startswith("state__")}
