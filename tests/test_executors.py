"""The executor layer: order, identical results across executors, errors, Dask start-up."""

import socket
import time

import numpy as np
import pytest

from flexarm.errors import ConfigError
from flexarm.executors import (
    DaskExecutor,
    ProcessExecutor,
    SerialExecutor,
    check_address,
    get_executor,
    parse_workers,
)
from flexarm.optim import get_optimizer, minimize
from flexarm.optim.testfunctions import G06

distributed = pytest.importorskip("distributed")


def _square(v):
    return v * v


def _slow_identity(v):
    time.sleep(0.02 * (5 - v % 5))  # later items finish first
    return v


def _boom(v):
    if v == 3:
        raise ValueError("item 3")
    return v


def _same(a, b):
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun and a.nfev == b.nfev and a.nit == b.nit
    np.testing.assert_array_equal(a.history_best, b.history_best)


@pytest.fixture(scope="module")
def local_dask():
    ex = DaskExecutor(n_workers=2)
    yield ex
    ex.close()


def test_map_keeps_order_and_reports_each_result_once(local_dask):
    items = list(range(10))
    for ex in (SerialExecutor(), ProcessExecutor(2), local_dask):
        seen = []
        out = ex.map(_slow_identity, items, on_result=lambda i, v, s=seen: s.append((i, v)))
        assert out == items
        assert sorted(seen) == [(i, i) for i in items]  # every (index, value) exactly once
        assert ex.map(_square, []) == []
        if isinstance(ex, ProcessExecutor):
            ex.close()


def test_exception_in_a_task_propagates(local_dask):
    for ex in (SerialExecutor(), ProcessExecutor(2), local_dask):
        with pytest.raises(ValueError, match="item 3"):
            ex.map(_boom, range(6))
        assert ex.map(_square, [2, 3]) == [4, 9]  # still usable afterwards
        if isinstance(ex, ProcessExecutor):
            ex.close()


@pytest.mark.parametrize("name", ["de", "hs"])
def test_optimizer_identical_with_1_2_workers_and_dask(name, local_dask):
    def opt():
        return get_optimizer(name, batch_size=8) if name == "hs" else get_optimizer(name)

    a = minimize(G06(), opt(), 300, seed=5, workers=1)
    b = minimize(G06(), opt(), 300, seed=5, workers=2)
    c = minimize(G06(), opt(), 300, seed=5, workers=local_dask)
    _same(a, b)
    _same(a, c)
    # with an executor that is borrowed, minimize leaves it open for the next run
    d = minimize(G06(), opt(), 300, seed=5, workers=local_dask)
    _same(a, d)


def test_parse_workers_and_addresses():
    assert parse_workers("3") == 3 and parse_workers(2) == 2
    assert parse_workers("dask") == "dask" and parse_workers("DASK:4") == "dask:4"
    for bad in ("0", "-1", "two", "dask:0", "dask:x", "1.5"):
        with pytest.raises(ConfigError, match="--workers"):
            parse_workers(bad)
    assert check_address("tcp://127.0.0.1:8786") == "tcp://127.0.0.1:8786"
    for bad in ("127.0.0.1:8786", "tcp://127.0.0.1", "tcp://h:0", "udp://h:1", "tcp://h:99999"):
        with pytest.raises(ConfigError, match="--scheduler"):
            check_address(bad)
    with pytest.raises(ConfigError, match="not both"):
        get_executor(2, scheduler="tcp://127.0.0.1:8786")
    assert isinstance(get_executor(1), SerialExecutor)
    ex = get_executor("2")
    assert isinstance(ex, ProcessExecutor) and ex.workers == 2
    ex.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_scheduler_is_a_quick_config_error():
    port = _free_port()  # nothing listens there
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="no Dask scheduler answered"):
        DaskExecutor(address=f"tcp://127.0.0.1:{port}", connect_timeout=1.0)
    assert time.perf_counter() - t0 < 15


def test_compare_accepts_an_executor(local_dask):
    from flexarm.optim.compare import compare

    a = compare(G06, ["de", "random"], [0, 1], 200, workers=1)
    b = compare(G06, ["de", "random"], [0, 1], 200, workers=local_dask)
    with ProcessExecutor(2) as ex:
        c = compare(G06, ["de", "random"], [0, 1], 200, workers=ex)
    for other in (b, c):
        assert [(r.optimizer, r.seed, r.fun, r.nfev) for r in a.runs] == \
            [(r.optimizer, r.seed, r.fun, r.nfev) for r in other.runs]


def _suicide(v):
    if v == 2:
        import os

        os.kill(os.getpid(), 9)
    time.sleep(0.05)
    return v


def test_a_dead_local_worker_is_an_error_not_a_hang():
    from flexarm.errors import FlexarmError

    ex = ProcessExecutor(2)
    seen = []
    with pytest.raises(FlexarmError, match="worker process died"):
        ex.map(_suicide, range(6), on_result=lambda i, v: seen.append(i))
    assert 2 not in seen
    assert ex.map(_square, [3]) == [9]  # a new pool after the broken one
    ex.close()
