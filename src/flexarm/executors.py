"""One executor layer: evaluate many independent tasks serially, in local processes or on Dask.

Everything that evaluates many independent things (the optimizer's batches,
``compare``, ``reproduce``, ``flexarm sweep`` and ``flexarm pareto``) goes
through :class:`Executor`::

    with get_executor(workers) as ex:       # 1, 4, "dask", or an Executor
        values = ex.map(fn, items)          # in the order of ``items``

``workers`` may be

- an ``int`` N: N local processes (``multiprocessing``, "spawn"); 1 runs in the
  calling process;
- ``"dask"`` (or ``"dask:N"``): a ``dask.distributed.LocalCluster`` of N
  single-threaded worker processes on this machine (N defaults to the number
  of CPUs);
- a scheduler address ``"tcp://HOST:PORT"``: an existing Dask cluster (``dask
  scheduler`` + ``dask worker``, or dask-jobqueue on SLURM/PBS);
- an :class:`Executor`, or any map-like, as scipy's ``workers`` takes it: a callable
  ``map(fn, iterable)`` such as ``multiprocessing.Pool(4).map`` or the builtin ``map``,
  or an object with such a ``map`` method (``concurrent.futures.ProcessPoolExecutor``,
  ``multiprocessing.Pool``, a ``dask.distributed.Client``'s ``map`` is not one: it
  returns futures). The caller owns it and closes it.

The command line parses ``--workers`` / ``--scheduler`` once, at the edge
(:func:`parse_executor`); everything below takes the spec or an executor.

``map`` never draws a random number and returns the results in input order, so
a computation whose items do not depend on each other gives bitwise the same
result whatever the executor and the number of workers.  Dask is imported
lazily (``pip install -e '.[dask]'``); a worker that dies is replaced by
Dask's own retry of its tasks on the surviving workers.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import re
import signal
from collections.abc import Callable, Iterable
from typing import Any

from flexarm.errors import ConfigError, FlexarmError

__all__ = [
    "CONNECT_TIMEOUT",
    "DaskExecutor",
    "Executor",
    "MapExecutor",
    "ProcessExecutor",
    "SerialExecutor",
    "as_map_like",
    "executor_spec",
    "get_executor",
    "is_executor_spec",
    "parse_executor",
    "parse_workers",
    "workers_label",
]

CONNECT_TIMEOUT = 5.0
"""Seconds to wait for an existing Dask scheduler before giving up (start-up error)."""

OnResult = Callable[[int, Any], None]
"""``on_result(index, value)``: called in the calling process as each task finishes."""

_ADDRESS = re.compile(r"^tcp://(?P<host>\[[0-9A-Fa-f:]+\]|[A-Za-z0-9_.\-]+):(?P<port>\d{1,5})$")


class Executor:
    """Base class: ``map(fn, items) -> list`` in input order, and context management.

    Subclasses implement :meth:`_map`; :meth:`close` releases processes or
    connections (called by ``__exit__``).

    Attributes
    ----------
    workers : int
        Number of tasks that may run at once (used to split a batch into chunks).
    """

    workers: int = 1
    name: str = "executor"

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any],
            on_result: OnResult | None = None) -> list[Any]:
        """Apply ``fn`` to every item and return the results in the order of ``items``.

        Parameters
        ----------
        fn : callable
            Picklable top-level function (or ``functools.partial`` of one) for
            the parallel executors.
        items : iterable, length N
            Picklable arguments.
        on_result : callable, optional
            ``on_result(i, value)`` in the calling process as soon as item ``i``
            is done (completion order; used to write results incrementally).

        Returns
        -------
        list, length N
            ``[fn(item) for item in items]``.  An exception raised by ``fn``
            propagates (the remaining tasks are cancelled).
        """
        items = list(items)
        if not items:
            return []
        return self._map(fn, items, on_result)

    def _map(self, fn, items: list[Any], on_result: OnResult | None) -> list[Any]:
        raise NotImplementedError

    def close(self) -> None:
        """Release workers and connections (idempotent)."""

    def describe(self) -> str:
        """One-line description, e.g. ``"2 local processes"``."""
        return self.name

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class SerialExecutor(Executor):
    """Every task in the calling process, in order."""

    name = "serial"

    def __init__(self) -> None:
        self.workers = 1

    def _map(self, fn, items, on_result):
        out = []
        for i, item in enumerate(items):
            value = fn(item)
            if on_result is not None:
                on_result(i, value)
            out.append(value)
        return out

    def describe(self) -> str:
        return "serial (in process)"


class MapExecutor(Executor):
    """Any map-like wrapped as an executor (the caller owns and closes what it wraps).

    Parameters
    ----------
    mapper : callable
        ``mapper(fn, items) -> iterable`` of ``fn(item)`` in input order, e.g.
        ``multiprocessing.Pool(4).map``, ``concurrent.futures.Executor.map`` or ``map``.
    workers : int, optional
        How many tasks it runs at once (batches are split into that many chunks);
        default: the wrapped pool's size when it tells (``_max_workers``,
        ``_processes``), else 1 (one chunk per batch).

    Notes
    -----
    ``on_result`` is called in input order after the map returns (a map-like has
    no completion events).
    """

    name = "map"

    def __init__(self, mapper: Callable[..., Iterable[Any]], workers: int | None = None) -> None:
        if not callable(mapper):
            raise ConfigError("workers", mapper, "a map-like must be callable as "
                              "map(fn, iterable)")
        owner = getattr(mapper, "__self__", None)
        if workers is None:
            workers = next((int(n) for n in (getattr(owner, "_max_workers", None),
                                             getattr(owner, "_processes", None))
                            if isinstance(n, int) and n >= 1), 1)
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ConfigError("workers", workers, "must be a positive integer")
        self.mapper = mapper
        self.workers = workers

    def _map(self, fn, items, on_result):
        out = list(self.mapper(fn, items))
        if len(out) != len(items):
            raise FlexarmError(f"the map-like {self.describe()} returned {len(out)} results "
                               f"for {len(items)} tasks")
        if on_result is not None:
            for i, value in enumerate(out):
                on_result(i, value)
        return out

    def describe(self) -> str:
        name = getattr(self.mapper, "__qualname__", None) or type(self.mapper).__name__
        return f"map-like {name} ({self.workers} at once)"


def as_map_like(workers: Any) -> MapExecutor | None:
    """``workers`` as a :class:`MapExecutor` if it is a map-like (not an int, a str or an
    :class:`Executor`), else None."""
    if isinstance(workers, Executor | int | str) or workers is None:
        return None
    if callable(workers):
        return MapExecutor(workers)
    method = getattr(workers, "map", None)
    if callable(method):
        return MapExecutor(method)
    return None


def is_executor_spec(workers: Any) -> bool:
    """True for what :func:`get_executor` takes without parsing: an Executor, a str
    (``dask[:N]``, ``tcp://...``) or a map-like; ints are checked by the caller."""
    return isinstance(workers, Executor | str) or as_map_like(workers) is not None


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class ProcessExecutor(Executor):
    """A pool of ``workers`` local processes ("spawn"; workers ignore SIGINT).

    The pool is started on first use and kept until :meth:`close`, so a
    sequence of ``map`` calls (an optimizer's batches) pays the start-up once.
    On Ctrl-C the worker processes are terminated without waiting for their
    tasks.  A worker that dies (killed by the OS) is not retried: the map
    raises :class:`~flexarm.errors.FlexarmError` (use Dask for retries).
    """

    name = "processes"

    def __init__(self, workers: int, context: str = "spawn") -> None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ConfigError("--workers", workers, "must be a positive integer or 'dask'")
        self.workers = int(workers)
        self.context = context
        self._pool = None

    def _get_pool(self):
        if self._pool is None:
            from concurrent.futures import ProcessPoolExecutor

            self._pool = ProcessPoolExecutor(self.workers,
                                             mp_context=mp.get_context(self.context),
                                             initializer=_ignore_sigint)
        return self._pool

    def _map(self, fn, items, on_result):
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool

        pool = self._get_pool()
        out: list[Any] = [None] * len(items)
        try:
            index = {pool.submit(fn, it): i for i, it in enumerate(items)}
            pending = set(index)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in sorted(done, key=index.__getitem__):
                    i = index[fut]
                    out[i] = fut.result()
                    if on_result is not None:
                        on_result(i, out[i])
        except BrokenProcessPool:
            self._terminate()
            raise FlexarmError("a local worker process died (killed by the OS?); finished "
                               "results are kept; use --workers dask to retry lost tasks") \
                from None
        except BaseException:
            self._terminate()
            raise
        return out

    def _terminate(self) -> None:
        if self._pool is not None:
            procs = list(getattr(self._pool, "_processes", {}).values())
            self._pool.shutdown(wait=False, cancel_futures=True)
            for p in procs:
                if p.is_alive():
                    p.terminate()
            for p in procs:
                p.join(timeout=5)
            self._pool = None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None

    def describe(self) -> str:
        return f"{self.workers} local processes"


class DaskExecutor(Executor):
    """Tasks on a Dask cluster: a new ``LocalCluster`` or an existing scheduler.

    Parameters
    ----------
    address : str, optional
        ``tcp://HOST:PORT`` of a running scheduler; None starts a
        ``LocalCluster(n_workers, threads_per_worker=1, processes=True)``.
    n_workers : int, optional
        Workers of the local cluster (default ``os.cpu_count()``).
    connect_timeout : float
        Seconds to wait for ``address`` (an unreachable scheduler is a
        :class:`~flexarm.errors.ConfigError`).

    Notes
    -----
    Tasks are submitted with ``pure=False`` (never merged) and gathered in
    input order.  Dask reschedules the tasks of a worker that dies on the
    others (up to ``distributed.scheduler.allowed-failures`` times).
    """

    name = "dask"

    def __init__(self, address: str | None = None, n_workers: int | None = None,
                 connect_timeout: float = CONNECT_TIMEOUT) -> None:
        try:
            import distributed
        except ImportError:  # pragma: no cover - depends on the environment
            raise ConfigError("--workers" if address is None else "--scheduler",
                              address or "dask", "needs Dask: pip install -e '.[dask]'") \
                from None
        self.address = address
        self._cluster = None
        if address is None:
            n = int(n_workers or os.cpu_count() or 1)
            if n < 1:
                raise ConfigError("--workers", f"dask:{n_workers}", "needs >= 1 worker")
            self._cluster = distributed.LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                silence_logs=40)
            self._client = distributed.Client(self._cluster, set_as_default=False)
        else:
            check_address(address)
            try:
                self._client = distributed.Client(address, timeout=connect_timeout,
                                                  set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise ConfigError("--scheduler", address,
                                  f"no Dask scheduler answered within {connect_timeout:g} s "
                                  f"({exc.__class__.__name__}); start one with `dask "
                                  "scheduler` and check HOST:PORT") from None
        info = self._client.scheduler_info()
        self.workers = max(1, sum(int(w.get("nthreads", 1)) for w in
                                  info.get("workers", {}).values()))

    def _map(self, fn, items, on_result):
        import distributed

        futures = self._client.map(fn, items, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        out: list[Any] = [None] * len(items)
        try:
            for fut in distributed.as_completed(futures, loop=self._client.loop):
                i = index[fut.key]
                out[i] = fut.result()
                if on_result is not None:
                    on_result(i, out[i])
        except BaseException:
            self._client.cancel(futures)
            raise
        return out

    def close(self) -> None:
        if getattr(self, "_client", None) is not None:
            self._client.close()
            self._client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None

    def describe(self) -> str:
        where = self.address or "LocalCluster"
        return f"dask ({where}, {self.workers} worker threads)"


def check_address(address: str) -> str:
    """Validate a scheduler address ``tcp://HOST:PORT``; returns it."""
    m = _ADDRESS.match(address.strip()) if isinstance(address, str) else None
    if m is None or not 0 < int(m["port"]) < 65536:
        raise ConfigError("--scheduler", address, "must look like tcp://HOST:PORT, "
                          "e.g. tcp://127.0.0.1:8786")
    return address.strip()


def parse_workers(text: str | int) -> int | str:
    """Read ``--workers``: a positive integer, ``dask`` or ``dask:N``.

    Returns
    -------
    int or str
        The int, or the normalized string ``"dask"`` / ``"dask:N"``.
    """
    if isinstance(text, int) and not isinstance(text, bool):
        value: int | str = text
    else:
        s = str(text).strip().lower()
        if s == "dask" or re.fullmatch(r"dask:\d+", s):
            if s != "dask" and int(s[5:]) < 1:
                raise ConfigError("--workers", text, "dask:N needs N >= 1")
            return s
        try:
            value = int(s)
        except ValueError:
            raise ConfigError("--workers", text, "must be a positive integer, 'dask' or "
                              "'dask:N'") from None
    if value < 1:
        raise ConfigError("--workers", text, "must be a positive integer, 'dask' or 'dask:N'")
    return value


def parse_executor(workers: str | int, scheduler: str | None) -> tuple[int | str, str | None]:
    """Read the ``--workers`` / ``--scheduler`` pair of a command.

    Returns
    -------
    workers : int or str
        :func:`parse_workers` of ``workers``.
    scheduler : str or None
        The validated address (:func:`check_address`), if given; then ``workers``
        must be left at 1.
    """
    spec = parse_workers(workers)
    if scheduler is not None:
        check_address(scheduler)
        if spec != 1:
            raise ConfigError("--scheduler", scheduler, "give either --workers or "
                              "--scheduler, not both")
    return spec, scheduler


def executor_spec(workers: str | int, scheduler: str | None = None) -> int | str:
    """The ``--workers`` / ``--scheduler`` pair as one spec, parsed once at the edge.

    Returns
    -------
    int or str
        An int (local processes; 1 = serial), ``"dask"`` / ``"dask:N"``, or the
        scheduler's ``"tcp://HOST:PORT"``: what :func:`get_executor` takes.
    """
    spec, address = parse_executor(workers, scheduler)
    return spec if address is None else address


def get_executor(workers: int | str | Executor = 1, scheduler: str | None = None) -> Executor:
    """The executor for a ``--workers`` / ``--scheduler`` pair.

    Parameters
    ----------
    workers : int, str, Executor or map-like
        N (local processes; 1 = serial), ``"dask"``/``"dask:N"`` (LocalCluster),
        ``"tcp://HOST:PORT"`` (existing scheduler), an :class:`Executor`
        (returned as is), or a map-like (wrapped in a :class:`MapExecutor`).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of an existing scheduler; excludes ``workers`` other
        than 1.

    Returns
    -------
    Executor
        Use it as a context manager; an executor passed in is returned unchanged
        (its owner closes it).
    """
    wrapped = as_map_like(workers)
    if wrapped is not None:
        workers = wrapped
    if isinstance(workers, Executor):
        if scheduler is not None:
            raise ConfigError("--scheduler", scheduler, "not together with an Executor")
        return workers
    if isinstance(workers, str) and workers.strip().startswith("tcp://"):
        scheduler, workers = workers, 1
    if scheduler is not None:
        if workers not in (1, "1"):
            raise ConfigError("--scheduler", scheduler, "give either --workers or "
                              "--scheduler, not both")
        return DaskExecutor(address=check_address(scheduler))
    spec = parse_workers(workers)
    if isinstance(spec, str):
        return DaskExecutor(n_workers=int(spec[5:]) if ":" in spec else None)
    return SerialExecutor() if spec == 1 else ProcessExecutor(spec)


def borrowed(executor: Executor) -> _Borrowed:
    """Context manager around an executor that someone else closes."""
    return _Borrowed(executor)


class _Borrowed:
    def __init__(self, executor: Executor) -> None:
        self.executor = executor

    def __enter__(self) -> Executor:
        return self.executor

    def __exit__(self, *exc) -> None:
        pass


def executor_context(workers: int | str | Executor = 1, scheduler: str | None = None):
    """``with executor_context(workers) as ex``: closes the executor only if it made it
    (an Executor or a map-like passed in belongs to the caller)."""
    wrapped = as_map_like(workers)
    if wrapped is not None:
        if scheduler is not None:
            raise ConfigError("--scheduler", scheduler, "not together with a map-like")
        return borrowed(wrapped)
    if isinstance(workers, Executor):
        return borrowed(workers)
    return get_executor(workers, scheduler)


def workers_label(workers: int | str | Executor) -> int | str:
    """What to record of a ``workers`` argument in result files (JSON): the int or string
    given, the process count of a local executor, or the description of a Dask one."""
    if isinstance(workers, int | str):
        return workers
    if isinstance(workers, SerialExecutor | ProcessExecutor):
        return int(workers.workers)
    wrapped = as_map_like(workers)
    return (wrapped or workers).describe()
