"""The FMI-Adapter: any FMI 2.0/3.0 FMU as (a part of) a ROS node."""
from .adapter import FMIAdapter, RawStepping
from .errors import (
                     AdapterStateError,
                     FMIAdapterError,
                     FMUCallError,
                     FMUFileError,
                     FMUValidationWarning,
                     StopTimeReached,
                     UnknownVariableError,
                     VariableUsageError,
)

__all__ = ["FMIAdapter", "RawStepping", "FMIAdapterError", "FMUFileError", "FMUCallError", "UnknownVariableError",
           "VariableUsageError", "AdapterStateError", "StopTimeReached", "FMUValidationWarning"]
