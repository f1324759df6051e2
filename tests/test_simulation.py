"""The library ``simulate()`` (issue 9, item 5) against closed forms and the CLI."""

import dataclasses
import json

import numpy as np
import pytest

from flexarm.cli import main
from flexarm.errors import ConfigError
from flexarm.planning.problems import joint_endpoints
from flexarm.simulation import SimulationResult, TorqueTable, simulate


def test_quintic_peaks_match_the_closed_form(table3):
    """q = q0 + d (10 z^3 - 15 z^4 + 6 z^5): peak rate 15/8 |d|/T at z = 1/2 and peak
    acceleration (10/sqrt(3)) |d|/T^2 at z = 1/2 -+ sqrt(3)/6."""
    res = simulate(table3, "quintic", samples=20001)
    q0, q1 = joint_endpoints(table3)
    d, T = np.abs(q1 - q0), table3.task.duration
    np.testing.assert_allclose(res.peak_velocity, 15 / 8 * d / T, rtol=1e-12)
    np.testing.assert_allclose(res.peak_acceleration, 10 / np.sqrt(3) * d / T**2, rtol=1e-7)
    # the output grid is the uniform one asked for plus dense samples in every piece
    t = res.response.t
    assert res.mode == "prescribed" and np.all(np.diff(t) > 0)
    assert np.all(np.isin(np.linspace(0, T, 20001), t))
    assert res.tip_error_final == pytest.approx(0.0, abs=1e-9)


def test_result_is_frozen_data_with_summary_and_dict(table3):
    res = simulate(table3, "trapezoid", [0.25, 0.75, 0.25, 0.75], samples=201)
    assert isinstance(res, SimulationResult)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.mode = "x"
    np.testing.assert_array_equal(res.peak_torque, np.abs(res.response.tau).max(axis=0))
    d = res.to_dict()
    json.dumps(d)  # plain JSON values
    assert d["params"] == [0.25, 0.75, 0.25, 0.75] and d["mode"] == "prescribed"
    assert set(d["margins"]) == {m.name for m in res.margins}
    assert f"{res.peak_torque[0]:.4g}" in res.summary()


def test_open_loop_replays_prescribed_torques(table3):
    """Rigid inverse dynamics, then forward simulation under those torques, returns to q."""
    pres = simulate(table3, "trapezoid", [0.25, 0.75, 0.25, 0.75], samples=2001)
    table = TorqueTable(t=pres.response.t, tau=pres.response.tau, source="replay")
    res = simulate(table3, torques=table)
    assert res.mode == "open-loop" and res.torques_source == "replay"
    assert np.abs(res.response.q - pres.response.q).max() < 1e-3
    with pytest.raises(ConfigError, match="cannot be combined"):
        simulate(table3, "trapezoid", [0.25, 0.75, 0.25, 0.75], torques=table)


def test_cli_writes_what_the_library_returns(table3, tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["simulate", "--preset", "paper-table3", "--params", "0.25,0.75,0.25,0.75",
                 "--samples", "301", "--no-plots", "--out", str(out)]) == 0
    lib = simulate(table3, "trapezoid", [0.25, 0.75, 0.25, 0.75], samples=301).to_dict()
    cli = json.loads((out / "result.json").read_text())
    for key in ("peak_torque", "peak_velocity", "peak_acceleration", "params", "q_goal"):
        np.testing.assert_allclose(cli[key], lib[key], rtol=1e-12)
    assert capsys.readouterr().out.startswith("prescribed rigid simulation")


def test_simulate_is_exported():
    import flexarm

    assert flexarm.simulate is simulate


def test_cli_spline_parameterization_reaches_the_profile(table3, tmp_path):
    out = tmp_path / "o"
    x = [0.3, 0.6, 0.3, 0.6]
    assert main(["simulate", "--preset", "paper-table3", "--profile", "spline",
                 "--spline-parameterization", "via", "--params", ",".join(map(str, x)),
                 "--samples", "201", "--no-plots", "-q", "--out", str(out)]) == 0
    via = simulate(table3, "spline", x, samples=201, parameterization="via")
    blend = simulate(table3, "spline", x, samples=201)
    cli = json.loads((out / "result.json").read_text())
    np.testing.assert_allclose(cli["peak_velocity"], via.peak_velocity, rtol=1e-12)
    assert not np.allclose(via.peak_velocity, blend.peak_velocity)


def test_torque_table_refuses_torques_beyond_the_config_bound():
    """The library refuses |tau| > MAX_MAGNITUDE (1e300 overflowed the rigid integrator),
    naming the row and column, as the command line does."""
    from flexarm.arm import MAX_MAGNITUDE

    with pytest.raises(ConfigError, match=r"row 2.*tau2 = 1e\+300 N m"):
        TorqueTable(t=[0.0, 0.5], tau=[[0.0, 0.0], [1.0, 1e300]])
    TorqueTable(t=[0.0, 0.5], tau=[[0.0, 0.0], [1.0, MAX_MAGNITUDE]])        # at the bound
