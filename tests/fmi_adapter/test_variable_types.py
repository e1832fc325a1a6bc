"""Every FMI 2.0 and 3.0 variable type is mapped (the widths of FMI 3.0, an
Enumeration by its declared items, through the API the standard gives it) or
left out and refused by name where it is used; a value outside a type, a
min/max or an Enumeration's items is refused before it reaches the FMU; an
FMU that ends in its error state ends the node once, never a loop of errors.

Selector.fmu (test_fmus/selector) has an Enumeration input ``gear`` (1
Reverse, 2 Neutral, 3 Drive) that its FMI 3.0 build serves through
fmi3GetInt64/SetInt64 only, as the standard says; the other types are given
to crafted copies of the model description (their binary need not serve
them: what is checked here happens before any FMI call).
"""
from __future__ import annotations

import math
import re
import zipfile
from collections.abc import Callable

import pytest
import rospy
from std_msgs.msg import Float64, Int32

from conftest import built_fmu
from fmi_adapter import FMIAdapter, VariableUsageError
from fmi_adapter.errors import FMIAdapterError
from fmi_adapter.messages import MessageMappingError, read_inputs, std_message
from fmi_adapter.system import FMISystem
from fmi_adapter.system_description import SystemDescriptionError, read_system
from rosharness import Node, publish_until, wait_for

SELECTOR = {v: built_fmu("fmi_adapter", f"fmus/fmi{v}/Selector.fmu") for v in (2, 3)}
DELAY3 = built_fmu("fmi_adapter", "fmus/fmi3/TransportDelay.fmu")
T0 = rospy.Time(1_700_000_000, 0)
REVERSE, NEUTRAL, DRIVE = 1, 2, 3


def at(seconds: float) -> rospy.Time:
    return T0 + rospy.Duration.from_sec(seconds)


def crafted(tmp_path, source: str, edit: Callable[[str], str], name: str = "crafted.fmu") -> str:
    """A copy of FMU `source` whose modelDescription.xml is edit(its text)."""
    out = tmp_path / name
    with zipfile.ZipFile(source) as zin, zipfile.ZipFile(out, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            zout.writestr(item, data)
    return str(out)


def with_variables(xml: str, lines: str) -> str:
    """FMI 3.0 model description text with `lines` added to its ModelVariables."""
    return xml.replace("</ModelVariables>", lines + "\n  </ModelVariables>")


# --------------------------------------------------------------- Enumerations
@pytest.mark.parametrize("version", [2, 3])
def test_an_enumeration_is_read_and_written_through_its_standards_api(version):
    # FMI 3.0: fmi3GetInt64/SetInt64 (the build refuses Int32 for it, as the
    # Reference FMUs do: "Get Int32 is not allowed for value reference 34")
    with FMIAdapter(SELECTOR[version], 0.01) as a:
        a.set_initial_value("gear", DRIVE)
        a.exit_initialization_mode(T0)
        assert a.get_value("gear_out") == DRIVE
        a.set_input_values(at(0.0), {"x": 2.0})
        a.do_steps_until(at(0.05))
        assert a.get_output_value("y") == 2.0
        a.set_input_values(at(0.05), {"gear": REVERSE})
        a.do_steps_until(at(0.1))
        assert a.output_reader("gear_out", "y", "in_drive")() == (REVERSE, -2.0, False)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("bad", [99, 0, 4, -1, 2.5, 2**40, math.nan, "Drive", True, None])
def test_a_value_outside_the_items_never_reaches_the_fmu(version, bad):
    # The FMU itself refuses such a gear at its next step and ends in its
    # error state; the adapter refuses it first, naming the items.
    with FMIAdapter(SELECTOR[version], 0.01) as a:
        with pytest.raises(VariableUsageError,
                           match=r"variable 'gear' is an Enumeration; .* is not one of its items "
                                 r"1 \(Reverse\), 2 \(Neutral\), 3 \(Drive\)"):
            a.set_initial_value("gear", bad)
        a.exit_initialization_mode(T0)
        with pytest.raises(VariableUsageError, match="is not one of its items"):
            a.set_input_value("gear", at(0.0), bad)
        a.do_steps_until(at(0.05))  # the FMU is well: the last good value holds
        assert a.get_value("gear_out") == NEUTRAL


def test_enumerations_travel_as_int32_by_their_items(tmp_path):
    wide = crafted(tmp_path, SELECTOR[3], lambda xml: xml.replace(
        '<Item name="Drive" value="3"/>', '<Item name="Drive" value="4294967296"/>'))
    with FMIAdapter(SELECTOR[2], 0.01) as a2, FMIAdapter(SELECTOR[3], 0.01) as a3, \
            FMIAdapter(wide, 0.01) as a_wide:
        assert std_message(a2.get_variable("gear")) is Int32
        assert std_message(a3.get_variable("gear")) is Int32
        assert std_message(a_wide.get_variable("gear")).__name__ == "Int64"
        assert std_message(a3.get_variable("y")) is Float64


# ------------------------------------------------------ widths, min/max, types
FMI3_TYPES = """\
    <Int8 name="i8" valueReference="3000" causality="parameter" variability="fixed" start="0"/>
    <UInt16 name="u16" valueReference="3001" causality="parameter" variability="fixed" start="0"/>
    <UInt64 name="u64" valueReference="3002" causality="parameter" variability="fixed" start="0"/>
    <Float32 name="f32" valueReference="3003" causality="parameter" variability="fixed" start="0"/>
    <Int32 name="bounded" valueReference="3004" causality="input" start="5" min="1" max="10"/>
    <Float64 name="ratio" valueReference="3005" causality="input" start="0.5" min="0" max="1"/>
    <String name="label" valueReference="3006" causality="input"><Start value="x"/></String>
    <Binary name="blob" valueReference="3007" causality="output"/>
    <Float32 name="f32_out" valueReference="3008" causality="output"/>
    <Int8 name="i8_in" valueReference="3009" causality="input" start="0"/>"""


@pytest.fixture
def typed(tmp_path) -> str:
    return crafted(tmp_path, DELAY3, lambda xml: with_variables(xml, FMI3_TYPES), "typed.fmu")


@pytest.mark.parametrize("name, value, allowed", [
    ("i8", 128, r"an Int8; 128 is not a whole number in \[-128, 127\]"),
    ("i8", -129, r"an Int8; -129 is not a whole number in \[-128, 127\]"),
    ("u16", -1, r"a UInt16; -1 is not a whole number in \[0, 65535\]"),
    ("u16", 65536, r"a UInt16; 65536 is not a whole number in \[0, 65535\]"),
    ("u64", -1, r"a UInt64; -1 is not a whole number in \[0, 18446744073709551615\]"),
    ("u64", 2**64, r"is not a whole number in \[0, 18446744073709551615\]"),
    ("f32", 1e39, r"a Float32; 1e\+39 is not a finite number in \[-3.40282e\+38, 3.40282e\+38\]"),
    ("f32", math.inf, r"refused non-finite value inf for 'f32'"),
    ("bounded", 0, r"an Int32; 0 is not a whole number in \[1, 10\]"),
    ("bounded", 11, r"an Int32; 11 is not a whole number in \[1, 10\]"),
    ("ratio", 1.5, r"a Float64; 1.5 is not a finite number in \[0, 1\]"),
    ("ratio", -1e-9, r"a Float64; -1e-09 is not a finite number in \[0, 1\]"),
    ("label", "hello", r"'label' is a String, a type the adapter does not map"),
])
def test_values_outside_a_type_or_its_min_max_are_refused_before_the_fmu(typed, name, value,
                                                                           allowed):
    with FMIAdapter(typed, 0.001) as a:
        with pytest.raises(VariableUsageError, match=allowed):
            a.set_initial_value(name, value)
        assert a.get_value("y") == 0.0  # the FMU was never called with it: it is well


def test_every_type_of_fmi3_is_mapped_or_named_as_left_out(typed):
    with FMIAdapter(typed, 0.001) as a:
        kinds = {name: (a.get_variable(name).type_name, a.get_variable_kind(name))
                 for name in ("i8", "u16", "u64", "f32", "label", "blob")}
        assert kinds == {"i8": ("Int8", "integer"), "u16": ("UInt16", "integer"),
                         "u64": ("UInt64", "integer"), "f32": ("Float32", "real"),
                         "label": ("String", None), "blob": ("Binary", None)}
        assert [std_message(a.get_variable(n)).__name__ for n in ("i8", "u16", "u64", "f32")] \
            == ["Int8", "UInt16", "UInt64", "Float32"]
        assert std_message(a.get_variable("label")) is None
        with pytest.raises(VariableUsageError, match=r"output 'blob' of .* is a Binary, a type "
                                                     "the adapter does not map"):
            a.output_reader("blob")


def system_of(tmp_path, typed: str, connections: list[str] | None = None) -> dict:
    return {"components": {"a": {"fmu": typed}, "b": {"fmu": typed}},
            "connections": connections or []}


def test_a_system_takes_an_fmu_with_unmapped_types_and_names_them(tmp_path, typed):
    # before: "output 'Float32_continuous_output' has a type the adapter does not read",
    # naming no component, for the Reference FMUs' Feedthrough
    description = read_system(system_of(tmp_path, typed), "~system")
    with FMISystem(description) as system:
        assert system.left_out == [("a", "label", "String"), ("a", "blob", "Binary"),
                                   ("b", "label", "String"), ("b", "blob", "Binary")]
        assert ("a", "f32_out") in system.free_outputs and ("a", "i8_in") in system.free_inputs
        assert ("a", "label") not in system.free_inputs
        assert ("a", "blob") not in system.free_outputs
        with pytest.raises(MessageMappingError, match=r"~inputs/t/fields/data: a.label is a "
                                                      r"String, a type the adapter does not map"):
            read_inputs({"t": {"type": "std_msgs/Float64", "fields": {"data": "a.label"}}},
                        system)


@pytest.mark.parametrize("connection, words", [
    ("a.blob -> b.label", r"connection a.blob -> b.label: a.blob is a Binary, a type the "
                          "adapter does not map"),
    ("a.f32_out -> b.label", r"b.label is a String, a type the adapter does not map"),
    ("a.y -> b.i8_in", r"type mismatch: a.y is a Float64, b.i8_in is an Int8"),
    ("a.steps -> b.i8_in", r"type mismatch: a.steps is an Int32, b.i8_in is an Int8, which "
                           "cannot hold every value of the other"),
])
def test_a_connection_that_cannot_carry_its_values_is_refused_by_name(tmp_path, typed,
                                                                      connection, words):
    description = read_system(system_of(tmp_path, typed, [connection]), "~system")
    with pytest.raises(SystemDescriptionError, match=words):
        FMISystem(description).close()


def test_a_connection_into_a_wider_type_is_taken(tmp_path, typed):
    description = read_system(system_of(tmp_path, typed, ["a.f32_out -> b.x"]), "~system")
    with FMISystem(description) as system:
        assert ("b", "x") not in system.free_inputs


# ------------------------------------------------------------ the node, ROS
def rosrun(*args: str) -> list[str]:
    return ["rosrun", "fmi_adapter", "fmi_adapter_node", *args]


@pytest.mark.parametrize("version", [2, 3])
def test_the_node_takes_an_enumeration_as_int32_and_refuses_a_value_off_its_items(ros_master,
                                                                                  version):
    name = f"gears{version}"
    with Node(ros_master, rosrun(f"_fmu_path:={SELECTOR[version]}", f"__name:={name}")) as node:
        out: list[int] = []
        sub = rospy.Subscriber(f"/{name}/gear_out", Int32, lambda m: out.append(m.data))
        pub = rospy.Publisher(f"/{name}/gear", Int32, queue_size=10)
        try:
            wait_for(lambda: out, 20.0, what=f"/{name}/gear_out")
            publish_until(pub, lambda: Int32(DRIVE), lambda: out[-1] == DRIVE, 15.0, "Drive")
            publish_until(pub, lambda: Int32(99), lambda: "99 is not one of its items"
                          in node.output(), 15.0, "the warning about 99")
            count = len(out)
            wait_for(lambda: len(out) > count + 5, 10.0, what="outputs after the refusal")
            assert out[-1] == DRIVE  # the last good value holds, the FMU is well
            text = node.output()
            assert ("variable 'gear' is an Enumeration; 99 is not one of its items 1 (Reverse), "
                    "2 (Neutral), 3 (Drive); the last good value holds") in text
            assert "[ERROR]" not in text and node.process.poll() is None
        finally:
            sub.unregister()
            pub.unregister()


@pytest.mark.parametrize("version", [2, 3])
def test_an_fmu_in_its_error_state_ends_the_node_once(ros_master, version):
    # before: "[ERROR] ... failed with status error" every second, forever, nothing published
    with Node(ros_master, rosrun(f"_fmu_path:={SELECTOR[version]}", "_fail_at:=0.3",
                                 f"__name:=failing{version}")) as node:
        assert node.wait(30.0) == 1, node.output()
        text = node.output()
        fatal = [line for line in text.splitlines() if "[FATAL]" in line]
        assert len(fatal) == 1, text
        assert re.search(r"fmi[23]DoStep failed with status error in .*Selector.fmu: fail_at = "
                         r"0.3 s reached: the model fails here on purpose; the FMU is in its "
                         r"error state, so the node ends", fatal[0]), text
        assert "[ERROR]" not in text and "Traceback" not in text
        # a failure of the model, not of a parameter: _fail_at stays as given
        assert "taken off the master" not in fatal[0]
        assert rospy.get_param(f"/failing{version}/fail_at") == 0.3
    rospy.delete_param(f"/failing{version}")


@pytest.mark.parametrize("version", [2, 3])
def test_a_failed_step_in_a_system_names_its_component(version):
    # two components of one FMU file: the path alone would not say which failed
    description = read_system({"components": {
        "a": {"fmu": SELECTOR[version]}, "b": {"fmu": SELECTOR[version],
                                                 "parameters": {"fail_at": "5e-2"}}},
        "connections": ["a.gear_out -> b.gear", "a.y -> b.x"]}, "~system")
    with FMISystem(description) as system:
        system.exit_initialization_mode(T0)
        with pytest.raises(FMIAdapterError, match=r"component 'b': fmi[23]DoStep failed with "
                                                  r"status error in .*Selector.fmu: fail_at = "
                                                  r"0.05 s reached"):
            system.do_steps_until(at(1.0))
