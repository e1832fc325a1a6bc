"""One model variable as the adapter sees it, and the conversion of a value
given from Python or a ROS parameter to that variable's type.

A value that the variable's type cannot hold is refused with a
VariableUsageError naming the variable, the value and what is allowed; it is
never rounded, wrapped or coerced (a Boolean set to 2.5, an Integer set to
"abc" or to 2**40, a Real set to a list all fail here, before any FMI call).
"""
from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from typing import Any

import numpy as np

from node_kit.params import from_text

from .errors import VariableUsageError
from .fmu_instance import BOOLEAN, INTEGER, REAL, FMUInstance, ValueType, value_type

_TRUE_WORDS = ("true", "1")
_FALSE_WORDS = ("false", "0")
_BOOLEAN_WORDS = "true or false (also 1 or 0, or the strings 'true'/'false')"


def _bound(text: Any, kind: str) -> float | int | None:
    """A min or max attribute as a number of `kind`, or None (absent or not a number)."""
    if text in (None, ""):
        return None
    try:
        number = float(text)
    except (TypeError, ValueError):
        return None
    if kind == INTEGER and number.is_integer():
        return int(text) if isinstance(text, str) and text.strip().lstrip("+-").isdigit() \
            else int(number)
    return number


class Variable:
    """What the adapter needs of one model variable, with its raw reader and writer.

    Args:
        v: fmpy's ScalarVariable (FMI 2.0) or model variable (FMI 3.0).
        instance: the running FMU, for the reader and writer.

    Attributes:
        vtype: how its values travel (fmi_adapter.fmu_instance.ValueType), or
            None for a type the adapter does not map (String, Binary, Clock).
        type_name: its FMI type as declared ("Float32", "Enumeration", ...).
        items: an Enumeration's declared items, {value: name}; else None.
        low, high: the values it may take: its type's range, narrowed for an
            input by its declared min/max (of the variable, else of its
            declared type).
    """

    __slots__ = ("name", "type_name", "vtype", "kind", "causality", "variability", "initial",
                 "vr", "start", "items", "low", "high", "read", "write")

    def __init__(self, v: Any, instance: FMUInstance):
        self.name: str = v.name
        self.type_name: str = v.type
        self.vtype: ValueType | None = value_type(instance.fmi3, v.type)
        self.kind: str | None = self.vtype.kind if self.vtype is not None else None
        self.causality: str = v.causality
        self.variability: str = v.variability
        self.initial: str | None = getattr(v, "initial", None)
        self.vr: int = v.valueReference
        self.start = v.start
        self.items: dict[int, str] | None = None
        self.low: float | int | None = None
        self.high: float | int | None = None
        self.read: Callable[[], Any] | None = None
        self.write: Callable[[Any], None] | None = None
        if self.vtype is None:
            return
        declared = getattr(v, "declaredType", None)
        self.low, self.high = self.vtype.low, self.vtype.high
        # An input's declared min/max bound what it may be sent while the FMU
        # runs: a value the FMU refuses then leaves it in its error state. A
        # parameter's are the FMU's to check at exitInitializationMode, once,
        # in its own words (open bounds, units), as the DevKit's FMUs do.
        for attr in ("min", "max") if self.causality == "input" else ():
            bound = _bound(getattr(v, attr, None), self.vtype.kind)
            if bound is None and declared is not None:
                bound = _bound(getattr(declared, attr, None), self.vtype.kind)
            if bound is not None:  # a declared bound narrows the type's range, never widens it
                if attr == "min":
                    self.low = max(self.low, bound)
                else:
                    self.high = min(self.high, bound)
        if v.type == "Enumeration" and declared is not None and declared.items:
            items = {}
            for item in declared.items:
                value = _bound(item.value, INTEGER)
                if isinstance(value, int):
                    items[value] = item.name
            self.items = items or None
        self.read = instance.make_reader(self.vtype, self.vr, f"get_value({self.name!r})")
        self.write = instance.make_writer(self.vtype, [self.vr], f"setting {self.name!r}")

    def allowed(self) -> str:
        """The values it takes, in words ("a whole number in [-128, 127]")."""
        if self.kind == BOOLEAN:
            return _BOOLEAN_WORDS
        if self.items is not None:
            return "one of its items " + ", ".join(f"{value} ({name})" for value, name
                                                    in sorted(self.items.items()))
        if self.kind == INTEGER:
            return f"a whole number in [{self.low}, {self.high}]"
        low, high = self.low, self.high
        assert low is not None and high is not None
        finite_low, finite_high = math.isfinite(low), math.isfinite(high)
        if finite_low and finite_high:
            return f"a finite number in [{low:g}, {high:g}]"
        if finite_low:
            return f"a finite number >= {low:g}"
        if finite_high:
            return f"a finite number <= {high:g}"
        return "a finite number"

    def describe(self) -> str:
        """Its type, for messages ("an Int8", "a Float64")."""
        article = "an" if self.type_name[:1] in "AEIO" else "a"  # a UInt8, an Int8
        if self.vtype is None:
            return (f"{article} {self.type_name}, a type the adapter does not map (it maps "
                    "numbers and Booleans; String, Binary and Clock variables it leaves out)")
        return f"{article} {self.type_name}"

    @property
    def settable_before_start(self) -> bool:
        """Whether the standard lets an importer set it in initialisation mode:
        inputs, parameters (fixed or tunable), and any variable whose start
        value is ``initial="exact"`` or ``"approx"``. A calculated variable
        (an output or local without such a start, a calculated parameter)
        gets its value from the model: setting it is an error of the
        importer that many FMUs ignore silently."""
        if self.variability == "constant" or self.causality == "independent":
            return False
        if self.causality in ("input", "parameter"):
            return True
        return self.initial in ("exact", "approx")

    def _refuse(self, value: Any) -> VariableUsageError:
        return VariableUsageError(f"variable {self.name!r} is {self.describe()}; "
                                  f"{value!r} is not {self.allowed()}")

    def convert(self, value: Any) -> float | int | bool:
        """`value` as this variable's type, within its declared values.

        Raises:
            VariableUsageError: a value the variable cannot hold exactly (a
                non-finite Real, a fractional Integer, one outside the
                type's range, the declared min/max or an Enumeration's
                items, a Boolean other than true/false/1/0, a string for a
                number, None, a list), or a type the adapter does not map.
                Nothing reaches the FMU then: an FMU given a value it
                refuses may end in its error state.
        """
        if self.vtype is None:
            raise VariableUsageError(f"variable {self.name!r} is {self.describe()}")
        # bool is a number in Python; for a Real or an Integer it is a slip, not a value.
        if self.kind == REAL:
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
                raise self._refuse(value)
            converted = float(value)
            if not math.isfinite(converted):
                raise VariableUsageError(f"refused non-finite value {converted} for "
                                         f"{self.name!r}: it must be {self.allowed()}")
            if not self.low <= converted <= self.high:  # type: ignore[operator]
                raise self._refuse(value)
            return converted
        if self.kind == INTEGER:
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
                raise self._refuse(value)
            if isinstance(value, numbers.Integral):
                converted_int = int(value)
            else:
                as_float = float(value)
                if not (math.isfinite(as_float) and as_float.is_integer()):
                    raise self._refuse(value)
                converted_int = int(as_float)
            if self.items is not None and converted_int not in self.items:
                raise self._refuse(value)
            if not self.low <= converted_int <= self.high:  # type: ignore[operator]
                raise self._refuse(value)
            return converted_int
        if isinstance(value, str):
            word = value.strip().lower()
            if word in _TRUE_WORDS:
                return True
            if word in _FALSE_WORDS:
                return False
            raise self._refuse(value)
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        if isinstance(value, numbers.Real) and value in (0, 1):
            return bool(value)
        raise self._refuse(value)

    def parameter_value(self, given: Any) -> Any:
        """`given` as a ROS parameter or a YAML file holds it, for this
        variable: numeric text as its number (YAML 1.1 reads `1e6` as a
        string; params.from_text), for convert to check like any value."""
        return from_text(given) if self.kind in (REAL, INTEGER) else given

    def start_value(self) -> float | int | bool:
        """The start value of the model description, or the type's zero."""
        if self.start is None:
            return 0.0 if self.kind == REAL else (0 if self.kind == INTEGER else False)
        if self.kind == REAL:
            return float(self.start)
        if self.kind == INTEGER:
            return int(float(self.start))
        return self.convert(str(self.start))


def carries(source: Variable, target: Variable, names: tuple[str, str] | None = None
            ) -> str | None:
    """Why a connection from output `source` to input `target` could not
    carry every value of `source` exactly, or None when it can: both mapped,
    of one kind, the target's range holding the source's (an Int32 into an
    Int8 would wrap, a Float64 into a Float32 overflow), and an Enumeration
    target declaring every item of its source. The target's declared
    min/max are the target FMU's to enforce: a connection's values are
    moved between the two FMUs without passing Python.

    Args:
        names: the two variables as the message names them (with their
            components, say); their own names by default.
    """
    source_name, target_name = names or (source.name, target.name)
    for var, name in ((source, source_name), (target, target_name)):
        if var.vtype is None:
            return f"{name} is {var.describe()}"
    assert source.vtype is not None and target.vtype is not None
    what = f"{source_name} is {source.describe()}, {target_name} is {target.describe()}"
    if source.kind != target.kind:
        return f"type mismatch: {what}"
    if target.vtype.low > source.vtype.low or target.vtype.high < source.vtype.high:
        return f"type mismatch: {what}, which cannot hold every value of the other"
    if target.items is not None and (source.items is None
                                     or not set(source.items) <= set(target.items)):
        return (f"type mismatch: {what} of the items "
                f"{', '.join(str(v) for v in sorted(target.items))}, which do not hold every "
                "value of the other")
    return None
