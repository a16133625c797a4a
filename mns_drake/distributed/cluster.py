"""The one module that talks to Dask.

``dask_client`` gives a client of a ``LocalCluster`` (one single-threaded
worker process per core, listening on loopback only, no dashboard) or of
an existing scheduler (``--scheduler tcp://HOST:8786``). ``map_tasks``
submits a function over many argument tuples and yields each result as it
completes. A worker process that dies midway has its task run again by
Dask's scheduler on another worker (up to ``ALLOWED_FAILURES`` times).
"""

from __future__ import annotations

import contextlib
import logging
import os
import warnings

import dask

from mns_drake.distributed.tasks import failure

# Times a task may lose its worker before the sweep gives it up.
ALLOWED_FAILURES = 3

# The local cluster's workers run one simulation each, all Python
# callbacks and large arrays: Dask's statistical profiler (a stack sample
# every 10 ms) and its nanny's MALLOC_TRIM_THRESHOLD_ of 64 KiB (every
# freed frame returned to the kernel, and paged in again) slow a shard by
# half (docs/performance.md); BLAS stays on one thread as Dask sets it.
_CONFIG = {
    "distributed.scheduler.allowed-failures": ALLOWED_FAILURES,
    "distributed.worker.profile.enabled": False,
    "distributed.nanny.pre-spawn-environ": {
        "OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1,
        "OPENBLAS_NUM_THREADS": 1},
}


def _display_plugin():
    from distributed import WorkerPlugin

    class Display(WorkerPlugin):
        """Starts a worker's X display for RenderEngineGl on its main
        thread (the event loop's), at set-up: a virtual display dies with
        the thread that started it, and a task's thread may end before the
        worker does (the display went with it, and Xlib's fatal error
        with the worker)."""

        def setup(self, worker):
            from mns_drake.robot.rendering import ensure_display
            ensure_display()
            # Each run's "Meshcat listening" line says nothing here.
            logging.getLogger("drake").setLevel(logging.WARNING)

    return Display()


@contextlib.contextmanager
def dask_client(*, workers: int | None = None, scheduler: str | None = None):
    """A ``distributed.Client``: of ``scheduler``, or of a new local cluster
    of ``workers`` processes (default: one per core)."""
    from distributed import Client, LocalCluster

    # The cluster's own chatter (its start, its stop, a comm closed as it
    # stops) is not the run's: only its errors are shown.
    logging.getLogger("distributed").setLevel(logging.ERROR)
    warnings.filterwarnings("ignore", message="Port .* is already in use",
                            category=UserWarning)
    with dask.config.set(_CONFIG):
        if scheduler:
            with Client(scheduler) as client:
                client.register_plugin(_display_plugin(), name="display")
                yield client
            return
        with LocalCluster(n_workers=workers or os.cpu_count() or 1,
                          threads_per_worker=1, processes=True,
                          host="127.0.0.1", dashboard_address=None,
                          silence_logs=logging.ERROR) as cluster, \
                Client(cluster) as client:
            # Workers that join later (after one was lost) get it too.
            client.register_plugin(_display_plugin(), name="display")
            yield client


def worker_pids(client) -> list[int]:
    """The process ids of the cluster's workers (those of this machine)."""
    return sorted(client.run(os.getpid).values())


def map_tasks(client, function, jobs, *, key_prefix: str):
    """Submits ``function(*job)`` for every job at once; returns an
    iterator of (job index, result) as each completes (in any order). The
    function reports its own errors in its result (a dict with ``ok``); a
    task Dask gives up on (its worker lost ``ALLOWED_FAILURES`` times) is
    reported the same way. Leaving the iteration early cancels the rest."""
    futures = {client.submit(function, *job, pure=False,
                             key=f"{key_prefix}-{i}"): i
               for i, job in enumerate(jobs)}
    return _as_completed(futures)


def _as_completed(futures):
    from distributed import as_completed

    try:
        for future in as_completed(futures):
            try:
                result = future.result()
            except Exception as e:      # noqa: BLE001 - reported
                result = failure(e)
            yield futures[future], result
    finally:
        for future in futures:
            future.cancel()
