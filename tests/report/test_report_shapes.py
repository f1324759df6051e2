"""The nodal shapes (shapes.npz) and the deformed centre line drawn from them, against the
model's own tip (the compiled kernels) and the rigid forward kinematics."""

import numpy as np
import pytest

from flexarm import kinematics
from flexarm.config import load_preset
from flexarm.errors import ConfigError
from flexarm.report.shapes import node_positions, read_shapes, shapes_of, write_shapes
from flexarm.simulation import simulate

X = [0.25, 0.75, 0.25, 0.75]


def _run(kind, kin="complete"):
    sc = load_preset("paper-table3", [("model.kind", kind), ("links.elements", 2),
                                      ("model.kinematics", kin), ("model.time_step", 0.004),
                                      ("payload.mass", 2.0)])
    return sc, simulate(sc, "trapezoid", X, samples=41).response


@pytest.mark.parametrize("kin", ["complete", "paper"])
def test_last_node_is_the_models_deformed_tip_and_k0_the_rigid_chain(kin):
    sc, resp = _run("large", kin)
    s = shapes_of(sc, resp)
    pts = node_positions(s, 1.0)
    assert pts.shape == (len(resp.t), 1 + 2 + 2, 2)
    # the compiled kernel's tip (TIP output of the integrator) vs the numpy centre line
    np.testing.assert_allclose(pts[:, -1], resp.tip, atol=1e-12)
    rigid = node_positions(s, 0.0)
    np.testing.assert_allclose(rigid[:, -1], resp.rigid_tip, atol=1e-12)
    elbow = kinematics.forward(sc.arm.lengths[:1], resp.q[:, :1])
    np.testing.assert_allclose(rigid[:, 2], elbow, atol=1e-12)
    # the deformation is visible: the deformed tip is not the rigid one
    assert np.max(np.hypot(*(pts[:, -1] - rigid[:, -1]).T)) > 1e-4


def test_magnification_is_affine_under_paper_kinematics():
    sc, resp = _run("small", "paper")
    s = shapes_of(sc, resp)
    p0, p1, p7 = (node_positions(s, k) for k in (0.0, 1.0, 7.0))
    np.testing.assert_allclose(p7, p0 + 7.0 * (p1 - p0), atol=1e-12)


def test_rigid_response_draws_straight_links():
    sc, resp = _run("rigid")
    s = shapes_of(sc, resp)
    assert s.qf.shape == (len(resp.t), 0) and list(s.elements) == [0, 0]
    pts = node_positions(s, 100.0)
    assert pts.shape == (len(resp.t), 3, 2)
    np.testing.assert_allclose(pts[:, -1], resp.rigid_tip, atol=1e-12)


def test_round_trip_is_compact_and_float32_accurate(tmp_path):
    sc, resp = _run("large")
    write_shapes(tmp_path / "shapes.npz", sc, resp)
    s = read_shapes(tmp_path / "shapes.npz")
    assert s.complete and list(s.elements) == [2, 2]
    np.testing.assert_allclose(node_positions(s)[:, -1], resp.tip, atol=1e-6)
    raw = resp.t.nbytes + resp.q.nbytes + resp.qf.nbytes
    assert (tmp_path / "shapes.npz").stat().st_size < raw


def test_unreadable_shapes_name_the_file(tmp_path):
    bad = tmp_path / "shapes.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(ConfigError, match="shapes.npz"):
        read_shapes(bad)
