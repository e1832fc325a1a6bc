"""Shared fixtures: the workspace's paths and a roscore of the test session's own.

It also marks the tests that need ROS processes, so that `make test-fast`
(`pytest -m "not ros and not slow"`) runs the ROS-free rest in seconds:

- ``ros``: the test uses the ``ros_master`` fixture (directly or through
  another fixture), or its code (or a helper or fixture of its module that
  it uses) starts ROS processes: roscore, rosrun, roslaunch, rostest,
  rosbag, or rosharness's ``Node``/``RosMaster``. A test may also say
  ``@pytest.mark.ros`` itself.
- ``slow``: said by the test itself (``@pytest.mark.slow``), for tests of
  many seconds of processes: a whole catkin_make and install, a study's
  worker pools and Dask clusters killed or lost on purpose.

What the marks say is also checked while the tests run: a test that is not
marked ``ros`` and starts a ROS master or node (a roscore, a roslaunch that
runs a launch, rosrun, rostest, rosbag record or play, scripts/run_launch.py)
fails, naming the command (see _ros_start). The static marking above cannot
see every helper of another module; this check sees what actually starts.
"""
from __future__ import annotations

import ast
import functools
import inspect
import os
import pathlib
import re
import shlex
import subprocess
import textwrap
from collections.abc import Callable, Iterator, Sequence
from types import ModuleType

import pytest

from rosharness import RosMaster

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEVEL_SHARE = ROOT / "devel" / "share"

# What in a test's code starts a ROS process: a command line whose program is
# one of ROS's tools, or rosharness's master and node classes. Plain
# subprocesses of Python (fmpy validate, a ROS-free CLI) do not count: they
# need no master.
_ROS_COMMAND = re.compile(r"^(roscore|rosrun|roslaunch|rostest|rosbag|rosnode|rostopic)(\s|$)")
# DevKitRun (tests/faults/faultrun.py): a roslaunch of the DevKit through run_launch.py
_ROS_NAMES = {"RosMaster", "ros_master", "Node", "DevKitRun"}


def built_fmu(package: str, relative: str) -> str:
    """The path of an FMU that the build put into the devel space.

    Args:
        package: the ROS package whose share folder holds it.
        relative: its path inside that share folder.

    Raises:
        pytest.fail: the FMU is not there (the workspace is not built).
    """
    path = DEVEL_SHARE / package / relative
    if not path.exists():
        pytest.fail(f"{path} is missing: build the workspace first (make build)")
    return str(path)


@pytest.fixture(scope="session")
def ros_master() -> Iterator[RosMaster]:
    """A roscore on a free loopback port, started for this session and stopped
    by its own pid; the test process's rospy is initialised against it."""
    with RosMaster() as master:
        os.environ.update(master.env)
        import rospy
        rospy.init_node("pytest_client", anonymous=True, disable_signals=True)
        yield master


UNRENDERED = b"not rendered: the test is marked plots('unrendered') (tests/conftest.py)\n"


@pytest.fixture(autouse=True)
def _plots(request: pytest.FixtureRequest) -> Iterator[None]:
    """A test (or module) marked ``plots("unrendered")`` has matplotlib draw
    nothing: a figure's savefig writes a short stand-in file where the PNG
    goes, and tight_layout lays out nothing. Every figure is still made,
    plotted into and saved where it belongs, so that what a test checks of
    which plots are written holds; only the pixels, most of an analysis'
    time, are left out. For the tests that are not about the plots; a test
    of a module so marked that is about them says ``plots("rendered")``."""
    mark = request.node.get_closest_marker("plots")
    if mark is None or mark.args[0] != "unrendered":
        yield
        return
    from matplotlib.figure import Figure

    def savefig(self: Figure, fname: object, **kwargs: object) -> None:
        if hasattr(fname, "write"):
            fname.write(UNRENDERED)
        else:
            pathlib.Path(os.fsdecode(fname)).write_bytes(UNRENDERED)  # type: ignore[arg-type]
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(Figure, "savefig", savefig)
        patch.setattr(Figure, "tight_layout", lambda self, *args, **kwargs: None)
        yield


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "ros: needs a roscore or starts ROS processes (set by tests/conftest.py)")
    config.addinivalue_line(
        "markers", "slow: many seconds of processes (a whole catkin_make; worker pools and Dask "
        "clusters killed or lost on purpose); left out by make test-fast")
    config.addinivalue_line(
        "markers", "plots(how): 'unrendered' (matplotlib draws no pixels) or 'rendered' "
                   "(see tests/conftest.py's _plots)")


_sources: dict[object, str] = {}   # each function's once: a parametrised test is many items


def _source(obj: object) -> str:
    if obj not in _sources:
        try:
            _sources[obj] = inspect.getsource(obj)  # type: ignore[arg-type]
        except (OSError, TypeError):
            _sources[obj] = ""
    return _sources[obj]


def _parse(source: str) -> ast.AST | None:
    try:
        return ast.parse(textwrap.dedent(source))
    except SyntaxError:
        return None


@functools.cache
def _names_used(source: str) -> frozenset[str]:
    """The plain names that a piece of source code refers to (calls, decorators, arguments)."""
    tree = _parse(source)
    if tree is None:
        return frozenset()
    return frozenset(node.id for node in ast.walk(tree) if isinstance(node, ast.Name))


@functools.cache
def _starts_ros(source: str) -> bool:
    """Whether a piece of source code itself starts a ROS process (see _ROS_COMMAND)."""
    tree = _parse(source)
    if tree is None:
        return False
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            if _ROS_COMMAND.match(node.value):
                return True
            continue
        name = node.id if isinstance(node, ast.Name) else getattr(node, "attr", None)
        if name in _ROS_NAMES:
            return True
    return False


def _ros_helpers(module: ModuleType) -> set[str]:
    """Names of the module's own functions, classes and fixtures that start
    ROS processes, followed through the module's helpers calling helpers."""
    own: dict[str, str] = {}
    for name, obj in vars(module).items():
        if getattr(obj, "__module__", None) != module.__name__:
            continue
        wrapped = getattr(obj, "__wrapped__", obj)  # fixtures
        if inspect.isfunction(wrapped) or inspect.isclass(wrapped):
            own[name] = _source(wrapped)
    ros = {name for name, source in own.items() if _starts_ros(source)}
    changed = True
    while changed:
        changed = False
        for name, source in own.items():
            if name not in ros and _names_used(source) & ros:
                ros.add(name)
                changed = True
    return ros


def _shares_a_fixture(item: pytest.Item) -> bool:
    """Whether the test asks (itself or through the fixtures it asks for) for
    a fixture of module, class or package scope: one made once for several
    tests. (An autouse fixture alone, as faultrun's case table, does not count.)"""
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return False
    todo = [*info.argnames, *(name for mark in item.iter_markers("usefixtures")
                              for name in mark.args)]
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        defs = info.name2fixturedefs.get(name)
        if name in seen or not defs:
            continue
        seen.add(name)
        if defs[-1].scope in ("module", "class", "package"):
            return True
        todo.extend(defs[-1].argnames)
    return False


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        # pytest-xdist (make test runs --dist loadgroup): the tests of a module
        # that share a module's fixture run on one worker, which makes it
        # once; the others go one by one to whichever worker is free. Modules
        # whose fixtures share work among them (test_devkit_launch's
        # launched) name one group in XDIST_GROUP.
        if _shares_a_fixture(item):
            group = getattr(getattr(item, "module", None), "XDIST_GROUP",
                            item.nodeid.split("::")[0])
            item.add_marker(pytest.mark.xdist_group(group))
    helpers: dict[str, set[str]] = {}
    for item in items:
        if item.get_closest_marker("ros"):
            continue
        module = getattr(item, "module", None)
        function = getattr(item, "function", None)
        if module is None or function is None:
            continue
        if module.__name__ not in helpers:
            helpers[module.__name__] = _ros_helpers(module)
        ros_names = helpers[module.__name__]
        source = _source(function)
        fixtures = set(getattr(item, "fixturenames", ()))
        if ("ros_master" in fixtures or fixtures & ros_names
                or _starts_ros(source) or _names_used(source) & ros_names):
            item.add_marker(pytest.mark.ros)
    if os.environ.get("PYTEST_XDIST_WORKER"):
        # longest first, as the workers take them: the slow tests, then those
        # that start ROS (a launch takes seconds), then the rest, which fill
        # the end (each worker sorts alike: their collections must be equal)
        items.sort(key=lambda item: 0 if item.get_closest_marker("slow") else
                   1 if item.get_closest_marker("ros") else 2)


# ------------------------------------------------------------------ the check at run time

# roslaunch's options that print and end: no master, no node
_ROSLAUNCH_QUERIES = {"--nodes", "--find-node", "--args", "--files", "--dump-params",
                      "--ros-args", "-h", "--help"}
_ROS_PROGRAMS = {"roscore", "rosrun", "rostest", "rosnode", "rostopic", "rosservice",
                 "rosparam"}
_SHELL_ROS = re.compile(r"(^|[\s;&|(`])(roscore|roslaunch|rosrun|rostest)\s")


def _ros_start(args: object) -> str | None:
    """What starts a ROS master or node in a command line (subprocess.Popen's
    `args`), shown; None when it starts none."""
    if isinstance(args, (str, bytes, os.PathLike)):
        text = os.fsdecode(args)
        try:
            argv = shlex.split(text)
        except ValueError:
            argv = text.split()
    elif isinstance(args, Sequence):
        argv = [os.fsdecode(a) if isinstance(a, (bytes, os.PathLike)) else str(a) for a in args]
    else:
        return None
    if not argv:
        return None
    program = os.path.basename(argv[0])
    shown = " ".join(argv)[:200]
    if program in _ROS_PROGRAMS:
        return shown
    if program == "roslaunch" and not _ROSLAUNCH_QUERIES & set(argv[1:]):
        return shown
    if program == "rosbag" and argv[1:2] in (["record"], ["play"]):
        return shown
    if any(os.path.basename(a) == "run_launch.py" for a in argv):
        return shown
    if program in ("bash", "sh") and any(_SHELL_ROS.search(a) for a in argv[1:]):
        return shown
    return None


# The test whose setup, call or teardown runs now (None between tests).
_running: pytest.Item | None = None
_popen_init: Callable[..., None] = subprocess.Popen.__init__


def _checked_popen_init(self: subprocess.Popen, args: object, *rest: object,
                        **options: object) -> None:
    item = _running
    if item is not None and not item.get_closest_marker("ros"):
        started = _ros_start(args)
        if started is not None:
            self._child_created = False  # type: ignore[attr-defined]  # Popen.__del__: none started
            pytest.fail(f"{item.nodeid} starts ROS ({started!r}) but is not marked ros: "
                        "give it @pytest.mark.ros, or name what starts it in "
                        "tests/conftest.py's _ROS_NAMES, so that make test-fast leaves "
                        "it out", pytrace=False)
    _popen_init(self, args, *rest, **options)


subprocess.Popen.__init__ = _checked_popen_init  # type: ignore[method-assign]


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    global _running
    _running = item
    try:
        return (yield)
    finally:
        _running = None
