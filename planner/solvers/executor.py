"""One way to run many independent tasks: in this process, in local worker processes, or on Dask.

Every executor takes a module-level function ``fn`` and a list of payloads and
yields one :class:`Outcome` per payload; :meth:`Executor.run` returns them in
submission order, so what a caller builds from them does not depend on the
number of workers or on which finished first. A task that raises, or whose
worker process dies, becomes an Outcome with ``error`` set; the other tasks
are unaffected. ``prepare(index, payload)`` makes each payload when a worker takes it
(``lazy``; Dask sends all at submission): multi-start's budget needs the cubic start's end.

- :class:`InProcessExecutor`: one task after the other here (``workers=1``).
- :class:`ProcessExecutor`: a ``concurrent.futures.ProcessPoolExecutor`` kept for
  every run until :meth:`Executor.close`, with the "forkserver" start method where
  there is one ("spawn" elsewhere): no fork of a threaded parent, and the server
  imports planner once (``PRELOAD``), so a new worker starts in a fraction of a
  second instead of importing Pinocchio and scipy again (seconds). With
  ``caller=True`` this process works too while the server boots. Like any spawning
  pool, a script that uses it needs the ``if __name__ == "__main__":`` guard. One
  task per worker is in flight (and, without ``caller``, ``QUEUED_AHEAD`` queued once
  the run's first task is done), so when a worker dies the tasks that may
  have killed it are known: each is re-run alone, and only the one that dies alone
  is failed.
- :class:`DaskExecutor`: a ``dask.distributed.Client`` (``pip install
  fourier-planner[dask]``); Dask re-runs a task whose worker died and gives up
  with ``KilledWorker``, which becomes the task's error.

Each task runs with one BLAS thread (the NLPs are small and dense: more threads only
contend), which also makes the numbers the same whichever executor ran it. No pool module loads before use.
"""

from __future__ import annotations

import os
import queue
import threading
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, wait
from dataclasses import dataclass
from typing import Any

from planner._checks import choice, whole
from planner.exceptions import InvalidInputError
from planner.solvers.workers import one_blas_thread, worker_init

SCHEDULER_TIMEOUT_S = 5.0
# Queued beyond a task per worker, which takes it at once instead of idling 2-3 ms; only once a task
# is done (multi-start's budget is then known) and without caller (it could not take a queued one).
QUEUED_AHEAD = 1
PRELOAD = ["planner.solvers.multistart", "planner.solvers.batch"]  # what the forkserver imports once


@dataclass(frozen=True)
class Outcome:
    """What one task gave: ``value`` or, if it raised or its worker died, ``error`` (one line)."""

    index: int
    value: Any = None
    error: str | None = None

    @property
    def ok(self) -> bool:
        """True when the task returned a value."""
        return self.error is None


def describe(exc: BaseException) -> str:
    """One line naming an exception: its type, then its message."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


Prepare = Callable[[int, Any], Any]  # (index, payload) -> the payload to send, at dispatch


def ready(prepare: Prepare | None, index: int, payload: Any) -> Any:
    """The payload sent for task ``index``: ``prepare``'s, if any."""
    return payload if prepare is None else prepare(index, payload)


def call(fn: Callable[[Any], Any], payload: Any) -> tuple[Any, str | None]:
    """``fn(payload)`` with one BLAS thread, here or in a worker: (value, None) or (None, message)."""
    try:
        with one_blas_thread():
            return fn(payload), None
    except Exception as exc:  # a task's failure is data, not a reason to stop the others
        return None, describe(exc)


class Executor(ABC):
    """Runs ``fn(payload)`` for every payload; see the module docstring."""

    workers: int = 1
    lazy: bool = True  # prepares each task when a worker takes it (Dask: all at submission)

    @abstractmethod
    def completed(
        self, fn: Callable[[Any], Any], payloads: Sequence[Any], prepare: Prepare | None = None
    ) -> Iterator[Outcome]:
        """Outcomes as the tasks finish (any order; ``Outcome.index`` is the payload's position);
        ``prepare(index, payload)`` makes each payload as it is sent (it may use what finished)."""

    def run(
        self,
        fn: Callable[[Any], Any],
        payloads: Sequence[Any],
        on_outcome: Callable[[Outcome], None] | None = None,
        prepare: Prepare | None = None,
    ) -> list[Outcome]:
        """Every task's Outcome in submission order; ``on_outcome`` sees each as it finishes (here,
        before the tasks sent after it are prepared; ``prepare``: see completed)."""
        out: list[Outcome | None] = [None] * len(payloads)
        for outcome in self.completed(fn, payloads, prepare):
            out[outcome.index] = outcome
            if on_outcome is not None:
                on_outcome(outcome)
        return [o for o in out if o is not None]

    def close(self) -> None:  # noqa: B027 - most executors hold nothing between runs
        """Release what the executor holds (nothing unless said otherwise)."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class InProcessExecutor(Executor):
    """One task after the other in this process (one BLAS thread while they run)."""

    def completed(
        self, fn: Callable[[Any], Any], payloads: Sequence[Any], prepare: Prepare | None = None
    ) -> Iterator[Outcome]:
        for index, payload in enumerate(payloads):
            yield Outcome(index, *call(fn, ready(prepare, index, payload)))


def _noop() -> None:  # a worker's first task: its result waits until the worker is up
    pass


class ProcessExecutor(Executor):
    """Local worker processes (``workers``, default: all cores), kept until :meth:`close`.

    ``caller=True`` makes this process one of the ``workers`` (``workers - 1`` worker
    processes): it runs tasks from the same queue, while the forkserver boots in a
    background thread (seconds when cold: it imports Pinocchio and scipy) and after. A
    task that crashes the caller ends it (as ``workers=1`` would): for trusted tasks
    (the starts of one checked problem), not a batch of arbitrary files.
    """

    def __init__(
        self, workers: int | None = None, start_method: str | None = None, caller: bool = False
    ) -> None:
        import multiprocessing

        self.workers = check_workers(workers)
        if start_method is None:
            methods = multiprocessing.get_all_start_methods()
            start_method = "forkserver" if "forkserver" in methods else "spawn"
        self.start_method = choice(start_method, "start_method", ("forkserver", "spawn"))
        self.caller = bool(caller) and self.workers > 1
        self.processes = self.workers - 1 if self.caller else self.workers
        self._live = None  # the pool, made on first use and kept for every run until close()
        self._boot: threading.Thread | None = None

    def _context(self):
        import multiprocessing

        context = multiprocessing.get_context(self.start_method)
        if self.start_method == "forkserver":
            context.set_forkserver_preload(PRELOAD)
        return context

    def _pool(self, workers: int):
        from concurrent.futures import ProcessPoolExecutor  # not at import: planner.solve loads this module

        return ProcessPoolExecutor(workers, mp_context=self._context(), initializer=worker_init)

    def _shared_pool(self):
        """The pool of this executor; with ``caller``, its processes start in the background."""
        if self._live is None:
            self._live = self._pool(self.processes)
            if self.caller and self._boot is None:
                self._boot = threading.Thread(target=self._warm, args=(self._live,), daemon=True)
                self._boot.start()
        return self._live

    def _warm(self, pool) -> None:
        """The boot thread: a no-op task per worker starts the processes (a cold forkserver imports
        PRELOAD first); a no-op process of its own would cost a fork (0.1 s) beside a running solve."""
        try:
            for future in [pool.submit(_noop) for _ in range(self.processes)]:
                future.result()
        except Exception:  # the pool was stopped meanwhile (Ctrl-C): nothing to warm
            pass

    def close(self) -> None:
        """End the worker processes (after their tasks: none is in flight between runs)."""
        if self._live is not None:
            _stop(self._live, graceful=True)
            self._live = None

    def completed(
        self, fn: Callable[[Any], Any], payloads: Sequence[Any], prepare: Prepare | None = None
    ) -> Iterator[Outcome]:
        pending = deque((index, payload, prepare) for index, payload in enumerate(payloads))
        while pending:
            suspects: list[tuple[int, Any]] = []  # prepared payloads
            yield from self._parallel(fn, pending, suspects)
            for index, payload in suspects:  # one of them killed its worker: find which
                yield from self._alone(fn, index, payload)

    def _parallel(self, fn, pending: deque, suspects: list) -> Iterator[Outcome]:
        """Run from ``pending`` until done or a worker dies; in-flight tasks then go to ``suspects``.

        A feeder thread keeps one task on every worker process (the next is sent the
        moment one finishes, so none waits behind a slow one); this thread yields what
        finished and, with ``caller``, runs tasks from the same queue in between.
        """
        pool = self._shared_pool()
        lock, finished, stop = threading.Lock(), queue.SimpleQueue(), threading.Event()
        feeder = threading.Thread(
            target=self._feed, args=(fn, pool, pending, lock, finished, suspects, stop), daemon=True
        )
        feeder.start()
        clean = fed = False
        try:
            while not fed:
                item = None
                if self.caller:
                    with lock:
                        item = pending.popleft() if pending else None
                if item is not None:
                    yield Outcome(item[0], *call(fn, ready(item[2], item[0], item[1])))
                try:  # after a local task take what finished; else wait, in slices (Ctrl-C)
                    out = finished.get_nowait() if item is not None else finished.get(timeout=0.2)
                except queue.Empty:
                    continue
                if isinstance(out, BaseException):
                    raise out
                if out is None:
                    fed = True
                else:
                    yield out
            clean = not suspects
        finally:
            stop.set()
            feeder.join()
            if not clean:  # a dead worker, Ctrl-C or an abandoned run: end the pool now
                _stop(pool, graceful=False)
                self._live = None

    def _feed(self, fn, pool, pending: deque, lock, finished, suspects: list, stop) -> None:
        """The feeder thread of :meth:`_parallel`: submit, collect, put None on ``finished`` at the end."""
        from concurrent.futures.process import BrokenProcessPool

        inflight: dict = {}
        depth = self.processes  # tasks in flight (see QUEUED_AHEAD)
        try:
            while self._boot is not None and self._boot.is_alive() and pending and not stop.is_set():
                self._boot.join(0.05)  # the caller may take every task meanwhile: then there is no wait
            while not stop.is_set():
                with lock:
                    while pending and len(inflight) < depth and not suspects:
                        index, payload, prepare = pending.popleft()
                        payload = ready(prepare, index, payload)
                        try:
                            inflight[pool.submit(call, fn, payload)] = (index, payload)
                        except BrokenProcessPool:  # a worker died since the last wait
                            suspects.append((index, payload))
                if not inflight and not suspects:
                    return
                done = wait(inflight, timeout=0.1, return_when=FIRST_COMPLETED)[0] if inflight else ()
                for future in done:
                    index, payload = inflight.pop(future)
                    try:
                        value, error = future.result()
                    except BrokenProcessPool:
                        suspects.append((index, payload))
                        continue
                    except Exception as exc:  # e.g. the value could not be sent back
                        value, error = None, describe(exc)
                    finished.put(Outcome(index, value, error))
                    if not self.caller:
                        depth = self.processes + QUEUED_AHEAD
                if suspects:
                    suspects.extend(inflight.values())
                    suspects.sort(key=lambda item: item[0])
                    return
        except BaseException as exc:  # the caller re-raises it: no task is lost silently
            finished.put(exc)
        finally:
            finished.put(None)

    def _alone(self, fn, index: int, payload: Any) -> Iterator[Outcome]:
        from concurrent.futures.process import BrokenProcessPool

        pool = self._pool(1)
        try:
            value, error = pool.submit(call, fn, payload).result()
        except BrokenProcessPool:
            value, error = None, "the worker process running it died (crashed, killed or out of memory)"
        except Exception as exc:
            value, error = None, describe(exc)
        finally:
            _stop(pool, graceful=False)
        yield Outcome(index, value, error)


def _stop(pool, graceful: bool) -> None:
    """Shut a process pool down; unless ``graceful``, end its workers now (Ctrl-C, a crash)."""
    if graceful:
        pool.shutdown(wait=True)
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        if proc.is_alive():
            proc.terminate()
    for proc in processes:
        proc.join(timeout=5)
    manager = getattr(pool, "_executor_manager_thread", None)  # it closes the pool's wake-up pipe:
    if manager is not None:  # running, it races Python's exit hook ("Bad file descriptor" on Ctrl-C)
        manager.join(timeout=5)


class DaskExecutor(Executor):
    """Tasks on a Dask cluster through ``client`` (a ``dask.distributed.Client``), not closed here."""

    lazy = False

    def __init__(self, client: Any) -> None:
        self.client = client
        try:
            self.workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
        except Exception:  # the count is informative only
            self.workers = 1

    def completed(
        self, fn: Callable[[Any], Any], payloads: Sequence[Any], prepare: Prepare | None = None
    ) -> Iterator[Outcome]:
        from distributed import as_completed

        sent = [ready(prepare, i, p) for i, p in enumerate(payloads)]
        futures = [self.client.submit(call, fn, p, pure=False) for p in sent]
        position = {f.key: i for i, f in enumerate(futures)}
        try:
            for future in as_completed(futures):
                index = position[future.key]
                try:
                    value, error = future.result()
                except Exception as exc:  # KilledWorker, a lost scheduler, an unpicklable value
                    value, error = None, describe(exc)
                yield Outcome(index, value, error)
        finally:
            left = [f for f in futures if not f.done()]
            if left:
                self.client.cancel(left)


def check_workers(workers: object) -> int:
    """Worker count: None means all cores; otherwise a whole number >= 1."""
    if workers is None:
        return max(1, os.cpu_count() or 1)
    return int(whole(workers, "workers", 1, detail=" >= 1 (or None: all cores)"))


def make_executor(workers: int | None = None, client: Any = None, caller: bool = False) -> Executor:
    """Dask if ``client`` is given, else local processes (``caller``: see ProcessExecutor) or this one."""
    if client is not None:
        if workers is not None:
            raise InvalidInputError("give workers (local processes) or client (Dask), not both")
        return DaskExecutor(client)
    n = check_workers(workers)
    return InProcessExecutor() if n == 1 else ProcessExecutor(n, caller=caller)


SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")


def connect(address: str, timeout_s: float = SCHEDULER_TIMEOUT_S) -> Any:
    """A ``dask.distributed.Client`` of the scheduler at ``address``; InvalidInputError if none answers."""
    if not isinstance(address, str) or not address.startswith(SCHEMES) or address[-3:] == "://":
        raise InvalidInputError(
            f"scheduler address {address!r} must look like tcp://HOST:PORT (schemes: {', '.join(SCHEMES)})"
        )
    try:
        from distributed import Client
    except ImportError:
        raise InvalidInputError("a Dask scheduler needs Dask: pip install 'fourier-planner[dask]'") from None
    try:
        return Client(address, timeout=timeout_s)
    except (OSError, TimeoutError) as exc:
        raise InvalidInputError(
            f"no Dask scheduler answered at {address} within {timeout_s:g} s ({describe(exc)}); "
            "give the address of a running scheduler (dask scheduler prints it)"
        ) from None
