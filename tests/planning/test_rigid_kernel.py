"""The fused rigid kernel against numpy references built on rigid.inverse_dynamics.

The references never use the kernel's own arithmetic: profiles come from
``Trapezoid.evaluate`` / ``Spline.evaluate``, torques from the vectorized RNEA
of :mod:`flexarm.dynamics.rigid`, bands from :mod:`flexarm.planning.timescale`
and margins from :func:`flexarm.planning.constraints.torque_margin`.
"""
from math import comb

import numpy as np
import pytest
from planning_helpers import preset, random_designs

from flexarm.arm import Arm, Limits, Link, Payload
from flexarm.dynamics import rigid
from flexarm.errors import ConfigError
from flexarm.planning import TipInertia, make
from flexarm.planning import _rigid_kernel as rk
from flexarm.planning.constraints import torque_margin
from flexarm.planning.timescale import rigid_time_terms, time_bands
from flexarm.profiles import Spline, Trapezoid, _clamped_spline_slopes

REL = 1e-9


# ----------------------------------------------------------------------------- profiles
def trapezoid_pp(x, q0, q1):
    """breaks (B, m, 4), coef (B, m, 3, 5) of the smooth trapezoid (eq. 4.1)."""
    x = np.atleast_2d(x)
    za, zb = x[:, 0::2], x[:, 1::2]
    q0 = np.asarray(q0, float)
    d = np.asarray(q1, float) - q0
    c = 1.0 / (1.0 + zb - za)
    w = 1.0 - zb
    B, m = za.shape
    coef = np.zeros((B, m, 3, 5))
    # blend 1: q0 + d c (2 z^3 / za^2 - z^4 / za^3)
    coef[:, :, 0, 0] = q0
    coef[:, :, 0, 3] = 2 * c * d / za**2
    coef[:, :, 0, 4] = -c * d / za**3
    # cruise, local s = z - za: q0 + d c (za + 2 s)
    coef[:, :, 1, 0] = q0 + d * c * za
    coef[:, :, 1, 1] = 2 * c * d
    # blend 2, local s = z - zb, u = 1 - s / w: 2u^3 - u^4 = sum_i [2 C(3,i) - C(4,i)] (-s/w)^i
    poly = np.array([2 * comb(3, i) - comb(4, i) for i in range(5)], float)
    for i in range(5):
        coef[:, :, 2, i] = -d * c * w * poly[i] * (-1.0 / w) ** i
    coef[:, :, 2, 0] += q0 + d
    breaks = np.stack([np.zeros((B, m)), za, zb, np.ones((B, m))], axis=-1)
    return breaks, coef


def spline_pp(x, q0, q1, **opt):
    """breaks (B, m, 4), coef (B, m, 3, 4) of the clamped cubic spline."""
    t, y = Spline(n_joints=len(q0), **opt).knots(np.atleast_2d(x), q0, q1)
    s = _clamped_spline_slopes(t, y)
    h = np.diff(t, axis=-1)
    dy = np.diff(y, axis=-1) / h
    s0, s1 = s[..., :-1], s[..., 1:]
    coef = np.stack([y[..., :-1], s0, (3 * dy - 2 * s0 - s1) / h,
                     (s0 + s1 - 2 * dy) / h**2], axis=-1)
    return t, coef


PP = {"trapezoid": trapezoid_pp, "spline": spline_pp}


def profile_obj(name, m):
    return Trapezoid(n_joints=m) if name == "trapezoid" else Spline(n_joints=m)


def ref_grid(breaks_b, per_piece):
    """The adapted grid of one candidate, duplicates kept (written independently)."""
    K = np.sort(breaks_b.ravel())
    pts = [K[i] + (K[i + 1] - K[i]) * k / per_piece
           for i in range(len(K) - 1) for k in range(per_piece)]
    return np.array(pts + [1.0])


EDGE = {"tiny-a": [3e-4, 0.5], "a=b": [0.4, 0.4], "tiny-b": [0.5, 1 - 3e-4],
        "both": [3e-4, 1 - 3e-4]}


def designs(rng, m, n_random):
    rows = [np.tile(v, m) for v in EDGE.values()]
    rows.append(np.array(([3e-4, 0.5, 0.5, 1 - 3e-4] * 2)[: 2 * m]))
    return np.vstack(rows + [random_designs(rng, n_random, n_joints=m, lo=1e-3, hi=1 - 1e-3)])


# ----------------------------------------------------------------------------- arms
def random_arm(rng, m, gravity=9.81):
    links = tuple(Link(length=rng.uniform(0.2, 1.5), area=rng.uniform(1e-3, 4e-3),
                       density=rng.uniform(1e3, 8e3), second_moment=1e-7, youngs_modulus=1e10,
                       shear_modulus=1e9) for _ in range(m))
    lim = Limits(velocity=tuple(rng.uniform(1, 5, m)), acceleration=tuple(rng.uniform(5, 20, m)),
                 torque=tuple(rng.uniform(50, 300, m)))
    return Arm(links=links, limits=lim, payload=Payload(mass=rng.uniform(0, 3),
                                                        inertia=rng.uniform(0, 0.1)),
               gravity=gravity)


# ----------------------------------------------------------------------------- tests
@pytest.mark.parametrize("m", [1, 2, 3])
def test_terms_equal_rnea_for_random_states(m):
    rng = np.random.default_rng(10 + m)
    for trial in range(3):
        arm = random_arm(rng, m, gravity=[9.81, 0.0, 3.7][trial])
        N = 50
        q, dq, ddq = (rng.uniform(-3, 3, (N, m)) for _ in range(3))
        # generic=True: the m-link recursion (the batches use a fused loop for m = 2)
        for generic in (False, True):
            t = rk.inverse_dynamics_terms(arm, q, dq, ddq, generic=generic)
            for mt, it in [(0.0, 0.0), (1.0, 0.0), (rng.uniform(0, 5), rng.uniform(0, 0.5))]:
                tau = t["hL"] + mt * t["hT"] + it * t["al"][:, None] + t["QL"] + mt * t["QT"]
                ref = rigid.inverse_dynamics(arm, q, dq, ddq, payload_mass=mt,
                                             payload_inertia=it)
                scale = np.abs(ref).max()
                np.testing.assert_allclose(tau, ref, rtol=REL, atol=REL * scale)
            # the gravity parts alone are rigid.gravity
            np.testing.assert_allclose(t["QL"], rigid.gravity(arm, q, payload_mass=0.0),
                                       rtol=REL, atol=1e-12)
            np.testing.assert_allclose(t["al"], ddq.sum(-1), rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize("name", ["trapezoid", "spline"])
@pytest.mark.parametrize("m", [1, 2, 3])
def test_profile_polynomials_equal_profiles(name, m):
    rng = np.random.default_rng(3)
    q0, q1 = rng.uniform(-2, 2, m), rng.uniform(-2, 2, m)
    X = designs(rng, m, 20)
    br, cf = PP[name](X, q0, q1)
    z, q, dq, ddq = rk.profile_states(br, cf, per_piece=17)
    prof = profile_obj(name, m)
    for b in range(len(X)):
        rq, rdq, rddq = prof.evaluate(X[b], z[b], q0, q1)
        # 1e-12 of the scale; on a piece of width h both evaluations lose about
        # eps |q| / h^k to cancellation in the k-th derivative (h = 3e-4 at the edges)
        w = np.diff(br[b], axis=-1)
        hmin = w[w > 0].min()
        qs = np.abs(rq).max()
        for k, (a, r) in enumerate(((q[b], rq[0]), (dq[b], rdq[0]), (ddq[b], rddq[0]))):
            tol = 1e-12 * np.abs(r).max() + 8 * np.finfo(float).eps * qs / hmin**k
            np.testing.assert_allclose(a, r, rtol=1e-12, atol=tol)
        # the kernel's grid is the adapted grid without the repeats of zero-width pairs
        full = ref_grid(br[b], 17)
        np.testing.assert_array_equal(np.unique(z[b]), np.unique(full))
        assert len(full) == (m * 4 - 1) * 17 + 1
    np.testing.assert_array_equal(rk.adapted_grid(br[:1], 17)[0], ref_grid(br[0], 17))


# -- numpy references on the same grid -----------------------------------------------------
def _states(prof, x, z, q0, q1, rest):
    q, dq, ddq = (a[0] for a in prof.evaluate(x, z, q0, q1))
    if rest:
        zero = np.zeros((1, len(q0)))
        q = np.vstack([q0[None], q, q1[None]])
        dq = np.vstack([zero, dq, zero])
        ddq = np.vstack([zero, ddq, zero])
        z = np.concatenate([[0.0], z, [1.0]])
    return z, q[None], dq[None], ddq[None]


def ref_dlcc(arm, prof, x, z, q0, q1, T, inertia, mass_max, rest):
    z, q, dq, ddq = _states(prof, x, z, q0, q1, rest)
    i0 = float(inertia(0.0))
    i1 = float(inertia(1.0)) - i0
    tau0 = rigid.inverse_dynamics(arm, q, dq / T, ddq / T**2, payload_mass=0.0,
                                  payload_inertia=i0)
    tau1 = rigid.inverse_dynamics(arm, q, dq / T, ddq / T**2, payload_mass=1.0,
                                  payload_inertia=i0 + i1) - tau0
    tmax = np.asarray(arm.limits.torque, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(tau1 > 0, (tmax - tau0) / tau1,
                      np.where(tau1 < 0, (-tmax - tau0) / tau1, np.inf))
        lo = np.where(tau1 > 0, (-tmax - tau0) / tau1,
                      np.where(tau1 < 0, (tmax - tau0) / tau1, -np.inf))
    bad = (tau1 == 0) & (np.abs(tau0) > tmax)
    up = np.where(bad, -np.inf, up)[0]
    lo = np.where(bad, np.inf, lo)[0]
    k = np.argmin(up.ravel())
    n, j = divmod(k, up.shape[1])
    m_hi = min(up.ravel()[k], mass_max)
    ms = max(m_hi, 0.0)
    tau = rigid.inverse_dynamics(arm, q, dq / T, ddq / T**2, payload_mass=ms,
                                 payload_inertia=float(inertia(ms)))
    tm = torque_margin(z * T, tau, arm.limits)["torque"]
    return {"m_lo": lo.max(), "m_hi": m_hi, "t_hi": z[n] * T, "j_hi": j,
            "torque": tuple(np.asarray(v)[0] for v in tm)}


def ref_mintime(arm, prof, x, z, q0, q1, mass, inertia, rest):
    z, q, dq, ddq = _states(prof, x, z, q0, q1, rest)
    h, Q = rigid_time_terms(arm, q, dq, ddq, payload_mass=mass, payload_inertia=inertia)
    lim = arm.limits
    tb = time_bands(dq, ddq, h, Q, lim.velocity, lim.acceleration, lim.torque)
    Tmin = tb.T_min[0]
    Te = Tmin if np.isfinite(Tmin) else max(tb.T_v[0], tb.T_A[0])
    tau = rigid.inverse_dynamics(arm, q, dq / Te, ddq / Te**2, payload_mass=mass,
                                 payload_inertia=inertia)
    tm = torque_margin(z * Te, tau, lim)["torque"]
    wl, wu = tb.where_lower[0], tb.where_upper[0]
    return {"T_v": tb.T_v[0], "T_A": tb.T_A[0], "T_lower": tb.T_lower[0],
            "T_upper": tb.T_upper[0], "T_min": Tmin, "feasible": tb.feasible[0],
            "j_lower": wl[1], "z_lower": z[wl[0]] if wl[1] >= 0 else None,
            "j_upper": wu[1], "z_upper": z[wu[0]] if wu[1] >= 0 else None,
            "T_eval": Te, "torque": tuple(np.asarray(v)[0] for v in tm)}


def close(a, b, what):
    a, b = float(a), float(b)
    if np.isinf(b) or np.isinf(a):
        assert a == b, what
    else:
        assert a == pytest.approx(b, rel=REL, abs=REL * max(1.0, abs(b))), what


def check_torque(got, ref, b, what):
    for name, i in (("value", 0), ("time", 1), ("quantity", 3), ("limit", 4)):
        close(got[i][b], ref[i], f"{what} torque {name}")
    assert int(got[2][b]) == int(ref[2]), f"{what} torque joint"


def _setup(presetname, name, n_random, seed):
    sc = preset(presetname)
    pb = make(sc, "dlcc", name)
    X = designs(np.random.default_rng(seed), 2, n_random)
    return sc.arm, pb.q0, pb.q1, X, profile_obj(name, 2)


# per_piece = 100: N = 701 spans several of the kernel's 256-sample blocks
@pytest.mark.parametrize("pp", [32, 100])
@pytest.mark.parametrize("presetname", ["paper-table3", "paper-table2"])
@pytest.mark.parametrize("name", ["trapezoid", "spline"])
def test_dlcc_batch_equals_numpy_reference(presetname, name, pp):
    arm, q0, q1, X, prof = _setup(presetname, name, 12, 1)
    br, cf = PP[name](X, q0, q1)
    T = 2.0 if presetname == "paper-table3" else 1.0
    for inertia in (TipInertia(), TipInertia(constant=0.02, radius=0.15)):
        got = rk.dlcc_batch(arm, br, cf, pp, T, inertia.constant, inertia.radius, 1e3)
        for b, x in enumerate(X):
            ref = ref_dlcc(arm, prof, x, ref_grid(br[b], pp), q0, q1, T, inertia, 1e3, True)
            what = f"{name} x={x}"
            for k in ("m_lo", "m_hi", "t_hi"):
                close(got[k][b], ref[k], f"{what} {k}")
            assert got["j_hi"][b] == ref["j_hi"], what
            check_torque(got["torque"], ref["torque"], b, what)


@pytest.mark.parametrize("pp", [32, 100])
@pytest.mark.parametrize("presetname", ["paper-table3", "paper-table2"])
@pytest.mark.parametrize("name", ["trapezoid", "spline"])
def test_mintime_batch_equals_numpy_reference(presetname, name, pp):
    arm, q0, q1, X, prof = _setup(presetname, name, 12, 2)
    br, cf = PP[name](X, q0, q1)
    for mass, inertia in ((0.0, 0.0), (4.0, 0.05)):
        got = rk.mintime_batch(arm, br, cf, pp, mass, inertia)
        for b, x in enumerate(X):
            ref = ref_mintime(arm, prof, x, ref_grid(br[b], pp), q0, q1, mass, inertia, True)
            what = f"{name} x={x} mass={mass}"
            for k in ("T_v", "T_A", "T_lower", "T_upper", "T_min", "T_eval"):
                close(got[k][b], ref[k], f"{what} {k}")
            assert bool(got["feasible"][b]) == bool(ref["feasible"]), what
            for k in ("j_lower", "j_upper"):
                assert got[k][b] == ref[k], f"{what} {k}"
            for k in ("z_lower", "z_upper"):
                if ref[k] is not None:
                    close(got[k][b], ref[k], f"{what} {k}")
            check_torque(got["torque"], ref["torque"], b, what)


@pytest.mark.parametrize("m", [1, 3])
@pytest.mark.parametrize("name", ["trapezoid", "spline"])
def test_batches_on_random_arms_with_one_and_three_links(m, name):
    rng = np.random.default_rng(20 + m)
    arm = random_arm(rng, m)
    q0, q1 = rng.uniform(-1.5, 1.5, m), rng.uniform(-1.5, 1.5, m)
    X = designs(rng, m, 6)
    br, cf = PP[name](X, q0, q1)
    prof = profile_obj(name, m)
    inertia = TipInertia(constant=0.01, radius=0.1)
    pp = 40 if m == 3 else 16    # m = 3: N = 441, two blocks
    got = rk.dlcc_batch(arm, br, cf, pp, 1.5, inertia.constant, inertia.radius, 50.0)
    gmt = rk.mintime_batch(arm, br, cf, pp, 2.0, 0.03, T_eval=1.7)
    for b, x in enumerate(X):
        z = ref_grid(br[b], pp)
        ref = ref_dlcc(arm, prof, x, z, q0, q1, 1.5, inertia, 50.0, True)
        for k in ("m_lo", "m_hi", "t_hi"):
            close(got[k][b], ref[k], k)
        check_torque(got["torque"], ref["torque"], b, "dlcc")
        ref = ref_mintime(arm, prof, x, z, q0, q1, 2.0, 0.03, True)
        for k in ("T_lower", "T_upper", "T_v", "T_A"):
            close(gmt[k][b], ref[k], k)
        zr, qr, dqr, ddqr = _states(prof, x, z, q0, q1, True)
        tau = rigid.inverse_dynamics(arm, qr, dqr / 1.7, ddqr / 1.7**2, payload_mass=2.0,
                                     payload_inertia=0.03)
        tm = torque_margin(zr * 1.7, tau, arm.limits)["torque"]
        check_torque(gmt["torque"], tuple(np.asarray(v)[0] for v in tm), b, "min-time")


@pytest.mark.parametrize("name", ["trapezoid", "spline"])
def test_uniform_grid_without_rest_equals_todays_problems(name):
    """Tie to the current reference path: the plain 2001-sample grid, no rest samples."""
    sc = preset("paper-table3")
    inertia = TipInertia(constant=0.01, radius=0.2)
    X = designs(np.random.default_rng(7), 2, 20)
    pd = make(sc, "dlcc", name, tip_inertia=inertia)
    pt = make(sc, "min-time", name, payload=3.0, tip_inertia=inertia)
    br, cf = PP[name](X, pd.q0, pd.q1)
    got = rk.dlcc_batch(sc.arm, br, cf, None, pd.duration, inertia.constant, inertia.radius,
                        pd.mass_max, zeta=pd.zeta, rest=False)
    ref = pd.rigid_mass_bounds(X)
    for k in ("m_lo", "m_hi", "t_hi"):
        np.testing.assert_allclose(got[k], ref[k], rtol=REL, atol=REL)
    np.testing.assert_array_equal(got["j_hi"], ref["j_hi"])
    # today's torque margin at m* = max(m_hi, 0), as DLCCProblem._evaluate_rigid forms it
    bm = pd.rigid_margins(X, pd.duration, np.maximum(ref["m_hi"], 0.0))
    for f, i in (("value", 0), ("time", 1), ("quantity", 3), ("limit", 4)):
        np.testing.assert_allclose(got["torque"][i], getattr(bm, f)["torque"], rtol=REL,
                                   atol=REL)
    np.testing.assert_array_equal(got["torque"][2], bm.joint["torque"])
    gm = rk.mintime_batch(sc.arm, br, cf, None, 3.0, float(inertia(3.0)), zeta=pt.zeta,
                          rest=False)
    tb = pt.bands(X)
    for k in ("T_upper", "T_v", "T_min"):
        np.testing.assert_allclose(gm[k], getattr(tb, k), rtol=REL, atol=REL)
    # T_lower = sqrt(|h| / (1 -+ Q)) and T_A = sqrt(max |q''| / k_a) are square roots of a
    # round-off when q'' ~ 0: q'' at the far end of a tiny blend is a cancellation in the
    # local power basis (~eps |D| / width). That happens here for za = 3e-4, zb = 1 - 3e-4,
    # whose blends fall between the 2001 samples (issue 9's defect), leaving only z = 0, 1.
    # Compare both where above 1e-6 s; below, both are round-off (T_min is unaffected).
    for k in ("T_lower", "T_A"):
        tl, rl = gm[k], getattr(tb, k)
        big = np.maximum(tl, rl) > 1e-6
        np.testing.assert_allclose(tl[big], rl[big], rtol=REL)
        assert np.all(tl[~big] < 1e-6) and np.all(rl[~big] < 1e-6)
        assert big.sum() >= len(X) - 1
    np.testing.assert_array_equal(gm["feasible"], tb.feasible)
    # today's torque margin at the evaluation time
    bm = pt.rigid_margins(X, gm["T_eval"], 3.0)
    for f, i in (("value", 0), ("time", 1), ("quantity", 3), ("limit", 4)):
        np.testing.assert_allclose(gm["torque"][i], getattr(bm, f)["torque"], rtol=REL,
                                   atol=REL)
    np.testing.assert_array_equal(gm["torque"][2], bm.joint["torque"])


@pytest.mark.parametrize("name", ["trapezoid", "spline"])
def test_mintime_with_an_external_kinematic_bound(name):
    """T_kin (e.g. exact kinematic peaks) replaces the grid's max(T_v, T_A)."""
    arm, q0, q1, X, prof = _setup("paper-table3", name, 8, 4)
    br, cf = PP[name](X, q0, q1)
    grid = rk.mintime_batch(arm, br, cf, 50, 1.0, 0.0)
    T_kin = 1.3 * np.maximum(grid["T_v"], grid["T_A"])
    got = rk.mintime_batch(arm, br, cf, 50, 1.0, 0.0, T_kin=T_kin)
    T_min = np.maximum(T_kin, grid["T_lower"])
    np.testing.assert_array_equal(got["T_min"], T_min)
    np.testing.assert_array_equal(got["feasible"], T_min <= grid["T_upper"])
    np.testing.assert_array_equal(got["T_eval"], T_min)
    for b, x in enumerate(X):
        zr, qr, dqr, ddqr = _states(prof, x, ref_grid(br[b], 50), q0, q1, True)
        Te = T_min[b]
        tau = rigid.inverse_dynamics(arm, qr, dqr / Te, ddqr / Te**2, payload_mass=1.0,
                                     payload_inertia=0.0)
        tm = torque_margin(zr * Te, tau, arm.limits)["torque"]
        check_torque(got["torque"], tuple(np.asarray(v)[0] for v in tm), b, "T_kin")


def test_rest_samples_bind_the_holding_torque():
    """A spline starts with q'' != 0; the rest sample is the holding torque Q(q0)."""
    sc = preset("paper-table3")
    pb = make(sc, "dlcc", "spline")
    x = np.array([0.3, 0.6, 0.3, 0.6])
    br, cf = spline_pp(x, pb.q0, pb.q1)
    got = rk.dlcc_batch(sc.arm, br, cf, 64, 2.0, 0.0, 0.0, 1e3)
    Q0 = rigid.gravity(sc.arm, pb.q0, payload_mass=0.0)
    Q1 = rigid.gravity(sc.arm, pb.q0, payload_mass=1.0) - Q0
    Q0e = rigid.gravity(sc.arm, pb.q1, payload_mass=0.0)
    Q1e = rigid.gravity(sc.arm, pb.q1, payload_mass=1.0) - Q0e
    tm = np.array(sc.arm.limits.torque)
    static = min(np.min((tm - Q0) / Q1), np.min((tm - Q0e) / Q1e))
    assert got["m_hi"][0] <= static * (1 + 1e-12)
    no_rest = rk.dlcc_batch(sc.arm, br, cf, 64, 2.0, 0.0, 0.0, 1e3, rest=False)
    assert got["m_hi"][0] <= no_rest["m_hi"][0]


def test_bad_inputs_are_config_errors():
    sc = preset("paper-table3")
    br, cf = trapezoid_pp(np.array([0.2, 0.8, 0.2, 0.8]), np.zeros(2), np.ones(2))
    with pytest.raises(ConfigError, match="per_piece"):
        rk.dlcc_batch(sc.arm, br, cf, 0, 2.0, 0.0, 0.0, 1e3)
    with pytest.raises(ConfigError, match="T = "):
        rk.dlcc_batch(sc.arm, br, cf, 8, -1.0, 0.0, 0.0, 1e3)
    with pytest.raises(ConfigError, match="breaks"):
        rk.dlcc_batch(sc.arm, br[:, :1], cf[:, :1], 8, 2.0, 0.0, 0.0, 1e3)
    bad = br.copy()
    bad[0, 0, 1] = 0.9
    with pytest.raises(ConfigError, match="non-decreasing"):
        rk.mintime_batch(sc.arm, bad, cf, 8, 0.0, 0.0)
