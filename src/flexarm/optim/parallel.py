"""Batch evaluation through an executor, identical to the serial evaluation.

The batch ``X`` is split into at most ``executor.workers`` contiguous chunks
(``numpy.array_split``), each chunk is evaluated by ``problem.evaluate`` on the
executor (:mod:`flexarm.executors`: local processes, a Dask LocalCluster or an
existing Dask scheduler), and the results are concatenated in order.  No
random number is drawn in a worker, so as long as a problem's rows do not
depend on each other the result is bitwise the same as ``problem.evaluate(X)``,
whatever the executor and the number of workers.

The problem travels with every chunk as a small pickled payload, but a worker
unpickles it only once per run (:class:`SharedProblem`, keyed by a token), so
its lazily built model and caches stay warm from batch to batch.
"""

from __future__ import annotations

import contextlib
import functools
import pickle
import uuid
from collections import OrderedDict
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from flexarm.executors import Executor, executor_context

__all__ = ["make_mapper", "chunk_rows", "DEFAULT_CONTEXT", "SharedProblem"]

DEFAULT_CONTEXT = "spawn"
"""Start method of local pools: "spawn" is safe with threaded libraries (numba, BLAS)."""

Mapper = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]

_CACHE: OrderedDict[str, Any] = OrderedDict()
_CACHE_SIZE = 4


def _lookup(token: str, payload: bytes) -> Any:
    problem = _CACHE.get(token)
    if problem is None:
        problem = pickle.loads(payload)
        _CACHE[token] = problem
        while len(_CACHE) > _CACHE_SIZE:
            _CACHE.popitem(last=False)
    return problem


class SharedProblem:
    """A problem pickled once, unpickled at most once per worker process.

    Parameters
    ----------
    problem : Problem
        Picklable problem.
    """

    def __init__(self, problem: Any) -> None:
        self.problem = problem
        self.token = uuid.uuid4().hex
        self._payload: bytes | None = None

    def evaluate(self, X: np.ndarray) -> Any:
        """The problem's ``evaluate`` (a map-like may run tasks in this process, unpickled)."""
        return self.problem.evaluate(X)

    def __reduce__(self):
        if self._payload is None:
            self._payload = pickle.dumps(self.problem, protocol=pickle.HIGHEST_PROTOCOL)
        return _lookup, (self.token, self._payload)


def _eval_chunk(problem: Any, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    F, G = problem.evaluate(X)
    return np.asarray(F, dtype=float), np.asarray(G, dtype=float)


def chunk_rows(n_rows: int, workers: int) -> list[slice]:
    """Contiguous row slices covering ``range(n_rows)`` in order, at most ``workers`` of them."""
    bounds = np.linspace(0, n_rows, min(workers, max(n_rows, 1)) + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


def _serial(problem: Any) -> Mapper:
    def evaluate(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _eval_chunk(problem, X)

    return evaluate


@contextlib.contextmanager
def make_mapper(problem: Any, workers: int | str | Executor = 1,
                context: str = DEFAULT_CONTEXT) -> Iterator[Mapper]:
    """Context manager yielding ``evaluate(X) -> (F, G)`` over an executor.

    Parameters
    ----------
    problem : Problem
        Picklable problem (only required to be picklable if the executor is
        not serial).
    workers : int, str or Executor
        Anything :func:`flexarm.executors.get_executor` accepts: N local
        processes (1: the calling process), ``"dask"``, ``"tcp://HOST:PORT"``,
        or an executor (left open: its owner closes it).
    context : str
        multiprocessing start method of a local pool made here.

    Yields
    ------
    callable
        ``X (b, n_var) -> (F (b,), G (b, n_con))``; batches of one row, and
        every batch of a one-worker executor, are evaluated in the calling
        process.
    """
    serial = _serial(problem)
    if isinstance(workers, int) and not isinstance(workers, Executor) and workers <= 1:
        yield serial
        return
    if isinstance(workers, int):
        from flexarm.executors import ProcessExecutor

        workers = ProcessExecutor(int(workers), context=context)
    with executor_context(workers) as ex:
        if ex.workers <= 1 and ex.name == "serial":
            yield serial
            return
        fn = functools.partial(_eval_chunk, SharedProblem(problem))

        def evaluate(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            if X.shape[0] < 2:
                return serial(X)
            parts = ex.map(fn, [X[s] for s in chunk_rows(X.shape[0], ex.workers)])
            F = np.concatenate([p[0].reshape(-1) for p in parts])
            G = np.concatenate([p[1].reshape(p[0].size, -1) for p in parts])
            return F, G

        yield evaluate
