"""fmi_adapter_node through a real roscore: topics, params, remapping,
simulated time, clock-master mode and the errors that end it at start."""
from __future__ import annotations

import time

import pytest
import rospy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64

from conftest import built_fmu
from rosharness import Collector, Node, publish_until, wait_for

DELAY2 = built_fmu("fmi_adapter", "fmus/fmi2/TransportDelay.fmu")
DELAY3 = built_fmu("fmi_adapter", "fmus/fmi3/TransportDelay.fmu")


def rosrun(*args: str) -> list[str]:
    return ["rosrun", "fmi_adapter", "fmi_adapter_node", *args]


def test_papers_example_delay_param_and_remapped_input(ros_master):
    # Paper §4.2: _step_size:=0.001 _d:=0.5 __name:=nodeB, input from /nodeA/angle.
    node = Node(ros_master, rosrun(f"_fmu_path:={DELAY2}", "_step_size:=0.001", "_d:=0.5",
                                   "__name:=nodeB", "/nodeB/x:=/nodeA/angle"))
    with node, Collector("/nodeB/y", Float64) as y:
        pub = rospy.Publisher("/nodeA/angle", Float64, queue_size=10)
        wait_for(lambda: y.messages, 20.0, what="/nodeB/y from nodeB")
        wait_for(lambda: pub.get_num_connections() > 0, 10.0, what="nodeB subscribing")
        first = time.monotonic()
        publish_until(pub, lambda: Float64(1.25),
                      lambda: y.messages[-1][1].data == pytest.approx(1.25), 15.0,
                      "y = 1.25", period=0.02)
        arrived = next(t for t, m in y.messages if m.data == pytest.approx(1.25))
        # d = 0.5 s from the parameter server (the FMU's own default is 1 s)
        assert 0.4 < arrived - first < 0.9, node.output()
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
        for _ in range(10):
            pub.publish(Float64(float("nan")))
            time.sleep(0.02)
        wait_for(lambda: len(y.messages) > n + 10, 5.0, what="more outputs")
        assert all(m.data == 3.0 for _, m in y.messages[n:])
        wait_for(lambda: "refused non-finite value nan for input 'x'" in node.output(), 5.0,
                 what="the warning in the node's log")


def test_simulated_time_drives_the_fmu(ros_master):
    rospy.set_param("/use_sim_time", True)
    clock = rospy.Publisher("/clock", Clock, queue_size=10)
    try:
        node = Node(ros_master, rosrun(f"_fmu_path:={DELAY2}", "_d:=2.0", "__name:=sim_node"))
        with node, Collector("/sim_node/y", Float64) as y:
            x = rospy.Publisher("/sim_node/x", Float64, queue_size=10)
            wait_for(lambda: x.get_num_connections() > 0 and clock.get_num_connections() > 0,
                     20.0, what="sim_node subscribing")
            sim = rospy.Time(100)
            clock.publish(Clock(sim))
            wall_start = time.monotonic()
            # 3 simulated seconds in 10 ms clock ticks, x = 7 throughout
            for _ in range(300):
                sim += rospy.Duration.from_sec(0.01)
                x.publish(Float64(7.0))
                clock.publish(Clock(sim))
                time.sleep(0.002)
            wall = time.monotonic() - wall_start
            wait_for(lambda: y.messages[-1][1].data == 7.0, 5.0, what="y = 7 after the delay")
            # The 2 s delay elapsed in simulated time, faster than the wall clock.
            assert wall < 2.0
    finally:
        clock.unregister()  # nothing of this test's clock may reach the next one
        rospy.set_param("/use_sim_time", False)


def test_clock_master_runs_faster_than_real_time(ros_master):
    node = Node(ros_master, rosrun(f"_fmu_path:={DELAY2}", "_clock_master:=true",
                                   "_update_period:=0.01", "__name:=clock_node"))
    with node, Collector("/clock", Clock) as clock:
        wait_for(lambda: clock.messages, 20.0, what="/clock from clock_node")
        t0, m0 = clock.messages[0]
        time.sleep(1.0)
        t1, m1 = clock.messages[-1]
        sim = (m1.clock - m0.clock).to_sec()
        assert sim > 3.0 * (t1 - t0), f"{sim} s simulated in {t1 - t0} s"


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
