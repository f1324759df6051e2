"""The flexible bound's dynamics: CasADi expressions from the simulator's kernels.

* the transcription's step residual, torques and tip equal the compiled kernels' (as the
  simulator's loop forms them) at random states, to 1e-10 relative, for both models and
  both kinematics options, with rotary inertia and Rayleigh damping;
* the simulator's own states (the generalized-alpha loop at one step per sample) satisfy
  the transcription's step equations: the NLP's discrete dynamics are the simulator's.
"""

import dataclasses

import numpy as np
import pytest

pytest.importorskip("casadi")

from flexarm import config as cfg  # noqa: E402
from flexarm.bound.flexible_dynamics import numeric_step, step_functions  # noqa: E402
from flexarm.bound.flexible_verify import alpha_history  # noqa: E402
from flexarm.dynamics import integrate  # noqa: E402
from flexarm.dynamics.flexible import INTEGRATORS, RHO_INF, _outputs  # noqa: E402
from flexarm.models import get_model  # noqa: E402

CASES = [(kind, kin, rot) for kind in ("small", "large") for kin, rot in
         (("paper", False), ("complete", True))]


def _scenario(kind, kinematics, rotary, elements=2, **model):
    sets = [("model.kind", kind), ("model.kinematics", kinematics),
            ("model.rotary_inertia", rotary), ("links.elements", elements)]
    sets += [(f"model.{k}", v) for k, v in model.items()]
    return cfg.load_preset("paper-table3", sets)


@pytest.mark.parametrize(("kind", "kinematics", "rotary"), CASES)
def test_step_residual_equals_kernels(kind, kinematics, rotary):
    sc = _scenario(kind, kinematics, rotary)
    mass = 3.7
    model = get_model(sc.model)
    ch = model.chain(sc.arm.with_payload(mass))
    rng = np.random.default_rng(11)
    K0 = model._damping_matrix(ch)
    alpha, beta = 0.3, 2e-4
    fun = step_functions(ch, alpha, beta, K0)
    m, nf = ch.m, ch.nf
    worst = 0.0
    for _ in range(25):
        qf = rng.normal(0, 0.02, nf)
        vf = rng.normal(0, 0.5, nf)
        af = rng.normal(0, 20, nf)
        qr = rng.uniform(-np.pi, np.pi, m)
        vr = rng.uniform(-3, 3, m)
        ar = rng.uniform(-10, 10, m)
        R, tau, tip = (np.asarray(x, float).ravel()
                       for x in fun.step(qf, vf, af, qr, vr, ar, mass))
        Rn, taun, tipn = numeric_step(ch, qf, vf, af, qr, vr, ar, alpha, beta, K0)
        for got, ref in ((R, Rn), (tau, taun), (tip, tipn)):
            err = np.max(np.abs(got - ref)) / max(np.max(np.abs(ref)), 1e-300)
            worst = max(worst, err)
    assert worst <= 1e-10


@pytest.mark.parametrize(("kind", "kinematics", "rotary"), CASES)
def test_simulator_states_satisfy_the_step_equations(kind, kinematics, rotary):
    """Run the simulator's loop with one step per sample on a cubic joint motion; its
    states (q_f, v_f, qdd_f; a_f from the recursion) solve the transcription's equations."""
    sc = _scenario(kind, kinematics, rotary, damping_stiffness=1e-4)
    mass = 2.0
    arm = sc.arm.with_payload(mass)
    model = get_model(sc.model)
    ch = model.chain(arm)
    m, nf = ch.m, ch.nf
    n_steps, T = 120, 0.3
    t = np.linspace(0.0, T, n_steps + 1)
    c3 = np.array([40.0, -30.0])                   # q_j(t) = q0_j + c3_j t^3: a(0) = 0
    q0 = np.array([-1.4, 1.7])
    th = q0 + c3 * t[:, None] ** 3
    dth = 3 * c3 * t[:, None] ** 2
    ddth = 6 * c3 * t[:, None]
    o = dataclasses.replace(sc.model, time_step=T / n_steps * (1 + 1e-12), newton_tol=1e-13)
    mdl = type(model)(options=o)
    qf0, _ = mdl.static_state(arm, th[0], ch)
    beta = o.damping_stiffness
    K0 = mdl._damping(ch, beta)
    out = _outputs(n_steps + 1, ch)
    integrate.run_loop(INTEGRATORS["fast"], t, th, dth, ddth, qf0, np.zeros(nf),
                       np.zeros(nf), o.time_step, *ch.args(), o.damping_mass, beta, K0,
                       RHO_INF, o.newton_tol, 25, *out)
    Q, V, A, TAU, TIP = out[:5]
    assert out[6][0] == 0
    am, af_, gam, bet = integrate.alpha_parameters(RHO_INF)
    aa = alpha_history(A[:, m:], am, af_)
    h = T / n_steps
    qf, vf = Q[:, m:], V[:, m:]
    # the linear generalized-alpha relations, to rounding
    dq_ = qf[1:] - qf[:-1] - h * vf[:-1] - h**2 * ((0.5 - bet) * aa[:-1] + bet * aa[1:])
    dv_ = vf[1:] - vf[:-1] - h * ((1 - gam) * aa[:-1] + gam * aa[1:])
    assert np.max(np.abs(dq_)) <= 1e-12 * np.max(np.abs(qf))
    assert np.max(np.abs(dv_)) <= 1e-11 * np.max(np.abs(vf))
    # the residual of every step, relative to the step's inertia/elastic forces
    fun = step_functions(ch, o.damping_mass, beta, K0).step.map(n_steps)
    R, tau, tip = (np.asarray(x, float) for x in fun(
        qf[1:].T, vf[1:].T, A[1:, m:].T, th[1:].T, dth[1:].T, ddth[1:].T, mass))
    Rref = np.array([numeric_step(ch, qf[k], np.zeros(nf), np.zeros(nf), th[k], dth[k],
                                  np.zeros(m), 0.0, 0.0, K0)[0] for k in range(1, n_steps + 1)])
    scale = np.max(np.abs(Rref))
    assert np.max(np.abs(R)) <= 1e-6 * scale
    assert np.max(np.abs(tau.T - TAU[1:])) <= 1e-9 * np.max(np.abs(TAU))
    assert np.max(np.abs(tip.T - TIP[1:])) <= 1e-12
