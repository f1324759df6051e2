"""``flexarm export`` (issue 24, item 5): exact resampling, ROS message shape, bad inputs."""

import json

import numpy as np
import pytest
import scipy.interpolate as si

from flexarm.cli import main
from flexarm.config import load_preset
from flexarm.dynamics import rigid
from flexarm.export import export_run, load_run, render, sample_times
from flexarm.planning.problems import joint_endpoints
from flexarm.profiles import get_profile
from flexarm.profiles.piecewise import hermite_pieces

TRAP = [0.2, 0.7, 0.3, 0.6]


def trapezoid_closed_form(za, zb, z):
    """Eq. (4.1) normalized motion s(z) and its first two z-derivatives, by hand."""
    c = 1.0 / (1.0 + zb - za)
    s, ds, dds = (np.empty_like(z) for _ in range(3))
    a = z < za
    u = z[a] / za
    s[a] = c * za * (2 * u**3 - u**4)
    ds[a] = c * (6 * u**2 - 4 * u**3)
    dds[a] = c * (12 * u - 12 * u**2) / za
    b = (z >= za) & (z < zb)
    s[b], ds[b], dds[b] = c * (2 * z[b] - za), 2 * c, 0.0
    e = z >= zb
    L = 1 - zb
    w = (1 - z[e]) / L
    s[e] = 1 - c * L * (2 * w**3 - w**4)
    ds[e] = c * (6 * w**2 - 4 * w**3)
    dds[e] = -c * (12 * w - 12 * w**2) / L
    return s, ds, dds


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("export")
    out = {}
    args = {"trap": ["--profile", "trapezoid", "--params", ",".join(map(str, TRAP))],
            "bspline": ["--profile", "bspline", "--control-points", "4",
                        "--params", "0.05,-0.02,0.1,0.03,-0.04,0.02,0.0,0.01"]}
    for key, extra in args.items():
        d = root / key
        rc = main(["simulate", "--preset", "paper-table3", "--no-plots", "-q",
                   "--set", "joints.name=['shoulder','elbow']", "--out", str(d), *extra])
        assert rc == 0
        out[key] = d
    return out


def test_trapezoid_export_equals_eq_4_1_at_the_sample_times(runs):
    sc = load_preset("paper-table3")
    T = sc.task.duration
    traj = export_run(runs["trap"], 250.0)
    assert traj.joint_names == ["shoulder", "elbow"]
    np.testing.assert_allclose(traj.t, np.arange(501) / 250.0, rtol=0, atol=1e-15)
    q0, q1 = joint_endpoints(sc)
    z = traj.t / T
    for j in range(2):
        s, ds, dds = trapezoid_closed_form(TRAP[2 * j], TRAP[2 * j + 1], z)
        d = q1[j] - q0[j]
        np.testing.assert_allclose(traj.positions[:, j], q0[j] + d * s, rtol=0, atol=1e-13)
        np.testing.assert_allclose(traj.velocities[:, j], d * ds / T, rtol=0, atol=1e-12)
        np.testing.assert_allclose(traj.accelerations[:, j], d * dds / T**2, rtol=0,
                                   atol=1e-11)
    # rigid feed-forward: the inverse dynamics of the motion with the run's payload
    tau = rigid.inverse_dynamics(sc.arm, traj.positions, traj.velocities, traj.accelerations)
    np.testing.assert_allclose(traj.effort, tau, rtol=1e-12, atol=1e-9)


def test_bspline_export_equals_scipy_bspline(runs):
    sc = load_preset("paper-table3")
    T = sc.task.duration
    traj = export_run(runs["bspline"], 333.0)       # T * rate not an integer: T is appended
    assert traj.t[-1] == T and np.all(np.diff(traj.t) > 0)
    np.testing.assert_allclose(np.diff(traj.t)[:-1], 1 / 333.0, rtol=1e-12)
    prof = get_profile("bspline", 2, control_points=4)
    x = np.array([0.05, -0.02, 0.1, 0.03, -0.04, 0.02, 0.0, 0.01])
    q0, q1 = joint_endpoints(sc)
    P = prof.control_points_of(x[None], q0, q1)[0]
    z = traj.t / T
    for j in range(2):
        spl = si.BSpline(prof.knots(), P[j], 5)
        for d, got in enumerate((traj.positions, traj.velocities, traj.accelerations)):
            np.testing.assert_allclose(got[:, j], spl(z, d) / T**d, rtol=0, atol=1e-10)


def test_json_round_trip_and_ros_shape(runs, tmp_path):
    path = tmp_path / "traj.json"
    assert main(["export", str(runs["trap"]), "--rate", "100", "--format", "json",
                 "--out", str(path)]) == 0
    msg = json.loads(path.read_text())
    assert set(msg) == {"header", "joint_names", "points"}
    assert msg["joint_names"] == ["shoulder", "elbow"]
    traj = export_run(runs["trap"], 100.0)
    assert len(msg["points"]) == traj.t.size == 201
    for k in (0, 57, 200):
        p = msg["points"][k]
        assert set(p) == {"positions", "velocities", "accelerations", "effort",
                          "time_from_start"}
        assert p["positions"] == traj.positions[k].tolist()        # bitwise through JSON
        assert p["effort"] == traj.effort[k].tolist()
        tfs = p["time_from_start"]
        assert tfs["sec"] + 1e-9 * tfs["nanosec"] == pytest.approx(traj.t[k], abs=1e-9)
    assert msg["points"][150]["time_from_start"] == {"sec": 1, "nanosec": 500_000_000}


def test_yaml_and_csv_carry_the_same_numbers(runs):
    yaml = pytest.importorskip("yaml")
    traj = export_run(runs["trap"], 50.0)
    msg = yaml.safe_load(render(traj, "yaml"))
    assert msg == json.loads(render(traj, "json"))
    lines = render(traj, "csv").splitlines()
    head = lines[0].split(",")
    assert head[:3] == ["time_from_start", "position_shoulder", "position_elbow"]
    assert head[-1] == "effort_elbow"
    row = np.array([float(v) for v in lines[12].split(",")])
    np.testing.assert_array_equal(row, np.concatenate(
        [[traj.t[11]], traj.positions[11], traj.velocities[11], traj.accelerations[11],
         traj.effort[11]]))


def test_sample_times():
    np.testing.assert_array_equal(sample_times(1.0, 4.0), [0, 0.25, 0.5, 0.75, 1.0])
    t = sample_times(1.0, 3.0)
    assert t[-1] == 1.0 and t.size == 4
    t = sample_times(0.1, 3.0)                    # rate below 1 / T: start and end
    np.testing.assert_array_equal(t, [0.0, 0.1])


def test_hermite_pieces_match_their_samples_and_are_c2():
    rng = np.random.default_rng(3)
    t = np.cumsum(np.r_[0, rng.uniform(0.05, 0.2, 9)])
    q, dq, ddq = (rng.normal(size=(10, 2)) for _ in range(3))
    pp = hermite_pieces(t, q, dq, ddq)
    T = t[-1]
    a, b, c = pp.evaluate(t[None] / T)
    np.testing.assert_allclose(a[0], q, atol=1e-12)
    np.testing.assert_allclose(b[0] / T, dq, atol=1e-10)
    np.testing.assert_allclose(c[0] / T**2, ddq, atol=1e-8)
    # an exact quintic is reproduced exactly
    coef = rng.normal(size=6)
    p = np.polynomial.Polynomial(coef)
    vals = [np.stack([p.deriv(k)(t)] * 2, -1) if k else np.stack([p(t)] * 2, -1)
            for k in range(3)]
    pp = hermite_pieces(t, *vals)
    z = np.linspace(0, 1, 401)
    np.testing.assert_allclose(pp.value(z[None])[0, :, 0], p(z * T), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("argv, text", [
    (["export", "/nonexistent/run", "--rate", "100"], "is not a directory"),
    (["export", ".", "--rate", "100"], "has no result.json"),
    (["export", ".", "--rate", "0"], "--rate = 0.0: must be a positive"),
    (["export", ".", "--rate", "-5"], "--rate = -5.0: must be a positive"),
    (["export", ".", "--rate", "nan"], "must be a positive"),
])
def test_bad_inputs_are_one_line_errors(argv, text, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert text in err and err.count("\n") == 1 and "Traceback" not in err


def test_too_many_points_and_bad_out(runs, capsys, tmp_path):
    assert main(["export", str(runs["trap"]), "--rate", "1e7"]) == 2
    assert "at most 1000000" in capsys.readouterr().err
    assert main(["export", str(runs["trap"]), "--rate", "10", "--out", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_bound_export_is_exact_on_the_transcription(tmp_path):
    """A bound's motion: the nodes' angles and rates at the nodes, and between them the
    cubic of the linear acceleration (checked against the dense re-check grid)."""
    from flexarm import io

    d = tmp_path / "bound"
    assert main(["bound", "--preset", "paper-table3", "--objective", "dlcc", "--intervals",
                 "20", "--no-plots", "-q", "--out", str(d)]) == 0
    header, nodes = io.read_timeseries(d / "nodes.csv")
    T = nodes[-1, 0]
    traj = export_run(d, 20 / T)                          # the samples are the nodes
    # nodes.csv carries 10 significant digits: the next node is met to that precision
    np.testing.assert_allclose(traj.t, nodes[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(traj.positions, nodes[:, 1:3], rtol=0, atol=1e-8)
    np.testing.assert_allclose(traj.velocities, nodes[:, 3:5], rtol=0, atol=1e-8)
    np.testing.assert_allclose(traj.accelerations[:-1], nodes[:-1, 5:7], rtol=0, atol=1e-8)
    # between the nodes: the bound's own dense re-check grid (flexarm.bound.api), 10 digits
    hd, dense = io.read_timeseries(d / "timeseries.csv")
    motion = load_run(d)
    got = motion.pieces.evaluate(dense[None, :, 0] / T)
    for k, name in enumerate(("q", "dq", "ddq")):
        ref = dense[:, [hd.index(f"{name}{j}") for j in (1, 2)]]
        np.testing.assert_allclose(got[k][0] / T**k, ref, rtol=1e-8, atol=1e-8)


def test_friction_in_the_rigid_effort_and_the_flexible_effort_spline(tmp_path):
    """Rigid: the effort is the inverse dynamics plus b qdot + tau_c tanh(qdot / w).
    Small model: the cubic spline of the run's torques passes through its samples."""
    from flexarm import io

    d = tmp_path / "fric"
    assert main(["simulate", "--preset", "paper-table3", "--params", "0.2,0.7,0.3,0.6",
                 "--set", "joints.viscous=[2.0, 1.0]", "--set", "joints.coulomb=3.0",
                 "--no-plots", "-q", "--out", str(d)]) == 0
    traj = export_run(d, 100.0)
    sc = load_preset("paper-table3")
    tau = rigid.inverse_dynamics(sc.arm, traj.positions, traj.velocities, traj.accelerations)
    v = traj.velocities
    hand = np.array([2.0, 1.0]) * v + 3.0 * np.tanh(v / 0.01)
    np.testing.assert_allclose(traj.effort, tau + hand, rtol=1e-12, atol=1e-9)
    f = tmp_path / "flex"
    assert main(["simulate", "--preset", "paper-table3", "--model", "small", "--params",
                 "0.2,0.7,0.3,0.6", "--samples", "201", "--no-plots", "-q",
                 "--out", str(f)]) == 0
    header, data = io.read_timeseries(f / "timeseries.csv")
    flex = export_run(f, 100.0)                 # the uniform samples are in the run's grid
    t = data[:, 0]
    k = np.searchsorted(t, flex.t)
    np.testing.assert_allclose(t[k], flex.t, atol=1e-12)
    np.testing.assert_allclose(flex.effort, data[k][:, [header.index("tau1"),
                                                        header.index("tau2")]],
                               rtol=1e-9, atol=1e-6)
