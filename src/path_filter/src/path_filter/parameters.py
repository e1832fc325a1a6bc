"""The Path Filter's parameters: one home for their names, defaults, units
and allowed ranges.

Names, defaults (``start``), units and descriptions come from the FMU's
``modelDescription.xml`` (the FMU's contract, which the C model must honour
anyway). FMI 2 can state only closed bounds, so the allowed ranges, most of
them open (``> 0``), live in :data:`RANGES` here; the C model's own checks
(``model_exit_initialization``) are held equal to them by the tests.

Everything else reads from here: the Python reference's defaults
(``PathFilterParams``), the node's parameter specs, the dynamic_reconfigure
``.cfg`` (at build time, which loads this file by path: so this module
imports nothing but the standard library), and the tests that tie
``config/devkit.yaml`` and the README to it.
"""
from __future__ import annotations

import math
import pathlib
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass

# The allowed range of each Real parameter: (low, low open) or (low, low open,
# high, high open); None: any finite number. The Integer parameter `estimator`
# takes one of ESTIMATORS instead. The rules that join two parameters are
# CROSS_RULE (|x_c| > trail_c) and TRAIL_RULE (estimator 1 needs trail_c > 0).
Range = tuple[float, bool] | tuple[float, bool, float, bool]
RANGES: dict[str, Range | None] = {
    "x_c": None,
    "y_c": None,
    "r_c": (0.0, True),
    "trail_c": (0.0, False),
    "w_max": (0.0, True),
    "T_phi": (0.0, True),
    "T_w": (0.0, True),
    "phi_hat_init": None,
    "w_hat_init": None,
    "h_int": (0.0, True),
    "v_eps": (0.0, False),
    "estimator": (0.0, False, 1.0, False),
    "mass": (0.0, True),
    "T_max": (0.0, True),
    "torque_share": (0.0, True, 1.0, False),
    "r_w": (0.0, True),
    "gauge": (0.0, True),
    "k_z": (0.0, False),
    "lead_angle": (0.0, True, math.pi / 2.0, True),
    "flip_curvature": (0.0, False),
    "T_yaw": (0.0, False),
}
CROSS_RULE = ("x_c", "|x_c| must exceed trail_c", "a caster on the driven axle cannot represent w")

# The estimators (the Integer parameter `estimator`), by the name the node takes.
PAPER, MEASURED = 0, 1
ESTIMATORS: dict[str, int] = {"paper": PAPER, "measured": MEASURED}
ESTIMATOR_RULE = ("it must be 0 (the paper's first-order lags) or 1 (the caster kinematics "
                  "driven by v_meas, w_meas)")
TRAIL_RULE = ("trail_c", "estimator 1 needs trail_c > 0 m",
              "the caster kinematics divide by the trail")

# Which parameters each estimator uses; the others are ignored by it.
PAPER_ONLY = ("T_phi", "T_w", "w_hat_init")
FEEDBACK_ONLY = ("mass", "T_max", "torque_share", "r_w", "gauge", "k_z", "lead_angle",
                 "flip_curvature", "T_yaw")

# The tuning constants that dynamic_reconfigure may change while the node runs
# (a change restarts the filter); the others are set once at start.
TUNING = ("w_max", "T_phi", "T_w", "x_c", "y_c", "r_c", "trail_c", "mass", "torque_share",
          "lead_angle", "flip_curvature", "T_yaw")

# What a tuning study varies, per filter (paper §3.1 and §6: the paper's four
# constants; the feedback filter's own): names of PARAMETERS, whose ranges hold.
STUDY_TUNING: dict[str, tuple[str, ...]] = {
    "paper": ("w_max", "T_phi", "T_w", "trail_c"),
    "feedback": ("w_max", "trail_c", "torque_share", "lead_angle", "flip_curvature", "T_yaw"),
}

SOURCE_MODEL_DESCRIPTION = (pathlib.Path(__file__).resolve().parents[2]
                            / "fmu" / "modelDescription.xml")
# The feedback filter's settings beyond the FMU's defaults (estimator 1 with a
# trail and its rolling rate for eq. 12): one home, read by the node's launch
# (rosparam load) and by as_sim's MiL runs (feedback_settings()).
FEEDBACK_YAML = SOURCE_MODEL_DESCRIPTION.parents[1] / "config" / "feedback.yaml"


class PathFilterError(ValueError):
    """An invalid Path Filter parameter; the message names it and its allowed range."""


@dataclass(frozen=True)
class FilterParameter:
    """One parameter of PathFilter.fmu, as its modelDescription states it.

    Args:
        name: the FMU variable's name (also the ROS parameter's, ``~name``).
        default: its start value.
        unit: its unit ("" for none).
        description: the modelDescription's description.
        low: the lower bound, or None for any finite number.
        low_open: the bound itself is excluded (``> low``).
        high: the upper bound, or None for none.
        high_open: the upper bound itself is excluded (``< high``).
        kind: float for a Real, int for an Integer (`estimator`).
    """

    name: str
    default: float
    unit: str
    description: str
    low: float | None
    low_open: bool
    high: float | None = None
    high_open: bool = False
    kind: type = float

    def allowed(self) -> str:
        """The rule in words, as the C model logs it ("it must be > 0 m")."""
        if self.kind is int:
            return ESTIMATOR_RULE
        if self.low is None:
            return "it must be a finite number"
        unit = f" {self.unit}" if self.unit else ""
        if self.high is not None:
            return (f"it must be in {'(' if self.low_open else '['}{self.low:g}, {self.high:g}"
                    f"{')' if self.high_open else ']'}{unit}")
        return f"it must be {'>' if self.low_open else '>='} {self.low:g}{unit}"

    def accepts(self, value: float) -> bool:
        """Whether `value` alone keeps this parameter's rule (NaN and infinities never)."""
        if isinstance(value, bool) or not math.isfinite(value):
            return False
        if self.kind is int:
            return value in ESTIMATORS.values()
        if self.low is not None and not (value > self.low if self.low_open else value >= self.low):
            return False
        if self.high is not None and not (value < self.high if self.high_open
                                          else value <= self.high):
            return False
        return True


def _read_model_description() -> bytes:
    """modelDescription.xml from the source tree, else from the built FMU
    (an install space has the FMU but not the sources)."""
    if SOURCE_MODEL_DESCRIPTION.is_file():
        return SOURCE_MODEL_DESCRIPTION.read_bytes()
    from .paths import default_fmu_path
    with zipfile.ZipFile(default_fmu_path()) as fmu:
        return fmu.read("modelDescription.xml")


def parse_parameters(xml_text: bytes | str) -> tuple[FilterParameter, ...]:
    """The parameters (causality="parameter") of a PathFilter modelDescription, in its order.

    Raises:
        PathFilterError: a parameter without a Real (or, for `estimator`,
            Integer) start value, or one that has no entry in RANGES (or an
            entry of RANGES that is no parameter).
    """
    root = ET.fromstring(xml_text)
    found = []
    for var in root.iter("ScalarVariable"):
        if var.get("causality") != "parameter":
            continue
        name = var.get("name", "")
        kind = int if name == "estimator" else float
        value = var.find("Integer" if kind is int else "Real")
        if value is None or value.get("start") is None:
            raise PathFilterError(f"modelDescription.xml: parameter {name} has no "
                                  f"{'Integer' if kind is int else 'Real'} start value")
        if name not in RANGES:
            raise PathFilterError(f"modelDescription.xml: parameter {name} has no range in "
                                  "path_filter.parameters.RANGES")
        bound = RANGES[name]
        low: float | None = None if bound is None else bound[0]
        low_open = False if bound is None else bound[1]
        high: float | None = bound[2] if bound is not None and len(bound) == 4 else None
        high_open = bool(bound[3]) if bound is not None and len(bound) == 4 else False
        found.append(FilterParameter(name, kind(value.get("start", "nan")), value.get("unit", ""),
                                     var.get("description", ""), low, low_open, high, high_open,
                                     kind))
    missing = set(RANGES) - {p.name for p in found}
    if missing:
        raise PathFilterError(f"modelDescription.xml lacks the parameters {sorted(missing)} "
                              "that path_filter.parameters.RANGES names")
    return tuple(found)


PARAMETERS: tuple[FilterParameter, ...] = parse_parameters(_read_model_description())
BY_NAME: dict[str, FilterParameter] = {p.name: p for p in PARAMETERS}


def defaults() -> dict[str, float]:
    """Every parameter's default (the FMU's start value), by name."""
    return {p.name: p.default for p in PARAMETERS}


def estimator_code(value: object) -> int:
    """The FMU's `estimator` Integer for a name of ESTIMATORS or the Integer itself.

    Raises:
        PathFilterError: anything else, naming what is allowed.
    """
    if isinstance(value, str) and value.strip().lower() in ESTIMATORS:
        return ESTIMATORS[value.strip().lower()]
    if not isinstance(value, bool) and isinstance(value, (int, float)) and value in (0, 1):
        return int(value)
    raise PathFilterError(f"estimator = {value!r} is invalid: it must be one of "
                          f"{', '.join(repr(k) for k in ESTIMATORS)} (or 0, 1)")


def feedback_settings(path: str | pathlib.Path | None = None) -> dict[str, float]:
    """The feedback filter's parameters beyond the defaults, from config/feedback.yaml.

    Args:
        path: another rosparam YAML of the same form (default: FEEDBACK_YAML).

    Raises:
        PathFilterError: the file cannot be read, is no mapping, or names a
            parameter or value that the rules refuse (the message names the file).
    """
    import yaml
    path = pathlib.Path(path) if path is not None else FEEDBACK_YAML
    if path == FEEDBACK_YAML and not path.is_file():
        from .paths import installed_config
        try:
            path = pathlib.Path(installed_config("feedback.yaml"))
        except FileNotFoundError as error:
            raise PathFilterError(str(error)) from None
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as error:
        raise PathFilterError(f"cannot read the filter settings {path}: {error}") from None
    if not isinstance(data, dict):
        raise PathFilterError(f"{path}: expected a mapping of parameter names to values")
    values: dict[str, float] = {}
    for name, value in data.items():
        if name == "estimator":
            values[name] = estimator_code(value)
        elif isinstance(value, bool) or not isinstance(value, (int, float)):
            raise PathFilterError(f"{path}: parameter {name} = {value!r} is not a number")
        else:
            values[name] = float(value)
    try:
        check({**defaults(), **values})
    except PathFilterError as error:
        raise PathFilterError(f"{path}: {error}") from None
    return values


def check(values: Mapping[str, float]) -> None:
    """Check a full or partial set of parameter values against the rules.

    Args:
        values: parameter values by name; the cross rule is checked when both
            x_c and trail_c are given.

    Raises:
        PathFilterError: for the first rule broken, naming the parameter, its
            value and the rule (the C model's wording).
    """
    for name, value in values.items():
        spec = BY_NAME.get(name)
        if spec is None:
            raise PathFilterError(f"unknown Path Filter parameter {name!r}; "
                                  f"the parameters are {', '.join(BY_NAME)}")
        if not spec.accepts(value):
            raise PathFilterError(f"parameter {name} = {value:g} is invalid: {spec.allowed()}")
    if "x_c" in values and "trail_c" in values and not abs(values["x_c"]) > values["trail_c"]:
        name, rule, why = CROSS_RULE
        raise PathFilterError(f"parameter {name} = {values[name]:g} is invalid: {rule} "
                              f"= {values['trail_c']:g} ({why})")
    if values.get("estimator") == MEASURED and "trail_c" in values and not values["trail_c"] > 0.0:
        name, rule, why = TRAIL_RULE
        raise PathFilterError(f"parameter {name} = {values[name]:g} is invalid: {rule} ({why})")
