"""Every example script runs (with a small budget) and prints its result."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))


def test_examples_exist():
    assert len(EXAMPLES) >= 4


#: examples with a test of their own on a reduced grid (more assertions, a third of the
#: time): examples/dlcc_vs_time.py in tests/study/test_example_dlcc_vs_time.py
OWN_TEST = {"dlcc_vs_time.py"}


def test_the_examples_left_out_here_have_their_own_test():
    own = (Path(__file__).parent / "study" / "test_example_dlcc_vs_time.py").read_text()
    for name in OWN_TEST:
        assert f'"{name}"' in own


@pytest.mark.parametrize("script", [p for p in EXAMPLES if p.name not in OWN_TEST],
                         ids=lambda p: p.name)
def test_example_runs(script):
    proc = subprocess.run([sys.executable, str(script), "60"], capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr
    assert proc.stdout.strip()
    if script.name != "flexible_replay.py":
        assert "(feasible)" in proc.stdout
