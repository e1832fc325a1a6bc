"""fmi_adapter_node through a real roscore: topics, params, remapping,
simulated time, clock-master mode and the errors that end it at start."""
from __future__ import annotations

import re
import signal
from itertools import pairwise

import pytest
import rospy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from conftest import built_fmu
from rosharness import Collector, Node, publish_until, tick_clock, wait_for

DELAY2 = built_fmu("fmi_adapter", "fmus/fmi2/TransportDelay.fmu")
DELAY3 = built_fmu("fmi_adapter", "fmus/fmi3/TransportDelay.fmu")


def rosrun(*args: str) -> list[str]:
    return ["rosrun", "fmi_adapter", "fmi_adapter_node", *args]


def test_papers_example_delay_param_and_remapped_input(ros_master):
    # Paper §4.2: _step_size:=0.001 _d:=0.5 __name:=nodeB, input from /nodeA/angle.
    # (That y follows x by d is timed in simulated time below, not here.)
    node = Node(ros_master, rosrun(f"_fmu_path:={DELAY2}", "_step_size:=0.001", "_d:=0.5",
                                   "__name:=nodeB", "/nodeB/x:=/nodeA/angle"))
    with node, Collector("/nodeB/y", Float64) as y:
        pub = rospy.Publisher("/nodeA/angle", Float64, queue_size=10)
        wait_for(lambda: y.messages, 20.0, what="/nodeB/y from nodeB")
        wait_for(lambda: pub.get_num_connections() > 0, 10.0, what="nodeB subscribing")
        publish_until(pub, lambda: Float64(1.25),
                      lambda: y.messages[-1][1].data == pytest.approx(1.25), 15.0,
                      "y = 1.25", period=0.02)
        assert "initial values from parameters: {'d': 0.5}" in node.output()
        assert rospy.get_param("/nodeB/d") == 0.5


def test_nan_input_is_refused_and_the_last_good_value_holds(ros_master):
    node = Node(ros_master, rosrun(f"_fmu_path:={DELAY3}", "_d:=0.0", "__name:=nan_node"))
    with node, Collector("/nan_node/y", Float64) as y:
        pub = rospy.Publisher("/nan_node/x", Float64, queue_size=10)
        wait_for(lambda: pub.get_num_connections() > 0, 20.0, what="nan_node subscribing")
        publish_until(pub, lambda: Float64(3.0),
                      lambda: y.messages and y.messages[-1][1].data == 3.0, 15.0, "y = 3",
                      period=0.02)
        n = len(y.messages)
        publish_until(pub, lambda: Float64(float("nan")),
                      lambda: "refused non-finite value nan for 'x'" in node.output(), 15.0,
                      "the warning in the node's log", period=0.02)
        wait_for(lambda: len(y.messages) > n + 10, 5.0, what="more outputs")
        assert all(m.data == 3.0 for _, m in y.messages[n:])


def test_simulated_time_drives_the_fmu_and_the_delay_runs_in_it(ros_master):
    rospy.set_param("/use_sim_time", True)
    clock = rospy.Publisher("/clock", Clock, queue_size=10)
    try:
        node = Node(ros_master, rosrun(f"_fmu_path:={DELAY2}", "_d:=2.0", "__name:=sim_node"))
        with node, Collector("/sim_node/y", Float64) as y:
            sim = rospy.Time(100)

            def tick(until: float, value: float) -> None:
                """The clock in 10 ms steps to `until`, x = `value` at each."""
                nonlocal sim
                sim = tick_clock(clock, sim, until, lambda: x.publish(Float64(value)))
            x = rospy.Publisher("/sim_node/x", Float64, queue_size=10)
            # The node subscribes its inputs once it has started at the first clock.
            publish_until(clock, lambda: Clock(sim), lambda: x.get_num_connections() > 0,
                          20.0, "sim_node started at simulated time 100 s and subscribing")
            # x = 0 for the first half second, then 7. (Were x = 7 from the
            # start, the FMU would hold that first value for the first d seconds.)
            tick(100.5, 0.0)
            tick(102.0, 7.0)
            wait_for(lambda: len(y.messages) >= 10, 5.0, what="outputs up to 102 s")
            # y = x(t - 2 s), and t - 2 s < 0.5 s after start: still 0.
            assert all(m.data == 0.0 for _, m in y.messages), [m.data for _, m in y.messages]
            tick(103.0, 7.0)
            wait_for(lambda: y.messages[-1][1].data == 7.0, 5.0, what="y = 7 after the delay")
    finally:
        clock.unregister()  # nothing of this test's clock may reach the next one
        rospy.set_param("/use_sim_time", False)


def test_a_clock_reset_restarts_the_fmu_there(ros_master):
    # A simulator started again (or rosbag play --loop) sets ROS time back: the
    # node must not sit waiting for its old time, but start afresh at the new.
    rospy.set_param("/use_sim_time", True)
    clock = rospy.Publisher("/clock", Clock, queue_size=10)
    try:
        node = Node(ros_master, rosrun(f"_fmu_path:={DELAY2}", "_d:=0.5", "__name:=reset_node"))
        with node, Collector("/reset_node/y", Float64) as y:
            x = rospy.Publisher("/reset_node/x", Float64, queue_size=10)
            sim = rospy.Time(100)
            publish_until(clock, lambda: Clock(sim), lambda: x.get_num_connections() > 0,
                          20.0, "reset_node started at 100 s")

            def tick(until: float, value: float) -> None:
                nonlocal sim
                sim = tick_clock(clock, sim, until, lambda: x.publish(Float64(value)))
            tick(100.2, 0.0)
            tick(101.5, 4.0)
            wait_for(lambda: y.messages and y.messages[-1][1].data == 4.0, 5.0, what="y = 4")
            sim = rospy.Time(50)
            publish_until(clock, lambda: Clock(sim),
                          lambda: "ROS time jumped back from 101." in node.output(), 10.0,
                          "the restart's warning")
            assert "to 50.000 s: the FMU restarted there" in node.output()
            # A fresh FMU: it follows x = 0 from the new start (the old one, stuck
            # at 101.5 s, would go on showing 4), then x = 4 after the delay.
            n = len(y.messages)
            tick(50.3, 0.0)
            wait_for(lambda: len(y.messages) > n + 5, 5.0, what="outputs after the reset")
            assert y.messages[-1][1].data == 0.0
            tick(51.0, 4.0)
            wait_for(lambda: y.messages[-1][1].data == 4.0, 5.0, what="y = 4 after the reset")
    finally:
        clock.unregister()
        rospy.set_param("/use_sim_time", False)


def test_clock_master_publishes_its_clock_on_the_grid_and_ends_at_the_stop_time(ros_master):
    # TransportDelay's stop time is 10 s of FMU time; the clock master starts
    # it at ROS time 1 s and steps 50 ms periods (exact multiples, computed by
    # multiplication). The period to 11 s reaches the stop time exactly and is
    # published; the next would pass it and ends the node. At twice real time
    # the run lasts 5 s: the collector connects long before the end (the
    # first messages may be missed, which the checks allow).
    node = Node(ros_master, rosrun(f"_fmu_path:={DELAY2}", "_clock_master:=true",
                                   "_update_period:=0.05", "_honour_stop_time:=true",
                                   "_real_time_factor:=2.0", "__name:=clock_node"))
    with node, Collector("/clock", Clock) as clock:
        assert node.wait(60.0) == 0, node.output()
        assert "the FMU reached its stop time" in node.output()
        ns = [m.clock.to_nsec() for _, m in clock.messages]
        assert ns, node.output()
        assert all(b > a for a, b in pairwise(ns))
        assert all((t - 1_000_000_000) % 50_000_000 == 0 for t in ns)
        assert ns[-1] == 11_000_000_000


def test_missing_fmu_path_ends_the_node_with_a_message(ros_master):
    with Node(ros_master, rosrun("__name:=no_path")) as node:
        assert node.wait(30.0) == 1
        assert "parameter /no_path/fmu_path is required" in node.output()


def test_broken_fmu_ends_the_node_with_the_librarys_error(ros_master, tmp_path):
    bad = tmp_path / "broken.fmu"
    bad.write_bytes(b"not a zip")
    with Node(ros_master, rosrun(f"_fmu_path:={bad}", "__name:=broken")) as node:
        assert node.wait(30.0) == 1
        assert "broken.fmu is not an FMU: not a zip archive" in node.output()


def test_launch_file_runs_the_node(ros_master):
    cmd = ["roslaunch", "--wait", "fmi_adapter", "fmi_adapter_node.launch",
           f"fmu_path:={DELAY3}", "node_name:=launched"]
    with Node(ros_master, cmd), Collector("/launched/steps", rospy.AnyMsg) as steps:
        wait_for(lambda: steps.messages, 30.0, what="/launched/steps")
        assert rospy.get_param("/launched/fmu_path") == DELAY3


@pytest.mark.parametrize("args, fatal", [
    (["_step_size:=abc"], "parameter /bad/step_size = 'abc' is invalid: it must be a number "
                          ">= 0 s"),
    (["_update_period:=0"], "parameter /bad/update_period = 0 is invalid: it must be a number "
                            "in [0.0001, 3600] s"),
    (["_update_period:=-1.0"], "parameter /bad/update_period = -1.0 is invalid"),
    (["_interface:=Foo"], "parameter /bad/interface = 'Foo' is invalid: it must be one of"),
    (["_clock_master:=maybe"], "parameter /bad/clock_master = 'maybe' is invalid: it must be "
                               "true or false"),
    (["_real_time_factor:=-2.0"], "parameter /bad/real_time_factor = -2.0 is invalid"),
    (["_step_size:=1e-12"], "step_size = 1e-12 s is below 1 ns, the resolution of ROS time"),
    (["_step_size:=0.0015e-6"], "is not a whole number of nanoseconds"),
    (["_d:=-1"], "parameter d = -1 is invalid: the delay must be >= 0 s"),
    (["_d:=abc"], "ROS parameter /bad/d = 'abc' cannot set 'd': variable 'd' is a Real"),
    (["_bypass:=2.5"], "ROS parameter /bad/bypass = 2.5 cannot set 'bypass': variable "
                       "'bypass' is a Boolean; 2.5 is not true or false"),
    (["_fmu_path:=/no/such.fmu"], "FMU file not found: /no/such.fmu"),
    (["_y:=3"], "ROS parameter /bad/y = 3 cannot set 'y': 'y' is a calculated output of"),
])
def test_a_bad_parameter_is_one_fatal_line_and_exit_status_1(ros_master, args, fatal):
    cmd = rosrun(*([] if any(a.startswith("_fmu_path") for a in args)
                   else [f"_fmu_path:={DELAY2}"]), *args, "__name:=bad")
    try:
        with Node(ros_master, cmd) as node:
            assert node.wait(30.0) == 1, node.output()
            out = node.output()
            fatal_lines = [line for line in out.splitlines() if "[FATAL]" in line]
            assert len(fatal_lines) == 1, out
            assert fatal in fatal_lines[0], out
            assert "Traceback" not in out
    finally:
        rospy.delete_param("/bad") if rospy.has_param("/bad") else None


def test_the_fmus_refusal_names_the_values_from_parameters(ros_master):
    with Node(ros_master, rosrun(f"_fmu_path:={DELAY3}", "_d:=-1", "__name:=refused")) as node:
        assert node.wait(30.0) == 1
        assert ("the FMU refused the initial values from parameters {'d': -1}: "
                "fmi3ExitInitializationMode failed") in node.output()


def test_an_unknown_parameter_is_warned_with_the_close_names(ros_master):
    node = Node(ros_master, rosrun(f"_fmu_path:={DELAY2}", "_dd:=1", "_step_sise:=0.01",
                                   "__name:=typo"))
    with node:
        wait_for(lambda: "unknown parameter ~step_sise" in node.output(), 20.0,
                 what="the warning about ~step_sise")
        out = node.output()
        assert "unknown parameter ~dd is ignored; did you mean d?" in out
        assert "unknown parameter ~step_sise is ignored; did you mean step_size" in out


PENDULUM2 = built_fmu("fmi_adapter", "fmus/fmi2/DampedPendulum.fmu")


def test_a_node_that_cannot_keep_up_says_so_publishes_and_ends_cleanly_on_sigint(ros_master):
    # The case: a 1 us step (and internal step) cannot run in real
    # time. The node says so with the figures, still publishes, and Ctrl-C
    # while its timer steps ends it with status 0: no segfault, no traceback.
    node = Node(ros_master, rosrun(f"_fmu_path:={PENDULUM2}", "_step_size:=0.000001",
                                   "_h_int:=0.000001", "__name:=slow"))
    with node, Collector("/slow/theta", Float64) as theta:
        wait_for(lambda: "falling behind real time" in node.output(), 30.0,
                 what="the falling-behind warning")
        wait_for(lambda: len(theta.messages) > 5, 20.0, what="outputs while behind")
        assert re.search(r"falling behind real time: the FMU is [0-9.]+ s behind ROS time; it "
                         r"steps at [0-9.e+-]+ s of FMU time per s of wall time \(\d+ steps "
                         r"of 1e-06 s in [0-9.e+-]+ s\)", node.output()), node.output()
        node.process.send_signal(signal.SIGINT)
        assert node.wait(30.0) == 0, node.output()
        assert "Traceback" not in node.output()


PENDULUM2 = built_fmu("fmi_adapter", "fmus/fmi2/DampedPendulum.fmu")


def test_an_fmu_variable_takes_a_number_in_exponent_form_as_every_node_does(ros_master):
    # rosparam's YAML 1.1 reads `_m:=2e0` as the text '2e0': before, refused
    # as "not a finite number", while the other nodes' parameters read it
    with Node(ros_master, rosrun(f"_fmu_path:={PENDULUM2}", "_m:=2e0", "_l:=5E-1",
                                 "__name:=exponent")) as node:
        wait_for(lambda: "initial values from parameters" in node.output(), 20.0,
                 what="the node's start")
        assert "initial values from parameters: {'l': 0.5, 'm': 2.0}" in node.output()
        assert rospy.get_param("/exponent/m") == 2.0  # written back as the number it is
    rospy.delete_param("/exponent")


def test_a_refused_command_line_parameter_does_not_stay_for_the_next_start(ros_master):
    # before: /stale/m stayed on the master, and every later start of /stale
    # (without _m) failed with the old value
    with Node(ros_master, rosrun(f"_fmu_path:={PENDULUM2}", "_m:=heavy",
                                 "__name:=stale")) as node:
        assert node.wait(30.0) == 1
        fatal = [line for line in node.output().splitlines() if "[FATAL]" in line]
        assert len(fatal) == 1 and fatal[0].endswith(
            "ROS parameter /stale/m = 'heavy' cannot set 'm': variable 'm' is a Real; 'heavy' is "
            "not a finite number (this command line's ~fmu_path, ~m are taken off the master "
            "again, so that a later start of /stale does not meet them)"), node.output()
    assert not rospy.has_param("/stale/m")
    with Node(ros_master, rosrun(f"_fmu_path:={PENDULUM2}", "__name:=stale")) as node:
        wait_for(lambda: any(t == "/stale/theta" for t, _ in rospy.get_published_topics()),
                 20.0, what="the second start running")
        assert "[FATAL]" not in node.output()
    rospy.delete_param("/stale")
