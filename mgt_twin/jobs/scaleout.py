"""Independent cases on a Dask cluster: ``--workers N`` (a local one) or ``--scheduler ADDRESS``.

A benchmark of hundreds of cases, a nightly diagnosis of a fleet's bags or a Monte-Carlo
band outgrows one process; each of its cases is independent (a pure function of its spec:
its own seeds, a config), so they scale out as they are.  ``dask.distributed`` runs them:
pure Python, numpy-native, and a local cluster (worker processes on this machine) is the
same API as a remote one.

What the callers rely on:

* **Same result as in one process**, order included.  Each case is computed by the same
  function from the same spec, whatever the worker; the results are put back in case
  order (:func:`run`), and a case's numbers do not depend on which process computes it
  (numba's kernel is deterministic, and per-process caches only hold deterministic runs).
  One thing would make them depend on it: a BLAS reduction's result depends on how many
  threads split it (the healthy baseline's Gaussian-process fit moved J by up to 3 % of its
  value between a process with two OpenBLAS threads and a Dask worker, which starts with
  one).  So every case runs with the BLAS pools at one thread (:func:`_one`, threadpoolctl),
  in this process and on every worker alike: the result no longer depends on the worker,
  nor on the machine's core count.
* **A lost worker loses nothing.**  When a worker process dies (killed, out of memory),
  the scheduler gives its cases to another worker -- the local cluster's nanny starts a
  new process -- up to ``ALLOWED_FAILURES`` deaths per case (dask's
  ``distributed.scheduler.allowed-failures``); only a case that kills every worker that
  takes it fails the run.  With a checkpoint (:mod:`mgt_twin.jobs.checkpoint`) the finished
  cases are stored as they arrive, so even a lost client loses none.
* Workers are processes with one task thread each: the optimisers are Python, so threads
  would share one interpreter lock.  On a local cluster the machine's cores are shared out:
  each worker's numba kernel runs on cores / workers threads (:func:`_on_worker`; the
  kernel's result does not depend on its thread count, ``test/test_lanes.py``), so the
  serial parts of one case (truth runs, fits) overlap another's kernel work instead of N
  kernels queuing for all cores -- 16 independent-truth cases took 119 s on two workers
  against 153 s in one process here, the same JSON.  Each worker compiles nothing when the
  kernel cache is warm (``make install``); it loads it.

:func:`run` with ``workers`` of 1 (or None) and no ``scheduler`` computes in this process,
without importing Dask at all.
"""
from __future__ import annotations

import os

ALLOWED_FAILURES = 5             # worker deaths a case may see before the run gives it up


def run(fn, items: list, *, args: tuple = (), workers: int | None = None, scheduler: str | None = None,
        on_result=None) -> list:
    """``[fn(item, *args) for item in items]``, in the order of ``items``.

    ``on_result(i, result)`` is called as each finishes (in finishing order on a cluster).
    ``fn`` must be importable by the workers (a module-level function of this package).
    """
    if scheduler is None and (workers is None or workers <= 1):
        out = []
        for i, item in enumerate(items):
            r = _one(fn, item, *args)
            if on_result:
                on_result(i, r)
            out.append(r)
        return out
    if not items:
        return []
    import uuid

    import dask
    from distributed import Client, LocalCluster, as_completed
    run_id = uuid.uuid4().hex[:12]             # keys unique on a scheduler shared with other runs
    with dask.config.set({"distributed.scheduler.allowed-failures": ALLOWED_FAILURES}):
        cluster = None
        if scheduler is None:
            cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True,
                                   dashboard_address=None, silence_logs=40)
        try:
            with _client(Client, cluster if cluster is not None else scheduler) as client:
                # a local cluster shares this machine's cores: each worker's numba kernel gets its share
                threads = max(1, (os.cpu_count() or 1) // int(workers)) if cluster is not None else 0
                futures = [client.submit(_on_worker, threads, fn, item, *args, pure=False,
                                         key=f"mgt_twin-{run_id}-{i}")
                           for i, item in enumerate(items)]
                index = {f.key: i for i, f in enumerate(futures)}
                out: list = [None] * len(items)
                for fut in as_completed(futures):
                    i = index[fut.key]
                    out[i] = fut.result()
                    fut.release()
                    if on_result:
                        on_result(i, out[i])
                return out
        finally:
            if cluster is not None:
                cluster.close()


def _client(client_cls, target):
    """A client of the local cluster or of the scheduler at ``target``; an unreachable or
    malformed address is one line naming ``--scheduler``."""
    try:
        return client_cls(target, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        from ..errors import UserError
        raise UserError("--scheduler", "ADDRESS", "a reachable Dask scheduler (e.g. tcp://host:8786)",
                        f"{target} ({type(exc).__name__})") from None


def _one(fn, item, *args):
    """``fn(item, *args)`` with the BLAS thread pools at one thread (see the module docstring)."""
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=1, user_api="blas"):
        return fn(item, *args)


def _on_worker(threads: int, fn, item, *args):
    """:func:`_one` on a worker; ``threads`` > 0: the numba kernel's threads for this task
    (the cores of a local cluster shared among its workers: N workers each running the
    ensemble on all cores would only queue behind each other)."""
    if threads > 0:
        import numba
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    return _one(fn, item, *args)
