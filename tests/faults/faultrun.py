"""Running the DevKit launch and hurting it: the fault-injection suite's tools.

Each :class:`DevKitRun` is one ``scripts/run_launch.py`` of
``launch/devkit.launch`` under a roscore of its own on a free loopback port
(roslaunch starts it; it ends with the launch, and the whole process group
is killed by its id if anything is left). Its ``bag_dir`` does not exist
beforehand, so every run also checks that the launch creates it.

Every case records its outcome in :data:`CASES`; :func:`write_case_table`
writes them as a Markdown table (``out/faults/cases.md``) for the closing
note of issue 8.
"""
from __future__ import annotations

import contextlib
import fcntl
import glob
import json
import os
import pathlib
import re
import signal
import subprocess
import sys
import threading
import time
import xmlrpc.client
from collections.abc import Iterator

import pytest

from rosharness import RosMaster, free_port, wait_for

ROOT = pathlib.Path(__file__).resolve().parents[2]
PY = sys.executable
RUN_LAUNCH = str(ROOT / "scripts" / "run_launch.py")
DEVKIT = str(ROOT / "launch" / "devkit.launch")
TABLE = ROOT / "out" / "faults" / "cases.md"
PARTS = TABLE.parent / "cases.parts"   # each test process's cases (write_case_table)
SEGFAULT = re.compile(r"Segmentation fault|core dumped|exit code -11\b|signal 11\b")

CASES: list[dict[str, str]] = []


@contextlib.contextmanager
def case(name: str, command: str) -> Iterator[None]:
    """Record the outcome of the checks inside as one row of the table."""
    try:
        yield
    except BaseException as error:
        first = (str(error).strip().splitlines() or [type(error).__name__])[0]
        CASES.append({"case": name, "command": command, "outcome": "FAIL: " + first[:160]})
        raise
    CASES.append({"case": name, "command": command, "outcome": "ok"})


def write_case_table() -> None:
    """Write every recorded case of this test run as a Markdown table, with
    the counts. Under pytest-xdist each worker process records its own
    cases: each keeps them in a part file of the run (PARTS), and the table
    is written from all of the run's parts, under a lock."""
    if not CASES:
        return
    PARTS.mkdir(parents=True, exist_ok=True)
    run = os.environ.get("PYTEST_XDIST_TESTRUNUID", f"pid{os.getpid()}")
    worker = os.environ.get("PYTEST_XDIST_WORKER", "main")
    with open(PARTS / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        for old in PARTS.glob("*.json"):      # an earlier run's
            if not old.name.startswith(f"{run}."):
                old.unlink()
        (PARTS / f"{run}.{worker}.json").write_text(json.dumps(CASES))
        cases = [c for part in sorted(PARTS.glob(f"{run}.*.json"))
                 for c in json.loads(part.read_text())]
        failed = sum(1 for c in cases if c["outcome"] != "ok")
        lines = [f"# Fault and bad-input cases: {len(cases)} tried, {len(cases) - failed} ok, "
                 f"{failed} failing", "", "| case | command | outcome |", "| --- | --- | --- |"]
        for c in cases:
            cells = [c[k].replace("|", "\\|") for k in ("case", "command", "outcome")]
            lines.append(f"| {cells[0]} | `{cells[1]}` | {cells[2]} |")
        TABLE.write_text("\n".join(lines) + "\n")


# The fault modules' shared fixtures; a module imports them by these names
# (the fixtures' own names are case_table and master).
@pytest.fixture(name="case_table", scope="module", autouse=True)
def case_table_fixture():
    """The table of cases (out/faults/cases.md), written when a module is done."""
    yield
    write_case_table()


@pytest.fixture(name="master", scope="module")
def master_fixture():
    """A roscore of the module's own, for the cases that need a running one."""
    with RosMaster() as m:
        yield m


def no_traceback(text: str, what: str) -> None:
    """Assert `text` holds no Python traceback; the message names its exception."""
    if "Traceback (most recent call last)" not in text:
        return
    # the exception's line: the first after the frames that is not indented
    tail = text.split("Traceback (most recent call last)")[-1].splitlines()[1:]
    last = next((line.strip() for line in tail
                 if line.strip() and not line.startswith((" ", "\t"))), "?")
    raise AssertionError(f"{what}: a traceback ({last[:120]})\n{text[-2000:]}")


def no_segfault(status: int | None, text: str, what: str) -> None:
    """Assert neither the status nor the text shows a segmentation fault."""
    assert status not in (139, -11), f"{what}: exit status {status} (segmentation fault)"
    found = SEGFAULT.search(text)
    assert found is None, f"{what}: {found.group(0)!r} in its output"


def children(pid: int) -> list[int]:
    """The pids whose parent is `pid` (from /proc)."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            with contextlib.suppress(OSError, IndexError, ValueError):
                stat = pathlib.Path(f"/proc/{entry}/stat").read_text()
                if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                    found.append(int(entry))
    return found


def running(pid: int, cmdline: bytes) -> bool:
    """Whether `pid` is still the process seen with `cmdline`, and not a zombie."""
    try:
        if pathlib.Path(f"/proc/{pid}/cmdline").read_bytes() != cmdline:
            return False
        state = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


class DevKitRun:
    """One DevKit launch through scripts/run_launch.py, with a clock probe.

    Args:
        tmp: a folder of the test's own.
        args: launch arguments, ``name:=value``.
        command: ``run_launch`` (default) or ``roslaunch`` (plain).
        port: the master's port (default: a free one; roslaunch starts it).
        launch: the launch file (default: launch/devkit.launch; another one
            gets no bag_dir).
    """

    def __init__(self, tmp: pathlib.Path, *args: str, command: str = "run_launch",
                 port: int | None = None, launch: str = DEVKIT):
        self.port = port or free_port()
        self.uri = f"http://127.0.0.1:{self.port}"
        self.home = tmp / "ros_home"
        self.bag_dir = tmp / "missing" / "bags"
        self.env = dict(os.environ, ROS_MASTER_URI=self.uri, ROS_IP="127.0.0.1",
                        ROS_HOSTNAME="127.0.0.1", ROS_HOME=str(self.home),
                        ROS_LOG_DIR=str(self.home / "log"))
        given_dir = launch != DEVKIT or any(a.startswith("bag_dir:=") for a in args)
        launch_args = [*([] if given_dir else [f"bag_dir:={self.bag_dir}"]), *args]
        if command == "run_launch":
            self.argv = [PY, RUN_LAUNCH, "-p", str(self.port), "--done-by", "manual_input",
                         launch, *launch_args]
        else:
            self.argv = ["roslaunch", "-p", str(self.port), launch, *launch_args]
        self.shown = " ".join(["scripts/run_launch.py" if command == "run_launch"
                               else "roslaunch", os.path.relpath(launch, ROOT), *args])
        self.log_path = tmp / "launch.log"
        self._log = open(self.log_path, "w")
        self.process = subprocess.Popen(self.argv, env=self.env, stdout=self._log,
                                        stderr=subprocess.STDOUT, start_new_session=True)
        self.probe: subprocess.Popen | None = None
        self.sim_time = 0.0
        self.status: int | None = None
        # roslaunch starts every node in a session of its own: the launch's
        # process group does not hold them, so their pids are collected
        self.seen: dict[int, bytes] = {}
        self._watching = True
        threading.Thread(target=self._watch_children, daemon=True).start()

    def _watch_children(self) -> None:
        while self._watching:
            for pid in children(self.process.pid):
                if pid not in self.seen:
                    with contextlib.suppress(OSError):
                        self.seen[pid] = pathlib.Path(f"/proc/{pid}/cmdline").read_bytes()
            time.sleep(0.2)

    # ------------------------------------------------------------- watching
    def output(self) -> str:
        """What the launch printed so far."""
        return self.log_path.read_text(errors="replace")

    def all_logs(self) -> str:
        """The launch's output and every node's log file."""
        texts = [self.output()]
        for path in glob.glob(str(self.home / "log" / "**" / "*.log"), recursive=True):
            texts.append(pathlib.Path(path).read_text(errors="replace"))
        return "\n".join(texts)

    def _master(self):
        import rosgraph
        return rosgraph.Master("/fault_test", master_uri=self.uri)

    def wait_master(self, timeout: float = 30.0) -> None:
        """Until the launch's master answers."""
        import rosgraph
        wait_for(lambda: self._alive_or_raise() and rosgraph.is_master_online(self.uri),
                 timeout, 0.1, f"the master on port {self.port}")

    def _alive_or_raise(self) -> bool:
        if self.process.poll() is not None:
            raise AssertionError(f"the launch ended early with {self.process.returncode}:\n"
                                 + self.output()[-2000:])
        return True

    def start_probe(self) -> None:
        """Start clock_probe.py, which reports /clock to self.sim_time."""
        self.wait_master()
        self.probe = probe = subprocess.Popen(
            [PY, str(pathlib.Path(__file__).with_name("clock_probe.py"))], env=self.env,
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
            start_new_session=True)

        def read() -> None:
            assert probe.stdout is not None
            for line in probe.stdout:
                with contextlib.suppress(ValueError):
                    self.sim_time = float(line)
        threading.Thread(target=read, daemon=True).start()

    def node_pid(self, node: str, timeout: float = 30.0) -> int:
        """The pid of `node` (``/PathFilter``) once it has registered."""
        def lookup() -> int | None:
            self._alive_or_raise()
            try:
                uri = self._master().lookupNode(node)
                code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/fault_test")  # type: ignore[misc,str-unpack]
            except Exception:
                return None
            return int(pid) if code == 1 else None  # type: ignore[arg-type]
        return wait_for(lookup, timeout, 0.05, f"{node} to register")

    def profile_start(self, timeout: float = 60.0) -> float:
        """The simulated time at which manual_input began its profile."""
        found = wait_for(lambda: self._alive_or_raise() and re.search(
            r"playing \S+ \([\d.]+ s\) from t = ([\d.]+) s", self.output()), timeout, 0.05,
            "manual_input to start its profile")
        return float(found.group(1))

    def at_profile_time(self, tau: float, timeout: float = 60.0) -> float:
        """Wait until the profile has run `tau` s of simulated time; the sim time."""
        start = self.profile_start(timeout)
        wait_for(lambda: self._alive_or_raise() and self.sim_time >= start + tau, timeout,
                 0.01, f"profile time {tau} s")
        return self.sim_time

    # -------------------------------------------------------------- hurting
    def hurt(self, node: str, sig: int) -> int:
        """Send `sig` to `node`; its pid."""
        pid = self.node_pid(node)
        os.kill(pid, sig)
        return pid

    def finish(self, timeout: float) -> int:
        """The launch's exit status; AssertionError (and everything killed)
        if it has not ended within `timeout` s."""
        try:
            self.status = self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            self.kill_all()
            raise AssertionError(f"{self.shown}: still running {timeout:.0f} s after the "
                                 f"fault (a hang):\n{self.output()[-1500:]}") from None
        finally:
            self._stop_probe()
        return self.status

    def leftovers(self) -> list[int]:
        """The launch's processes (its group, the nodes it started) still alive."""
        alive = [pid for pid, cmdline in self.seen.items() if running(pid, cmdline)]
        try:
            os.killpg(self.process.pid, 0)
        except ProcessLookupError:
            return alive
        return alive + [self.process.pid]

    def kill_all(self) -> None:
        """SIGKILL the launch's process group and each node it started (ours alone)."""
        self._watching = False
        for pid, cmdline in self.seen.items():
            if running(pid, cmdline):
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
        with contextlib.suppress(ProcessLookupError):
            os.killpg(self.process.pid, signal.SIGKILL)
        with contextlib.suppress(subprocess.TimeoutExpired):
            self.process.wait(10)
        self._stop_probe()

    def _stop_probe(self) -> None:
        if self.probe is not None and self.probe.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.probe.pid, signal.SIGKILL)
            self.probe.wait(10)

    def close(self) -> None:
        """Nothing of the run left running; the log closed."""
        if self.process.poll() is None or self.leftovers():
            self.kill_all()
        self._watching = False
        self._log.close()

    # ------------------------------------------------------------- results
    def bag(self) -> str:
        """The run's bag; a recorder's ``.bag.active`` is reindexed first
        (``rosbag reindex``, as a user would)."""
        bags = glob.glob(str(self.bag_dir / "*.bag"))
        active = glob.glob(str(self.bag_dir / "*.bag.active"))
        assert bags or active, f"no bag in {self.bag_dir}: {os.listdir(self.bag_dir)}"
        if not bags:
            done = subprocess.run(["rosbag", "reindex", active[0]], env=self.env,
                                  capture_output=True, text=True, timeout=60)
            assert done.returncode == 0, f"rosbag reindex {active[0]}: {done.stderr[-500:]}"
            return active[0]
        return bags[0]
