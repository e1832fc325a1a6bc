"""One home per fact: the Path Filter's parameters are defined by the FMU's
modelDescription.xml (names, defaults, units) and path_filter.parameters
(allowed ranges); every other place that states them must agree."""
from __future__ import annotations

import math
import re

import pytest
import yaml

from conftest import ROOT, built_fmu
from fmi_adapter import FMIAdapter, FMUCallError
from path_filter import PathFilterError, PathFilterParams
from path_filter.parameters import (
    BY_NAME,
    FEEDBACK_ONLY,
    PAPER_ONLY,
    PARAMETERS,
    RANGES,
    STUDY_TUNING,
    TUNING,
    check,
    feedback_settings,
    parse_parameters,
)
from path_filter.runner import ESTIMATOR_PARAM, NODE_PARAMS

FMU = built_fmu("path_filter", "PathFilter.fmu")
PAPER_NAMES = ["x_c", "y_c", "r_c", "trail_c", "w_max", "T_phi", "T_w", "phi_hat_init",
               "w_hat_init", "h_int", "v_eps"]
FEEDBACK_NAMES = ["estimator", "mass", "T_max", "torque_share", "r_w", "gauge", "k_z",
                  "lead_angle", "flip_curvature", "T_yaw"]
NAMES = PAPER_NAMES + FEEDBACK_NAMES
# the DevKit's values, design note §5 (which the FMU's start values are)
DEVKIT = {"x_c": 0.40, "y_c": -0.25, "r_c": 0.05, "trail_c": 0.0, "w_max": 100.0,
          "T_phi": 0.01, "T_w": 0.01, "phi_hat_init": 0.0, "w_hat_init": 0.0, "h_int": 0.001,
          "v_eps": 1e-6}
# the feedback filter's defaults: the DevKit's vehicle at its heaviest load
# (design note §5: 250 kg, T_max 8 N m, r_w 0.1 m, gauge 0.4 m, k_z 0.3 m) and
# the tuning that holds the targets of issue 10 at 150-250 kg
FEEDBACK = {"estimator": 0, "mass": 250.0, "T_max": 8.0, "torque_share": 0.4, "r_w": 0.1,
            "gauge": 0.4, "k_z": 0.3, "lead_angle": 0.5, "flip_curvature": 0.04, "T_yaw": 0.5}


def test_the_model_description_gives_the_parameters_with_units():
    assert [p.name for p in PARAMETERS] == NAMES
    assert {p.name: p.default for p in PARAMETERS} == DEVKIT | FEEDBACK
    units = {p.name: p.unit for p in PARAMETERS}
    assert units == {"x_c": "m", "y_c": "m", "r_c": "m", "trail_c": "m", "w_max": "rad/s",
                     "T_phi": "s", "T_w": "s", "phi_hat_init": "rad", "w_hat_init": "rad/s",
                     "h_int": "s", "v_eps": "m/s", "estimator": "", "mass": "kg",
                     "T_max": "N m", "torque_share": "", "r_w": "m", "gauge": "m", "k_z": "m",
                     "lead_angle": "rad", "flip_curvature": "rad/m", "T_yaw": "s"}
    assert all(p.description for p in PARAMETERS)
    assert BY_NAME["estimator"].kind is int and type(BY_NAME["estimator"].default) is int


def test_a_model_description_out_of_step_with_the_ranges_is_refused():
    text = (ROOT / "src/path_filter/fmu/modelDescription.xml").read_text()
    with pytest.raises(PathFilterError, match="lacks the parameters .'v_eps'."):
        parse_parameters(_drop(text, "v_eps"))
    with pytest.raises(PathFilterError, match="parameter v_epsilon has no range"):
        parse_parameters(text.replace('name="v_eps"', 'name="v_epsilon"'))


def _drop(text: str, name: str) -> str:
    """The model description without the ScalarVariable `name`."""
    return re.sub(r'<!-- \d+ --><ScalarVariable name="' + name + r'".*?</ScalarVariable>', "",
                  text, flags=re.S)


def test_the_reference_has_the_same_parameters_in_the_same_order_and_defaults():
    assert PathFilterParams.names() == NAMES
    assert PathFilterParams().as_dict() == DEVKIT | FEEDBACK


def test_the_built_fmu_starts_with_its_model_descriptions_start_values():
    with FMIAdapter(FMU) as a:
        assert a.get_parameter_names() == NAMES
        assert {name: a.get_value(name) for name in NAMES} == DEVKIT | FEEDBACK
        md = {v.name: v for v in a.model_description.modelVariables}
        assert {n: md[n].unit or "" for n in NAMES} == {p.name: p.unit for p in PARAMETERS}


def boundary_cases():
    for p in PARAMETERS:
        if p.kind is int:
            values = [-1, 0, 1, 2]
        elif p.low is None:
            values = [-1e3, 1e3]
        else:
            values = [p.low - 0.5, p.low, p.low + 1e-3]
            if p.high is not None:
                values += [p.high - 1e-3, p.high, p.high + 0.5]
        for value in values:
            yield p.name, value


@pytest.mark.parametrize("name, value", list(boundary_cases()))
def test_the_c_model_refuses_exactly_what_the_ranges_refuse(name, value):
    spec = BY_NAME[name]
    # the others such that no rule joining two parameters comes in: estimator 1
    # needs a trail; h_int is held to the time constants, and they to it
    trail = {"trail_c": 0.04} if name == "estimator" else \
        {"T_phi": 1.0, "T_w": 1.0} if name == "h_int" else \
        {"h_int": 1e-5} if name in ("T_phi", "T_w") else {}
    with FMIAdapter(FMU) as a:
        a.set_initial_value(name, value)
        for other, v in trail.items():
            a.set_initial_value(other, v)
        if spec.accepts(value):
            a.exit_initialization_mode(0.0)
            check({name: value, **trail})
        else:
            message = f"parameter {name} = {value:g} is invalid: {spec.allowed()}"
            with pytest.raises(FMUCallError) as error:
                a.exit_initialization_mode(0.0)
            assert message in str(error.value)
            with pytest.raises(PathFilterError) as error:
                check({name: value})
            assert str(error.value) == message


@pytest.mark.parametrize("x_c, trail_c", [(0.4, 0.4), (-0.3, 0.3), (0.0, 0.0), (0.2, 0.5),
                                          (0.4, 0.39), (-0.4, 0.1)])
def test_the_c_model_and_the_python_agree_on_the_cross_rule(x_c, trail_c):
    allowed = abs(x_c) > trail_c
    with FMIAdapter(FMU) as a:
        a.set_initial_value("x_c", x_c)
        a.set_initial_value("trail_c", trail_c)
        if allowed:
            a.exit_initialization_mode(0.0)
            check({"x_c": x_c, "trail_c": trail_c})
            return
        with pytest.raises(FMUCallError, match=r"\|x_c\| must exceed trail_c"):
            a.exit_initialization_mode(0.0)
    with pytest.raises(PathFilterError, match=rf"parameter x_c = {x_c:g} is invalid: \|x_c\|"):
        check({"x_c": x_c, "trail_c": trail_c})


@pytest.mark.parametrize("values, limit", [
    # estimator 0: a fifth of the faster lag (hand: min(0.01, 0.02) / 5 = 0.002 s)
    ({"T_phi": 0.01, "T_w": 0.02, "h_int": 0.002}, None),
    ({"T_phi": 0.01, "T_w": 0.02, "h_int": 0.0021}, "min(T_phi, T_w) / 5 = 0.002 s"),
    ({"T_phi": 0.5, "T_w": 0.005, "h_int": 0.0011}, "min(T_phi, T_w) / 5 = 0.001 s"),
    # estimator 1 ignores T_phi, T_w: a fifth of T_yaw (0.05 / 5 = 0.01 s), none at T_yaw 0
    ({"estimator": 1, "trail_c": 0.04, "T_phi": 1e-3, "T_yaw": 0.05, "h_int": 0.01}, None),
    ({"estimator": 1, "trail_c": 0.04, "T_yaw": 0.05, "h_int": 0.011}, "T_yaw / 5 = 0.01 s"),
    ({"estimator": 1, "trail_c": 0.04, "T_yaw": 0.0, "h_int": 0.1}, None),
])
def test_the_c_model_and_the_python_hold_h_int_to_the_time_constants(values, limit):
    full = {name: p.default for name, p in BY_NAME.items()} | values
    with FMIAdapter(FMU) as a:
        for name, value in values.items():
            a.set_initial_value(name, value)
        if limit is None:
            a.exit_initialization_mode(0.0)
            check(full)
            return
        message = (f"parameter h_int = {values['h_int']:g} is invalid: it must be <= {limit} "
                   "(at least 5 internal steps per time constant of ")
        with pytest.raises(FMUCallError) as error:
            a.exit_initialization_mode(0.0)
        assert message in str(error.value)
    with pytest.raises(PathFilterError) as raised:
        check(full)
    assert str(raised.value).startswith(message)
    with pytest.raises(PathFilterError, match="parameter h_int = "):
        PathFilterParams(**full).validate()   # the reference refuses it too


def test_every_rule_refuses_nan_and_infinity():
    for p in PARAMETERS:
        for bad in (math.nan, math.inf, -math.inf):
            assert not p.accepts(bad), (p.name, bad)


def test_the_reconfigure_cfg_reads_the_defaults_and_clamps_nothing():
    from path_filter.cfg import PathFilterConfig as cfg
    doubles = [q for q in cfg.config_description["parameters"] if q["type"] == "double"]
    assert [q["name"] for q in doubles] == list(TUNING)
    for q in doubles:
        p = BY_NAME[q["name"]]
        assert q["default"] == p.default
        # dynamic_reconfigure's server clamps into [min, max] before the node
        # sees a value: no bound at all, so that the node's check is the only one
        assert q["min"] == -math.inf and q["max"] == math.inf
        assert p.description in q["description"] and p.allowed() in q["description"]
    assert cfg.defaults["enabled"] is True


def test_the_devkit_yaml_states_the_model_descriptions_values():
    loaded = yaml.safe_load((ROOT / "src/path_filter/config/devkit.yaml").read_text())
    assert loaded == DEVKIT


def test_estimator_1_without_a_trail_is_refused_by_the_c_model_and_the_python():
    message = ("parameter trail_c = 0 is invalid: estimator 1 needs trail_c > 0 m (the caster "
               "kinematics divide by the trail)")
    with FMIAdapter(FMU) as a:
        a.set_initial_value("estimator", 1)
        with pytest.raises(FMUCallError) as error:
            a.exit_initialization_mode(0.0)
        assert message in str(error.value)
    with pytest.raises(PathFilterError) as error:
        check({"estimator": 1, "trail_c": 0.0})
    assert str(error.value) == message
    check({"estimator": 0, "trail_c": 0.0})
    with FMIAdapter(FMU) as a:  # with a trail it starts
        a.set_initial_value("estimator", 1)
        a.set_initial_value("trail_c", 0.04)
        a.exit_initialization_mode(0.0)


def test_the_feedback_settings_are_one_file_and_hold_the_rules(tmp_path):
    loaded = yaml.safe_load((ROOT / "src/path_filter/config/feedback.yaml").read_text())
    settings = feedback_settings()
    assert settings == {**loaded, "estimator": 1}
    assert loaded["estimator"] == "measured"
    assert set(loaded) <= set(NAMES)
    bad = tmp_path / "bad.yaml"
    bad.write_text("estimator: measured\ntrail_c: 0\n")
    with pytest.raises(PathFilterError, match=f"{bad}: parameter trail_c = 0 is invalid"):
        feedback_settings(bad)
    bad.write_text("estimator: kalman\n")
    with pytest.raises(PathFilterError, match="estimator = 'kalman' is invalid: it must be one "
                                              "of 'paper', 'measured'"):
        feedback_settings(bad)
    bad.write_text("w_max: fast\n")
    with pytest.raises(PathFilterError, match="parameter w_max = 'fast' is not a number"):
        feedback_settings(bad)
    with pytest.raises(PathFilterError, match="cannot read the filter settings"):
        feedback_settings(tmp_path / "missing.yaml")


def test_the_study_tunes_only_parameters_that_have_ranges():
    for names in STUDY_TUNING.values():
        assert set(names) <= set(NAMES) - {"estimator"}
    assert set(PAPER_ONLY) <= set(PAPER_NAMES) and set(FEEDBACK_ONLY) <= set(FEEDBACK_NAMES)


def readme_rows() -> dict[str, list[str]]:
    """path_filter_node's table in the package's README (generated by
    scripts/docs.py from the node's specs): name -> default, allowed, meaning."""
    text = (ROOT / "src/path_filter/README.md").read_text()
    section = text.split("<!-- params: path_filter.runner:", 1)[1].split("<!-- /params -->", 1)[0]
    rows = {}
    for line in section.splitlines():
        m = re.match(r"\| `~(\w+)` \| (.*)$", line)
        if m:
            rows[m.group(1)] = [cell.strip() for cell in re.split(r"(?<!\\)\|", m.group(2))]
    return rows


def test_the_readme_table_states_every_parameter_with_its_default_unit_and_range():
    rows = readme_rows()
    assert set(rows) == set(NAMES) | {spec.name for spec in NODE_PARAMS}
    for p in PARAMETERS:
        default, allowed = rows[p.name][:2]
        if p.name == "estimator":   # the node takes the estimators' names
            assert default == f"`{ESTIMATOR_PARAM.default}`"
            assert allowed == ESTIMATOR_PARAM.allowed()
            continue
        assert default == f"{p.default:g} {p.unit}".strip(), p.name
        if p.low is None:   # any finite number
            assert allowed.startswith("a number") and "in [" not in allowed, p.name
        else:               # the range in the words the C model logs
            assert "it must be " + allowed.removeprefix("a number ") == p.allowed(), p.name
    for spec in NODE_PARAMS:
        default, allowed = rows[spec.name][:2]
        if spec.kind is bool:
            assert default == ("true" if spec.default else "false"), spec.name
        elif spec.kind is float:
            assert default == f"{spec.default:g} {spec.unit}", spec.name
        assert allowed == spec.allowed(), spec.name
    assert set(RANGES) == set(NAMES)
