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


# Files sent to the xdist workers first (``--dist loadfile`` in pyproject.toml hands out
# whole files in collection order): the longest ones, so that no long file starts last
# while the other worker runs out of work. The order of the tests within a file is kept.
LONGEST_FIRST = ("test_reproduce.py",)


def pytest_collection_modifyitems(session, config, items):
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
