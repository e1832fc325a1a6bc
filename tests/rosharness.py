"""Running ROS processes from tests: a roscore of our own and nodes under it.

Nothing here assumes a master is running or talks to anything but loopback.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import pathlib
import random
import signal
import socket
import subprocess
import tempfile
import time

# The ports free_port gives: below the kernel's ephemeral range (32768 and
# up on Linux), so that neither a socket bound to port 0 (every node's
# XML-RPC and TCPROS server) nor an outgoing connection takes one between its
# choice and the master's start; and each held by a lock file in
# PORT_LOCKS while this process may still start something on it, so that two
# test processes at once (pytest-xdist's workers, another checkout's suite)
# never get the same port. ``roslaunch -p PORT`` takes a master it finds on
# its port for its own: a port given twice would join two tests' launches.
PORT_RANGE = (20000, 32000)
PORT_LOCKS = pathlib.Path(tempfile.gettempdir()) / "rosharness-ports"
# A port's lock is kept until this many later ports were given: by then its
# master is long bound to it (or gone), and a process holds few files open.
PORTS_HELD = 64
_held: dict[int, int] = {}   # port -> the descriptor holding its lock, oldest first
_random = random.SystemRandom()   # not the random module's own: tests seed that one


def _lock_port(port: int) -> int | None:
    """A descriptor holding `port`'s lock, or None when another process holds it."""
    path = PORT_LOCKS / str(port)
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except PermissionError:   # another user's lock file: a lock needs no write access
        fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return fd


def _bindable(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_port() -> int:
    """A loopback port that nothing listens on and that no other test process
    of this machine is given meanwhile (see PORT_RANGE)."""
    if not PORT_LOCKS.is_dir():
        PORT_LOCKS.mkdir(exist_ok=True)
        with contextlib.suppress(OSError):   # for every user's test processes
            PORT_LOCKS.chmod(0o1777)
    low, high = PORT_RANGE
    start = _random.randrange(high - low)
    for k in range(high - low):
        port = low + (start + k) % (high - low)
        if port in _held:
            continue
        fd = _lock_port(port)
        if fd is None:
            continue
        if not _bindable(port):
            os.close(fd)
            continue
        _held[port] = fd
        while len(_held) > PORTS_HELD:
            os.close(_held.pop(next(iter(_held))))
        return port
    raise RuntimeError(f"no free port in {low}..{high - 1}: every one is in use or "
                       f"locked in {PORT_LOCKS}")


def wait_for(predicate, timeout: float, interval: float = 0.02, what: str = "condition"):
    """Poll `predicate` until it returns a truthy value; AssertionError on timeout."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def drain(fd: int) -> bytes:
    """What is left to read on `fd` (a pty's master side) until its other side
    closes or it stays silent for 0.2 s."""
    import select
    seen = b""
    while select.select([fd], [], [], 0.2)[0]:
        try:
            chunk = os.read(fd, 4096)
        except OSError:                # the terminal's other side has closed
            break
        if not chunk:
            break
        seen += chunk
    return seen


def publish_until(pub, make_message, predicate, timeout: float, what: str,
                  period: float = 0.05):
    """Publish make_message() every `period` s until predicate() holds. rospy
    may drop the first message on a new connection, so a test that needs an
    answer repeats its question."""
    def attempt():
        pub.publish(make_message())
        time.sleep(period)
        return predicate()
    return wait_for(attempt, timeout, interval=0.0, what=what)


def tick_clock(clock, sim, until: float, publish_input, step: float = 0.01,
               stamped: bool = False):
    """Simulated time from `sim` (a rospy.Time) in steps of `step` s to
    `until` (s): at each, `publish_input()` (`publish_input(t)` with the
    tick's time t when `stamped`) and then /clock on the publisher `clock`.
    Returns the time reached (the caller's next `sim`)."""
    import rospy
    from rosgraph_msgs.msg import Clock
    while sim < rospy.Time.from_sec(until):
        sim += rospy.Duration.from_sec(step)
        if stamped:
            publish_input(sim)
        else:
            publish_input()
        clock.publish(Clock(sim))
        time.sleep(0.002)  # pacing the publisher, not an ordering
    return sim


class RosMaster:
    """`roscore -p PORT` with its own ROS_MASTER_URI, log and home folders."""

    def __init__(self):
        self.port = free_port()
        self.home = tempfile.mkdtemp(prefix="ros_home_")
        self.uri = f"http://127.0.0.1:{self.port}"
        self.env = {
            "ROS_MASTER_URI": self.uri,
            "ROS_IP": "127.0.0.1",
            "ROS_HOSTNAME": "127.0.0.1",
            "ROS_HOME": self.home,
            "ROS_LOG_DIR": os.path.join(self.home, "log"),
        }
        self.process: subprocess.Popen | None = None

    def child_env(self, **extra: str) -> dict[str, str]:
        env = dict(os.environ)
        env.update(self.env)
        env.update(extra)
        return env

    def __enter__(self) -> RosMaster:
        self.process = subprocess.Popen(
            ["roscore", "-p", str(self.port)], env=self.child_env(),
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
        import rosgraph
        master = rosgraph.Master("/rosharness", master_uri=self.uri)

        def online():
            if self.process.poll() is not None:
                raise RuntimeError(f"roscore on port {self.port} exited with "
                                   f"{self.process.returncode}")
            try:
                master.getPid()
                return True
            except Exception:
                return False
        wait_for(online, 30.0, 0.1, f"roscore on port {self.port}")
        return self

    def __exit__(self, *exc) -> None:
        stop_process(self.process)


def stop_process(process: subprocess.Popen | None, timeout: float = 10.0) -> None:
    """SIGINT the process group of `process` (ours alone), then SIGKILL."""
    if process is None or process.poll() is not None:
        return
    try:
        os.killpg(process.pid, signal.SIGINT)
        process.wait(timeout)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout)
    except ProcessLookupError:
        pass


class Node:
    """A node started with rosrun (or any command) under the test master."""

    def __init__(self, master: RosMaster, command: list[str], **env: str):
        self.log = tempfile.NamedTemporaryFile(prefix="node_", suffix=".log", delete=False)
        self.process = subprocess.Popen(command, env=master.child_env(**env), stdout=self.log,
                                        stderr=subprocess.STDOUT, start_new_session=True)

    def output(self) -> str:
        with open(self.log.name, encoding="utf-8", errors="replace") as f:
            return f.read()

    def wait(self, timeout: float) -> int:
        return self.process.wait(timeout)

    def stop(self) -> None:
        stop_process(self.process)

    def __enter__(self) -> Node:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()
        os.unlink(self.log.name)


class Collector:
    """Subscribe to a topic and keep (receive time, message) pairs."""

    def __init__(self, topic: str, msg_type, tcp_nodelay: bool = False):
        import rospy
        self.messages: list = []
        self.sub = rospy.Subscriber(topic, msg_type, self._on, queue_size=1000,
                                    tcp_nodelay=tcp_nodelay)

    def _on(self, msg) -> None:
        self.messages.append((time.monotonic(), msg))

    def wait_connected(self, timeout: float = 20.0) -> Collector:
        """Until a publisher is connected: earlier messages would be lost."""
        wait_for(lambda: self.sub.get_num_connections() > 0, timeout,
                 what=f"a publisher of {self.sub.resolved_name}")
        return self

    def close(self) -> None:
        self.sub.unregister()

    def __enter__(self) -> Collector:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
