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
from rosharness import Collector, Node, publish_until, wait_for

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
