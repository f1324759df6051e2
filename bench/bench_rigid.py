"""Benchmark: the fused rigid kernel vs today's rigid evaluation (issue 12, target 1).

Candidates per second on one core (``NUMBA_NUM_THREADS=1``, no ``parallel=True``), on
paper-table3, for DLCC (T = 2 s) and minimum time (tip mass 0), trapezoid and spline,
batches of 64 random designs. Each figure is the best of several repeats and is
printed with its ratio against the baseline measured in the same run:

* baseline: ``DLCCProblem.evaluate`` / ``MinTimeProblem.evaluate`` on the default
  2001-sample grid (every margin: kinematic, singularity, end point, torque);
  also ``rigid_mass_bounds`` / ``bands`` alone (the part the kernel replaces);
* kernel: ``dlcc_batch`` / ``mintime_batch`` on the adapted grid at per_piece = 64,
  128, 256 and 285 (N = (m (P+1) - 1) per_piece + 1 = 1996 nominal; the kernel skips
  the zero-width pairs, so fewer distinct samples), and on the uniform 2001 grid,
  including the conversion of the design vectors to breaks/coef (numpy, below).

Target: >= 10,000 candidates/s. Run: .venv/bin/python bench/bench_rigid.py (< 1 min).
"""

from __future__ import annotations

import os
import time
from math import comb

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from flexarm.config import load_preset  # noqa: E402
from flexarm.planning import _rigid_kernel as rk  # noqa: E402
from flexarm.planning import make  # noqa: E402
from flexarm.profiles import Spline, _clamped_spline_slopes  # noqa: E402

B = 64
TARGET = 10_000.0


# Design vectors -> piecewise polynomials (the profile interface H1 is adding to
# profiles.py; this stand-in is the same construction as tests/planning/test_rigid_kernel.py).
def trapezoid_pp(x, q0, q1):
    za, zb = x[:, 0::2], x[:, 1::2]
    d = q1 - q0
    c = 1.0 / (1.0 + zb - za)
    w = 1.0 - zb
    Bn, m = za.shape
    coef = np.zeros((Bn, m, 3, 5))
    coef[:, :, 0, 0] = q0
    coef[:, :, 0, 3] = 2 * c * d / za**2
    coef[:, :, 0, 4] = -c * d / za**3
    coef[:, :, 1, 0] = q0 + d * c * za
    coef[:, :, 1, 1] = 2 * c * d
    poly = [2 * comb(3, i) - comb(4, i) for i in range(5)]
    for i in range(5):
        coef[:, :, 2, i] = -d * c * w * poly[i] * (-1.0 / w) ** i
    coef[:, :, 2, 0] += q0 + d
    breaks = np.stack([np.zeros((Bn, m)), za, zb, np.ones((Bn, m))], axis=-1)
    return breaks, coef


def spline_pp(x, q0, q1):
    t, y = Spline(n_joints=len(q0)).knots(x, q0, q1)
    s = _clamped_spline_slopes(t, y)
    h = np.diff(t, axis=-1)
    dy = np.diff(y, axis=-1) / h
    s0, s1 = s[..., :-1], s[..., 1:]
    return t, np.stack([y[..., :-1], s0, (3 * dy - 2 * s0 - s1) / h,
                        (s0 + s1 - 2 * dy) / h**2], axis=-1)


PP = {"trapezoid": trapezoid_pp, "spline": spline_pp}


def best_of(fn, repeats: int, window: float = 0.0) -> float:
    """Smallest wall time of at least ``repeats`` calls (and ``window`` seconds), s.

    The machine is shared: the best of many short calls is the figure least
    disturbed by other processes.
    """
    best = np.inf
    t_end = time.perf_counter() + window
    k = 0
    while k < repeats or time.perf_counter() < t_end:
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
        k += 1
    return best


def bench_case(sc, obj: str, prof: str, rows: list) -> None:
    """Baseline and kernel figures of one (objective, profile) on paper-table3."""
    arm = sc.arm
    pd = make(sc, "dlcc", prof)
    pb = pd if obj == "dlcc" else make(sc, "min-time", prof)
    X = pd.repair(pd.xl + np.random.default_rng(0).random((B, pd.n_var)) * (pd.xu - pd.xl))
    q0, q1 = pd.q0, pd.q1
    pb.evaluate(X[:4])
    base = B / best_of(lambda: pb.evaluate(X), 5)
    part = pb.rigid_mass_bounds if obj == "dlcc" else pb.bands
    base_part = B / best_of(lambda: part(X), 5)
    print(f"{obj:8s} {prof:9s} baseline evaluate (2001 grid): {base:8.0f}/s   "
          f"{'rigid_mass_bounds' if obj == 'dlcc' else 'bands'} alone: {base_part:8.0f}/s")

    def run(pp, zeta):
        br, cf = PP[prof](X, q0, q1)
        if obj == "dlcc":
            return rk.dlcc_batch(arm, br, cf, pp, pd.duration, 0.0, 0.0, pd.mass_max, zeta=zeta)
        return rk.mintime_batch(arm, br, cf, pp, pb.payload, 0.0, zeta=zeta)

    for label, pp, zeta in (("pp=64", 64, None), ("pp=128", 128, None), ("pp=256", 256, None),
                            ("pp=285", 285, None), ("uniform 2001", None, pd.zeta)):
        run(pp, zeta)
        if zeta is None:
            nz = rk.profile_states(*PP[prof](X, q0, q1), per_piece=pp)[0]
            ns = f"N={(2 * 4 - 1) * pp + 1} ({np.mean([z.size for z in nz]):.0f} distinct)"
        else:
            ns = f"N={zeta.size}"
        rate = B / best_of(lambda pp=pp, zeta=zeta: run(pp, zeta), 15, 0.5)
        flag = "ok" if rate >= TARGET else "BELOW TARGET"
        print(f"    kernel {label:13s} {ns:24s} {rate:9.0f}/s  x{rate / base:7.1f} "
              f"vs evaluate, x{rate / base_part:6.1f} vs part  [{flag}]")
        rows.append((obj, prof, label, rate, base))


def main() -> None:
    t_start = time.perf_counter()
    sc = load_preset("paper-table3")
    t0 = time.perf_counter()
    pd = make(sc, "dlcc", "trapezoid")
    b1, c1 = trapezoid_pp(np.array([[0.25, 0.75, 0.25, 0.75]]), pd.q0, pd.q1)
    rk.dlcc_batch(sc.arm, b1, c1, 8, 2.0, 0.0, 0.0, 1e3)
    rk.mintime_batch(sc.arm, b1, c1, 8, 0.0, 0.0)
    print(f"first kernel calls (numba compile or cache load): {time.perf_counter() - t0:.2f} s")
    print(f"paper-table3, batch of {B}, one core; candidates/s (best of >= 0.5 s of repeats); "
          f"ratio = kernel / baseline\n")
    rows: list = []
    for prof in ("trapezoid", "spline"):
        for obj in ("dlcc", "min-time"):
            bench_case(sc, obj, prof, rows)
    worst = min(r[3] for r in rows if r[2] in ("pp=285", "uniform 2001"))
    print(f"\nslowest kernel figure at N ~ 2001: {worst:.0f}/s (target {TARGET:.0f}/s); "
          f"total bench time {time.perf_counter() - t_start:.1f} s")


if __name__ == "__main__":
    main()
