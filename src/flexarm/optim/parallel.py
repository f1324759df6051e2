"""Process-pool evaluation of a batch, identical to the serial evaluation.

The batch ``X`` is split into at most ``workers`` contiguous chunks
(``numpy.array_split``), each chunk is evaluated by ``problem.evaluate`` in a
worker process, and the results are concatenated in order.  No random number
is drawn in a worker, so as long as a problem's rows do not depend on each
other the result is bitwise the same as ``problem.evaluate(X)``, whatever the
number of workers.

Workers ignore SIGINT, so Ctrl-C reaches only the parent, which then
terminates the pool.  The problem is pickled once per worker (pool
initializer), not once per batch.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import signal
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

__all__ = ["make_mapper", "chunk_rows", "DEFAULT_CONTEXT"]

DEFAULT_CONTEXT = "spawn"
"""Start method of the pool: "spawn" is safe with threaded libraries (numba, BLAS)."""

_WORKER_PROBLEM: Any = None

Mapper = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def _init_worker(problem: Any) -> None:
    global _WORKER_PROBLEM
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER_PROBLEM = problem


def _eval_chunk(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    F, G = _WORKER_PROBLEM.evaluate(X)
    return np.asarray(F, dtype=float), np.asarray(G, dtype=float)


def chunk_rows(n_rows: int, workers: int) -> list[slice]:
    """Contiguous row slices covering ``range(n_rows)`` in order, at most ``workers`` of them."""
    bounds = np.linspace(0, n_rows, min(workers, max(n_rows, 1)) + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]


def _serial(problem: Any) -> Mapper:
    def evaluate(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F, G = problem.evaluate(X)
        return np.asarray(F, dtype=float), np.asarray(G, dtype=float)

    return evaluate


@contextlib.contextmanager
def make_mapper(problem: Any, workers: int = 1, context: str = DEFAULT_CONTEXT) -> Iterator[Mapper]:
    """Context manager yielding ``evaluate(X) -> (F, G)`` over ``workers`` processes.

    Parameters
    ----------
    problem : Problem
        Picklable problem (only required to be picklable if ``workers > 1``).
    workers : int
        Number of processes; 1 evaluates in the calling process.
    context : str
        multiprocessing start method.

    Yields
    ------
    callable
        ``X (b, n_var) -> (F (b,), G (b, n_con))``; batches of one row are
        evaluated in the calling process.
    """
    serial = _serial(problem)
    if workers <= 1:
        yield serial
        return
    pool = mp.get_context(context).Pool(workers, initializer=_init_worker, initargs=(problem,))
    terminated = False
    try:

        def evaluate(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            if X.shape[0] < 2:
                return serial(X)
            chunks = [X[s] for s in chunk_rows(X.shape[0], workers)]
            # map_async + get keeps the parent responsive to KeyboardInterrupt
            try:
                parts = pool.map_async(_eval_chunk, chunks).get(timeout=None)
            except KeyboardInterrupt:
                nonlocal terminated
                pool.terminate()  # do not wait for the workers' current chunks
                terminated = True
                raise
            F = np.concatenate([p[0].reshape(-1) for p in parts])
            G = np.concatenate([p[1].reshape(p[0].size, -1) for p in parts])
            return F, G

        yield evaluate
    except BaseException:
        pool.terminate()
        terminated = True
        raise
    finally:
        if not terminated:
            pool.close()
        pool.join()
