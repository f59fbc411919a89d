"""Running many independent runs: a local process pool, or any ``concurrent.futures.Executor``
(Dask's ``Client.get_executor()``), with the run function handed in.

``run_indices(run, params, todo, finish)`` calls ``run(params, i)`` for every ``i`` in ``todo``
in worker processes and ``finish(i, result, error, status=None)`` in this process as each ends,
where ``run`` returns ``(i, result, error)``. A run whose worker dies (a crash in compiled code,
the OOM killer) is retried alone once; if it kills its worker again it is finished with status
``Worker_Crashed`` and the others go on. On Ctrl-C the workers are terminated at once and
``KeyboardInterrupt`` propagates: runs already finished were handed to ``finish``, the rest
were not.
"""
from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

CRASHED = "Worker_Crashed"


def run_indices(run, params, todo, finish, executor=None, workers: int | None = None):
    """Run ``run(params, i)`` for each ``i`` of ``todo`` (module docstring)."""
    if executor is not None:
        _run_on(executor, run, params, todo, finish)
    else:
        _run_local(run, params, todo, finish, workers or os.cpu_count() or 1)


def _run_on(executor, run, params, todo, finish):
    futs = {executor.submit(run, params, i): i for i in todo}
    try:
        for f in as_completed(futs):
            i = futs[f]
            try:
                _, g, err = f.result()
                finish(i, g, err)
            except Exception as e:  # the worker died (Dask: KilledWorker) or the task could not run
                finish(i, None, f"{type(e).__name__}: {e}", CRASHED)
    except KeyboardInterrupt:
        for f in futs:
            f.cancel()
        raise


def _worker_init(parent: int, period: float = 1.0):
    """Pool worker initializer: end this worker when its parent is gone (a run killed hard
    leaves no worker behind)."""

    def watch():
        while True:
            time.sleep(period)
            if os.getppid() != parent:
                os._exit(0)
    threading.Thread(target=watch, daemon=True, name="amber-opt-parent-watch").start()


class _Pool:
    """A process pool that knows its workers: the child processes started since it was made
    (``multiprocessing.active_children``; a worker still starting up is one of them)."""

    def __init__(self, workers: int):
        self._before = {p.pid for p in multiprocessing.active_children()}
        self.ex = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(), initializer=_worker_init,
                                      initargs=(os.getpid(),))

    def submit(self, *a):
        return self.ex.submit(*a)

    def stop(self):
        """Ctrl-C: end the workers now (they may be deep in IPOPT, where only a signal reaches
        them): SIGTERM, then SIGKILL after half a second. The pool then fails every future it
        holds (BrokenProcessPool); none is cancelled first, since the pool's manager thread
        cannot fail a cancelled future (it raises InvalidStateError on Python 3.11)."""
        procs = [p for p in multiprocessing.active_children() if p.pid not in self._before]
        for sig in (signal.SIGTERM, signal.SIGKILL):
            for p in procs:
                try:
                    os.kill(p.pid, sig)
                except (ProcessLookupError, PermissionError):
                    pass
            deadline = time.time() + 0.5
            for p in procs:
                p.join(max(0.0, deadline - time.time()))
            if not any(p.is_alive() for p in procs):
                break
        self.ex.shutdown(wait=False)

    def shutdown(self):
        self.ex.shutdown(wait=True, cancel_futures=True)


def _run_local(run, params, todo, finish, workers):
    """Process pool; a broken pool is rebuilt, the runs it was solving are retried alone."""
    pending = list(todo)
    suspects: list = []
    while pending or suspects:
        if suspects:  # one at a time, so a crash names its run
            i = suspects.pop(0)
            pool = _Pool(1)
            try:
                fut = pool.submit(run, params, i)
                _, g, err = fut.result()
                finish(i, g, err)
            except BrokenProcessPool as e:
                finish(i, None, f"the worker process died while solving this run ({e})", CRASHED)
            except KeyboardInterrupt:
                pool.stop()
                raise
            pool.shutdown()
            continue
        pool = _Pool(min(workers, len(pending)))
        futs: dict = {}
        finished = set()
        try:
            for i in pending:
                futs[pool.submit(run, params, i)] = i
            pending = []
            for f in as_completed(futs):
                i = futs[f]
                try:
                    _, g, err = f.result()
                except BrokenProcessPool:
                    break
                finish(i, g, err)
                finished.add(i)
        except KeyboardInterrupt:
            pool.stop()
            raise
        pool.shutdown()
        # the pool broke: the runs in flight (the first unfinished ones, in
        # submission order) are suspects and run alone; the rest go back
        unfinished = [i for i in futs.values() if i not in finished]
        suspects.extend(unfinished[:workers])
        pending = unfinished[workers:]
