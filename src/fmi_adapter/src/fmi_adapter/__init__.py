"""The FMI-Adapter: any FMI 2.0/3.0 FMU as (a part of) a ROS node."""
from __future__ import annotations

from typing import TYPE_CHECKING

from node_kit.lazy import lazy_exports

if TYPE_CHECKING:  # the names for type checkers; at run time each is imported on first use
    from .adapter import FMIAdapter
    from .errors import (
        AdapterStateError,
        FMIAdapterError,
        FMUCallError,
        FMUFileError,
        FMUValidationWarning,
        SimulationTerminated,
        StopTimeReached,
        UnknownVariableError,
        VariableUsageError,
    )
    from .master import RawStepping

_HOMES = {  # each name the package exports: the module that defines it
    "FMIAdapter": "adapter",
    "RawStepping": "master",
    "AdapterStateError": "errors",
    "FMIAdapterError": "errors",
    "FMUCallError": "errors",
    "FMUFileError": "errors",
    "FMUValidationWarning": "errors",
    "SimulationTerminated": "errors",
    "StopTimeReached": "errors",
    "UnknownVariableError": "errors",
    "VariableUsageError": "errors",
}
__all__ = list(_HOMES)
__getattr__, __dir__ = lazy_exports(__name__, _HOMES)
