"""The `ros` marker of tests/conftest.py, which `make test-fast` leaves out."""
from __future__ import annotations

import linecache
import types
from collections.abc import Iterator
from contextlib import contextmanager

import conftest


@contextmanager
def module_from(source: str) -> Iterator[types.ModuleType]:
    """A test module made of `source`, its text where inspect looks for it."""
    module = types.ModuleType("fake_test_module")
    module.__file__ = "<fake_test_module>"
    linecache.cache[module.__file__] = (len(source), None, source.splitlines(True),
                                        module.__file__)
    try:
        exec(compile(source, module.__file__, "exec"), module.__dict__)  # noqa: S102 (a literal)
        yield module
    finally:
        del linecache.cache[module.__file__]


def test_ros_tool_command_lines_and_the_harness_count_as_ros():
    assert conftest._starts_ros('subprocess.run(["rosrun", "as_mil", "mil"])')
    assert conftest._starts_ros('subprocess.run("roslaunch launch/devkit.launch", shell=True)')
    assert conftest._starts_ros("with Node(master, cmd) as node: pass")
    assert conftest._starts_ros("with rosharness.RosMaster() as m: pass")


def test_mentions_in_text_and_plain_subprocesses_do_not():
    # A message that names a ROS tool, a subprocess of Python: no master needed.
    assert not conftest._starts_ros('pytest.raises(BagError, match="try rosbag reindex")')
    assert not conftest._starts_ros('subprocess.run([sys.executable, "-m", "fmpy", "validate"])')
    assert not conftest._starts_ros("rosbags_reader = open_bag(path)")


def test_helpers_that_start_ros_are_followed_through_other_helpers():
    source = ("import subprocess\n"
              "def launch(args):\n"
              "    return subprocess.run(['roslaunch', *args])\n"
              "def launch_twice(args):\n"
              "    return launch(args), launch(args)\n"
              "def parse(text):\n"
              "    return text.split()\n")
    with module_from(source) as module:
        assert conftest._ros_helpers(module) == {"launch", "launch_twice"}
