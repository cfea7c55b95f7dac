"""Execution backends: ``executor.map(fn, items)`` -> the results as they complete.

An executor knows nothing of what it runs: it calls ``fn(item)`` for every item of an
iterable (consumed lazily: at most :attr:`~Executor.window` items are in flight, so an
iterable of a million items costs no memory) and yields the results in the order they
complete. Three backends:

* :class:`SerialExecutor` -- in this process, in order;
* :class:`ProcessExecutor` -- ``spawn``-ed local processes
  (``concurrent.futures.ProcessPoolExecutor``). ``fn`` is sent once to each worker (it
  must be picklable); each worker ignores Ctrl-C (the main process stops them), exits when
  the main process is killed, and starts with one BLAS / OpenMP thread
  (:data:`SINGLE_THREAD_ENV`, set before numpy loads in it): the workers are the
  parallelism, a multithreaded BLAS in each would only oversubscribe the cores;
* :class:`DaskExecutor` -- an existing Dask distributed cluster; ``fn`` is scattered once
  to every worker (the Dask workers' own environment decides their BLAS threads: start
  them with ``OPENBLAS_NUM_THREADS=1 dask worker ADDRESS --nthreads 1``).

:func:`dask_client` connects to a scheduler; a malformed or unreachable address is one
:class:`~stewart_pin.errors.StewartPinError` line, at once.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from typing import Callable, Iterable, Iterator

from stewart_pin.errors import StewartPinError
from stewart_pin.studies.validation import one_line

WINDOW_PER_SLOT = 2
"""Items in flight per worker (process or Dask thread)."""
DASK_CONNECT_TIMEOUT_S = 10
"""How long ``--scheduler`` waits for the scheduler to answer."""
SINGLE_THREAD_ENV = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                            "MKL_NUM_THREADS", "BLIS_NUM_THREADS",
                                            "VECLIB_MAXIMUM_THREADS", "NUMEXPR_NUM_THREADS")}
"""The environment of a local worker process: one thread for every BLAS / OpenMP library."""


def default_workers() -> int:
    """All the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


class SerialExecutor:
    """Runs every item in this process, in order."""

    slots = 1
    window = 1

    def map(self, fn: Callable, items: Iterable) -> Iterator:
        for item in items:
            yield fn(item)

    def close(self) -> None:
        pass


# --- local processes -------------------------------------------------------------------

_POOL_FN: Callable | None = None


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:  # the main process is gone (killed): stop too
            os._exit(1)


def _pool_init(fn: Callable, parent: int) -> None:
    global _POOL_FN
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the main process handles Ctrl-C
    _POOL_FN = fn
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()


def _pool_call(item):
    assert _POOL_FN is not None
    return _POOL_FN(item)


@contextlib.contextmanager
def _environment(values: dict | None) -> Iterator[None]:
    """``os.environ`` with ``values`` while the workers are spawned (they inherit it)."""
    if not values:
        yield
        return
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class ProcessExecutor:
    """``workers`` spawned local processes; ``env``: their extra environment (default one
    BLAS thread each, :data:`SINGLE_THREAD_ENV`; ``{}`` leaves it as it is)."""

    def __init__(self, workers: int, env: dict | None = None):
        if workers < 1:
            raise StewartPinError(f"--workers must be at least 1, got {workers}")
        self.slots = workers
        self.window = WINDOW_PER_SLOT * workers
        self.env = SINGLE_THREAD_ENV if env is None else env

    def map(self, fn: Callable, items: Iterable) -> Iterator:
        import multiprocessing
        from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
        from concurrent.futures.process import BrokenProcessPool

        pool = ProcessPoolExecutor(max_workers=self.slots,
                                   mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_pool_init, initargs=(fn, os.getpid()))
        queue = iter(items)
        pending: set = set()
        try:
            with _environment(self.env):  # the workers start at the first submit
                pending.update(pool.submit(_pool_call, i) for i in _take(queue, self.window))
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                pending.update(pool.submit(_pool_call, i) for i in _take(queue, len(done)))
                for future in done:
                    yield future.result()
        except BrokenProcessPool as err:
            raise StewartPinError(f"a worker process died ({err}); the finished trials are "
                                  "saved: rerun with --resume") from None
        finally:
            for future in pending:
                future.cancel()
            pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        pass


def _take(queue: Iterator, n: int) -> list:
    out = []
    for _ in range(n):
        item = next(queue, _END)
        if item is _END:
            break
        out.append(item)
    return out


_END = object()


# --- Dask ------------------------------------------------------------------------------

def _apply(fn: Callable, item):
    return fn(item)


SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
"""The address schemes ``--scheduler`` accepts (``tcp`` when none is given)."""


def check_scheduler_address(address: str) -> None:
    """A scheduler address Dask can connect to, ``[SCHEME://]HOST:PORT`` with a scheme of
    :data:`SCHEMES`: a malformed one is a one-line error before any connection is tried
    (a failed ``Client`` would print a traceback from its destructor)."""
    from distributed.comm import parse_address
    from distributed.comm.addressing import parse_host_port

    text = f"--scheduler {address!r} is not a Dask scheduler address (e.g. tcp://host:8786)"
    if not isinstance(address, str) or not address.strip() or any(c.isspace() for c in address):
        raise StewartPinError(text)
    try:
        scheme, location = parse_address(address, strict=False)
        if scheme not in SCHEMES:
            raise ValueError(f"unknown scheme {scheme!r}, known: {', '.join(SCHEMES)}")
        host, port = parse_host_port(location)
        if not host or not port or not 0 < int(port) < 65536:
            raise ValueError("it needs a host and a port from 1 to 65535")
    except Exception as err:  # noqa: BLE001 -- the parser's own errors vary
        raise StewartPinError(f"{text}: {one_line(err)}") from None


def dask_client(address: str):
    """A Dask client connected to ``address`` (checked first), or a one-line error."""
    try:
        from distributed import Client
    except ImportError as err:  # pragma: no cover - a declared dependency
        raise StewartPinError(f"--scheduler needs dask.distributed ({err})") from None
    check_scheduler_address(address)
    try:
        return Client(address, timeout=DASK_CONNECT_TIMEOUT_S, set_as_default=False)
    except Exception as err:  # noqa: BLE001 -- an unreachable or wrong address
        raise StewartPinError(f"cannot connect to the Dask scheduler at {address} "
                              f"({one_line(f'{type(err).__name__}: {err}')[:300]})") from None


class DaskExecutor:
    """Runs the items on a Dask cluster through ``client`` (closed by :meth:`close`)."""

    def __init__(self, client):
        self.client = client
        self.slots = max(1, sum(client.nthreads().values()))
        self.window = WINDOW_PER_SLOT * self.slots

    def map(self, fn: Callable, items: Iterable) -> Iterator:
        from distributed import as_completed

        client = self.client
        futures: set = set()  # in flight only: the done ones are let go
        try:
            spec = client.scatter(fn, broadcast=True, hash=False)
            completed = as_completed(loop=client.loop)
            tag = f"{os.getpid()}-{time.time_ns()}"

            def submit(item):
                f = client.submit(_apply, spec, item, pure=False, key=f"stewart-pin-{tag}-{item}")
                futures.add(f)
                completed.add(f)

            queue = iter(items)
            for item in _take(queue, self.window):
                submit(item)
            for future in completed:
                result = future.result()
                futures.discard(future)
                future.release()
                yield result
                for item in _take(queue, 1):
                    submit(item)
        finally:
            for f in futures:
                if not f.done():
                    f.cancel()

    def close(self) -> None:
        self.client.close()
