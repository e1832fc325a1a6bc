"""The Path Filter (paper §3): Python reference, parameters, and the ROS node."""
from .reference import PathFilter, PathFilterError, PathFilterParams

__all__ = ["PathFilter", "PathFilterError", "PathFilterParams"]
