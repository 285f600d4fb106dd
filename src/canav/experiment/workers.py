"""Where a study's batches run: local worker processes or a Dask cluster, and how they stop.

Both runners hand every finished batch to a ``finish`` callback as it comes back (the run store
appends it at once), and on Ctrl-C keep what has finished, cancel what has not, stop the workers
(local workers ignore SIGINT themselves: the parent decides) and re-raise ``KeyboardInterrupt``
for :func:`canav.experiment.montecarlo.execute` to turn into :class:`canav.errors.Interrupted`.

Local workers are started with ``spawn``, which re-imports the user's main script in each worker:
:func:`check_not_bootstrapping` makes an unguarded script fail with one line
(:data:`MAIN_GUARD_HELP`) instead of a long multiprocessing traceback per worker.
"""
from __future__ import annotations

import contextlib

import os

from canav.errors import InputError


def connect(scheduler: str, *, timeout_s: float = 5.0):
    """Connect to a running Dask scheduler, or raise :class:`InputError` with one clear line."""
    try:
        from distributed import Client
    except ImportError as exc:  # pragma: no cover - distributed is a dependency
        raise InputError(f"--scheduler {scheduler}: dask.distributed is not installed ({exc})") from None
    if "://" not in scheduler and ":" not in scheduler:
        raise InputError(f"--scheduler {scheduler!r}: expected an address like tcp://HOST:PORT")
    try:
        return Client(scheduler, timeout=f"{timeout_s}s", set_as_default=False)
    except Exception as exc:  # OSError, TimeoutError, ValueError from address parsing, ...
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler "
                         f"within {timeout_s:g} s ({msg})") from None


def _ignore_sigint() -> None:  # pragma: no cover - runs in the worker processes
    """Worker initializer: Ctrl-C is the parent's to handle (it stops the workers itself)."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


MAIN_GUARD_HELP = ("worker processes could not start: a script that calls canav's studies with "
                   "several workers must do so under `if __name__ == \"__main__\":` (each worker "
                   "re-imports the script), or pass workers=1")


#: local worker processes per core at most (more only adds processes that wait)
MAX_WORKERS_PER_CORE = 4


def check_not_bootstrapping() -> None:
    """In a spawned worker that is re-importing the user's unguarded script: leave quietly.

    The parent then reports :data:`MAIN_GUARD_HELP` in one line instead of the workers' long
    multiprocessing tracebacks.
    """
    import multiprocessing as mp
    import sys
    if getattr(mp.current_process(), "_inheriting", False):
        sys.exit(1)


class InterruptGuard:
    """Defers Ctrl-C while a finished batch is being stored, so that every batch is either in the
    store *and* counted, or neither.

    Used as ``with InterruptGuard() as guard:`` around a study; ``with guard.critical():`` around
    the bookkeeping of one batch. A SIGINT that arrives inside a critical section raises
    ``KeyboardInterrupt`` as the section ends; elsewhere at once, as usual. Only the main thread
    can own signal handlers, and a handler the caller installed is left alone.
    """

    def __init__(self):
        self.depth = 0
        self.pending = False
        self._old = None

    def __enter__(self) -> "InterruptGuard":
        import signal
        import threading

        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self._old = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc) -> None:
        if self._old is not None:
            import signal
            signal.signal(signal.SIGINT, self._old)
            self._old = None

    def _handler(self, signum, frame):
        if self.depth:
            self.pending = True
        else:
            raise KeyboardInterrupt

    @contextlib.contextmanager
    def critical(self):
        self.depth += 1
        try:
            yield
        finally:
            self.depth -= 1
            if self.pending and not self.depth:
                self.pending = False
                raise KeyboardInterrupt


def run_pool(run_batch, fn, split, workers: int, rep, finish) -> None:
    """Run ``run_batch(fn, batch)`` for the batches ``split(n_workers)`` in local worker processes.

    ``finish`` gets each batch's result as it comes back; ``rep`` (an ``ExecutionReport``) the
    number of workers really used. On Ctrl-C: finished batches are kept (``finish``), pending
    ones cancelled, the workers stopped, and the ``KeyboardInterrupt`` re-raised.
    """
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    cap = MAX_WORKERS_PER_CORE * (os.cpu_count() or 1)
    batches = split(min(workers, cap))
    n = min(workers, len(batches), cap)
    note = f" (--jobs {workers}: at most {MAX_WORKERS_PER_CORE} per core)" if workers > cap else ""
    rep.workers, rep.where = n, f"local x{n}{note}"
    # "spawn": safe with threads in the parent (rich's refresh thread, Dask, numba)
    pool = ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn"),
                               initializer=_ignore_sigint)
    pending: set = set()
    interrupted = False
    try:
        pending = {pool.submit(run_batch, fn, b) for b in batches}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                finish(fut.result())
    except BrokenProcessPool:
        import sys
        main = sys.modules.get("__main__")
        if getattr(main, "__file__", None) and not getattr(main, "__spec__", None):
            raise InputError(MAIN_GUARD_HELP) from None
        raise
    except KeyboardInterrupt:
        interrupted = True
        for fut in [f for f in pending if f.done() and not f.cancelled() and f.exception() is None]:
            finish(fut.result())          # batches that came back meanwhile are kept too
        # Stop the workers; the pool then fails every pending future with BrokenProcessPool.
        # They are not cancelled first: Python 3.11's pool raises InvalidStateError in its
        # manager thread when it fails a cancelled future (CPython gh-107219, fixed in 3.12).
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=not interrupted)


def capped_batch(cap: int, run_batch, fn, batch):
    """``run_batch(fn, batch)`` under the cell cap ``cap`` (:func:`canav.grid.max_cells`).

    A local worker inherits ``$CANAV_MAX_CELLS`` (``--max-cells``) from the parent; a Dask worker
    runs in its own environment, so each batch carries the submitter's cap and sets it first.
    It is left set: every batch a worker runs sets its own.
    """
    from canav.grid import MAX_CELLS_ENV

    os.environ[MAX_CELLS_ENV] = str(int(cap))
    return run_batch(fn, batch)


def run_dask(run_batch, fn, split, scheduler: str, rep, finish) -> None:
    """As :func:`run_pool` on a Dask cluster; on Ctrl-C the pending batches are cancelled there.
    Each batch runs under the submitting process's cell cap (:func:`capped_batch`)."""
    from canav.grid import max_cells

    cap = max_cells()
    client = connect(scheduler)
    futures = []
    try:
        from distributed import as_completed
        n_workers = max(1, sum(w.get("nthreads", 1) for w in
                               client.scheduler_info().get("workers", {}).values()))
        rep.workers, rep.where = n_workers, f"dask {scheduler}"
        futures = [client.submit(capped_batch, cap, run_batch, fn, b, pure=False)
                   for b in split(n_workers)]
        seen = set()
        try:
            for fut in as_completed(futures, loop=client.loop):
                seen.add(fut.key)
                finish(fut.result())
        except KeyboardInterrupt:
            rest = [f for f in futures if f.key not in seen]
            for f in rest:
                if f.status == "finished":
                    finish(f.result())
            client.cancel([f for f in rest if f.status != "finished"])
            raise
    finally:
        client.close()
