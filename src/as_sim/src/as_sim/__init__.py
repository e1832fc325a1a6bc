"""The ActiveShuttle DevKit stand-in: the vehicle model (its C and FMUs) and its ROS nodes."""
from __future__ import annotations

from typing import TYPE_CHECKING

from node_kit.lazy import lazy_exports

if TYPE_CHECKING:  # the names for type checkers; at run time each is imported on first use
    from .errors import (
                         AsSimError,
                         CommandError,
                         JoystickError,
                         PlantError,
                         PlantParameterError,
                         SettingError,
    )
    from .params import ParameterError, PlantParams
    from .plant import Plant

_HOMES = {  # each name the package exports: the module that defines it
    "AsSimError": "errors",
    "CommandError": "errors",
    "JoystickError": "errors",
    "PlantError": "errors",
    "PlantParameterError": "errors",
    "SettingError": "errors",
    "ParameterError": "params",
    "PlantParams": "params",
    "Plant": "plant",
}
__all__ = list(_HOMES)
__getattr__, __dir__ = lazy_exports(__name__, _HOMES)
