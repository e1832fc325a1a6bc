"""fmi_adapter_node with ~system, ~inputs and ~outputs through a real roscore:
several FMUs in one node, messages mapped field by field, free topics, the
clock master, and the start-up errors (one FATAL line, exit status 1)."""
from __future__ import annotations

from itertools import pairwise

import pytest
import rospy
from geometry_msgs.msg import TwistStamped
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Int32

from conftest import built_fmu
from rosharness import Collector, Node, publish_until, tick_clock, wait_for

DELAY2 = built_fmu("fmi_adapter", "fmus/fmi2/TransportDelay.fmu")
DELAY3 = built_fmu("fmi_adapter", "fmus/fmi3/TransportDelay.fmu")

CHAIN = {"components": {"a": {"fmu": DELAY2, "parameters": {"d": 0.0}},
                        "b": {"fmu": DELAY3, "parameters": {"d": 0.0}}},
         "connections": ["a.y -> b.x"]}
INPUTS = {"cmd": {"type": "geometry_msgs/TwistStamped", "fields": {"twist.linear.x": "a.x"}}}
OUTPUTS = {"out": {"type": "geometry_msgs/TwistStamped", "rate": 50.0, "frame_id": "chain",
                   "fields": {"twist.linear.x": "b.y"}}}


def rosrun(*args: str) -> list[str]:
    return ["rosrun", "fmi_adapter", "fmi_adapter_node", *args]


def configure(node: str, **params) -> None:
    for name, value in params.items():
        rospy.set_param(f"/{node}/{name}", value)


def test_two_fmus_in_one_node_with_messages_in_and_out(ros_master):
    configure("chain", system=CHAIN, inputs=INPUTS, outputs=OUTPUTS)
    with Node(ros_master, rosrun("__name:=chain", "cmd:=/chain_cmd")) as node, \
            Collector("/out", TwistStamped) as out, Collector("/chain/b/steps", Int32) as steps:
        pub = rospy.Publisher("/chain_cmd", TwistStamped, queue_size=10)
        wait_for(lambda: pub.get_num_connections() > 0, 30.0, what="the node subscribing")

        def command():
            msg = TwistStamped()
            msg.twist.linear.x = 1.25
            return msg
        publish_until(pub, command, lambda: out.messages and
                      out.messages[-1][1].twist.linear.x == 1.25, 15.0,
                      "/out carrying a.x through the connection to b.y", period=0.02)
        msg = out.messages[-1][1]
        assert msg.header.frame_id == "chain"
        stamps = [m.header.stamp.to_nsec() for _, m in out.messages]
        # at 50 Hz of FMU time (the collector may miss one, never see one off the grid)
        assert all(b > a and (b - a) % 20_000_000 == 0 for a, b in pairwise(stamps))
        wait_for(lambda: steps.messages, 10.0, what="the free topic of b.steps")
        log = node.output()
        assert "inputs /chain_cmd; outputs /out" in log


@pytest.mark.parametrize("params,args,words", [
    ({"system": "/no/such/system.ssd"}, [], "system description not found: /no/such/system.ssd"),
    ({"system": {**CHAIN, "connections": ["a.y -> b.xx"]}}, [],
     "component 'b' (.*) has no variable 'xx'"),
    ({"system": CHAIN, "inputs": {"cmd": {"type": "geometry_msgs/TwistStamped",
                                           "fields": {"twist.linear.q": "a.x"}}}}, [],
     r"/bad_node/inputs/cmd/fields: geometry_msgs/Vector3 has no field 'q'"),
    ({"system": CHAIN}, ["_fmu_path:=" + DELAY2], "are both set: give one"),
    ({"system": CHAIN}, ["_step_size:=0.01"], "is for one FMU"),
    ({"inputs": INPUTS}, ["_fmu_path:=" + DELAY2], "maps messages to the FMUs of ~system"),
    ({"system": CHAIN, "inputs": INPUTS, "outputs": {"cmd": OUTPUTS["out"]}}, [],
     r"/bad_node/outputs/cmd: topic /cmd is /bad_node/inputs/cmd's already"),
])
def test_a_bad_start_is_one_fatal_line_and_exit_status_1(ros_master, params, args, words):
    import re
    rospy.delete_param("/bad_node") if rospy.has_param("/bad_node") else None
    configure("bad_node", **params)
    try:
        with Node(ros_master, rosrun("__name:=bad_node", *args)) as node:
            assert node.wait(60.0) == 1, node.output()
            fatal = [line for line in node.output().splitlines() if "FATAL" in line]
            assert len(fatal) == 1 and re.search(words, fatal[0]), node.output()
    finally:
        rospy.delete_param("/bad_node")


def test_as_clock_master_it_owns_time_and_ends_at_the_stop_time(ros_master):
    configure("chain_clock", system=CHAIN, outputs=OUTPUTS)
    node = Node(ros_master, rosrun("__name:=chain_clock", "_clock_master:=true",
                                   "_honour_stop_time:=true", "_real_time_factor:=4.0",
                                   "_update_period:=0.05"))
    with node, Collector("/clock", Clock) as clock:
        assert node.wait(60.0) == 0, node.output()
        assert "the system reached its stop time" in node.output()
        ns = [m.clock.to_nsec() for _, m in clock.messages]
        assert ns and ns[-1] == 11_000_000_000  # TransportDelay's 10 s from 1 s
        assert all((t - 1_000_000_000) % 50_000_000 == 0 for t in ns)


def test_a_clock_set_back_restarts_every_fmu_there(ros_master):
    # As the one-FMU node does (test_adapter_node): a simulator started again
    # sets ROS time back; every FMU of the system starts afresh at the new
    # time with its parameters (a.d = 0.5 s), connected as before, and the
    # mapped and free topics go on from there.
    system = {**CHAIN, "components": {**CHAIN["components"],
                                      "a": {"fmu": DELAY2, "parameters": {"d": 0.5}}}}
    # the commands sampled at their stamps, and held: fed at their arrival,
    # their time would be the race between /clock's and /reset_cmd's
    # connections; interpolated, a step from 0 to 4 between two stamps leaves
    # round-off (2e-14) at the last 0's instant
    stamped = {"cmd": {**INPUTS["cmd"], "use_header_stamp": True}}
    configure("chain_reset", system=system, inputs=stamped, outputs=OUTPUTS,
              interpolate_input=False)
    rospy.set_param("/use_sim_time", True)
    clock = rospy.Publisher("/clock", Clock, queue_size=10)
    try:
        node = Node(ros_master, rosrun("__name:=chain_reset", "cmd:=/reset_cmd",
                                       "out:=/reset_out"))
        with node, Collector("/reset_out", TwistStamped) as out, \
                Collector("/chain_reset/b/steps", Int32) as steps:
            pub = rospy.Publisher("/reset_cmd", TwistStamped, queue_size=10)
            sim = rospy.Time(100)
            publish_until(clock, lambda: Clock(sim), lambda: pub.get_num_connections() > 0,
                          30.0, "chain_reset started at 100 s and subscribing")

            def command(value: float, stamp: rospy.Time) -> TwistStamped:
                msg = TwistStamped()
                msg.header.stamp = stamp
                msg.twist.linear.x = value
                return msg

            def tick(until: float, value: float) -> None:
                nonlocal sim
                sim = tick_clock(clock, sim, until, lambda t: pub.publish(command(value, t)),
                                 stamped=True)
            tick(100.2, 0.0)
            tick(101.5, 4.0)
            wait_for(lambda: out.messages and out.messages[-1][1].twist.linear.x == 4.0, 5.0,
                     what="b.y = 4")
            # the jump back must find the node's timer asleep (waiting for 101.51 s):
            # one that lands while a tick still steps to 101.5 s is seen only when the
            # new clock has run a period on (rospy's Rate), past 50.000 s; b's step
            # count, the last a tick publishes, says the tick to 101.5 s is done
            wait_for(lambda: steps.messages and steps.messages[-1][1].data >= 1500, 30.0,
                     what="the free topic b/steps at 101.5 s")
            steps_before = steps.messages[-1][1].data
            sim = rospy.Time(50)
            publish_until(clock, lambda: Clock(sim),
                          lambda: "ROS time jumped back from 101." in node.output(), 10.0,
                          "the restart's warning")
            assert ("to 50.000 s: every FMU of the system (a, b) restarted there from its "
                    "parameters") in node.output()
            n, m = len(out.messages), len(steps.messages)
            tick(50.3, 0.0)
            tick(51.5, 4.0)
            wait_for(lambda: out.messages[-1][1].twist.linear.x == 4.0, 5.0,
                     what="b.y = 4 after the reset")
            wait_for(lambda: len(steps.messages) > m, 5.0, what="b/steps after the reset")
        after = [(msg.header.stamp.to_sec(), msg.twist.linear.x) for _, msg in out.messages[n:]]
        # stamped on the new clock; 0 (the old system, stuck at 101.5 s, showed 4)
        # until x = 4, which came at about 50.3 s, has passed the delay d = 0.5 s
        assert all(50.0 <= t < 52.0 for t, _ in after), after
        first_four = min(t for t, y in after if y == 4.0)
        assert 50.3 + 0.5 - 0.05 <= first_four <= 50.3 + 0.5 + 0.05, after
        assert all(y == 0.0 for t, y in after if t < first_four)
        # b counts its steps anew from the new start (1500 at 101.5 s before)
        assert min(msg.data for _, msg in steps.messages[m:]) < steps_before / 2
    finally:
        clock.unregister()  # nothing of this test's clock may reach the next one
        rospy.set_param("/use_sim_time", False)


def test_a_publisher_of_the_wrong_type_on_an_input_is_named(ros_master):
    # rospy refuses it only in its log file and retries: the node received
    # nothing and said nothing
    from geometry_msgs.msg import Twist
    configure("typed", system=CHAIN, inputs=INPUTS, outputs=OUTPUTS)
    with Node(ros_master, rosrun("__name:=typed", "cmd:=/typed_cmd")) as node, \
            Collector("/out", TwistStamped).wait_connected():
        wrong = rospy.Publisher("/typed_cmd", Twist, queue_size=10)
        try:
            wait_for(lambda: "a publisher of geometry_msgs/Twist on /typed_cmd, which this node "
                             "subscribes as geometry_msgs/TwistStamped: its messages are not "
                             "received" in node.output(), 30.0, what="the warning")
        finally:
            wrong.unregister()
        assert node.output().count("a publisher of geometry_msgs/Twist") == 1
