"""minimize(x0=...): the warm start is in DE's first population and HS's first memory."""

from __future__ import annotations

import numpy as np
import pytest

from flexarm.errors import ConfigError
from flexarm.optim import minimize
from flexarm.optim.testfunctions import G06, Rastrigin


def test_de_x0_in_first_population():
    """With x0 at Rastrigin's global minimum and a budget of one population, the
    best point is x0 exactly (no random point of 40 in 4-D gets f = 0)."""
    pb = Rastrigin(n=4)
    budget = 15 * 4
    res = minimize(pb, "de", budget=budget, seed=3, x0=pb.x_opt)
    assert res.fun == 0.0
    np.testing.assert_array_equal(res.x, pb.x_opt)
    cold = minimize(pb, "de", budget=budget, seed=3)
    assert cold.fun > 1.0


def test_de_x0_constrained_start():
    """A feasible x0 next to G06's optimum: DE starts from it, so its first best is as good."""
    pb = G06()
    x0 = np.array([14.1, 5.0 - np.sqrt(17.195)])       # inside the thin feasible crescent
    F0, G0 = pb.evaluate(x0[None])
    assert np.all(G0 <= 0)
    res = minimize(pb, "de", budget=20, seed=0, x0=x0)
    assert res.feasible and res.fun <= F0[0] * (1 - 1e-12)   # F0 < 0: as good up to rounding


@pytest.mark.parametrize("x0", [[0.0, 0.0, 0.0], [0.0, np.nan], [0.0, 6.0]])
def test_x0_rejected(x0):
    with pytest.raises(ConfigError, match="x0"):
        minimize(Rastrigin(n=2), "de", budget=10, seed=0, x0=np.array(x0))


def test_hs_x0_in_first_memory():
    """HS puts x0 in its initial memory: with x0 at Rastrigin's minimum the best is x0."""
    pb = Rastrigin(n=2)
    res = minimize(pb, "hs", budget=50, seed=1, x0=pb.x_opt)
    assert res.fun == 0.0
    np.testing.assert_array_equal(res.x, pb.x_opt)
    cold = minimize(pb, "hs", budget=50, seed=1)
    assert cold.fun > 0.0


def test_resume_with_another_x0_is_refused(tmp_path):
    """The warm start is part of the run's fingerprint (one place: minimize)."""
    from flexarm.optim import CheckpointError

    pb = Rastrigin(n=2)
    minimize(pb, "de", budget=60, seed=0, x0=np.zeros(2), checkpoint_dir=tmp_path)
    with pytest.raises(CheckpointError, match="x0"):
        minimize(pb, "de", budget=120, seed=0, x0=np.full(2, 0.5), checkpoint_dir=tmp_path,
                 resume=True)
    res = minimize(pb, "de", budget=120, seed=0, x0=np.zeros(2), checkpoint_dir=tmp_path,
                   resume=True)
    assert res.nfev >= 60
