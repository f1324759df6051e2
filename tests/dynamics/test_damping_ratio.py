"""model.damping_ratio: the first locked-joint mode decays with the requested ratio.

Reference: the logarithmic decrement of a free-decay run (joints locked at the start
pose, the arm released undeformed under gravity so that it rings about its static
equilibrium), zeta = delta / sqrt(4 pi^2 + delta^2), against zeta_d (issue 10 item 4).
"""

import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.dynamics.modal import locked_modes, stiffness_damping_for_ratio
from flexarm.errors import ConfigError
from flexarm.models import Trajectory, get_model
from flexarm.planning.problems import joint_endpoints

PHYSICAL = [("model.kinematics", "complete"), ("model.rotary_inertia", True),
            ("model.axial_strain", "none")]


def _free_decay_ratio(kind, zeta_d, extra=()):
    sc = cfg.load_preset("paper-table3", [("model.kind", kind), ("model.initial", "undeformed"),
                                          ("model.damping_ratio", zeta_d),
                                          ("payload.mass", 1.0), *extra])
    mdl = get_model(sc.model)
    q0, _ = joint_endpoints(sc)
    modes = locked_modes(mdl, sc.arm, q0)
    t = np.linspace(0.0, 2.5, 2501)
    q = np.tile(q0, (t.size, 1))
    z = np.zeros_like(q)
    r = mdl.prescribed(sc.arm, Trajectory(t=t, q=q, dq=z, ddq=z))
    ch = mdl.chain(sc.arm)
    qf, _ = mdl.static_state(sc.arm, q0)
    d = r.deflection[:, 1] - qf[ch.tip_w_index[1] - ch.m]
    pk = np.flatnonzero((d[1:-1] > d[:-2]) & (d[1:-1] >= d[2:]) & (d[1:-1] > 0)) + 1
    amps = d[pk][2:18]            # skip the first cycles, where higher modes still ring
    delta = -np.polyfit(np.arange(amps.size), np.log(amps), 1)[0]
    period = float(np.mean(np.diff(r.t[pk][2:18])))
    return delta / np.sqrt(4 * np.pi**2 + delta**2), period, modes


@pytest.mark.parametrize("kind,extra", [("small", ()), ("large", ()), ("large", PHYSICAL)])
def test_log_decrement_matches_ratio(kind, extra):
    zeta_d = 0.02
    zeta, period, modes = _free_decay_ratio(kind, zeta_d, extra)
    assert abs(zeta / zeta_d - 1) < 0.05
    # the ringing mode is the first locked-joint mode (period within 5 %)
    assert abs(period / modes.first_period - 1) < 0.05


def test_beta_formula_and_validation():
    sc = cfg.load_preset("paper-table3", [("model.kind", "small")])
    mdl = get_model(sc.model)
    q0, _ = joint_endpoints(sc)
    w1 = locked_modes(mdl, sc.arm, q0).omega[0]
    assert stiffness_damping_for_ratio(mdl, sc.arm, q0, 0.01) == pytest.approx(0.02 / w1)
    assert stiffness_damping_for_ratio(mdl, sc.arm, q0, 0.0) == 0.0
    with pytest.raises(ConfigError, match="damping_ratio"):
        cfg.load_preset("paper-table3", [("model.damping_ratio", 1.5)])
    with pytest.raises(ConfigError, match="damping_ratio"):
        cfg.load_preset("paper-table3", [("model.damping_ratio", 0.01),
                                         ("model.damping_stiffness", 1e-4)])


def test_locked_modes_cantilever_frequency():
    """One link, clamped at the joint, no gravity, no payload: the first frequency is the
    Euler-Bernoulli cantilever's (1.8751^2) sqrt(EI / (rho A l^4)) within the shear
    correction (slender link: < 2 %)."""
    sc = cfg.load_preset("paper-table3", [("model.kind", "small"), ("gravity", 0.0)])
    arm = sc.arm
    link = arm.links[1]
    from dataclasses import replace

    one = replace(arm, links=(link,), limits=replace(arm.limits, velocity=(3.0,),
                                                     acceleration=(10.0,), torque=(230.0,),
                                                     position=None))
    one = one.with_payload(0.0, 0.0)
    mdl = get_model(sc.model)
    w = locked_modes(mdl, one, [0.0]).omega[0]
    EI = link.youngs_modulus * link.second_moment
    rhoA = link.density * link.area
    w_eb = 1.875104**2 * np.sqrt(EI / (rhoA * link.length**4))
    assert abs(w / w_eb - 1) < 0.02
