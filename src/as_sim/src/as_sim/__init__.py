"""The ActiveShuttle DevKit stand-in: vehicle model, MiL runs, and the ROS nodes."""
from .params import PlantParams, ParameterError
from .plant import Plant

__all__ = ["Plant", "PlantParams", "ParameterError"]
