"""Shared fixtures: the workspace's paths and a roscore of the test session's own.

It also marks the tests that need ROS processes, so that `make test-fast`
(`pytest -m "not ros and not slow"`) runs the ROS-free rest in seconds:

- ``ros``: the test uses the ``ros_master`` fixture (directly or through
  another fixture), or its code (or a helper or fixture of its module that
  it uses) starts ROS processes: roscore, rosrun, roslaunch, rostest,
  rosbag, or rosharness's ``Node``/``RosMaster``. A test may also say
  ``@pytest.mark.ros`` itself.
- ``slow``: said by the test itself (``@pytest.mark.slow``), for tests of a
  minute or more such as a whole catkin_make and install.
"""
from __future__ import annotations

import ast
import inspect
import os
import pathlib
import re
import textwrap
from collections.abc import Iterator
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


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "ros: needs a roscore or starts ROS processes (set by tests/conftest.py)")
    config.addinivalue_line(
        "markers", "slow: a minute or more (a whole catkin_make); left out by make test-fast")


def _source(obj: object) -> str:
    try:
        return inspect.getsource(obj)  # type: ignore[arg-type]
    except (OSError, TypeError):
        return ""


def _parse(source: str) -> ast.AST | None:
    try:
        return ast.parse(textwrap.dedent(source))
    except SyntaxError:
        return None


def _names_used(source: str) -> set[str]:
    """The plain names that a piece of source code refers to (calls, decorators, arguments)."""
    tree = _parse(source)
    if tree is None:
        return set()
    return {node.id for node in ast.walk(tree) if isinstance(node, ast.Name)}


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


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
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
