"""The Path Filter (paper §3): its parameters, the Python reference, and the
node's logic without ROS (path_filter.runner); path_filter.node is the ROS shell."""
from .parameters import PARAMETERS, TUNING, FilterParameter, PathFilterError
from .reference import PathFilter, PathFilterParams

__all__ = ["PathFilter", "PathFilterError", "PathFilterParams", "FilterParameter", "PARAMETERS",
           "TUNING"]
