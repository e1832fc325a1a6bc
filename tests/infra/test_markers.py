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



# Command lines for the check at run time (tests/conftest.py's _ros_start).
# Module constants, not in the tests' code: there the static marking would
# take the tests that only look at them for tests that start ROS.
STARTS_ROS = [["roscore", "-p", "20001"], ["/usr/bin/roslaunch", "-p", "1", "a.launch"],
              ["rosrun", "as_sim", "engine_sim_node"], ["rosbag", "record", "/velDes"],
              ["python3", "scripts/run_launch.py", "launch/devkit.launch"],
              ["bash", "-c", "source devel/setup.bash && roslaunch x.launch"],
              "roscore -p 20001"]
STARTS_NONE = [["roslaunch", "--dump-params", "a.launch"], ["roslaunch", "--nodes", "a.launch"],
               ["rosbag", "reindex", "a.bag"], ["python3", "-m", "fmpy", "validate", "x.fmu"],
               ["bash", "-c", "echo rosbags are read by rosbags"], []]


def test_what_starts_a_master_or_a_node_at_run_time():
    for argv in STARTS_ROS:
        assert conftest._ros_start(argv), argv
    for argv in STARTS_NONE:
        assert not conftest._ros_start(argv), argv


class _Unmarked:
    nodeid = "tests/x.py::test_unmarked"

    def get_closest_marker(self, name: str) -> None:
        return None


def test_an_unmarked_test_that_starts_a_master_fails_naming_it(monkeypatch):
    import subprocess

    import pytest
    monkeypatch.setattr(conftest, "_running", _Unmarked())
    with pytest.raises(pytest.fail.Exception, match=r"tests/x.py::test_unmarked starts ROS "
                                                    r"\('roscore -p 20001'\) but is not marked "
                                                    r"ros: give it @pytest.mark.ros"):
        subprocess.Popen(STARTS_ROS[0])
    # a command that starts no master goes on as before
    assert subprocess.run(["true"], check=False).returncode == 0
