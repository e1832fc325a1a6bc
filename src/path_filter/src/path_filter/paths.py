"""Where the build put PathFilter.fmu: for the node and the MiL runner,
without a master (no node needed to look)."""
from __future__ import annotations

from fmi_adapter.errors import FMUFileError


class FMUNotFoundError(FMUFileError):
    """PathFilter.fmu is in no workspace; the message says how to get one.

    An FMUFileError, so that whoever catches the FMI-Adapter's errors (the
    node's start, ``as_mil mil --filter fmu``) reports it in one line.
    """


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


def installed_config(name: str) -> str:
    """A file of path_filter's config/ in the devel or install space (an
    install space has no source tree).

    Raises:
        FileNotFoundError: no workspace holds it.
    """
    from catkin.find_in_workspaces import find_in_workspaces
    found = find_in_workspaces(search_dirs=["share"], project="path_filter",
                               path=f"config/{name}", first_match_only=True)
    if not found:
        raise FileNotFoundError(f"path_filter's config/{name} is not in any workspace of "
                                "CMAKE_PREFIX_PATH")
    return found[0]
