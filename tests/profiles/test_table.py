"""The ``table`` profile: a sampled motion with quintic Hermite pieces.

References: the simulator's own interpolant (``hermite5``), the quintic profile (a quintic
sampled into a table is the same motion: identical pieces and simulation), and scipy's
quintic spline for a table of angles only.
"""

import numpy as np
import pytest

from flexarm import config as cfg
from flexarm.dynamics._kernels import hermite5
from flexarm.errors import ConfigError
from flexarm.planning.problems import joint_endpoints
from flexarm.profiles import get_profile
from flexarm.profiles.table import Table
from flexarm.simulation import simulate


def _quintic_table(q0, q1, T, K):
    t = np.linspace(0.0, T, K)
    z = t / T
    d = q1 - q0
    q = q0 + np.outer(10 * z**3 - 15 * z**4 + 6 * z**5, d)
    dq = np.outer((30 * z**2 - 60 * z**3 + 30 * z**4) / T, d)
    ddq = np.outer((60 * z - 180 * z**2 + 120 * z**3) / T**2, d)
    return t, q, dq, ddq


def test_pieces_equal_the_simulators_hermite_interpolant():
    rng = np.random.default_rng(3)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.3, 6))])
    q, dq, ddq = (rng.normal(size=(t.size, 2)) for _ in range(3))
    prof = Table(n_joints=2, t=t, q=q, dq=dq, ddq=ddq)
    T = t[-1]
    zeta = np.sort(rng.uniform(0, 1, 200))
    got = prof.pieces(None, q[0], q[-1]).evaluate(zeta)
    for i, z in enumerate(zeta):
        k = min(int(np.searchsorted(t, z * T, side="right")) - 1, t.size - 2)
        d = t[k + 1] - t[k]
        out = [np.empty(2) for _ in range(3)]
        hermite5((z * T - t[k]) / d, d, q[k], dq[k], ddq[k], q[k + 1], dq[k + 1], ddq[k + 1],
                 *out)
        np.testing.assert_allclose(got[0][0, i], out[0], atol=1e-10)
        np.testing.assert_allclose(got[1][0, i] / T, out[1], atol=1e-9)
        np.testing.assert_allclose(got[2][0, i] / T**2, out[2], atol=1e-7)


def test_angles_only_use_the_rest_to_rest_quintic_spline():
    from scipy.interpolate import make_interp_spline

    t = np.linspace(0.0, 1.5, 9)
    q = np.column_stack([np.sin(t), t**2])
    prof = Table(n_joints=2, t=t, q=q)
    rest = [(1, np.zeros(2)), (2, np.zeros(2))]
    spl = make_interp_spline(t, q, k=5, bc_type=(rest, rest))
    zeta = np.linspace(0, 1, 101)
    got = prof.pieces(None, q[0], q[-1]).evaluate(zeta)
    np.testing.assert_allclose(got[0][0], spl(zeta * 1.5), atol=1e-10)


def test_a_sampled_quintic_simulates_as_the_quintic_profile():
    sc = cfg.load_preset("paper-table3", [("model.kind", "rigid")])
    q0, q1 = joint_endpoints(sc)
    t, q, dq, ddq = _quintic_table(q0, q1, sc.task.duration, 7)
    ref = simulate(sc, "quintic", samples=201)
    got = simulate(sc, "table", samples=201, t=t, q=q, dq=dq, ddq=ddq)
    T = sc.task.duration
    z = got.response.t / T
    d = q1 - q0
    np.testing.assert_allclose(got.response.q, q0 + np.outer(10 * z**3 - 15 * z**4
                                                             + 6 * z**5, d), atol=1e-10)
    np.testing.assert_allclose(got.response.ddq, np.outer((60 * z - 180 * z**2 + 120 * z**3)
                                                          / T**2, d), atol=1e-8)
    exact = {"velocity", "acceleration", "position", "singularity", "order"}
    for a, b in zip(got.margins, ref.margins, strict=True):
        assert a.name == b.name
        tol = 1e-9 if a.name in exact else 1e-3      # torque / end point: other samples
        assert a.value == pytest.approx(b.value, abs=tol), a.name


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"t": [0.0, 1.0], "q": [[0.0, 0.0], [1.0, 1.0]], "dq": [[0, 0], [0, 0]]},
     "both rates and accelerations"),
    ({"t": [0.5, 1.0], "q": [[0.0, 0.0], [1.0, 1.0]]}, "first time must be 0"),
    ({"t": [0.0, 1.0, 1.0], "q": [[0.0, 0.0], [1.0, 1.0], [1.0, 1.0]]}, "increase strictly"),
    ({"t": [0.0, 1.0], "q": [[0.0], [1.0]]}, "needs t"),
])
def test_bad_tables_are_one_line_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        Table(n_joints=2, **kwargs)


def test_a_table_off_the_task_poses_is_refused():
    sc = cfg.load_preset("paper-table3", [("model.kind", "rigid")])
    q0, q1 = joint_endpoints(sc)
    t, q, dq, ddq = _quintic_table(q0, q1 + 0.01, sc.task.duration, 5)
    with pytest.raises(ConfigError, match="goal pose"):
        simulate(sc, "table", t=t, q=q, dq=dq, ddq=ddq)
    assert get_profile("table", 2).n_params == 0       # the registry's empty member
    with pytest.raises(ConfigError, match="needs a sampled motion"):
        simulate(sc, "table")


def test_cli_simulate_motion_file(tmp_path, capsys):
    """``flexarm simulate --motion FILE``: the quintic written as a table reproduces the
    quintic profile's peak torques; a bad combination is a one-line error, exit 2."""
    import json

    from flexarm import io
    from flexarm.cli import main

    sc = cfg.load_preset("paper-table3")
    q0, q1 = joint_endpoints(sc)
    t, q, dq, ddq = _quintic_table(q0, q1, 1.5, 9)
    path = tmp_path / "motion.csv"
    io.write_csv(path, ["t", "q1", "q2", "dq1", "dq2", "ddq1", "ddq2"],
                 np.column_stack([t, q, dq, ddq]))
    out = tmp_path / "sim"
    assert main(["simulate", "--preset", "paper-table3", "--model", "rigid", "--motion",
                 str(path), "--no-plots", "--out", str(out)]) == 0
    ref = tmp_path / "ref"
    assert main(["simulate", "--preset", "paper-table3", "--model", "rigid", "--profile",
                 "quintic", "--duration", "1.5", "--no-plots", "--out", str(ref)]) == 0
    got = json.loads((out / "result.json").read_text())
    exp = json.loads((ref / "result.json").read_text())
    assert got["scenario"]["task"]["duration"] == 1.5
    assert got["peak_torque"] == pytest.approx(exp["peak_torque"], rel=1e-6)
    capsys.readouterr()
    code = main(["simulate", "--preset", "paper-table3", "--motion", str(path),
                 "--duration", "2", "--out", str(tmp_path / "bad")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "--motion" in err
    assert not (tmp_path / "bad").exists()
