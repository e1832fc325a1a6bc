"""ROS messages mapped to FMU variables (fmi_adapter.messages) and the
runner of a system between them (fmi_adapter.system_runner), without a
master: fields in and out, stamps from the FMU time, the output schedule,
and the start-up errors that name the topic, field and variable."""
from __future__ import annotations

import shutil

import pytest
from geometry_msgs.msg import TwistStamped
from std_msgs.msg import Float64

from as_sim.msg import CasterTruth
from conftest import built_fmu
from fmi_adapter import FMIAdapter, FMIAdapterError
from fmi_adapter.messages import (
    MessageMappingError,
    check_distinct_topics,
    field_spec,
    read_inputs,
    read_outputs,
)
from fmi_adapter.system import FMISystem
from fmi_adapter.system_description import from_mapping
from fmi_adapter.system_runner import SystemRunner

DELAY2 = built_fmu("fmi_adapter", "fmus/fmi2/TransportDelay.fmu")
PENDULUM2 = built_fmu("fmi_adapter", "fmus/fmi2/DampedPendulum.fmu")
NS = 1_000_000_000


@pytest.fixture
def system():
    d = from_mapping({"components": {"a": {"fmu": DELAY2, "parameters": {"d": 0.0}},
                                     "b": {"fmu": DELAY2, "parameters": {"d": 0.0}},
                                     "p": {"fmu": PENDULUM2}},
                      "connections": ["a.y -> b.x"]}, origin="test")
    with FMISystem(d, interpolate_input=False) as s:
        yield s


TWIST_IN = {"cmd": {"type": "geometry_msgs/TwistStamped",
                    "fields": {"twist.linear.x": "a.x", "twist.angular.z": "p.tau"}}}
TWIST_OUT = {"out": {"type": "geometry_msgs/TwistStamped", "rate": 100.0, "frame_id": "base",
                     "fields": {"twist.linear.x": "b.y", "twist.angular.z": "p.omega"}}}


def twist(v: float, w: float, stamp_ns: int = 0) -> TwistStamped:
    msg = TwistStamped()
    msg.twist.linear.x, msg.twist.angular.z = v, w
    msg.header.stamp.secs, msg.header.stamp.nsecs = divmod(stamp_ns, NS)
    return msg


def test_fields_in_and_out_with_stamps_from_the_fmu_time_at_the_rate(system):
    runner = SystemRunner(system, read_inputs(TWIST_IN, system), read_outputs(TWIST_OUT, system),
                          budget=10.0)
    sent: list = []

    def publish(key, msg):
        sent.append((key, msg.header.stamp.to_nsec(), msg.twist.linear.x, msg.header.frame_id))
    runner.start(5 * NS, publish)
    assert sent == [("out", 5 * NS, 0.0, "base")]
    assert runner.on_input(0, twist(0.7, 0.0), 5 * NS) is None
    runner.advance(5 * NS + 35_000_000, publish)  # 35 ms: due at 10, 20 and 30 ms
    assert [s[1] - 5 * NS for s in sent[1:]] == [10_000_000, 20_000_000, 30_000_000]
    assert all(s[2] == 0.7 for s in sent[1:])     # b.y = a.y = a.x through the connection
    assert system.time_ns() == 5 * NS + 35_000_000
    # the pendulum feels its torque: it swings faster than one left alone
    runner.on_input(0, twist(0.7, 2.0), system.time_ns())
    runner.advance(5 * NS + 100_000_000, publish)
    with FMIAdapter(PENDULUM2) as alone:
        alone.exit_initialization_mode(0.0)
        alone.do_steps_until(0.1)
        assert system.output_reader("p.omega")()[0] > alone.get_output_value("omega") + 0.05


@pytest.mark.parametrize("offset_s, words", [(3600.0, "3600.000 s after"),
                                               (-100.0, "100.000 s before")])
def test_a_header_stamp_of_another_clock_is_fed_at_its_arrival_with_a_warning(system, offset_s,
                                                                             words):
    # use_header_stamp: a year ahead it waited there, 100 s behind a newer
    # sample hid it; either command was lost without a word
    header_in = {"cmd": {**TWIST_IN["cmd"], "use_header_stamp": True}}
    runner = SystemRunner(system, read_inputs(header_in, system), [], budget=10.0)
    runner.start(200 * NS, lambda key, msg: None)
    read = system.output_reader("b.y")
    assert runner.on_input(0, twist(0.5, 0.0, 200 * NS + 5_000_000), 200 * NS) is None
    runner.advance(200 * NS + 10_000_000, lambda key, msg: None)
    assert read() == (0.5,)
    now = 200 * NS + 10_000_000
    warning = runner.on_input(0, twist(0.9, 0.0, now + int(offset_s * NS)), now)
    assert f"cmd: stamped {words} ROS time" in warning and "fed at its arrival" in warning
    runner.advance(now + 2_000_000, lambda key, msg: None)
    assert read() == (0.9,)
    # a stamp within a second of ROS time is latency: taken as it is
    assert runner.on_input(0, twist(0.1, 0.0, now + 500_000_000), now + 2_000_000) is None


def test_a_restart_without_its_fmu_file_says_so_and_restarts_once_it_is_back(tmp_path):
    # a clock set back after the FMU file was deleted (a rebuild) logged only
    # "FMU file not found", and the node published nothing from then on
    fmu = tmp_path / "A.fmu"
    shutil.copy(DELAY2, fmu)
    d = from_mapping({"components": {"a": {"fmu": str(fmu)}}}, origin="test")
    sent: list = []
    out = {"o": {"type": "std_msgs/Float64", "fields": {"data": "a.y"}, "rate": 100.0}}
    with FMISystem(d, interpolate_input=False) as s:
        runner = SystemRunner(s, [], read_outputs(out, s), budget=10.0)
        runner.start(100 * NS, lambda key, msg: sent.append(msg.data))
        runner.advance(101 * NS, lambda key, msg: sent.append(msg.data))
        fmu.unlink()
        with pytest.raises(FMIAdapterError, match=r"ROS time jumped back from 101.000 s to "
                                                  r"50.000 s and the system cannot restart: "
                                                  r".*FMU file not found: .*A\.fmu; it "
                                                  r"publishes nothing and tries again"):
            runner.advance(50 * NS, lambda key, msg: sent.append(msg.data))
        assert not runner.system.closed
        shutil.copy(DELAY2, fmu)
        n = len(sent)
        runner.advance(50 * NS + 20_000_000, lambda key, msg: sent.append(msg.data))
        assert runner.system.time_ns() == 50 * NS + 20_000_000 and len(sent) == n + 1  # there
        runner.advance(50 * NS + 40_000_000, lambda key, msg: sent.append(msg.data))
        assert len(sent) == n + 3  # and on at 100 Hz
        runner.close()


def test_unmapped_unconnected_ones_are_left_for_topics_of_their_own(system):
    runner = SystemRunner(system, read_inputs(TWIST_IN, system), read_outputs(TWIST_OUT, system),
                          budget=1.0)
    assert ("a", "x") not in runner.free_inputs and ("a", "bypass") in runner.free_inputs
    assert ("b", "y") not in runner.free_outputs and ("b", "steps") in runner.free_outputs
    assert ("b", "x") not in runner.free_inputs  # a connection drives it


def test_a_value_its_input_cannot_take_is_refused_and_the_last_good_one_holds(system):
    runner = SystemRunner(system, read_inputs(TWIST_IN, system), [], budget=1.0)
    runner.start(NS, lambda key, msg: None)
    runner.on_input(0, twist(0.5, 0.0), NS)
    warning = runner.on_input(0, twist(float("nan"), 0.0), NS + 1_000_000)
    assert "refused non-finite value nan" in warning and "the last good value holds" in warning
    runner.advance(NS + 20_000_000, lambda key, msg: None)
    assert system.output_reader("b.y")()[0] == 0.5


def test_arrays_and_nested_fields_and_integer_kinds():
    d = from_mapping({"components": {"a": {"fmu": DELAY2}}}, origin="test")
    with FMISystem(d) as s:
        [out] = read_outputs({"truth": {"type": "as_sim/CasterTruth", "fields": {
            "pose.theta": "a.y", "caster_angle[2]": "a.y", "caster_mode[1]": "a.steps",
            "v": "a.steps"}}}, s)
        msg = out.fill((1.5, 2.5, 3, 4), 7 * NS + 5)
        assert isinstance(msg, CasterTruth)
        assert msg.pose.theta == 1.5 and msg.caster_angle == [0.0, 0.0, 2.5, 0.0]
        assert msg.caster_mode[1] == 3 and msg.v == 4.0 and isinstance(msg.v, float)
        assert msg.header.stamp.to_nsec() == 7 * NS + 5


@pytest.mark.parametrize("config,words", [
    ({"cmd": {"type": "geometry_msgs/TwistStampd", "fields": {"x": "a.x"}}},
     r"~inputs/cmd/type: package 'geometry_msgs' has no message 'TwistStampd'; did you mean "
     r"TwistStamped"),
    ({"cmd": {"type": "no_such_msgs/X", "fields": {"x": "a.x"}}},
     r"no message package 'no_such_msgs' is installed"),
    ({"cmd": {"type": "TwistStamped", "fields": {"x": "a.x"}}},
     r"'TwistStamped' is not a message type <package>/<Type>"),
    ({"cmd": {"type": "geometry_msgs/TwistStamped", "fields": {"twist.linear.xx": "a.x"}}},
     r"geometry_msgs/Vector3 has no field 'xx'; did you mean x\? \(its fields: x, y, z\), in "
     r"'twist.linear.xx'"),
    ({"cmd": {"type": "geometry_msgs/TwistStamped", "fields": {"twist.linear": "a.x"}}},
     r"'twist.linear' is a geometry_msgs/Vector3 message, not a number or a bool"),
    ({"cmd": {"type": "geometry_msgs/TwistStamped", "fields": {"header.stamp": "a.x"}}},
     r"'header.stamp' is a time, not a number or a bool"),
    ({"cmd": {"type": "geometry_msgs/TwistStamped", "fields": {"twist.linear.x": "a.xx"}}},
     r"~inputs/cmd/fields/twist.linear.x: component 'a' .* has no variable 'xx'; did you mean x"),
    ({"cmd": {"type": "geometry_msgs/TwistStamped", "fields": {"twist.linear.x": "aa.x"}}},
     r"no component 'aa'; did you mean a"),
    ({"cmd": {"type": "geometry_msgs/TwistStamped", "fields": {"twist.linear.x": "b.x"}}},
     r"input b.x is driven by a connection"),
    ({"cmd": {"type": "geometry_msgs/TwistStamped", "fields": {"twist.linear.x": "a.y"}}},
     r"a.y is not an input \(its causality is output\)"),
    ({"cmd": {"type": "std_msgs/Float64", "fields": {"data": "a.bypass"}}},
     r"type mismatch: the float64 field data cannot carry its values to the Boolean a.bypass"),
    ({"cmd": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}, "rate": 10}},
     r"unknown key 'rate'"),
    ({"cmd": {"type": "std_msgs/Float64"}}, r"~inputs/cmd/fields: required"),
    ({"cmd": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}},
      "cmd2": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}}},
     r"input a.x is set by ~inputs/cmd/fields/data already"),
    ({"cmd": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}, "use_header_stamp": True}},
     r"std_msgs/Float64 has no header"),
    # topic names rospy takes and the master refuses (the node ran on, unsubscribed)
    ({"cmd": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}, "topic": "vel des"}},
     r"~inputs/cmd/topic: 'vel des' is not a legal ROS topic name"),
    ({"1cmd": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}}},
     r"~inputs/1cmd: '1cmd' is not a legal ROS topic name"),
    ({"cmd": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}, "topic": "/a//b"}},
     r"'/a//b' is not a legal ROS topic name"),
    ({"cmd": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}, "topic": "a/"}},
     r"'a/' is not a legal ROS topic name"),
])
def test_an_input_mapping_that_cannot_work_is_refused_at_start(system, config, words):
    with pytest.raises(MessageMappingError, match=words):
        read_inputs(config, system)


@pytest.mark.parametrize("config,words", [
    ({"o": {"type": "as_sim/CasterTruth", "fields": {"caster_angle[4]": "b.y"}}},
     r"caster_angle has 4 elements \(indices 0 to 3\)"),
    ({"o": {"type": "as_sim/CasterTruth", "fields": {"caster_angle": "b.y"}}},
     r"caster_angle is an array \(float64\[4\]\); give an element, caster_angle\[0\]"),
    ({"o": {"type": "as_sim/CasterTruth", "fields": {"v[0]": "b.y"}}}, r"v is a float64, not an"),
    ({"o": {"type": "as_sim/CasterTruth", "fields": {"caster_mode[0]": "b.y"}}},
     r"type mismatch: the Real b.y cannot carry its values to the int8 field caster_mode\[0\]"),
    ({"o": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}}},
     r"a.x is not an output \(its causality is input\)"),
    ({"o": {"type": "std_msgs/Float64", "fields": {"data": "b.y"}, "rate": 0}},
     r"~outputs/o/rate = 0 is invalid: it must be a number in \(0, 10000\] Hz"),
    # a frame_id was dropped without a word
    ({"o": {"type": "std_msgs/Float64", "fields": {"data": "b.y"}, "frame_id": "base"}},
     r"~outputs/o/frame_id = 'base': std_msgs/Float64 has no header to carry it"),
    ({"o": {"type": "std_msgs/Float64", "fields": {"data": "b.y"}, "topic": "1o"}},
     r"~outputs/o/topic: '1o' is not a legal ROS topic name"),
])
def test_an_output_mapping_that_cannot_work_is_refused_at_start(system, config, words):
    with pytest.raises(MessageMappingError, match=words):
        read_outputs(config, system)


@pytest.mark.parametrize("inputs,outputs,words", [
    ({}, {"o": {"type": "std_msgs/Float64", "fields": {"data": "b.y"}},
          "o2": {"type": "std_msgs/Float64", "fields": {"data": "p.omega"}, "topic": "o"}},
     r"~outputs/o2: topic /ns/o is ~outputs/o's already"),
    ({}, {"o": {"type": "std_msgs/Float64", "fields": {"data": "b.y"}},
          "o2": {"type": "std_msgs/Int32", "fields": {"data": "a.steps"}, "topic": "/ns/o"}},
     r"~outputs/o2: topic /ns/o is ~outputs/o's already"),
    ({"cmd": {"type": "std_msgs/Float64", "fields": {"data": "a.x"}}},
     {"cmd": {"type": "std_msgs/Float64", "fields": {"data": "b.y"}}},
     r"~outputs/cmd: topic /ns/cmd is ~inputs/cmd's already"),
])
def test_two_mappings_on_one_topic_are_refused(system, inputs, outputs, words):
    def resolve(name: str) -> str:
        return name if name.startswith("/") else "/ns/" + name
    with pytest.raises(MessageMappingError, match=words):
        check_distinct_topics(read_inputs(inputs, system), read_outputs(outputs, system),
                              resolve)
    check_distinct_topics(read_inputs(TWIST_IN, system), read_outputs(TWIST_OUT, system),
                          resolve)


def test_an_output_faster_than_the_system_steps_is_refused(system):
    outputs = read_outputs({"o": {"type": "std_msgs/Float64", "fields": {"data": "b.y"},
                                  "rate": 5000.0}}, system)
    with pytest.raises(MessageMappingError, match=r"rate 5000 Hz is faster than the system "
                                                  r"steps \(every 0.001 s, at most 1000 Hz\)"):
        SystemRunner(system, [], outputs, budget=1.0)


def test_a_field_spec_names_its_kind():
    assert field_spec(Float64, "data", "x").kind == "real"
    assert field_spec(CasterTruth, "caster_mode[3]", "x").kind == "integer"
