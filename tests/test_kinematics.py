import numpy as np
import pytest

from flexarm import kinematics as kin
from flexarm.errors import InfeasibleTaskError


@pytest.mark.parametrize("preset", ["paper-table3", "paper-table2"])
@pytest.mark.parametrize("elbow", [1, -1])
def test_ik_reaches_preset_points(preset, elbow):
    from flexarm.config import load_preset

    sc = load_preset(preset)
    for point in (sc.task.start, sc.task.goal):
        q = kin.inverse(sc.arm.lengths, point, elbow)
        assert np.sign(q[1]) == elbow
        assert np.abs(kin.forward(sc.arm.lengths, q) - np.asarray(point)).max() <= 1e-12


def test_table3_angles_match_law_of_cosines(table3):
    # ERRATA item 1: cos(theta2) = -0.125 at the start, +0.125 at the goal
    q0 = kin.inverse(table3.arm.lengths, table3.task.start, 1)
    q1 = kin.inverse(table3.arm.lengths, table3.task.goal, 1)
    assert np.cos(q0[1]) == pytest.approx(-0.125, abs=1e-14)
    assert np.cos(q1[1]) == pytest.approx(0.125, abs=1e-14)
    np.testing.assert_allclose(q0, [-1.4455, 1.6961], atol=5e-5)
    np.testing.assert_allclose(q1, [-0.4240, 1.4455], atol=5e-5)


def test_jacobian_against_finite_differences(rng):
    lengths = np.array([0.5, 0.4, 0.3, 0.2])
    for _ in range(10):
        q = rng.uniform(-3, 3, 4)
        J = kin.jacobian(lengths, q)
        h = 1e-6
        fd = np.column_stack([(kin.forward(lengths, q + h * e) - kin.forward(lengths, q - h * e))
                              / (2 * h) for e in np.eye(4)])
        np.testing.assert_allclose(J, fd, atol=1e-9)


def test_joint_positions_end_at_tip(rng):
    lengths = np.array([0.5, 0.4, 0.3])
    q = rng.uniform(-3, 3, (5, 3))
    pts = kin.joint_positions(lengths, q)
    assert pts.shape == (5, 4, 2)
    np.testing.assert_allclose(pts[:, -1], kin.forward(lengths, q), atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(np.diff(pts, axis=1), axis=-1),
                               np.broadcast_to(lengths, (5, 3)), atol=1e-14)


def test_numeric_ik_for_three_links_and_redundancy():
    lengths = np.array([0.5, 0.4, 0.3])
    point = np.array([0.6, 0.5])
    q = kin.inverse(lengths, point, 1)
    assert np.abs(kin.forward(lengths, q) - point).max() <= 1e-12
    seed = q + np.array([0.3, -0.2, 0.1])
    q2 = kin.ik_numeric(lengths, point, seed)
    assert np.abs(kin.forward(lengths, q2) - point).max() <= 1e-12
    # numeric IK on two links agrees with the closed form on the same branch
    q_cf = kin.ik_two_link(0.4, 1.6, [1.2, 1.2], 1)
    q_nu = kin.ik_numeric(np.array([0.4, 1.6]), [1.2, 1.2], q_cf + 0.1)
    np.testing.assert_allclose(q_nu, q_cf, atol=1e-10)


def test_out_of_reach_raises():
    with pytest.raises(InfeasibleTaskError):
        kin.ik_two_link(0.4, 1.6, [3.0, 0.0], 1)


def test_singularity_distance():
    d = kin.singularity_distance(np.array([[0.3, 0.0], [0.3, np.pi - 0.1], [0.0, -1.5],
                                           [0.0, -np.pi + 0.2]]))
    np.testing.assert_allclose(d[:, 0], [0.0, 0.1, 1.5, 0.2], atol=1e-12)
