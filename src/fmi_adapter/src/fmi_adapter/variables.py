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

from .errors import VariableUsageError
from .fmu_instance import BOOLEAN, INTEGER, KIND_OF_TYPE, REAL, FMUInstance

INT32_MIN, INT32_MAX = -2**31, 2**31 - 1
_TRUE_WORDS = ("true", "1")
_FALSE_WORDS = ("false", "0")

_ALLOWED = {
    REAL: "a finite number",
    INTEGER: f"a whole number in [{INT32_MIN}, {INT32_MAX}]",
    BOOLEAN: "true or false (also 1 or 0, or the strings 'true'/'false')",
}


class Variable:
    """What the adapter needs of one model variable, with its raw reader and writer.

    Args:
        v: fmpy's ScalarVariable.
        instance: the running FMU, for the reader and writer.
    """

    __slots__ = ("name", "kind", "causality", "variability", "initial", "vr", "start", "read",
                 "write")

    def __init__(self, v: Any, instance: FMUInstance):
        self.name: str = v.name
        self.kind: str | None = KIND_OF_TYPE.get(v.type)
        self.causality: str = v.causality
        self.variability: str = v.variability
        self.initial: str | None = getattr(v, "initial", None)
        self.vr: int = v.valueReference
        self.start = v.start
        self.read: Callable[[], Any] | None = None
        self.write: Callable[[Any], None] | None = None
        if self.kind is not None:
            self.read = instance.make_reader(self.kind, self.vr, f"get_value({self.name!r})")
            self.write = instance.make_writer(self.kind, [self.vr], f"setting {self.name!r}")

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
        kind = self.kind or "variable of no known type"
        return VariableUsageError(f"variable {self.name!r} is a {kind.capitalize()}; "
                                  f"{value!r} is not {_ALLOWED.get(kind, 'settable')}")

    def convert(self, value: Any) -> float | int | bool:
        """`value` as this variable's type.

        Raises:
            VariableUsageError: a value the type cannot hold exactly (a
                non-finite Real, a fractional or out-of-range Integer, a
                Boolean other than true/false/1/0, a string for a number,
                None, a list), or a type the adapter does not handle.
        """
        if self.kind is None:
            raise VariableUsageError(f"variable {self.name!r} has a type the adapter does not "
                                     "handle (Real/Float64, Integer/Int32/Enumeration and "
                                     "Boolean are)")
        # bool is a number in Python; for a Real or an Integer it is a slip, not a value.
        if self.kind == REAL:
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
                raise self._refuse(value)
            converted = float(value)
            if not math.isfinite(converted):
                raise VariableUsageError(f"refused non-finite value {converted} for "
                                         f"{self.name!r}: it must be {_ALLOWED[REAL]}")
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
            if not INT32_MIN <= converted_int <= INT32_MAX:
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

    def start_value(self) -> float | int | bool:
        """The start value of the model description, or the type's zero."""
        if self.start is None:
            return 0.0 if self.kind == REAL else (0 if self.kind == INTEGER else False)
        if self.kind == REAL:
            return float(self.start)
        if self.kind == INTEGER:
            return int(float(self.start))
        return self.convert(str(self.start))
