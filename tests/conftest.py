"""Shared fixtures: the workspace's paths and a roscore of the test session's own."""
from __future__ import annotations

import os
import pathlib

import pytest

from rosharness import RosMaster

ROOT = pathlib.Path(__file__).resolve().parents[1]
DEVEL_SHARE = ROOT / "devel" / "share"


def built_fmu(package: str, relative: str) -> str:
    path = DEVEL_SHARE / package / relative
    if not path.exists():
        pytest.fail(f"{path} is missing: build the workspace first (make build)")
    return str(path)


@pytest.fixture(scope="session")
def ros_master():
    """A roscore on a free loopback port, started for this session and stopped
    by its own pid; the test process's rospy is initialised against it."""
    with RosMaster() as master:
        os.environ.update(master.env)
        import rospy
        rospy.init_node("pytest_client", anonymous=True, disable_signals=True)
        yield master
