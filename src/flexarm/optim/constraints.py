"""Constraint handling: Deb's feasibility rules and a static penalty.

A candidate is described by its objective ``f`` (to minimize) and its total
constraint violation

.. math:: \\mathrm{cv}(x) = \\sum_j \\max(0, g_j(x)),

so that ``cv == 0`` means feasible.  A failed evaluation (``f`` nan or inf, or a
nan constraint) is mapped to ``f = +inf, cv = +inf``: infeasible and worse than
every other candidate, never an exception.

Deb's rules (Deb 2000, *Comput. Methods Appl. Mech. Engrg.* 186, 311-338):

1. a feasible candidate beats an infeasible one;
2. of two feasible candidates the smaller objective wins;
3. of two infeasible candidates the smaller total violation wins.

The penalty method ranks by ``f + r * cv`` with a fixed factor ``r``.
"""

from __future__ import annotations

import enum

import numpy as np

__all__ = [
    "ConstraintHandling",
    "sanitize",
    "total_violation",
    "deb_key",
    "rank",
    "better",
    "better_one",
    "best_index",
    "penalty_fitness",
]


class ConstraintHandling(enum.StrEnum):
    """How candidates are compared inside an optimizer."""

    DEB = "deb"
    PENALTY = "penalty"


def total_violation(G: np.ndarray) -> np.ndarray:
    """Total constraint violation.

    Parameters
    ----------
    G : ndarray, shape (pop, n_con)
        Constraint values, feasible iff all ``<= 0``.  ``n_con`` may be 0.

    Returns
    -------
    cv : ndarray, shape (pop,)
        ``sum(max(G, 0))`` per row; ``inf`` where a row contains nan.
    """
    G = np.asarray(G, dtype=float)
    if G.ndim != 2:
        raise ValueError(f"G must have shape (pop, n_con), got {G.shape}")
    if G.shape[1] == 0:
        return np.zeros(G.shape[0])
    with np.errstate(invalid="ignore"):
        cv = np.sum(np.maximum(G, 0.0), axis=1)
    cv[np.isnan(G).any(axis=1)] = np.inf
    return cv


def sanitize(F: np.ndarray, G: np.ndarray, n_con: int) -> tuple[np.ndarray, np.ndarray]:
    """Objective and total violation of a batch, with failures made worst.

    Parameters
    ----------
    F : array_like, shape (pop,)
        Objective values as returned by ``Problem.evaluate``.
    G : array_like, shape (pop, n_con)
        Constraint values; for ``n_con == 0`` any array of size 0 is accepted.
    n_con : int
        Number of constraints of the problem.

    Returns
    -------
    f : ndarray, shape (pop,)
        Copy of ``F`` with nan and +-inf replaced by ``+inf``.
    cv : ndarray, shape (pop,)
        Total violation, ``inf`` where ``f`` is not finite.
    """
    f = np.array(F, dtype=float).reshape(-1)
    pop = f.shape[0]
    G = np.asarray(G, dtype=float)
    G = np.zeros((pop, 0)) if n_con == 0 and G.size == 0 else G.reshape(pop, n_con)
    cv = total_violation(G)
    bad = ~np.isfinite(f)
    f[bad] = np.inf
    cv[bad] = np.inf
    return f, cv


def deb_key(f: np.ndarray, cv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lexicographic sort key implementing Deb's rules.

    Returns
    -------
    primary : ndarray of bool, shape (pop,)
        True for infeasible candidates (sorted after feasible ones).
    secondary : ndarray, shape (pop,)
        ``f`` for feasible candidates, ``cv`` for infeasible ones.
    """
    infeasible = cv > 0
    return infeasible, np.where(infeasible, cv, f)


def penalty_fitness(f: np.ndarray, cv: np.ndarray, factor: float) -> np.ndarray:
    """Static penalty ``f + factor * cv`` (``inf`` for failed evaluations)."""
    with np.errstate(invalid="ignore"):
        out = f + factor * cv
    out[np.isnan(out)] = np.inf
    return out


def rank(
    f: np.ndarray,
    cv: np.ndarray,
    handling: ConstraintHandling = ConstraintHandling.DEB,
    penalty: float = 1e6,
) -> np.ndarray:
    """Indices sorting candidates from best to worst (stable).

    Parameters
    ----------
    f, cv : ndarray, shape (pop,)
        Objectives and total violations.
    handling : ConstraintHandling
        Deb's rules or the static penalty.
    penalty : float
        Penalty factor (used only by ``PENALTY``).

    Returns
    -------
    order : ndarray of int, shape (pop,)
        Ties keep their original order, so earlier candidates win ties.
    """
    if ConstraintHandling(handling) is ConstraintHandling.PENALTY:
        return np.argsort(penalty_fitness(f, cv, penalty), kind="stable")
    primary, secondary = deb_key(f, cv)
    return np.lexsort((secondary, primary))


def better(
    f1: np.ndarray,
    cv1: np.ndarray,
    f2: np.ndarray,
    cv2: np.ndarray,
    handling: ConstraintHandling = ConstraintHandling.DEB,
    penalty: float = 1e6,
) -> np.ndarray:
    """Elementwise "candidate 1 is strictly better than candidate 2".

    Parameters
    ----------
    f1, cv1, f2, cv2 : ndarray, shape (k,) or scalars
        Objectives and total violations of the two sides.

    Returns
    -------
    ndarray of bool, shape (k,)
    """
    f1, cv1, f2, cv2 = (np.asarray(a, dtype=float) for a in (f1, cv1, f2, cv2))
    if ConstraintHandling(handling) is ConstraintHandling.PENALTY:
        return penalty_fitness(np.atleast_1d(f1), np.atleast_1d(cv1), penalty) < (
            penalty_fitness(np.atleast_1d(f2), np.atleast_1d(cv2), penalty)
        )
    feas1, feas2 = cv1 <= 0, cv2 <= 0
    both_feas = feas1 & feas2
    both_inf = ~feas1 & ~feas2
    return np.atleast_1d((feas1 & ~feas2) | (both_feas & (f1 < f2)) | (both_inf & (cv1 < cv2)))


def better_one(
    f1: float,
    cv1: float,
    f2: float,
    cv2: float,
    handling: ConstraintHandling = ConstraintHandling.DEB,
    penalty: float = 1e6,
) -> bool:
    """Scalar version of :func:`better` (fast path for one-at-a-time updates)."""
    if handling is ConstraintHandling.PENALTY:
        p1 = penalty_fitness(np.array([f1]), np.array([cv1]), penalty)[0]
        p2 = penalty_fitness(np.array([f2]), np.array([cv2]), penalty)[0]
        return bool(p1 < p2)
    feas1, feas2 = cv1 <= 0, cv2 <= 0
    if feas1 and feas2:
        return bool(f1 < f2)
    if feas1 != feas2:
        return bool(feas1)
    return bool(cv1 < cv2)


def best_index(
    f: np.ndarray,
    cv: np.ndarray,
    handling: ConstraintHandling = ConstraintHandling.DEB,
    penalty: float = 1e6,
) -> int:
    """Index of the best candidate (first one on ties)."""
    return int(rank(f, cv, handling, penalty)[0])


def check_handling(prefix: str, s: object) -> None:
    """Validate the ``constraint_handling`` and ``penalty`` fields of a settings object.

    ``constraint_handling`` is converted to :class:`ConstraintHandling` in place
    (the settings are frozen dataclasses); a bad value raises ConfigError naming
    ``{prefix}.constraint_handling``.
    """
    from flexarm.errors import ConfigError
    from flexarm.validate import check_range

    try:
        object.__setattr__(s, "constraint_handling", ConstraintHandling(s.constraint_handling))
    except ValueError:
        raise ConfigError(
            f"{prefix}.constraint_handling",
            s.constraint_handling,
            f"one of {', '.join(c.value for c in ConstraintHandling)}",
        ) from None
    check_range(f"{prefix}.penalty", s.penalty, 0, lo_open=True)
