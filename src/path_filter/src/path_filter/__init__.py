"""The Path Filter (paper §3): its parameters, the Python reference, and the
node's logic without ROS (path_filter.runner); path_filter.node is the ROS shell."""
from __future__ import annotations

from typing import TYPE_CHECKING

from node_kit.lazy import lazy_exports

if TYPE_CHECKING:  # the names for type checkers; at run time each is imported on first use
    from .parameters import PARAMETERS, TUNING, FilterParameter, PathFilterError
    from .reference import PathFilter, PathFilterParams

_HOMES = {  # each name the package exports: the module that defines it
    "PARAMETERS": "parameters",
    "TUNING": "parameters",
    "FilterParameter": "parameters",
    "PathFilterError": "parameters",
    "PathFilter": "reference",
    "PathFilterParams": "reference",
}
__all__ = list(_HOMES)
__getattr__, __dir__ = lazy_exports(__name__, _HOMES)
