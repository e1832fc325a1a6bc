"""Where the build put PathFilter.fmu: ROS-free, for the node and the MiL runner."""
from __future__ import annotations


class FMUNotFoundError(FileNotFoundError):
    """PathFilter.fmu is in no workspace; the message says how to get one."""


def default_fmu_path() -> str:
    """PathFilter.fmu in the devel or install space of CMAKE_PREFIX_PATH.

    Raises:
        FMUNotFoundError: no workspace holds it (not built, or not sourced).
    """
    from catkin.find_in_workspaces import find_in_workspaces
    found = find_in_workspaces(search_dirs=["share"], project="path_filter",
                               path="PathFilter.fmu", first_match_only=True)
    if not found:
        raise FMUNotFoundError("PathFilter.fmu is not in any workspace of CMAKE_PREFIX_PATH: "
                               "build the workspace (make build) or set ~fmu_path")
    return found[0]
