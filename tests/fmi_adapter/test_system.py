"""FMISystem and its descriptions (SSD and the mapping form) with the test
FMUs of fmi_adapter: connections in feedthrough order, multi-rate lockstep,
the errors that name what is wrong, and no crash after a close."""
from __future__ import annotations

import shutil
import textwrap

import pytest

from conftest import built_fmu
from fmi_adapter import AdapterStateError, FMIAdapter, FMIAdapterError, VariableUsageError
from fmi_adapter.system import FMISystem
from fmi_adapter.system_description import (
    SystemDescriptionError,
    from_mapping,
    read_ssd,
    read_system,
    resolve_source,
)

DELAY2 = built_fmu("fmi_adapter", "fmus/fmi2/TransportDelay.fmu")
DELAY3 = built_fmu("fmi_adapter", "fmus/fmi3/TransportDelay.fmu")
PENDULUM2 = built_fmu("fmi_adapter", "fmus/fmi2/DampedPendulum.fmu")


def system(components: dict, connections=(), **extra) -> FMISystem:
    data = {"components": components, "connections": list(connections), **extra}
    return FMISystem(from_mapping(data, origin="test"), interpolate_input=False)


def chain(d1: float = 0.0, d2: float = 0.0) -> FMISystem:
    return system({"a": {"fmu": DELAY2, "parameters": {"d": d1}},
                   "b": {"fmu": DELAY3, "parameters": {"d": d2}}}, ["a.y -> b.x"])


def test_a_chain_with_feedthrough_passes_a_value_within_the_same_step():
    # delay 0 is y = x at once (feedthrough): a's output at t reaches b at t
    with chain() as s:
        s.exit_initialization_mode(1.0)
        set_x = s.input_setter("a.x")
        read = s.output_reader("a.y", "b.y")
        set_x(1.0, 2.5)
        s.do_steps_until(1.0)
        assert read() == (2.5, 2.5)
        set_x(1.01, -1.0)
        s.do_steps_until(1.01)
        assert read() == (-1.0, -1.0)
        assert s.free_inputs == [("a", "x"), ("a", "bypass"), ("b", "bypass")]
        assert s.free_outputs == [("a", "steps"), ("b", "y"), ("b", "steps")]


def test_delays_add_up_through_a_connection():
    # y_b(t) = x(t - 0.3 - 0.2): a step in x at 0.1 s shows at b at 0.6 s
    with chain(0.3, 0.2) as s:
        s.exit_initialization_mode(0.0)
        set_x = s.input_setter("a.x")
        read = s.output_reader("b.y")
        set_x(0.1, 1.0)
        s.do_steps_until(0.599)
        assert read()[0] == pytest.approx(0.0, abs=1e-9)
        s.do_steps_until(0.602)
        assert read()[0] == pytest.approx(1.0, abs=1e-9)
        assert s.get_simulation_time().to_nsec() == 602_000_000


def test_a_loop_through_an_output_without_feedthrough_is_no_algebraic_loop():
    # pendulum.theta comes from its state: delay.y -> pendulum.tau -> (state) -> theta -> delay.x
    with system({"pendulum": {"fmu": PENDULUM2}, "delay": {"fmu": DELAY2,
                                                           "parameters": {"d": 0.0}}},
                ["pendulum.theta -> delay.x", "delay.y -> pendulum.tau"]) as s:
        s.exit_initialization_mode(0.0)
        s.do_steps_until(0.5)
        theta, y = s.output_reader("pendulum.theta", "delay.y")()
        assert y == theta != 0.5     # tau = theta fed back: it swung differently
    with FMIAdapter(PENDULUM2, 0.01) as alone:
        alone.exit_initialization_mode(0.0)
        alone.do_steps_until(0.5)
        assert alone.get_output_value("theta") != theta


def test_an_algebraic_loop_is_refused_naming_its_connections():
    with pytest.raises(SystemDescriptionError, match=r"algebraic loop: .*a\.y -> b\.x.*b\.y -> "
                                                     r"a\.x|algebraic loop: .*b\.y -> a\.x.*a\.y"
                                                     r" -> b\.x"):
        system({"a": {"fmu": DELAY2}, "b": {"fmu": DELAY2}}, ["a.y -> b.x", "b.y -> a.x"])


def test_a_slower_component_steps_at_its_own_points_and_holds_in_between():
    with system({"fast": {"fmu": DELAY2, "parameters": {"d": 0.0}},
                 "slow": {"fmu": DELAY2, "step_size": 0.01}},
                ["fast.y -> slow.x"], step_size=0.001) as s:
        s.exit_initialization_mode(0.0)
        s.do_steps_until(0.1)
        steps = s.output_reader("fast.steps", "slow.steps")()
        assert steps == (100, 10)


def test_a_step_that_is_not_a_multiple_of_the_master_step_is_refused():
    with pytest.raises(SystemDescriptionError, match=r"component 'slow' steps by 0\.0015 s, which "
                                                     r"is not a whole multiple of the master step "
                                                     r"0\.001 s"):
        system({"fast": {"fmu": DELAY2}, "slow": {"fmu": DELAY2, "step_size": 0.0015}},
               step_size=0.001)


@pytest.mark.parametrize("connection,words", [
    ("a.yy -> b.x", r"component 'a' \(.*TransportDelay.fmu\) has no variable 'yy'; did you mean y"),
    ("aa.y -> b.x", r"no component 'aa'; did you mean a"),
    ("a.y -> b.y", r"b\.y is an output: an output connected to an output"),
    ("a.x -> b.x", r"a\.x is not an output \(its causality is input\)"),
    ("a.steps -> b.x", r"type mismatch: a\.steps is an Integer, b\.x is a Real"),
    ("a.y -> b.d", r"b\.d is not an input \(its causality is parameter\)"),
])
def test_a_connection_that_does_not_fit_the_fmus_is_refused_naming_it(connection, words):
    with pytest.raises(SystemDescriptionError, match=words):
        system({"a": {"fmu": DELAY2}, "b": {"fmu": DELAY2}}, [connection])


def test_an_input_connected_twice_is_refused():
    with pytest.raises(SystemDescriptionError, match=r"input c\.x is connected twice: from a\.y "
                                                     r"and from b\.y"):
        system({"a": {"fmu": DELAY2}, "b": {"fmu": DELAY2}, "c": {"fmu": DELAY2}},
               ["a.y -> c.x", "b.y -> c.x"])


def test_parameters_unknown_or_bad_are_refused_naming_component_and_variable():
    with pytest.raises(SystemDescriptionError, match=r"component 'a' parameter 'dd': .* has no "
                                                     r"such variable; did you mean d"):
        system({"a": {"fmu": DELAY2, "parameters": {"dd": 1.0}}})
    with pytest.raises(SystemDescriptionError, match=r"component 'a' parameter 'd': .*'abc'"):
        system({"a": {"fmu": DELAY2, "parameters": {"d": "abc"}}})


def test_a_parameter_the_fmu_refuses_at_initialisation_names_the_component():
    with system({"plant": {"fmu": PENDULUM2, "parameters": {"l": -1.0}}}) as s, \
            pytest.raises(FMIAdapterError, match="component 'plant'"):
        s.exit_initialization_mode(0.0)


def test_a_connected_input_takes_no_samples():
    with chain() as s:
        s.exit_initialization_mode(0.0)
        with pytest.raises(VariableUsageError, match="b.x is driven by a connection"):
            s.input_setter("b.x")
        with pytest.raises(VariableUsageError, match="driven by a connection"):
            s.set_input_value("b.x", 0.0, 1.0)


def test_stepping_semantics_max_steps_backwards_and_after_close():
    s = chain()
    s.exit_initialization_mode(2.0)
    assert s.do_steps_until(2.5, max_steps=100) is False
    assert s.get_fmu_time() == pytest.approx(0.1)
    assert s.do_steps_until(2.5) is True
    with pytest.raises(FMIAdapterError, match="before the system's time"):
        s.do_steps_until(2.0)
    s.components["a"].close()  # a component closed behind the system's back: refused, no crash
    with pytest.raises(AdapterStateError, match="component 'a' .* was closed"):
        s.do_steps_until(3.0)
    s.close()
    s.close()
    with pytest.raises(AdapterStateError, match="closed FMISystem"):
        s.do_steps_until(3.0)


def test_the_stop_time_ends_the_system_when_honoured():
    d = from_mapping({"components": {"a": {"fmu": DELAY2}}}, origin="test")
    with FMISystem(d, honour_stop_time=True) as s:
        s.exit_initialization_mode(0.0)
        assert s.do_steps_until(20.0) is True
        assert s.reached_stop_time
        assert s.get_fmu_time() == pytest.approx(10.0)


# ------------------------------------------------------------ descriptions
SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="Chain"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="Chain">
    <ssd:Connectors>
      <ssd:Connector name="u" kind="input"><ssc:Real/></ssd:Connector>
    </ssd:Connectors>
    <ssd:Elements>
      <ssd:Component name="a" source="fmus/TransportDelay.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="input"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="a">
                <ssv:Parameters>
                  <ssv:Parameter name="d"><ssv:Real value="0.25"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="b" source="fmus/TransportDelay.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
        <ssd:Annotations>
          <ssc:Annotation type="org.ros.fmi_adapter">
            <fa:Step xmlns:fa="http://wiki.ros.org/fmi_adapter" size="0.002"/>
          </ssc:Annotation>
        </ssd:Annotations>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startConnector="u" endElement="a" endConnector="x"/>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="x"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"""

MAPPING = """
name: Chain
components:
  a: {fmu: fmus/TransportDelay.fmu, parameters: {d: 0.25}}
  b: {fmu: fmus/TransportDelay.fmu, step_size: 0.002}
connections:
  - a.y -> b.x
connectors:
  u: a.x
"""


@pytest.fixture
def files(tmp_path):
    (tmp_path / "fmus").mkdir()
    shutil.copy(DELAY2, tmp_path / "fmus" / "TransportDelay.fmu")
    (tmp_path / "chain.ssd").write_text(SSD)
    (tmp_path / "chain.yaml").write_text(MAPPING)
    return tmp_path


def test_the_ssd_and_the_yaml_describe_the_same_system(files):
    ssd = read_system(str(files / "chain.ssd"))
    yaml_form = read_system(str(files / "chain.yaml"))
    assert ssd.components == yaml_form.components
    assert ssd.connections == yaml_form.connections
    assert [(c.name, c.component, c.variable) for c in ssd.connectors] == [("u", "a", "x")]
    assert ssd.connectors[0].kind == "input" and yaml_form.connectors[0].kind is None
    assert ssd.components[0].path == str(files / "fmus" / "TransportDelay.fmu")
    with FMISystem(ssd) as s:
        assert s.get_step_size().to_sec() == 0.001
        s.exit_initialization_mode(0.0)
        s.do_steps_until(0.01)
        assert s.output_reader("a.steps", "b.steps")() == (10, 5)
        assert s.get_value("a.d") == 0.25


def test_an_ssd_that_fails_the_schema_is_refused_naming_the_file(files):
    bad = files / "bad.ssd"
    bad.write_text(SSD.replace('startConnector="y"', 'startConnectr="y"'))
    with pytest.raises(SystemDescriptionError, match=r"bad\.ssd: Failed to validate"):
        read_ssd(str(bad))
    with pytest.raises(SystemDescriptionError, match=r"not found: .*missing\.ssd"):
        read_ssd(str(files / "missing.ssd"))
    (files / "junk.ssd").write_text("<not xml")
    with pytest.raises(SystemDescriptionError, match=r"junk\.ssd: cannot be read as an SSD"):
        read_ssd(str(files / "junk.ssd"))


@pytest.mark.parametrize("element, allowed", [
    ('<ssv:Real value="abc"/>', "a number"), ('<ssv:Integer value="1.5"/>', "a whole number"),
    ('<ssv:Boolean value="maybe"/>', "true, false, 1 or 0")])
def test_an_ssd_parameter_value_its_type_cannot_hold_is_refused_naming_it(files, element,
                                                                          allowed):
    # the schema lets such SSV values through inside an SSD: a ValueError traceback before
    bad = files / "bad.ssd"
    bad.write_text(SSD.replace('<ssv:Real value="0.25"/>', element))
    with pytest.raises(SystemDescriptionError,
                       match=rf"bad\.ssd: component 'a' parameter 'd': ssv:\w+ value .* is "
                             rf"invalid: it must be {allowed}"):
        read_ssd(str(bad))


@pytest.mark.parametrize("old, new, words", [
    ('<ssd:Connector name="y" kind="output"><ssc:Real/>',
     '<ssd:Connector name="y" kind="input"><ssc:Real/>',
     r"component 'a' connector 'y' is declared input but a\.y is an output"),
    ('<ssd:Connector name="y" kind="output"><ssc:Real/>',
     '<ssd:Connector name="y" kind="output"><ssc:Integer/>',
     r"component 'a' connector 'y' is declared Integer but a\.y is Real"),
    ('<ssd:Connector name="y" kind="output"><ssc:Real/>',
     '<ssd:Connector name="yy" kind="output"><ssc:Real/>',
     r"component 'a' connector 'yy': .*TransportDelay\.fmu has no variable 'yy'; did you mean y"),
])
def test_a_component_connector_the_fmu_contradicts_is_refused(files, old, new, words):
    # the SSD's declarations of a component's connectors were never compared
    # with its FMU: a system that said y is an Integer input ran as if right
    bad = files / "bad.ssd"
    assert old in SSD
    bad.write_text(SSD.replace(old, new))
    with pytest.raises(SystemDescriptionError, match=words):
        FMISystem(read_ssd(str(bad)))


@pytest.mark.parametrize("experiment, words", [
    ('startTime="20" stopTime="13"', r"startTime = '20' is invalid: it must be a number before "
                                     r"stopTime = '13'"),
    ('startTime="13" stopTime="13"', r"startTime = '13' is invalid"),
    ('startTime="NaN"', r"startTime = 'NaN' is invalid: it must be a number"),
])
def test_a_default_experiment_that_starts_at_or_after_its_stop_is_refused(files, experiment,
                                                                          words):
    bad = files / "bad.ssd"
    bad.write_text(SSD.replace("</ssd:System>\n", f"</ssd:System>\n  <ssd:DefaultExperiment "
                                                   f"{experiment}/>\n"))
    with pytest.raises(SystemDescriptionError, match=rf"bad\.ssd: DefaultExperiment {words}"):
        read_ssd(str(bad))
    ok = files / "ok.ssd"
    ok.write_text(SSD.replace("</ssd:System>\n", '</ssd:System>\n  <ssd:DefaultExperiment '
                                                  'startTime="0" stopTime="13"/>\n'))
    assert read_ssd(str(ok)).stop_time == 13.0


def test_a_system_connector_of_the_wrong_kind_is_refused(files):
    wrong = files / "wrong.ssd"
    wrong.write_text(SSD.replace('name="u" kind="input"', 'name="u" kind="output"'))
    with pytest.raises(SystemDescriptionError, match="system connector 'u' is declared output "
                                                     "but a.x is an input"):
        FMISystem(read_ssd(str(wrong)))


@pytest.mark.parametrize("data,words", [
    ({}, "components: required"),
    ({"components": {"a": {"fmu": "x.fmu"}}, "conections": []},
     "unknown key 'conections'; did you mean connections"),
    ({"components": {"a": {"fmu": "x.fmu", "paramters": {}}}},
     "components/a: unknown key 'paramters'; did you mean parameters"),
    ({"components": {"a": {}}}, "components/a/fmu: required"),
    ({"components": {"a": {"fmu": "x.fmu", "step_size": -1}}},
     r"components/a/step_size = -1 is invalid: it must be a number of seconds > 0"),
    ({"components": {"a": {"fmu": "x.fmu"}}, "connections": ["a.y b.x"]},
     r"connections\[0\]: 'a.y b.x' is not '<component>.<output> -> <component>.<input>'"),
    ({"components": {"a": {"fmu": "x.fmu"}}, "connections": ["a.y -> c.x"]},
     r"no component 'c' \(the components are a\)"),
    ({"components": {"a.b": {"fmu": "x.fmu"}}}, "component name 'a.b' is invalid"),
    ({"components": {"a": {"fmu": "package://no_such_package/X.fmu"}}},
     "not in the share folder of package 'no_such_package'"),
    ({"components": {"a": {"fmu": "http://example.com/X.fmu"}}}, "not http://"),
])
def test_a_bad_mapping_is_refused_naming_the_key(data, words):
    with pytest.raises(SystemDescriptionError, match=words):
        from_mapping(data, origin="/node/system")


def test_a_missing_fmu_names_the_component(tmp_path):
    d = from_mapping({"components": {"plant": {"fmu": str(tmp_path / "none.fmu")}}}, "test")
    with pytest.raises(FMIAdapterError, match=r"test: component 'plant': FMU file not found"):
        FMISystem(d)


def test_sources_resolve_relative_absolute_file_and_package(tmp_path):
    assert resolve_source("a/b.fmu", "/base") == "/base/a/b.fmu"
    assert resolve_source("/x/y.fmu", "/base") == "/x/y.fmu"
    assert resolve_source("file:///x/y%20z.fmu", "/base") == "/x/y z.fmu"
    assert resolve_source("package://pkg/p/X.fmu", "/base",
                          find=lambda pkg, rel: f"/ws/share/{pkg}/{rel}") == "/ws/share/pkg/p/X.fmu"


def test_read_system_refuses_what_it_cannot_read(tmp_path):
    with pytest.raises(SystemDescriptionError, match="must be an .ssd, .ssp or .yaml file"):
        read_system(str(tmp_path / "x.txt"))
    with pytest.raises(SystemDescriptionError, match="give the path of an .ssd"):
        read_system(42)
    (tmp_path / "broken.yaml").write_text(textwrap.dedent("""
        components: [unclosed
    """))
    with pytest.raises(SystemDescriptionError, match="broken.yaml is not valid YAML"):
        read_system(str(tmp_path / "broken.yaml"))
