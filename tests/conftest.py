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


# ``FLEXARM_CPU_DURATIONS=FILE pytest ...``: append each test's CPU seconds (this process
# and the child processes it waited for; setup, call and teardown) to FILE as
# "seconds<TAB>nodeid" lines. Unlike --durations it does not count the time the test waited
# for a core, so it ranks the suite's costs on a loaded machine too (issue 22 part 9).
_CPU_LOG = __import__("os").environ.get("FLEXARM_CPU_DURATIONS")


def _cpu_now() -> float:
    import resource

    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


if _CPU_LOG:
    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(item, nextitem):
        start = _cpu_now()
        yield
        with open(_CPU_LOG, "a") as fh:
            fh.write(f"{_cpu_now() - start:.2f}\t{item.nodeid}\n")


def pytest_configure(config):
    """Warm numba's cache before the xdist workers start (see tests/_warmup.py): only in
    the controller of a run with two or more workers; FLEXARM_NO_WARMUP=1 skips it. A
    failure here is not the suite's business (the tests then compile for themselves)."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    if hasattr(config, "workerinput") or os.environ.get("FLEXARM_NO_WARMUP"):
        return
    n = getattr(config.option, "numprocesses", None)
    if not isinstance(n, int) or n < 2:
        return
    script = Path(__file__).with_name("_warmup.py")
    procs = [subprocess.Popen([sys.executable, str(script), group],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for group in ("flexible", "rigid")]
    for p in procs:
        p.wait()
