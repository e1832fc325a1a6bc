#!/usr/bin/env python3
"""roslaunch with an exit status that tells whether the run went through.

  scripts/run_launch.py [-p PORT] [--grace S] [--done-by NODE] FILE.launch [name:=value ...]

``roslaunch`` ends when a ``required`` node ends, but its exit status is 0
whatever happened: a simulator that refused its parameters and a profile
driven to its end look the same to a script. This runs the same launch
through roslaunch's own Python API (``roslaunch.parent.ROSLaunchParent``
with a process listener), prints what roslaunch prints, and then:

* exit status 0: the run ended the way it should: the node named by
  ``--done-by`` (devkit.launch: ``manual_input``, when its profile is done)
  ended with status 0, or, without ``--done-by``, every node that ended on
  its own was a required one ending with status 0;
* 2: a bad command line: an option out of range, or a launch argument the
  file does not declare (``mas:=250``: the close names are suggested);
* 1: the file did not load (a refused launch argument), or a node of the
  launch is already running on the master (another launch's), or a node died with
  a non-zero status, or a node that is not required ended before the run:
  one line per such node, with its status and log file. A node that is not
  required (the Path Filter) leaves the others running for ``--grace``
  seconds of wall time (3), so that the bag shows what the vehicle did
  without it; then the launch is stopped;
* 130 (143): stopped by SIGINT (SIGTERM), after roslaunch's own clean stop.

Against a master that was already running, ``/use_sim_time`` is put back as
it was (deleted if it was unset) when the launch ends, so that a later
``rosrun`` does not wait for a /clock that nobody publishes.

The nodes (and the master it starts) are tied to this process: should it
die without its clean stop (``kill -9``), each gets SIGINT from the kernel
(Linux's parent-death signal) and ends as on Ctrl-C, the recorder closing
its bag. (``/use_sim_time`` of a master that was already running then stays
as the launch set it.)
"""
from __future__ import annotations

import argparse
import ctypes
import difflib
import math
import os
import re
import signal
import sys
import threading
import time
import urllib.parse
from dataclasses import dataclass, field
from typing import Any

try:
    from node_kit.argtypes import number
except ImportError:  # the workspace not sourced: nothing of the launch would be found
    sys.exit("run_launch: the catkin workspace is not set up here: run `make build` and "
             "`source devel/setup.bash` first")

GRACE = 3.0  # s of wall time the others run on after a node that is not required died
PR_SET_PDEATHSIG = 1  # linux/prctl.h


class NodesDieWithUs:
    """What roslaunch's node processes see as the module ``subprocess``: the
    same, but each child started gets SIGINT when this process dies.

    roslaunch starts every node in a session of its own (so that Ctrl-C on
    the terminal reaches roslaunch alone, which then stops them in order);
    a launcher killed with SIGKILL stops nothing, and its nodes, the master
    among them, would run on unowned. The kernel's parent-death signal is
    the one stop that needs no code of ours to run. It is sent when the
    thread that started the child ends: roslaunch starts them from the main
    thread (and respawns from its monitor's), which live as long as we do.
    """

    def __init__(self) -> None:
        import subprocess
        self._subprocess: Any = subprocess
        self._prctl = ctypes.CDLL(None, use_errno=True).prctl  # loaded before any fork

    def __getattr__(self, name: str) -> Any:
        return getattr(self._subprocess, name)

    def Popen(self, *args: Any, preexec_fn: Any = None, **kwargs: Any) -> Any:  # noqa: N802
        """subprocess.Popen, the child tied to this process."""
        parent, prctl = os.getpid(), self._prctl

        def tie_to_parent() -> None:
            if preexec_fn is not None:
                preexec_fn()
            prctl(PR_SET_PDEATHSIG, int(signal.SIGINT), 0, 0, 0)
            if os.getppid() != parent:  # we died before the tie held
                os.kill(os.getpid(), signal.SIGINT)
        return self._subprocess.Popen(*args, preexec_fn=tie_to_parent, **kwargs)


@dataclass
class Ending:
    """A node that ended on its own while the launch ran."""

    name: str
    exit_code: int | None
    required: bool
    after: float  # wall seconds since the launch started
    respawn: bool = False  # roslaunch starts the node again

    def failed(self, done_by: str | None = None) -> bool:
        """Whether this end makes the run a failure: any end but a status-0
        end of the node that ends the run (`done_by`; any required one if
        None) or of a node that roslaunch respawns."""
        if self.exit_code != 0:
            return True
        if self.respawn:
            return False
        if done_by is None:
            return not self.required
        # roslaunch names its processes NAME-N
        return self.name.rsplit("-", 1)[0] != done_by

    def describe(self) -> str:
        """One line: which node, how, when."""
        how = (f"was killed by signal {-self.exit_code}" if self.exit_code is not None
               and self.exit_code < 0 else f"exited with status {self.exit_code}")
        kind = "required node" if self.required else "node"
        return f"{kind} {self.name} {how} after {self.after:.1f} s"


@dataclass
class RunWatch:
    """What the run's nodes did; fed by roslaunch's process listener."""

    done_by: str | None = None
    started: float = field(default_factory=time.monotonic)
    endings: list[Ending] = field(default_factory=list)
    stop_at: float | None = None
    lock: threading.Lock = field(default_factory=threading.Lock)

    def ended(self, name: str, exit_code: int | None, required: bool, grace: float,
              respawn: bool = False) -> None:
        """Note a node that ended on its own (any thread); a failed one that
        is neither required nor respawned schedules the launch's stop `grace` s
        later (a respawned one runs again: its failure is in the exit status)."""
        now = time.monotonic()
        with self.lock:
            ending = Ending(name, exit_code, required, now - self.started, respawn)
            self.endings.append(ending)
            if ending.failed(self.done_by) and not (ending.required or ending.respawn) \
                    and self.stop_at is None:
                self.stop_at = now + grace

    def failures(self) -> list[Ending]:
        """The endings that make the run a failure."""
        with self.lock:
            return [e for e in self.endings if e.failed(self.done_by)]


def exit_status(watch: RunWatch, signal_number: int | None) -> int:
    """The launch's exit status (see the module's doc)."""
    if signal_number is not None:
        return 128 + signal_number
    return 1 if watch.failures() else 0


def master_uri(port: int | None) -> str:
    """The master the launch talks to: ROS_MASTER_URI, with `port` if given."""
    uri = os.environ.get("ROS_MASTER_URI", "http://localhost:11311")
    if port is None:
        return uri
    parts = urllib.parse.urlsplit(uri)
    return parts._replace(netloc=f"{parts.hostname or 'localhost'}:{port}").geturl()


class Interrupted(BaseException):
    """SIGINT or SIGTERM before roslaunch has its handlers: the launch ends
    where it is (a BaseException, so that no ``except Exception`` on the way
    takes it for a fault)."""


class SimTimeGuard:
    """Remembers /use_sim_time on a master that runs before the launch and
    puts it back afterwards. On a master the launch starts it does nothing:
    that master ends with the launch."""

    MISSING = object()

    def __init__(self, uri: str):
        import rosgraph
        self.master = rosgraph.Master("/run_launch", master_uri=uri)
        self.before: Any = None  # None: the launch starts the master
        if rosgraph.is_master_online(uri):
            self.before = self.master.getParam("/use_sim_time") \
                if self.master.hasParam("/use_sim_time") else self.MISSING

    def restore(self) -> None:
        """Put /use_sim_time back as it was (a master gone by now is left alone)."""
        if self.before is None:
            return
        try:
            if self.before is self.MISSING:
                if self.master.hasParam("/use_sim_time"):
                    self.master.deleteParam("/use_sim_time")
            else:
                self.master.setParam("/use_sim_time", self.before)
        except Exception as error:  # the master died with the launch: nothing to restore
            print(f"run_launch: could not restore /use_sim_time: {error}", file=sys.stderr)


# argparse types of -p (a TCP port) and --grace (wall seconds)
port_number = number(lambda port: 1 <= port <= 65535, "a port number (1 to 65535)", int)
seconds = number(lambda s: math.isfinite(s) and s >= 0.0, "a finite number of seconds >= 0")


def launch_file_args(path: str) -> tuple[set[str], set[str]]:
    """The <arg> names of a launch file: (those a caller may set, those it may
    not: fixed with value=). The file's own parse errors are left to roslaunch.

    Raises:
        OSError: the file cannot be read.
    """
    import xml.etree.ElementTree as ElementTree
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError:
        return set(), set()
    settable: set[str] = set()
    fixed: set[str] = set()
    for arg in root.iter("arg"):
        name = arg.get("name")
        if name:
            (fixed if "value" in arg.attrib else settable).add(name)
    return settable, fixed


def unknown_launch_args(names: list[str], settable: set[str], fixed: set[str]) -> list[str]:
    """One message per name in `names` the launch file does not let a caller
    set, with the close names it has."""
    problems = []
    for name in names:
        if name in settable:
            continue
        if name in fixed:
            problems.append(f"{name} is set by the launch file itself and cannot be given")
            continue
        close = difflib.get_close_matches(name, sorted(settable), n=3, cutoff=0.6)
        hint = (f"did you mean {' or '.join(close)}?" if close
                else f"it has {', '.join(sorted(settable))}")
        problems.append(f"{name} is not an argument of the launch file ({hint})")
    return problems


def launch_node_names(path: str) -> list[str]:
    """The global names of the nodes a launch file declares (under its
    <group ns> and the node's ns), whether or not their if/unless holds."""
    import xml.etree.ElementTree as ElementTree
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError:
        return []
    names: list[str] = []

    def walk(element: Any, ns: str) -> None:
        for child in element:
            if child.tag == "group":
                walk(child, ns + child.get("ns", "").strip("/") + "/"
                     if child.get("ns") else ns)
            elif child.tag == "node" and child.get("name"):
                inner = child.get("ns", "").strip("/")
                name = ns + (inner + "/" if inner else "") + child.get("name")
                if name not in names:  # one name under two conditions (the recorders)
                    names.append(name)
    walk(root, "/")
    return names


def launched_elsewhere(master: Any) -> set[str]:
    """The global names of the nodes that the launches on `master` (those
    whose roslaunch still answers, listed in /roslaunch/uris) have started,
    registered or not yet."""
    import xmlrpc.client
    try:
        launches = master.getParam("/roslaunch/uris")
    except Exception:  # rosgraph.MasterError: no launch there
        return set()
    names: set[str] = set()
    for launch_uri in launches.values() if isinstance(launches, dict) else ():
        try:
            with _socket_timeout(2.0):
                answer: Any = xmlrpc.client.ServerProxy(launch_uri).get_node_names()
            code, _, processes = answer
        except Exception:  # a launch gone without a trace but its parameter
            continue
        if code == 1:
            # roslaunch names a process NAME-N, NAME its node's name without the leading /
            names.update("/" + process.rsplit("-", 1)[0] for process in processes)
    return names


def running_nodes(uri: str, names: list[str]) -> list[str]:
    """Which of `names` are registered on the master at `uri` by a node that
    still answers (a registration left by a killed node does not count),
    each as 'NAME (pid N)', or started by a launch on it that still runs.
    Empty when no master runs there."""
    import xmlrpc.client

    import rosgraph
    if not rosgraph.is_master_online(uri):
        return []
    master = rosgraph.Master("/run_launch", master_uri=uri)
    found = []
    started = launched_elsewhere(master)
    for name in names:
        try:
            node_uri = master.lookupNode(name)
        except Exception:  # rosgraph.MasterError: not registered
            if name in started:
                found.append(f"{name} (starting)")
            continue
        try:
            proxy = xmlrpc.client.ServerProxy(node_uri)
            with _socket_timeout(2.0):
                answer: Any = proxy.getPid("/run_launch")
            code, _, pid = answer
        except Exception:  # gone without unregistering
            continue
        found.append(f"{name} (pid {pid})" if code == 1 else name)
    return found


class StartLock:
    """Held by the one run_launch that starts a launch on a master port: two
    that start at once would both start a master on it, and the one whose
    master lost would end the other's launch with its own (killing the
    master it started). An abstract Unix socket: the kernel lets go of it
    when the process ends, however it ends."""

    def __init__(self, uri: str):
        import socket
        port = urllib.parse.urlsplit(uri).port or 11311
        self.address = f"\0run_launch master port {port}"
        self.socket = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)

    def acquire(self, timeout: float) -> bool:
        """Take it, waiting up to `timeout` s for another run_launch's start;
        whether it was taken."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                self.socket.bind(self.address)
                return True
            except OSError:  # EADDRINUSE: another run_launch starts
                if time.monotonic() >= deadline:
                    return False
                time.sleep(0.1)

    def release(self) -> None:
        """Let the next run_launch start."""
        self.socket.close()


START_WAIT = 120.0  # s a launch waits for another one's start on its master port


class _socket_timeout:
    """The default socket timeout for a while (xmlrpc.client has no timeout of its own)."""

    def __init__(self, seconds: float):
        self.seconds = seconds

    def __enter__(self) -> None:
        import socket
        self.before = socket.getdefaulttimeout()
        socket.setdefaulttimeout(self.seconds)

    def __exit__(self, *exc: object) -> None:
        import socket
        socket.setdefaulttimeout(self.before)


def not_started(error: Exception, uri: str) -> str:
    """What roslaunch's error at start says, in a line: devkit.launch's checks
    have printed their line already; the rest of the message says what
    roslaunch could not run.

    Args:
        error: roslaunch's RLException (or ValueError).
        uri: the master the launch talks to.
    """
    text = str(error).strip() or repr(error)
    if "run_id on parameter server does not match" in text:
        # two launches started a master on one port at once: the other one's
        # master won, and its run_id is on the parameter server
        return (f"another launch started a master on {uri} at the same time (its run_id is "
                "on the parameter server); wait for it to end, or give this one a master of "
                "its own (-p PORT)")
    text = re.sub(r"command \[\[.*?\]\] returned", "the command returned", text, flags=re.S)
    return text.split("\n\nParam xml is", 1)[0].strip()  # the tag, again


def parse(argv: list[str]) -> argparse.Namespace:
    """The command line; launch arguments (name:=value) are kept in order."""
    p = argparse.ArgumentParser(prog="run_launch.py", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("-p", "--port", type=port_number, help="master port (as roslaunch -p)")
    p.add_argument("--grace", type=seconds, default=GRACE,
                   help="s the others run on after a node that is not required died")
    p.add_argument("--done-by", metavar="NODE",
                   help="the node whose end with status 0 is the run's normal end")
    p.add_argument("launch", help="the launch file")
    p.add_argument("args", nargs="*", help="launch arguments, name:=value")
    args = p.parse_args(argv)
    bad = [a for a in args.args if ":=" not in a]
    if bad:
        p.error(f"launch arguments are name:=value, got {' '.join(bad)}")
    if args.done_by is not None and not re.fullmatch(r"[A-Za-z_][\w/]*", args.done_by):
        p.error(f"--done-by {args.done_by!r} is not a node name")
    from node_kit.params import master_uri_problem
    bad_uri = master_uri_problem(master_uri(None))
    if bad_uri:  # rosgraph would die on it in a traceback
        p.error(bad_uri)
    if not os.path.isfile(args.launch):
        p.error(f"launch file {args.launch} does not exist")
    try:
        problems = unknown_launch_args([a.split(":=", 1)[0] for a in args.args],
                                       *launch_file_args(args.launch))
    except OSError as error:
        p.error(f"launch file {args.launch} cannot be read: {error.strerror}")
    if problems:
        p.error(f"{args.launch}: " + "; ".join(problems))
    return args


def main(argv: list[str] | None = None) -> int:
    """Run the launch; its exit status (see the module's doc)."""
    got_signal: list[int] = []

    def interrupt(number: int, frame: Any) -> None:
        got_signal.append(number)
        # roslaunch's handler calls this one too, from the thread that
        # stops it (below): there it only notes the signal
        if threading.current_thread() is threading.main_thread():
            raise Interrupted

    # until roslaunch installs its handlers (with its process monitor), a
    # signal ends the launch where it is, quietly: an import, the file's load
    signal.signal(signal.SIGINT, interrupt)
    signal.signal(signal.SIGTERM, interrupt)
    try:
        return launch(parse(sys.argv[1:] if argv is None else argv), got_signal)
    except Interrupted:
        return 128 + got_signal[0]


def launch(args: argparse.Namespace, got_signal: list[int]) -> int:
    """Run the launch of `args`; its exit status. `got_signal` collects the
    signals that stop it."""
    import roslaunch
    import roslaunch.core
    import roslaunch.nodeprocess
    import roslaunch.parent
    import roslaunch.pmon
    import roslaunch.rlutil

    # roslaunch stops the nodes on SIGINT/SIGTERM in its handler rl_signal,
    # which is meant to call the handler it replaced; but when its monitor
    # re-acquires the signals it records rl_signal itself as the one replaced,
    # and the earlier handler is never called. So rl_signal is wrapped where
    # roslaunch looks it up, before any handler is installed.
    roslaunch_handler = roslaunch.pmon.rl_signal
    uri = master_uri(args.port)
    starting = threading.Event()  # set while parent.start() runs
    starting.set()

    def stop_when_master_is_up(number: int, frame: Any) -> None:
        # roslaunch stops the master it started with SIGINT; one that still
        # imports (its first half second) ends with a KeyboardInterrupt
        # traceback of its own: so while the launch starts, its stop waits
        # (5 s at most) for the master to answer
        import rosgraph
        deadline = time.monotonic() + 5.0
        while starting.is_set() and time.monotonic() < deadline \
                and not rosgraph.is_master_online(uri):
            time.sleep(0.05)
        roslaunch_handler(number, frame)

    def note_signal(number: int, frame: Any) -> None:
        got_signal.append(number)
        if starting.is_set():
            threading.Thread(target=stop_when_master_is_up, args=(number, frame),
                             daemon=True).start()
        else:
            roslaunch_handler(number, frame)

    roslaunch.pmon.rl_signal = note_signal
    roslaunch.nodeprocess.subprocess = NodesDieWithUs()

    # one launch at a time starts on a master port (StartLock); after the
    # other's start, its nodes are on the master or in its roslaunch
    start_lock = StartLock(uri)
    if not start_lock.acquire(START_WAIT):
        print(f"run_launch: {args.launch} was not started: another launch has been starting "
              f"on {uri} for {START_WAIT:g} s; stop it, or give this one a master of its own "
              "(-p PORT)", file=sys.stderr)
        return 1
    # two launches on one master would share node names: the later one's
    # nodes would replace the earlier one's, and both runs be spoiled
    clash = running_nodes(uri, launch_node_names(args.launch))
    if clash:
        start_lock.release()
        print(f"run_launch: {args.launch} was not started: {', '.join(clash)} already "
              f"running on {uri} (another launch?); stop it, or give this one a master of "
              "its own (-p PORT)", file=sys.stderr)
        return 1
    guard = SimTimeGuard(uri)
    uuid = roslaunch.rlutil.get_or_generate_uuid(None, False)
    roslaunch.configure_logging(uuid)
    watch = RunWatch(done_by=args.done_by)

    class Listener(roslaunch.pmon.ProcessListener):
        def process_died(self, process_name: str, exit_code: int) -> None:
            # called before roslaunch forgets the process: its spec is still there
            process = parent.runner.pm.get_process(process_name) if parent.runner else None
            watch.ended(process_name, exit_code, bool(process and process.required),
                        args.grace, bool(process and process.respawn))

    parent = roslaunch.parent.ROSLaunchParent(
        uuid, [(os.path.abspath(args.launch), args.args)], port=args.port,
        process_listeners=[Listener()])
    try:
        try:
            try:
                parent.start()
            finally:
                starting.clear()
                start_lock.release()
        except (roslaunch.core.RLException, ValueError) as error:
            if got_signal:  # interrupted while it loaded: the checks' end is no fault
                return 128 + got_signal[0]
            print(f"run_launch: {args.launch} was not started: {not_started(error, uri)}",
                  file=sys.stderr)
            return 1
        while parent.runner.spin_once() and not got_signal:
            if watch.stop_at is not None and time.monotonic() >= watch.stop_at:
                print("run_launch: stopping the launch: " +
                      "; ".join(e.describe() for e in watch.failures()), file=sys.stderr)
                break
            time.sleep(0.1)
    finally:
        parent.shutdown()
        guard.restore()
    import rospkg
    for ending in watch.failures():
        print(f"run_launch: {ending.describe()}; its log is in "
              f"{os.path.join(rospkg.get_log_dir(), uuid)}", file=sys.stderr)
    status = exit_status(watch, got_signal[0] if got_signal else None)
    if status:
        print(f"run_launch: {os.path.basename(args.launch)} ended with status {status}",
              file=sys.stderr)
    return status


if __name__ == "__main__":
    sys.exit(main())
