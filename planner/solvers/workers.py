"""Set-up of a pool's worker processes: Ctrl-C left to the parent, and no life after it."""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading

_CONTROLLER: list = []


def one_blas_thread():
    """A context of one BLAS thread: small dense NLPs only lose to BLAS threads, and results
    stay bit-for-bit whatever OPENBLAS_NUM_THREADS says (threadpoolctl's controller is made
    once: inspecting the loaded libraries costs milliseconds)."""
    if not _CONTROLLER:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0].limit(limits=1, user_api="blas")


def worker_init() -> None:
    """Worker processes leave Ctrl-C to the parent, which stops them, and end when it ends.

    A parent killed outright (SIGTERM with Python's default handler, SIGKILL) cannot stop
    its pool: the workers would wait forever on queues they hold open for each other, and
    keep the forkserver alive. So each worker watches its parent's sentinel (for the
    forkserver start method, the process that asked for it, not the forkserver).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = multiprocessing.parent_process()
    if parent is None:  # not a multiprocessing child (never the case in a pool)
        return

    def watch() -> None:
        parent.join()
        os._exit(1)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()
