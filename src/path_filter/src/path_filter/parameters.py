"""The Path Filter's 11 parameters: one home for their names, defaults, units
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

# The allowed range of each parameter: (bound, open). None: any finite number.
# The one rule that joins two parameters (|x_c| > trail_c) is CROSS_RULE.
RANGES: dict[str, tuple[float, bool] | None] = {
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
}
CROSS_RULE = ("x_c", "|x_c| must exceed trail_c", "a caster on the driven axle cannot represent w")

# The tuning constants that dynamic_reconfigure may change while the node runs
# (a change restarts the filter); the others are set once at start.
TUNING = ("w_max", "T_phi", "T_w", "x_c", "y_c", "r_c", "trail_c")

SOURCE_MODEL_DESCRIPTION = (pathlib.Path(__file__).resolve().parents[2]
                            / "fmu" / "modelDescription.xml")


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
    """

    name: str
    default: float
    unit: str
    description: str
    low: float | None
    low_open: bool

    def allowed(self) -> str:
        """The rule in words, as the C model logs it ("it must be > 0 m")."""
        if self.low is None:
            return "it must be a finite number"
        unit = f" {self.unit}" if self.unit else ""
        return f"it must be {'>' if self.low_open else '>='} {self.low:g}{unit}"

    def accepts(self, value: float) -> bool:
        """Whether `value` alone keeps this parameter's rule (NaN and infinities never)."""
        if not math.isfinite(value):
            return False
        if self.low is None:
            return True
        return value > self.low if self.low_open else value >= self.low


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
        PathFilterError: a parameter without a Real start value, or one that
            has no entry in RANGES (or an entry of RANGES that is no parameter).
    """
    root = ET.fromstring(xml_text)
    found = []
    for var in root.iter("ScalarVariable"):
        if var.get("causality") != "parameter":
            continue
        name = var.get("name", "")
        real = var.find("Real")
        if real is None or real.get("start") is None:
            raise PathFilterError(f"modelDescription.xml: parameter {name} has no Real start value")
        if name not in RANGES:
            raise PathFilterError(f"modelDescription.xml: parameter {name} has no range in "
                                  "path_filter.parameters.RANGES")
        bound = RANGES[name]
        found.append(FilterParameter(name, float(real.get("start", "nan")), real.get("unit", ""),
                                     var.get("description", ""),
                                     None if bound is None else bound[0],
                                     False if bound is None else bound[1]))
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
