import signal

import numpy as np
import pytest

from flexarm.config import load_preset

# A suite started in the background by a non-interactive shell (``cmd &``, nohup) begins
# with SIGINT ignored, and an ignored signal stays ignored in every child process: the
# Ctrl-C tests (tests/test_interrupt.py, tests/study/test_faults.py) would see their
# commands ignore SIGINT. Python's own handler is what an interactive start gives; a
# handled signal is reset to the default in children, so they get theirs too.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture
def table3():
    return load_preset("paper-table3")


@pytest.fixture
def table2():
    return load_preset("paper-table2")


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
