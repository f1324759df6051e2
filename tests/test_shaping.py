"""Input shaping (issue 23, part 3): impulses against the closed forms and published fits,
the shaped pieces against a brute-force convolution, a single-mode oscillator solved by
scipy, the tuning to the first locked-joint mode, and bad inputs."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flexarm import shaping
from flexarm.cli import main
from flexarm.errors import ConfigError
from flexarm.profiles import BSpline, Quintic, ShapedProfile, Spline, Trapezoid, get_profile
from flexarm.profiles.shapers import Shaper, residual_vibration


# ----------------------------------------------------------------------- impulses
@pytest.mark.parametrize("zeta", [0.0, 0.03, 0.15])
def test_zv_zvd_impulses_are_singer_seering_closed_forms(zeta):
    f = 2.5
    wd = 2 * math.pi * f * math.sqrt(1 - zeta**2)
    K = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    A, t = Shaper("zv", f, zeta).impulses()
    np.testing.assert_allclose(A, [1 / (1 + K), K / (1 + K)], rtol=1e-14)
    np.testing.assert_allclose(t, [0, math.pi / wd], rtol=1e-14)
    A, t = Shaper("zvd", f, zeta).impulses()
    np.testing.assert_allclose(A, np.array([1, 2 * K, K * K]) / (1 + K) ** 2, rtol=1e-14)
    np.testing.assert_allclose(t, [0, math.pi / wd, 2 * math.pi / wd], rtol=1e-14)


def test_undamped_ei_is_singhose_closed_form():
    V = 0.05
    A, t = Shaper("ei", 1.0, 0.0).impulses()
    np.testing.assert_allclose(A, [(1 + V) / 4, (1 - V) / 2, (1 + V) / 4], rtol=1e-14)
    np.testing.assert_allclose(t, [0, 0.5, 1.0], rtol=1e-14)


@pytest.mark.parametrize("zeta", [0.02, 0.05, 0.1])
def test_damped_ei_matches_singhose_curve_fit(zeta):
    # Singhose, Seering & Singer (1994) / Singhose's review (2009), Table: the fitted
    # amplitudes and middle time of the damped EI shaper, V = 5 % (independent of the
    # solve of the EI conditions in flexarm.profiles.shapers)
    V, z = 0.05, zeta
    A1 = 0.24968 + 0.24961 * V + 0.80008 * z + 1.23328 * V * z + 0.49599 * z**2 \
        + 3.17316 * V * z**2
    A3 = 0.25149 + 0.21474 * V - 0.83249 * z + 1.41251 * V * z + 0.85181 * z**2 \
        - 4.90094 * V * z**2
    t2 = (0.49990 + 0.46159 * V * z + 4.26169 * V * z**2 + 1.75601 * V * z**3
          + 8.57843 * V**2 * z - 108.644 * V**2 * z**2 + 336.989 * V**2 * z**3)
    sh = Shaper("ei", 1.0, zeta)
    A, t = sh.impulses()
    Td = sh.damped_period
    np.testing.assert_allclose(A, [A1, 1 - A1 - A3, A3], atol=1e-3)
    assert t[1] / Td == pytest.approx(t2, abs=3e-3)
    # the fit takes t3 = T_d; the exact EI conditions put it within 0.5 % of T_d
    assert t[2] / Td == pytest.approx(1.0, abs=5e-3)


@pytest.mark.parametrize("kind", ["zv", "zvd", "ei"])
@pytest.mark.parametrize("zeta", [0.0, 0.08])
def test_residual_vibration_at_design_frequency(kind, zeta):
    sh = Shaper(kind, 3.0, zeta)
    w = sh.omega
    expected = 0.05 if kind == "ei" else 0.0
    assert sh.residual(w) == pytest.approx(expected, abs=1e-12)
    assert np.sum(sh.impulses()[0]) == pytest.approx(1.0, abs=1e-14)
    h = 1e-5 * w
    slope = (sh.residual(w + h) - sh.residual(w - h)) / (2 * h) * w
    if kind in ("zvd", "ei"):       # flat at the design frequency (ZV: a V-shaped zero)
        assert abs(slope) < 1e-6


def test_residual_vibration_against_a_damped_oscillator_solved_by_scipy():
    # impulses of a shaper into x'' + 2 z w x' + w^2 x = 0: each impulse A_i sets a
    # velocity jump; the residual after the last is the amplitude of the free vibration
    w, z = 2 * math.pi * 1.7, 0.06
    sh = Shaper("zv", 1.7 * 1.15, z)        # 15 % frequency error: V is not zero
    A, t = sh.impulses()

    def free(y0, t0, t1):
        sol = solve_ivp(lambda _, y: [y[1], -2 * z * w * y[1] - w * w * y[0]], (t0, t1), y0,
                        rtol=1e-11, atol=1e-13)
        return sol.y[:, -1]

    y = np.zeros(2)
    for k in range(len(A)):
        y = y + [0.0, A[k]]
        if k + 1 < len(A):
            y = free(y, t[k], t[k + 1])
    wd = w * math.sqrt(1 - z * z)
    # amplitude of the damped free vibration from (x, v) at the last impulse
    amp = math.hypot(y[0], (y[1] + z * w * y[0]) / wd)
    single = 1.0 / wd                       # one unit impulse at t[-1]
    assert amp / single == pytest.approx(float(sh.residual(w, z)), rel=1e-8)


# ----------------------------------------------------------------------- pieces
def _families():
    return [Trapezoid(n_joints=2), Spline(n_joints=2), Quintic(n_joints=2),
            BSpline(n_joints=2, control_points=4)]


@pytest.mark.parametrize("kind", ["zv", "zvd", "ei"])
@pytest.mark.parametrize("family", range(4))
def test_shaped_pieces_equal_the_convolution(kind, family, rng):
    base = _families()[family]
    q0, q1 = np.array([0.2, -0.4]), np.array([1.1, 0.5])
    base = base.for_task(q0, q1, np.full(2, -np.inf), np.full(2, np.inf))
    T = 1.3
    prof = ShapedProfile(n_joints=2, base=base, shaper=kind).bound(3.1, 0.04, T)
    lo, hi = base.bounds()
    X = base.repair(lo + rng.random((3, base.n_params)) * (hi - lo))
    pp = prof.pieces(X, q0, q1)
    assert pp.shape[3] == base.pieces(X, q0, q1).shape[3]      # same degree
    z = np.linspace(0, 1, 4001)
    q, dq, ddq = pp.evaluate(z)
    A, t = prof.impulses()
    s = 1 - t[-1] / T
    ref = [np.zeros_like(q) for _ in range(3)]
    for a, ti in zip(A, t, strict=True):
        u = (z - ti / T) / s
        inside = ((u > 0) & (u < 1))[None, :, None]
        qu, dqu, ddqu = base.evaluate(X, np.clip(u, 0, 1), q0, q1)
        ref[0] += a * qu
        ref[1] += a * np.where(inside, dqu / s, 0.0)
        ref[2] += a * np.where(inside, ddqu / s**2, 0.0)
    np.testing.assert_allclose(q, ref[0], atol=1e-12)
    np.testing.assert_allclose(dq, ref[1], atol=1e-9)
    # q'' may jump at a break: compare away from the breaks
    far = np.min(np.abs(z[:, None] - pp.breaks.reshape(-1)[None, :]), axis=1) > 1e-6
    np.testing.assert_allclose(ddq[:, far], ref[2][:, far], atol=1e-8)
    np.testing.assert_allclose(q[:, 0], np.broadcast_to(q0, (3, 2)), atol=1e-14)
    np.testing.assert_allclose(q[:, -1], np.broadcast_to(q1, (3, 2)), atol=1e-14)


def test_shaped_exact_peaks_against_dense_sampling(rng):
    prof = get_profile("trapezoid", 2, shaper="zvd").bound(4.0, 0.02, 1.0)
    q0, q1 = np.array([0.0, 0.3]), np.array([1.2, -0.6])
    X = prof.repair(rng.random((4, 4)))
    d1 = prof.pieces(X, q0, q1).derivative()
    v, _ = d1.peak_abs()
    a, _ = d1.derivative().peak_abs()
    _, dq, ddq = prof.pieces(X, q0, q1).evaluate(np.linspace(0, 1, 200001))
    np.testing.assert_allclose(v, np.abs(dq).max(axis=1), rtol=1e-8)
    np.testing.assert_allclose(a, np.abs(ddq).max(axis=1), rtol=1e-4)
    assert np.all(a >= np.abs(ddq).max(axis=1) * (1 - 1e-12))


# ----------------------------------------------------------------------- single-mode test
def _residual_of(prof, x, w, z, T, settle=3.0, n=30001):
    """Residual amplitude after T of a mass on a spring-damper whose base follows the
    profile (q0 = 0, q1 = 1): x'' + 2 z w (x' - y') + w^2 (x - y) = 0, solved by
    scipy.signal.lsim (transfer function (2 z w s + w^2) / (s^2 + 2 z w s + w^2))."""
    from scipy import signal

    t = np.linspace(0.0, T + settle, n)
    y, _, _ = prof.evaluate(x, np.clip(t / T, 0.0, 1.0), np.zeros(1), np.ones(1))
    sys = signal.TransferFunction([2 * z * w, w * w] if z > 0 else [w * w],
                                  [1.0, 2 * z * w, w * w])
    _, out, _ = signal.lsim(sys, y[0, :, 0], t, interp=True)
    return np.abs(out[t >= T] - 1.0).max()


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_zvd_shaped_motion_leaves_under_one_percent_of_the_unshaped_residual(zeta):
    T, f = 1.0, 3.3
    w = 2 * math.pi * f
    x = np.array([0.2, 0.8])
    base = Trapezoid(n_joints=1)

    def shaped(kind, freq):
        return ShapedProfile(n_joints=1, base=base, shaper=kind).bound(freq, zeta, T)

    unshaped = _residual_of(base, x, w, zeta, T)
    assert unshaped > 0.01           # the plain trapezoid leaves a clear vibration
    res = {k: _residual_of(shaped(k, f), x, w, zeta, T) for k in ("zv", "zvd")}
    assert res["zvd"] < 0.01 * unshaped
    assert res["zv"] < 0.01 * unshaped
    # 20 % frequency error: ZVD is more robust than ZV
    off = {k: _residual_of(shaped(k, 1.2 * f), x, w, zeta, T) for k in ("zv", "zvd")}
    assert off["zvd"] < off["zv"]


# ----------------------------------------------------------------------- tuning, planning
def test_first_mode_damping_is_the_configured_ratio(table3):
    sc = replace(table3, model=replace(table3.model, kind="small", damping_ratio=0.04),
                 arm=table3.arm.with_payload(2.0, 0.0))
    f, z = shaping.first_mode(sc)
    assert z == pytest.approx(0.04, rel=1e-12)
    from flexarm.dynamics.modal import locked_modes
    from flexarm.models import get_model
    w = locked_modes(get_model(sc.model), sc.arm, shaping.start_pose(sc)).omega[0]
    assert f == pytest.approx(w / (2 * math.pi), rel=1e-12)
    # a heavier payload lowers the first frequency
    f2, _ = shaping.first_mode(replace(sc, arm=sc.arm.with_payload(6.0, 0.0)))
    assert f2 < f


def test_shaped_rigid_dlcc_margins_match_a_brute_force_check(table3, tmp_path):
    from flexarm.dynamics import rigid
    from flexarm.planning.api import plan
    from flexarm.simulation import simulate

    res = plan(table3, "dlcc", "trapezoid", budget=60, seed=1, shaper="zv",
               shaper_frequency=5.0)
    assert res.profile_options["shaper_damping"] == 0.0    # the rigid preset: undamped
    assert res.info["shaper"]["frequency_hz"] == 5.0
    lo, hi = res.info["shaper"]["frequency_range_hz"]
    assert 0 < lo <= hi
    sc = replace(table3, arm=table3.arm.with_payload(res.payload, table3.arm.payload.inertia))
    sim = simulate(sc, "trapezoid", res.x, samples=20001, **res.profile_options)
    mg = {m.name: m for m in sim.margins}
    assert mg["torque"].value == pytest.approx(res.margins[3].value, abs=2e-3)
    # brute force: the shaped motion's torques on a fine uniform grid
    prof = shaping.bind(get_profile("trapezoid", 2, **res.profile_options), sc, 2.0)
    from flexarm.planning.base import joint_endpoints
    q0, q1 = joint_endpoints(sc)
    z = np.linspace(0, 1, 200001)
    q, dq, ddq = prof.pieces(res.x, q0, q1).evaluate(z)
    tau = rigid.inverse_dynamics(sc.arm, q[0], dq[0] / 2.0, ddq[0] / 4.0)
    peak = np.max(np.abs(tau).max(axis=0) / np.asarray(sc.arm.limits.torque))
    assert 1 - peak == pytest.approx(mg["torque"].value, abs=1e-4)
    assert res.feasible


# ----------------------------------------------------------------------- bad inputs
PLAN = ["plan", "--preset", "paper-table3", "--model", "rigid", "--budget", "10", "-q"]


@pytest.mark.parametrize("args, text", [
    (["--objective", "min-time", "--shaper", "zvd"], "--shaper = 'zvd': is not supported"),
    (["--objective", "dlcc", "--profile", "spline", "--spline-parameterization", "via",
      "--shaper", "zv"], "cannot take --spline-parameterization via"),
    (["--objective", "dlcc", "--shaper-frequency", "3"], "needs --shaper"),
    (["--objective", "dlcc", "--shaper", "zv", "--shaper-frequency", "-1"], "> 0"),
    (["--objective", "dlcc", "--shaper", "zv", "--shaper-damping", "1.5"], "[0, 1)"),
    (["--objective", "dlcc", "--shaper", "zvd", "--shaper-frequency", "0.4"],
     "not shorter than the motion's T"),
])
def test_bad_shaper_inputs_are_one_line_errors(tmp_path, capsys, args, text):
    out = tmp_path / "o"
    assert main(PLAN + args + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and text in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_shaper_with_open_loop_torques_is_refused(tmp_path, capsys):
    csv = tmp_path / "t.csv"
    csv.write_text("t,tau1,tau2\n0,0,0\n1,0,0\n")
    assert main(["simulate", "--preset", "paper-table3", "--torques", str(csv), "--shaper",
                 "zv", "--out", str(tmp_path / "s"), "-q"]) == 2
    assert "profile options" in capsys.readouterr().err


def test_shaped_profile_unbound_is_refused():
    prof = get_profile("trapezoid", 2, shaper="zv")
    with pytest.raises(ConfigError, match="not tuned|not bound"):
        prof.pieces(np.array([0.2, 0.8, 0.2, 0.8]), np.zeros(2), np.ones(2))


def test_residual_vibration_shapes():
    v = residual_vibration([0.5, 0.5], [0.0, 0.1], np.linspace(1, 50, 7), 0.0)
    assert v.shape == (7,)


def test_compare_and_simulate_take_the_shaper(tmp_path):
    import json

    assert main(["compare", "--preset", "paper-table3", "--objective", "dlcc", "--shaper", "zv",
                 "--shaper-frequency", "6", "--optimizers", "de", "--seeds", "1", "--budget",
                 "20", "-q", "--out", str(tmp_path / "c")]) == 0
    info = json.loads((tmp_path / "c" / "compare.json").read_text())
    assert info["profile"] == "trapezoid"
    for kind in ("zv", None):
        out = tmp_path / f"s{kind}"
        args = ["simulate", "--preset", "paper-table3", "--params", "0.3,0.7,0.3,0.7",
                "--no-plots", "-q", "--out", str(out)]
        assert main(args + (["--shaper", kind, "--shaper-frequency", "6"] if kind else [])) == 0
    shaped, plain = (json.loads((tmp_path / n / "result.json").read_text())
                     for n in ("szv", "sNone"))
    assert shaped["profile_options"] == {"shaper": "zv", "shaper_frequency": 6.0}
    # the cruise is convolved into the same plateau of the shortened motion: the peak
    # velocity is the unshaped one times T / (T - t_last), t_last = 1 / (2 * 6 Hz)
    T = 2.0
    np.testing.assert_allclose(shaped["peak_velocity"],
                               np.array(plain["peak_velocity"]) * T / (T - 1 / 12), rtol=1e-9)
