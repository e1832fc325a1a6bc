"""fmi_adapter_node with an FMU that asks to end the simulation (the test
FMU Terminating, at its parameter t_end), through a real roscore: the node
says so once, publishes the outputs of that time, then steps it no more and
publishes nothing new, and stays up; as clock master its time ends there.
The one-FMU node and the ~system node alike."""
from __future__ import annotations

import pytest
import rospy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, Int32

from conftest import built_fmu
from rosharness import Collector, Node, publish_until, tick_clock, wait_for

pytestmark = pytest.mark.ros

TERMINATING2 = built_fmu("fmi_adapter", "fmus/fmi2/Terminating.fmu")
TERMINATING3 = built_fmu("fmi_adapter", "fmus/fmi3/Terminating.fmu")
DELAY2 = built_fmu("fmi_adapter", "fmus/fmi2/TransportDelay.fmu")
ENDED = "asked to end the simulation"


def rosrun(*args: str) -> list[str]:
    return ["rosrun", "fmi_adapter", "fmi_adapter_node", *args]


def run_past_its_end(master, command: list[str], elapsed_topic: str,
                     input_topic: str) -> tuple[str, list[float]]:
    """Run the node of `command` (its FMU ends at 0.5 s) on simulated time
    beside a witness (a TransportDelay node): both start at 100 s, the clock
    runs past 100.5 s and then one more second, which the witness is seen to
    step through; the node must still be up then, and is stopped.

    Returns:
        The node's output and the values of its output `elapsed_topic` (the
        FMU time since the start) received.
    """
    rospy.set_param("/use_sim_time", True)
    clock = rospy.Publisher("/clock", Clock, queue_size=10)
    u = rospy.Publisher(input_topic, Float64, queue_size=10)
    witness_x = rospy.Publisher("/witness/x", Float64, queue_size=10)  # to see it subscribe
    try:
        with Node(master, command) as node, \
                Node(master, rosrun(f"_fmu_path:={DELAY2}", "__name:=witness")), \
                Collector(elapsed_topic, Float64) as elapsed, \
                Collector("/witness/steps", Int32) as steps:
            sim = rospy.Time(100)
            # each node starts at the first clock and then subscribes its inputs
            publish_until(clock, lambda: Clock(sim),
                          lambda: u.get_num_connections() > 0
                          and witness_x.get_num_connections() > 0, 30.0,
                          "both nodes started at 100 s")
            elapsed.wait_connected()
            steps.wait_connected()
            sim = tick_clock(clock, sim, 101.0, lambda: u.publish(Float64(1.5)))
            wait_for(lambda: ENDED in node.output(), 10.0, what="the node saying its FMU ended")
            wait_for(lambda: elapsed.messages and elapsed.messages[-1][1].data == 0.5, 10.0,
                     what="the outputs where the FMU ended")
            received = len(elapsed.messages)
            # A second more, which the witness steps through (its step count
            # at 1 ms steps): were the FMU still stepped, its outputs would
            # have come with it.
            wait_for(lambda: steps.messages, 10.0, what="the witness stepping")
            steps_then = steps.messages[-1][1].data
            tick_clock(clock, sim, 102.0, lambda: u.publish(Float64(2.5)))
            wait_for(lambda: steps.messages[-1][1].data >= steps_then + 900, 10.0,
                     what="the witness stepping through the second after the end")
            assert len(elapsed.messages) == received, "outputs after the end"
            assert node.process.poll() is None, node.output()  # still up
            node.stop()  # SIGINT: an idle node ends as any other
            assert node.process.returncode == 0, node.output()
            return node.output(), [m.data for _, m in elapsed.messages]
    finally:
        for pub in (clock, u, witness_x):  # nothing of this test may reach the next one
            pub.unregister()
        rospy.set_param("/use_sim_time", False)


def the_line(out: str) -> str:
    """The one line of `out` that says the FMU ended, and nothing else gone wrong."""
    lines = [line for line in out.splitlines() if ENDED in line]
    assert len(lines) == 1, out
    assert "[WARN]" in lines[0], out
    assert "[ERROR]" not in out and "[FATAL]" not in out and "Traceback" not in out, out
    return lines[0]


def test_the_node_says_once_that_its_fmu_ended_and_publishes_nothing_new(ros_master):
    out, elapsed = run_past_its_end(
        ros_master, rosrun(f"_fmu_path:={TERMINATING2}", "_t_end:=0.5", "__name:=ends_node"),
        "/ends_node/elapsed", "/ends_node/u")
    assert elapsed[-1] == 0.5 and max(elapsed) == 0.5
    assert (f"/ends_node: {TERMINATING2} asked to end the simulation at t = 0.5 s (ROS time "
            "100.500 s) and was terminated there: it steps no more; the node publishes "
            "nothing new (its outputs at that time were the last) and stays up"
            ) in the_line(out)


def test_the_system_node_stops_with_a_component_that_ended(ros_master):
    rospy.set_param("/ends_system/system", {
        "components": {"ends": {"fmu": TERMINATING3, "parameters": {"t_end": 0.5}},
                       "delay": {"fmu": DELAY2, "parameters": {"d": 0.0}}},
        "connections": ["ends.y -> delay.x"]})
    try:
        out, elapsed = run_past_its_end(ros_master, rosrun("__name:=ends_system"),
                                        "/ends_system/ends/elapsed", "/ends_system/ends/u")
    finally:
        rospy.delete_param("/ends_system")
    assert elapsed[-1] == 0.5 and max(elapsed) == 0.5
    assert (f"/ends_system: component 'ends' ({TERMINATING3}) asked to end the simulation "
            "at t = 0.5 s (ROS time 100.500 s) and was terminated there: it steps no more; "
            "the node publishes nothing new") in the_line(out)


def test_as_clock_master_time_ends_with_the_last_period_its_fmu_completed(ros_master):
    # The clock master starts the FMU at ROS time 1 s and runs 50 ms periods at
    # twice real time; the FMU ends at 2 s of its time, the end of a period:
    # that period's /clock goes out, and time ends there, the node with it.
    node = Node(ros_master, rosrun(f"_fmu_path:={TERMINATING3}", "_t_end:=2.0",
                                   "_clock_master:=true", "_update_period:=0.05",
                                   "_real_time_factor:=2.0", "__name:=ends_clock"))
    with node, Collector("/clock", Clock) as clock, \
            Collector("/ends_clock/elapsed", Float64) as elapsed:
        assert node.wait(60.0) == 0, node.output()
        assert ("asked to end the simulation at t = 2 s (ROS time 3.000 s) and was terminated "
                "there: it steps no more; time ends with the last period it completed"
                ) in the_line(node.output())
        ns = [m.clock.to_nsec() for _, m in clock.messages]
        assert ns and ns[-1] == 3_000_000_000, node.output()
        assert elapsed.messages and elapsed.messages[-1][1].data == 2.0
