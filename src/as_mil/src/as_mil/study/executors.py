"""Where a study's runs run: :class:`LocalPool`, worker processes on this
machine, or :class:`DaskPool`, the workers of an existing Dask cluster; and
:func:`execute`, which keeps a pool busy with a plan's runs, runs again what
a dying worker took with it, and fails a run that kills its worker each time."""
from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
import sys
import time
from collections import deque
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from as_sim.errors import AsSimError

from ..case import Case, run_case
from ..errors import StudyError
from .spec import Key, Task, check_dask_address

if TYPE_CHECKING:
    from .plans import Plan

CONNECT_TIMEOUT = 5.0      # s to reach a Dask scheduler before giving up
NO_WORKERS_TIMEOUT = 30.0  # s a Dask cluster may go without workers (or scheduler) mid-study
WORKER_PROBE = "as_mil.study.executors:__name__"  # what a Dask worker must import to run the study
MAX_ATTEMPTS = 2           # times a run may kill its local worker process, alone, before it fails
POLL = 0.25                # s between looks at the runs in flight (Ctrl-C, progress, the cluster)


def run_task(case: Case) -> dict[str, Any]:
    """One run of a study, where a worker runs it (picklable, by name).

    Returns:
        {"status": "ok", "measures": run_case's measures, "wall_s"} or, for a
        run the model refuses, {"status": "failed", "error": the message}.
    """
    started = time.perf_counter()
    try:
        measures = run_case(case)
    except AsSimError as error:
        return {"status": "failed", "error": str(error), "wall_s": time.perf_counter() - started}
    return {"status": "ok", "measures": measures, "wall_s": time.perf_counter() - started}


def _worker_start() -> None:
    # Ctrl-C is the study's to handle: it stops the workers itself
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalPool:
    """Worker processes on this machine (forkserver: started clean, with the study's
    modules preloaded).

    Args:
        workers: how many.
    """

    def __init__(self, workers: int):
        import multiprocessing
        self.workers = self.slots = workers
        self.context = multiprocessing.get_context("forkserver")
        self.context.set_forkserver_preload(["as_mil.study.executors"])
        self.pool = self._new()

    def _new(self) -> cf.ProcessPoolExecutor:
        return cf.ProcessPoolExecutor(self.workers, mp_context=self.context,
                                      initializer=_worker_start)

    def submit(self, case: Case) -> cf.Future:
        """Run `case` on a worker."""
        return self.call(run_task, case)

    def call(self, function: Callable[..., Any], *args: Any) -> cf.Future:
        """`function(*args)` on a worker (both picklable: a module's function by name)."""
        return self.pool.submit(function, *args)

    def broken(self, error: BaseException) -> bool:
        """Whether `error` says a worker process died (the pool is then renewed)."""
        from concurrent.futures.process import BrokenProcessPool
        if not isinstance(error, BrokenProcessPool):
            return False
        self.close(cancel=True)
        self.pool = self._new()
        return True

    def check(self) -> None:
        """Nothing to look after: a dead worker shows as a broken pool."""

    def describe(self) -> str:
        """Where the runs run, in words."""
        return f"{self.workers} local worker process{'es' if self.workers > 1 else ''}"

    def close(self, cancel: bool = False) -> None:
        """Stop the workers; `cancel`: at once, dropping what runs."""
        processes = list(getattr(self.pool, "_processes", {}).values()) if cancel else []
        self.pool.shutdown(wait=not cancel, cancel_futures=cancel)
        for process in processes:  # a long run would otherwise finish first
            with contextlib.suppress(Exception):
                process.terminate()


class DaskPool:
    """The workers of an existing Dask cluster, through its scheduler.

    Args:
        address: tcp://HOST:PORT.

    Raises:
        StudyError: the scheduler cannot be reached within CONNECT_TIMEOUT.
    """

    def __init__(self, address: str):
        import logging
        check_dask_address(address)
        from distributed import Client
        # the client's own reports of lost connections would repeat ours (set
        # after the import, which configures distributed's logging)
        for name in ("distributed", "distributed.client", "distributed.batched",
                     "distributed.core", "distributed.comm"):
            logging.getLogger(name).setLevel(logging.CRITICAL)
        self.address = address
        done, client = _bounded(lambda: Client(address, timeout=CONNECT_TIMEOUT,
                                               set_as_default=False), CONNECT_TIMEOUT + 2.0)
        if not done:
            raise StudyError(f"the Dask scheduler at {address} did not answer within "
                             f"{CONNECT_TIMEOUT + 2.0:g} s: is it a Dask scheduler?")
        if isinstance(client, BaseException):
            raise StudyError(f"cannot reach the Dask scheduler at {address} within "
                             f"{CONNECT_TIMEOUT:g} s ({client}); is `dask scheduler` running "
                             "there, and is the address right?")
        self.client = client
        self.executor = self.client.get_executor(pure=False)
        self.unhealthy_since: float | None = None
        self.looked = 0.0
        self.probed: set[str] = set()  # the workers known to import the workspace
        try:
            self.slots = max(1, self._threads())
        except BaseException:
            self.close(cancel=True)
            raise

    def _workers(self) -> dict[str, int]:
        """{address: threads} of the cluster's workers (none without a scheduler)."""
        if self.client.status != "running":
            return {}
        done, info = _bounded(lambda: self.client.scheduler_info(n_workers=-1), 5.0)
        if not done or isinstance(info, BaseException):  # gone, or going: none to be had
            return {}
        return {address: int(w.get("nthreads", 1))
                for address, w in info.get("workers", {}).items()}

    def _threads(self) -> int:
        """The cluster's worker threads (0 without a scheduler), each new worker
        asked first whether it imports the workspace (_probe)."""
        workers = self._workers()
        new = [address for address in workers if address not in self.probed]
        if new:
            self._probe(new)
        return sum(workers.values())

    def _probe(self, workers: list[str]) -> None:
        """Ask `workers` to import the study's module (WORKER_PROBE), by name
        through the standard library, so that the question itself needs no
        workspace: a worker that cannot import it would die unpickling its
        first run, and the study would see only a cluster without workers.

        Raises:
            StudyError: naming the worker, its error and the fix.
        """
        import pkgutil
        done, answers = _bounded(lambda: self.client.run(
            pkgutil.resolve_name, WORKER_PROBE, workers=workers, on_error="return"), 30.0)
        if not done or isinstance(answers, BaseException):
            return  # a worker gone meanwhile: check() judges the cluster as it is
        for address in workers:
            answer = answers.get(address)
            if isinstance(answer, BaseException):
                raise StudyError(
                    f"the Dask worker {address} of {self.address} cannot import the workspace "
                    f"({type(answer).__name__}: {answer}), so it would die on its first run: "
                    "start every worker from a shell where the workspace is sourced, on this "
                    f"interpreter ({sys.executable}): `source devel/setup.bash && "
                    f"{os.path.join(os.path.dirname(sys.executable), 'dask')} worker "
                    f"{self.address}`")
            if answer is not None:
                self.probed.add(address)

    def submit(self, case: Case) -> cf.Future:
        """Run `case` on a worker of the cluster."""
        return self.call(run_task, case)

    def call(self, function: Callable[..., Any], *args: Any) -> cf.Future:
        """`function(*args)` on a worker of the cluster (both picklable)."""
        return self.executor.submit(function, *args)

    def broken(self, error: BaseException) -> bool:
        """The cluster retries a run whose worker died; no pool to renew."""
        return False

    def check(self) -> None:
        """Raise once the cluster has had no scheduler or no worker for NO_WORKERS_TIMEOUT.

        Raises:
            StudyError: naming the address.
        """
        if self.client.status in ("closing", "closed"):  # it gave up reconnecting
            raise StudyError(f"the Dask cluster at {self.address} lost its scheduler: the "
                             "finished runs are in study.csv; start it again and run the "
                             "study again")
        now = time.monotonic()
        if now - self.looked < 1.0:  # one question to the scheduler a second
            return
        self.looked = now
        threads = self._threads()
        healthy = threads > 0
        if healthy:
            self.unhealthy_since = None
            self.slots = threads
        elif self.unhealthy_since is None:
            self.unhealthy_since = now
        elif now - self.unhealthy_since > NO_WORKERS_TIMEOUT:
            what = ("lost its scheduler" if self.client.status != "running"
                    else "has no workers")
            raise StudyError(f"the Dask cluster at {self.address} {what} for "
                             f"{NO_WORKERS_TIMEOUT:g} s: the finished runs are in study.csv; "
                             "start workers (or the scheduler) and run the study again")

    def describe(self) -> str:
        """Where the runs run, in words."""
        return f"the Dask cluster at {self.address} ({self._threads()} worker threads)"

    def close(self, cancel: bool = False) -> None:
        """Let go of the cluster (it keeps running); `cancel`: drop what runs there."""
        with contextlib.suppress(Exception):
            self.executor.shutdown(wait=not cancel)
        with contextlib.suppress(Exception):
            self.client.close(timeout=2)


def _bounded(call: Callable[[], Any], seconds: float) -> tuple[bool, Any]:
    """`call()` in a thread of its own, given up after `seconds`: (done,
    result or the exception it raised). distributed's client can wait
    without end for a peer that accepts and never answers."""
    import threading
    box: dict[str, Any] = {}

    def run() -> None:
        try:
            box["result"] = call()
        except BaseException as error:  # handed to the caller
            box["result"] = error
    thread = threading.Thread(target=run, daemon=True, name="study-dask-call")
    thread.start()
    thread.join(seconds)
    return ("result" in box), box.get("result")


def _killed_worker(error: BaseException) -> bool:
    return type(error).__name__ == "KilledWorker"


def execute(pool: LocalPool | DaskPool, plan: Plan,
            record: Callable[[Task, Mapping[str, Any]], None],
            attempts: dict[Key, int] | None = None) -> None:
    """Run `plan`'s tasks on `pool` until the plan is exhausted, at most two
    per slot in flight, each result (or failure) handed to `record`.

    A task in flight when a local worker died is run again, alone once the
    others are out; one that kills its worker MAX_ATTEMPTS times alone
    fails (`attempts`: the deaths so far, by key).

    Raises:
        StudyError: the Dask cluster is lost (pool.check).
    """
    attempts = {} if attempts is None else attempts
    inflight: dict[cf.Future, Task] = {}
    suspects: deque[Task] = deque()  # in flight when a worker died: one at a time
    while True:
        while len(inflight) < 2 * pool.slots:
            if suspects:
                if inflight:
                    break
                batch = [suspects.popleft()]
            else:
                batch = plan.more(2 * pool.slots - len(inflight))
            if not batch:
                break
            for t in batch:
                inflight[pool.submit(t.case)] = t
        if not inflight:
            if plan.exhausted() and not suspects:
                return
            continue
        finished, _ = cf.wait(inflight, timeout=POLL, return_when=cf.FIRST_COMPLETED)
        pool.check()
        broken, alone = False, len(inflight) == 1
        for future in finished:
            t = inflight.pop(future)
            if future.cancelled():
                suspects.append(t)  # a lost cluster's: run it again
                continue
            error = future.exception()
            if error is None:
                record(t, future.result())
            elif broken or pool.broken(error):
                broken = True
                attempts[t.key] = attempts.get(t.key, 0) + alone
                if attempts[t.key] >= MAX_ATTEMPTS:
                    record(t, {"status": "failed", "error": (
                        f"its worker process died {MAX_ATTEMPTS} times while running it "
                        "alone (killed, out of memory, or a crash in the model)")})
                else:
                    suspects.append(t)
            elif _killed_worker(error):
                record(t, {"status": "failed", "error": (
                    "the Dask workers running it died (as often as the scheduler's "
                    "distributed.scheduler.allowed-failures allows)")})
            else:
                record(t, {"status": "failed", "error": f"{type(error).__name__}: {error}"})
        if broken:  # every run in flight died with the pool
            suspects.extend(inflight.values())
            inflight.clear()
