"""The ActiveShuttle DevKit stand-in: vehicle model, MiL runs, and the ROS nodes."""
from .errors import (
                     AsSimError,
                     CommandError,
                     JoystickError,
                     MilError,
                     PlantError,
                     PlantParameterError,
                     SettingError,
)
from .params import ParameterError, PlantParams
from .plant import Plant

__all__ = ["AsSimError", "CommandError", "JoystickError", "MilError", "ParameterError", "Plant",
           "PlantError", "PlantParameterError", "PlantParams", "SettingError"]
