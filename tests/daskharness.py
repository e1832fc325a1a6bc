"""A Dask cluster of our own for tests and benchmarks: `dask scheduler` and
`dask worker` as separate processes on loopback, on free ports, each in a
process group of its own and stopped by its pid.

The workers get this process's environment (the devel space sourced: they
import as_sim), one thread each and no nanny, so that a worker killed by a
test stays dead, as a crashed machine would.
"""
from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import tempfile

from rosharness import free_port, wait_for

DASK = str(pathlib.Path(sys.executable).with_name("dask"))


class DaskCluster:
    """A scheduler on 127.0.0.1 and `workers` workers.

    Args:
        workers: how many worker processes.
        worker_env: the workers' environment (default: this process's).
        **scheduler_config: Dask config for the scheduler, as DASK_* variables
            (e.g. DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="0").
    """

    def __init__(self, workers: int = 2, worker_env: dict[str, str] | None = None,
                 **scheduler_config: str):
        self.worker_env = worker_env
        self.port = free_port()
        self.address = f"tcp://127.0.0.1:{self.port}"
        self.n_workers = workers
        self.config = {f"DASK_{k}": v for k, v in scheduler_config.items()}
        self.logs = tempfile.mkdtemp(prefix="dask_")
        self.scheduler: subprocess.Popen | None = None
        self.workers: list[subprocess.Popen] = []

    def _start(self, name: str, argv: list[str], env: dict[str, str]) -> subprocess.Popen:
        log = open(os.path.join(self.logs, f"{name}.log"), "w")
        return subprocess.Popen([DASK, *argv], env=env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)

    def log(self, name: str) -> str:
        with open(os.path.join(self.logs, f"{name}.log"), errors="replace") as f:
            return f.read()

    def __enter__(self) -> DaskCluster:
        env = {**os.environ, **self.config}
        self.scheduler = self._start("scheduler", [
            "scheduler", "--host", "127.0.0.1", "--port", str(self.port), "--no-dashboard",
            "--no-show"], env)
        try:
            wait_for(lambda: "Scheduler at:" in self.log("scheduler")
                     or self.scheduler.poll() is not None, 60.0, 0.1, "the Dask scheduler")
            if self.scheduler.poll() is not None:
                raise RuntimeError(f"dask scheduler exited: {self.log('scheduler')}")
            for i in range(self.n_workers):
                self.workers.append(self._start(f"worker{i}", [
                    "worker", self.address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                    "--host", "127.0.0.1", "--name", f"w{i}"],
                    dict(os.environ if self.worker_env is None else self.worker_env)))
            wait_for(lambda: self.connected() >= self.n_workers, 90.0, 0.2,
                     f"{self.n_workers} Dask workers")
        except BaseException:
            self.__exit__()
            raise
        return self

    def connected(self) -> int:
        """How many workers the scheduler's log says have joined (and not left)."""
        text = self.log("scheduler")
        return text.count("Register worker") - text.count("Remove worker")

    def kill_worker(self, i: int) -> None:
        """SIGKILL worker `i`, as a crash would."""
        os.kill(self.workers[i].pid, signal.SIGKILL)
        self.workers[i].wait(10)

    def __exit__(self, *exc) -> None:
        for process in [*self.workers, self.scheduler]:
            if process is None or process.poll() is not None:
                continue
            try:
                os.killpg(process.pid, signal.SIGTERM)
                process.wait(10)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait(10)
            except ProcessLookupError:
                pass
