"""Checkpoint fingerprint, unusable files, the one JSON converter and atomic writer."""

import json
import os

import numpy as np
import pytest

from flexarm.io import atomic_write_text, to_jsonable, write_json
from flexarm.optim import CheckpointError, ConstraintHandling, Status, get_optimizer, minimize
from flexarm.optim.checkpoint import CHECKPOINT_NAME, fingerprint_difference, load_checkpoint
from flexarm.optim.testfunctions import G06, Sphere


def _same(a, b):
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun and a.nfev == b.nfev and a.status == b.status
    np.testing.assert_array_equal(a.history_best, b.history_best)


# ----------------------------------------------------------------------------- JSON, writer
def test_enums_become_their_names_everywhere(tmp_path):
    assert to_jsonable({"s": Status.MAX_NFEV, "c": ConstraintHandling.DEB,
                        "n": [np.float64(np.inf), np.int32(3), (1, 2)]}) == \
        {"s": "MAX_NFEV", "c": "DEB", "n": [None, 3, [1, 2]]}
    r = minimize(Sphere(2), "hs", 50, seed=0, checkpoint_dir=tmp_path)
    d = r.to_dict()
    assert d["status"] == "MAX_NFEV" and d["settings"]["constraint_handling"] == "DEB"
    assert get_optimizer("hs").settings_dict()["constraint_handling"] == "DEB"
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved == json.loads(json.dumps(d))
    meta, _ = load_checkpoint(tmp_path / CHECKPOINT_NAME)
    assert meta["settings"]["constraint_handling"] == "DEB"


def test_atomic_writer_text_bytes_and_umask(tmp_path):
    old = os.umask(0o027)
    try:
        atomic_write_text(tmp_path / "a.txt", "h\u00e9\n")
        atomic_write_text(tmp_path / "b.bin", b"\x00\x01\xff")
        write_json(tmp_path / "c.json", {"x": np.arange(2)})
    finally:
        os.umask(old)
    assert (tmp_path / "a.txt").read_bytes() == "h\u00e9\n".encode()
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\x01\xff"
    assert json.loads((tmp_path / "c.json").read_text()) == {"x": [0, 1]}
    for name in ("a.txt", "b.bin", "c.json"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.bin", "c.json"]


# ----------------------------------------------------------------------------- fingerprint
def test_fingerprint_difference_names_the_first_differing_leaf():
    a = {"objective": "dlcc", "scenario": {"limits": {"torque": [230, 230]}, "g": 9.81}}
    assert fingerprint_difference(a, json.loads(json.dumps(a))) is None
    b = {"objective": "dlcc", "scenario": {"limits": {"torque": [100, 230]}, "g": 9.81}}
    assert fingerprint_difference(a, b) == ("scenario.limits.torque", [230, 230], [100, 230])
    assert fingerprint_difference({"x": 1}, {"x": 1, "y": 2}) == ("y", "<absent>", 2)
    assert fingerprint_difference({"x": 1, "y": 2}, {"x": 1}) == ("y", 2, "<absent>")
    assert fingerprint_difference({"l": [{"a": 1}]}, {"l": [{"a": 2}]}) == ("l.0.a", 1, 2)


def _interrupted(tmp_path, fingerprint, name="hs", budget=600, at=300, seed=3, resume=False):
    def stop(nfev, best):
        if nfev >= at:
            raise KeyboardInterrupt

    r = minimize(G06(), name, budget, seed=seed, checkpoint_dir=tmp_path, callback=stop,
                 fingerprint=fingerprint, checkpoint_every=100, resume=resume)
    assert r.status is Status.INTERRUPTED
    return r


@pytest.mark.parametrize("change, message", [
    ({"fingerprint": {"problem": "g06", "scale": 2}},
     "the checkpoint is for scale 1, this run asks scale 2"),
    ({"fingerprint": {"problem": "g06"}}, "the checkpoint is for scale 1, this run asks scale "
                                          "<absent>"),
    ({"seed": 4}, "the checkpoint is for seed 3, this run asks seed 4"),
    ({"optimizer": "random"}, "the checkpoint is for optimizer hs, this run asks optimizer "
                              "random"),
    ({"problem": Sphere(2)}, "other size or bounds"),
])
def test_resume_refuses_a_different_run(tmp_path, change, message):
    fp = {"problem": "g06", "scale": 1}
    _interrupted(tmp_path, fp)
    kw = {"fingerprint": fp, "seed": 3, **change}
    problem = kw.pop("problem", G06())
    opt = kw.pop("optimizer", "hs")
    with pytest.raises(CheckpointError) as err:
        minimize(problem, opt, 600, checkpoint_dir=tmp_path, resume=True, **kw)
    assert message in err.value.reason and str(tmp_path) in str(err.value)


@pytest.mark.parametrize("name", ["hs", "de"])
def test_resume_with_a_larger_budget_equals_the_longer_run(tmp_path, name):
    fp = {"problem": "g06"}
    full = minimize(G06(), name, 900, seed=3)
    _interrupted(tmp_path, fp, name=name, budget=600, at=300)
    resumed = minimize(G06(), name, 900, seed=3, checkpoint_dir=tmp_path, resume=True,
                       fingerprint=fp)
    _same(full, resumed)


def test_interrupt_while_replaying_keeps_the_longer_checkpoint(tmp_path):
    fp = {"problem": "g06"}
    full = minimize(G06(), "de", 900, seed=3)
    _interrupted(tmp_path, fp, name="de", budget=900, at=500)
    n_saved = load_checkpoint(tmp_path / CHECKPOINT_NAME)[1]["log_X"].shape[0]
    assert n_saved >= 500
    _interrupted(tmp_path, fp, name="de", budget=900, at=200, resume=True)  # inside the replay
    assert load_checkpoint(tmp_path / CHECKPOINT_NAME)[1]["log_X"].shape[0] == n_saved
    again = minimize(G06(), "de", 900, seed=3, checkpoint_dir=tmp_path, resume=True,
                     fingerprint=fp)
    _same(full, again)


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04 truncated", b"not a zip"])
def test_unreadable_checkpoint_is_a_checkpoint_error(tmp_path, content):
    (tmp_path / CHECKPOINT_NAME).write_bytes(content)
    with pytest.raises(CheckpointError):
        minimize(Sphere(2), "hs", 100, seed=0, checkpoint_dir=tmp_path, resume=True)
    with pytest.raises(CheckpointError):
        load_checkpoint(tmp_path / "missing.npz")


def test_optimizer_library_imports_nothing_of_robots():
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys, flexarm.optim; print(' '.join(sorted(m for m in sys.modules "
            "if m.startswith('flexarm'))))")
    src = str(Path(__file__).resolve().parents[2] / "src")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": src}, check=True).stdout.split()
    # generic helpers only: errors, JSON/atomic io, validation, the executor layer, and the
    # root package's import-free registry of providers (flexarm.providers, loaded by
    # flexarm/__init__.py, not by the optimizer library)
    allowed = {"flexarm", "flexarm.errors", "flexarm.io", "flexarm.validate", "flexarm.executors",
               "flexarm.providers"}
    assert {m for m in out if not m.startswith("flexarm.optim")} <= allowed, out
