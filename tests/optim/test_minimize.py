"""The minimize driver: determinism, workers, repair, budget, checkpoints, Ctrl-C, errors."""

import json
import pickle

import numpy as np
import pytest

from flexarm.errors import ConfigError
from flexarm.optim import (
    OPTIMIZERS,
    Budget,
    Status,
    default_settings,
    get_optimizer,
    load_checkpoint,
    minimize,
)
from flexarm.optim.checkpoint import CHECKPOINT_NAME, RESULT_NAME
from flexarm.optim.testfunctions import G06, Rastrigin, SortedPair, Sphere

ALL = ["hs", "ihs", "ghs", "de", "slsqp", "random"]


class Failing(Sphere):
    """Sphere whose evaluation fails (nan) in half of the box."""

    def evaluate(self, X):
        F, G = super().evaluate(X)
        return np.where(X[:, 0] > 0, np.nan, F), G


def _same(a, b):
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun and a.nfev == b.nfev and a.nit == b.nit and a.status == b.status
    np.testing.assert_array_equal(a.history_best, b.history_best)


def test_registry_names():
    assert set(OPTIMIZERS) >= set(ALL)
    for name in ALL:
        assert get_optimizer(name).name == name
        s = default_settings(name)
        assert type(s).__name__.endswith("Settings")


@pytest.mark.parametrize("name", ALL)
def test_same_seed_same_result_and_history(name):
    p = G06()
    a = minimize(p, name, 600, seed=3)
    b = minimize(p, name, 600, seed=3)
    _same(a, b)
    c = minimize(p, name, 600, seed=4)
    assert not np.array_equal(a.x, c.x)
    # history: one entry per evaluation, monotone, equal to the final best if feasible
    assert a.history_nfev.tolist() == list(range(1, a.nfev + 1))
    assert a.nfev <= 600
    h = a.history_best
    assert np.all(np.diff(h[np.isfinite(h)]) <= 0)
    if a.feasible:
        assert h[-1] == a.fun
    assert np.all(a.x >= p.xl) and np.all(a.x <= p.xu)
    json.dumps(a.to_dict())  # JSON-able
    assert name in a.summary() and "status" in a.summary()


@pytest.mark.parametrize("name", ["hs", "de", "slsqp", "random"])
def test_workers_give_identical_results(name):
    opt = get_optimizer(name, batch_size=8) if name == "hs" else get_optimizer(name)
    a = minimize(G06(), opt, 400, seed=11, workers=1)
    b = minimize(G06(), opt, 400, seed=11, workers=2)
    _same(a, b)


def test_batch_mode_differs_from_classic_but_is_reproducible():
    a = minimize(Sphere(3), get_optimizer("hs", batch_size=5), 1000, seed=1)
    b = minimize(Sphere(3), get_optimizer("hs", batch_size=5), 1000, seed=1)
    _same(a, b)
    assert a.nit == (1000 - 10) // 5
    c = minimize(Sphere(3), "hs", 1000, seed=1)
    assert c.nit == 990


def test_repair_is_applied_and_reported():
    # SortedPair returns nan for a > b, so an unrepaired candidate would be infeasible
    for name in ALL:
        r = minimize(SortedPair(), name, 1500, seed=0)
        assert r.x[0] <= r.x[1]
        assert r.feasible and np.isfinite(r.fun), name
        assert r.fun < 1e-3, name


def test_failed_evaluations_do_not_crash():
    for name in ALL:
        r = minimize(Failing(2), name, 500, seed=0)
        assert r.feasible and r.x[0] <= 0, name


def test_budget_target_and_callback_stop():
    r = minimize(Sphere(2), "random", Budget(max_nfev=100_000, target=0.5), seed=0)
    assert r.status is Status.TARGET_REACHED and r.fun <= 0.5 and r.nfev < 100_000
    seen = []

    def cb(nfev, best):
        seen.append(nfev)
        return nfev >= 300

    r = minimize(Sphere(2), get_optimizer("random", batch_size=50), 10_000, seed=0, callback=cb)
    assert r.status is Status.CALLBACK and r.nfev == 300 and seen[:2] == [50, 100]
    r = minimize(Sphere(2), "de", 77, seed=0)  # budget not a multiple of the population
    assert r.nfev == 77 and r.status is Status.MAX_NFEV


@pytest.mark.parametrize("name", ["hs", "ihs", "de", "slsqp"])
def test_resume_equals_uninterrupted(tmp_path, name):
    problem, budget = G06(), 900
    opt = get_optimizer(name, batch_size=4) if name == "hs" else get_optimizer(name)
    full = minimize(problem, opt, budget, seed=5)

    def interrupt(nfev, best):
        if nfev >= 500:
            raise KeyboardInterrupt

    part = minimize(
        problem,
        opt,
        budget,
        seed=5,
        checkpoint_dir=tmp_path,
        checkpoint_every=100,
        callback=interrupt,
    )
    assert part.status is Status.INTERRUPTED and part.nfev < budget
    saved = json.loads((tmp_path / RESULT_NAME).read_text())
    assert saved["status"] == "INTERRUPTED" and saved["nfev"] == part.nfev
    meta, arrays = load_checkpoint(tmp_path / CHECKPOINT_NAME)
    assert meta["optimizer"] == name and "rng_state" in meta and meta["nfev"] <= part.nfev
    calls = []
    resumed = minimize(
        problem,
        opt,
        budget,
        seed=5,
        checkpoint_dir=tmp_path,
        resume=True,
        callback=lambda n, b: calls.append(n),
    )
    _same(full, resumed)
    assert resumed.status is Status.MAX_NFEV
    assert [f for f in tmp_path.iterdir() if f.name.endswith(".tmp")] == []
    # a checkpoint of another optimizer is refused
    other = get_optimizer("random")
    with pytest.raises(ConfigError, match="resume"):
        minimize(problem, other, budget, seed=5, checkpoint_dir=tmp_path, resume=True)


def test_periodic_checkpoint_resume_without_interrupt(tmp_path):
    full = minimize(Rastrigin(3), "hs", 700, seed=2)

    def crash(nfev, best):  # a crash (not Ctrl-C): no final checkpoint is written
        if nfev >= 650:
            raise RuntimeError("power cut")

    with pytest.raises(RuntimeError):
        minimize(Rastrigin(3), "hs", 700, seed=2, checkpoint_dir=tmp_path,
                 checkpoint_every=250, callback=crash)
    meta, arrays = load_checkpoint(tmp_path / CHECKPOINT_NAME)
    assert meta["nfev"] == 500 and arrays["state__memory"].shape == (10, 3)
    # resume from the 500-evaluation checkpoint reproduces the tail
    again = minimize(Rastrigin(3), "hs", 700, seed=2, checkpoint_dir=tmp_path, resume=True)
    _same(full, again)
    # a finished run leaves a final checkpoint: resuming it with the same budget changes nothing
    assert load_checkpoint(tmp_path / CHECKPOINT_NAME)[0]["nfev"] == 700
    _same(full, minimize(Rastrigin(3), "hs", 700, seed=2, checkpoint_dir=tmp_path, resume=True))


def test_problems_and_results_pickle():
    for p in (Sphere(3), G06(), SortedPair()):
        assert pickle.loads(pickle.dumps(p)) == p
    r = minimize(Sphere(2), "random", 50, seed=0)
    assert pickle.loads(pickle.dumps(r)).fun == r.fun


@pytest.mark.parametrize(
    ("name", "settings"),
    [
        ("hs", {"hms": 0}),
        ("hs", {"hmcr": 1.5}),
        ("hs", {"par": -0.1}),
        ("hs", {"bw": 0.0}),
        ("hs", {"batch_size": 2.5}),
        ("hs", {"constraint_handling": "lagrange"}),
        ("hs", {"colour": 1}),
        ("ihs", {"par_min": 0.9, "par_max": 0.5}),
        ("ihs", {"bw_min": 0.1, "bw_max": 0.01}),
        ("ghs", {"hmcr": "high"}),
        ("de", {"mutation": (0.5, 2.5)}),
        ("de", {"strategy": "best9bin"}),
        ("de", {"popsize": 0}),
        ("slsqp", {"fd_step": 0.5}),
        ("random", {"batch_size": 0}),
    ],
)
def test_bad_settings_raise_config_error(name, settings):
    with pytest.raises(ConfigError) as err:
        get_optimizer(name, **settings)
    assert any(key in str(err.value) for key in settings)


def test_bad_names_and_arguments():
    with pytest.raises(ConfigError, match="optimizer"):
        get_optimizer("pso")
    with pytest.raises(ConfigError, match="max_nfev"):
        Budget(max_nfev=0)
    with pytest.raises(ConfigError, match="workers"):
        minimize(Sphere(2), "hs", 100, seed=0, workers=0)
    with pytest.raises(ConfigError, match="max_nfev"):
        minimize(Sphere(2), "hs", 5, seed=0)  # budget smaller than the memory
    with pytest.raises(ConfigError, match="seed"):
        minimize(Sphere(2), "hs", 100, rng=np.random.default_rng(0), seed=0)
    with pytest.raises(ConfigError, match="resume"):
        minimize(Sphere(2), "hs", 100, seed=0, resume=True)
    # a Generator instead of a seed also gives a reproducible run
    a = minimize(Sphere(2), "hs", 200, rng=np.random.default_rng(9))
    b = minimize(Sphere(2), "hs", 200, rng=np.random.default_rng(9))
    _same(a, b)
