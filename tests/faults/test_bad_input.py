"""Every bad input of issue 8 that is a command: the DevKit launch's
arguments and the nodes' private parameters (rosrun). Each must be one FATAL
line naming the argument or parameter, exit status 1, no traceback, and end
by itself. Plus /use_sim_time on a master the launch did not start.
"""
from __future__ import annotations

import os
import subprocess

import pytest
from faultrun import DevKitRun, case, case_table_fixture, master_fixture, no_segfault, no_traceback  # noqa: F401 (pytest fixtures)

from conftest import built_fmu
from rosharness import Node, RosMaster, stop_process, wait_for

LOAD_BOUND = 30.0   # s: a refused launch or node ends well within this
NODE_BOUND = 10.0   # s: a node refusing a parameter at start


def fatal_lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if "FATAL" in line]


def assert_one_fatal_line(text: str, status: int | None, names: tuple[str, ...]) -> None:
    no_segfault(status, text, "the command")
    no_traceback(text, "the command")
    assert status == 1, f"exit status {status}, 1 expected\n{text[-1500:]}"
    lines = fatal_lines(text)
    assert len(lines) == 1, f"{len(lines)} FATAL lines, one expected\n{text[-1500:]}"
    for name in names:
        assert name in lines[0], f"the FATAL line does not name {name!r}: {lines[0]}"


# ------------------------------------------------------------ launch arguments
# (argument, what the FATAL line must name) refused while the file loads
LOAD_REFUSED = [
    ("mass:=abc", ("mass", "abc")),
    ("mass:=-5", ("mass", "-5")),
    ("mass:=nan", ("mass", "nan")),
    ("mass:=inf", ("mass", "inf")),
    ("sim_speed:=slow", ("sim_speed", "slow", "fast", "realtime")),
    ("input:=mouse", ("input", "mouse", "joystick")),
    ("profile:=S_X", ("profile", "S_X", "S_FIELD")),
    ("path_filter:=maybe", ("path_filter", "maybe")),
    ("record:=perhaps", ("record", "perhaps")),
]


@pytest.mark.parametrize("arg,names", LOAD_REFUSED, ids=[a for a, _ in LOAD_REFUSED])
def test_a_bad_launch_argument_is_refused_before_anything_starts(arg, names, tmp_path):
    run = DevKitRun(tmp_path, arg)
    try:
        with case(f"launch argument {arg}", run.shown):
            status = run.finish(LOAD_BOUND)
            assert_one_fatal_line(run.output(), status, names)
            assert "started with pid" not in run.output(), "nodes were started"
    finally:
        run.close()


def test_a_bag_dir_that_is_a_file_is_refused(tmp_path):
    afile = tmp_path / "not_a_folder"
    afile.write_text("x")
    run = DevKitRun(tmp_path, f"bag_dir:={afile}")
    try:
        with case("launch argument bag_dir:=<a file>", run.shown):
            status = run.finish(LOAD_BOUND)
            assert_one_fatal_line(run.output(), status, ("bag_dir", str(afile)))
    finally:
        run.close()


# engine_sim_node's own parameter checks: the node is required, so the launch
# ends with it; against a master that ran before, /use_sim_time is put back
NODE_REFUSED = [
    ("seed:=abc", ("seed", "abc")),
    ("seed:=1.5", ("seed", "1.5")),
    ("real_time_factor:=abc", ("real_time_factor", "abc")),
    ("real_time_factor:=-1", ("real_time_factor", "-1")),
]


@pytest.mark.parametrize("arg,names", NODE_REFUSED, ids=[a for a, _ in NODE_REFUSED])
def test_a_launch_argument_the_simulator_refuses_ends_the_launch(arg, names, tmp_path, master):
    import rosgraph
    params = rosgraph.Master("/fault_test", master_uri=master.uri)
    if params.hasParam("/use_sim_time"):
        params.deleteParam("/use_sim_time")
    run = DevKitRun(tmp_path, arg, "record:=false", port=master.port)
    try:
        with case(f"launch argument {arg} (engine_sim refuses it)", run.shown):
            status = run.finish(LOAD_BOUND)
            assert_one_fatal_line(run.output(), status, names)
            assert not params.hasParam("/use_sim_time"), \
                "/use_sim_time left behind on a master the launch did not start"
    finally:
        run.close()


def test_plain_roslaunch_ends_when_the_clock_master_dies_at_start(tmp_path):
    """The issue's hang: the clock master dead, the rest waiting for /clock."""
    run = DevKitRun(tmp_path, "seed:=abc", "record:=false", command="roslaunch")
    try:
        with case("plain roslaunch, engine_sim dies at start", run.shown):
            status = run.finish(LOAD_BOUND)
            no_segfault(status, run.output(), run.shown)
            assert "REQUIRED process [engine_sim" in run.output()
    finally:
        run.close()


def test_a_run_against_a_running_master_leaves_use_sim_time_as_it_was(tmp_path, master):
    import rosgraph
    params = rosgraph.Master("/fault_test", master_uri=master.uri)
    params.setParam("/use_sim_time", False)
    run = DevKitRun(tmp_path, "profile:=S_TURN", "record:=false", port=master.port)
    try:
        with case("whole run against a running master: /use_sim_time restored", run.shown):
            status = run.finish(120.0)
            assert status == 0, run.output()[-2000:]
            assert params.getParam("/use_sim_time") is False
    finally:
        run.close()
        params.deleteParam("/use_sim_time")


def test_a_node_left_waiting_for_clock_says_so(tmp_path, master):
    """After a plain roslaunch against a running master /use_sim_time stays
    true (roslaunch cannot undo it); a later node must say why it waits."""
    import rosgraph
    params = rosgraph.Master("/fault_test", master_uri=master.uri)
    forget_params(master)
    params.setParam("/use_sim_time", True)
    command = ["rosrun", "path_filter", "path_filter_node"]
    try:
        with case("a node under a left-over /use_sim_time", " ".join(command)), \
                Node(master, command) as node:
            wait_for(lambda: "/use_sim_time" in node.output(), 15.0, 0.1,
                     "the node to name /use_sim_time")
    finally:
        params.deleteParam("/use_sim_time")


# ---------------------------------------------------------- node parameters
def fmu(name: str) -> str:
    return built_fmu("fmi_adapter", f"fmus/fmi2/{name}.fmu")


ROSRUN_REFUSED = [
    (("as_sim", "engine_sim_node"), ["_rate:=0"], "rate"),
    (("as_sim", "engine_sim_node"), ["_rate:=-10"], "rate"),
    (("as_sim", "engine_sim_node"), ["_cmd_timeout:=-1"], "cmd_timeout"),
    (("as_sim", "engine_sim_node"), ["_cmd_timeout:=0"], "cmd_timeout"),
    (("as_sim", "engine_sim_node"), ["_seed:=abc"], "seed"),
    (("as_sim", "engine_sim_node"), ["_mass:=abc"], "m"),
    # beyond XML-RPC's integers: rospy.init_node itself would die in a traceback
    (("as_sim", "engine_sim_node"), ["_seed:=99999999999999999999"], "seed"),
    (("as_sim", "engine_sim_node"), ["_publish_clock:=true", "_clock_period:=0"],
     "clock_period"),
    (("as_sim", "engine_sim_node"), ["_publish_clock:=true", "_real_time_factor:=-1"],
     "real_time_factor"),
    (("path_filter", "path_filter_node"), ["_timeout:=0"], "timeout"),
    (("path_filter", "path_filter_node"), ["_timeout:=-1"], "timeout"),
    (("path_filter", "path_filter_node"), ["_w_max:=abc"], "w_max"),
    # r_c = 5 m is allowed and honoured (tests/path_filter); 0 is no wheel
    (("path_filter", "path_filter_node"), ["_r_c:=0"], "r_c"),
    (("path_filter", "path_filter_node"), ["_trail_c:=0.5"], "trail_c"),  # |x_c| = 0.4 must exceed it
    (("path_filter", "path_filter_node"), ["_rate:=-1"], "rate"),
    (("path_filter", "path_filter_node"), ["_fmu_path:=/no/such.fmu"], "/no/such.fmu"),
    (("as_sim", "manual_input_node"), ["_mode:=mouse"], "mode"),
    (("as_sim", "manual_input_node"), ["_profile:=S_X"], "S_X"),
    (("as_sim", "manual_input_node"), ["_rate:=0"], "rate"),
    (("fmi_adapter", "fmi_adapter_node"), ["_fmu_path:=/no/such.fmu"], "/no/such.fmu"),
    (("fmi_adapter", "fmi_adapter_node"), ["_fmu_path:={DampedPendulum}", "_step_size:=abc"],
     "step_size"),
    (("fmi_adapter", "fmi_adapter_node"), ["_fmu_path:={DampedPendulum}",
                                           "_step_size:=1e-12"], "step_size"),
    (("fmi_adapter", "fmi_adapter_node"), ["_fmu_path:={TransportDelay}", "_d:=-1"], "d"),
]


ROSCORE_PARAMS = {"/run_id", "/rosdistro", "/rosversion", "/roslaunch"}


def forget_params(master: RosMaster) -> None:
    """Delete what earlier cases left on the module's master (rosrun's
    ``_name:=value`` stays there after the node): each case starts clean."""
    import rosgraph
    params = rosgraph.Master("/fault_test", master_uri=master.uri)
    for name in params.getParamNames():
        top = "/" + name.strip("/").split("/")[0]
        if top not in ROSCORE_PARAMS and params.hasParam(top):
            params.deleteParam(top)


def rosrun_id(c) -> str:
    return f"{c[0][1]}-{'-'.join(a.split('/')[-1] for a in c[1])}"


@pytest.mark.parametrize("node,params,name", ROSRUN_REFUSED,
                         ids=[rosrun_id(c) for c in ROSRUN_REFUSED])
def test_a_bad_node_parameter_is_one_fatal_line(node, params, name, master):
    params = [p.format(DampedPendulum=fmu("DampedPendulum"),
                       TransportDelay=fmu("TransportDelay")) for p in params]
    forget_params(master)
    command = ["rosrun", *node, *params]
    shown = " ".join(["rosrun", *node, *(p.split("=")[0] + "=" + p.split("=")[1].split("/")[-1]
                                         for p in params)])
    with case(f"node parameter {' '.join(p.split('/')[-1] for p in params)}", shown), \
            Node(master, command) as proc:
        try:
            status = proc.wait(NODE_BOUND)
        except subprocess.TimeoutExpired:
            raise AssertionError(f"{shown}: still running after {NODE_BOUND:g} s "
                                 f"(the bad value was accepted):\n{proc.output()[-800:]}") \
                from None
        assert_one_fatal_line(proc.output(), status, (name,))


def test_a_mistyped_parameter_is_warned_about_with_the_close_name(master):
    forget_params(master)
    command = ["rosrun", "path_filter", "path_filter_node", "_w_maxx:=1"]
    with case("node parameter typo _w_maxx:=1", " ".join(command)), \
            Node(master, command) as node:
        wait_for(lambda: "w_maxx" in node.output(), 15.0, 0.1, "a warning naming ~w_maxx")
        line = next(line for line in node.output().splitlines() if "w_maxx" in line)
        assert "w_max" in line.replace("w_maxx", ""), line
        assert node.process.poll() is None, node.output()[-800:]
        stop_process(node.process)


@pytest.mark.parametrize("package, node", [("as_sim", "engine_sim_node"),
                                           ("as_sim", "manual_input_node"),
                                           ("path_filter", "path_filter_node"),
                                           ("fmi_adapter", "fmi_adapter_node")])
def test_private_parameters_without_a_master_are_one_line(package, node, tmp_path):
    # rosrun's _name:=value is set on the master inside rospy.init_node: with
    # none there it died in a ConnectionRefusedError traceback
    from rosharness import free_port
    uri = f"http://127.0.0.1:{free_port()}"
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_HOME=str(tmp_path))
    command = ["rosrun", package, node, "_rate:=5"]
    with case("a private parameter, no master", " ".join(command)):
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=60)
        no_traceback(done.stdout + done.stderr, node)
        assert done.returncode == 1, done.stderr[-800:]
        assert f"no ROS master answers at {uri}" in done.stderr and "start roscore" in \
            done.stderr, done.stderr[-800:]
