"""A DevKit run in simulated time is a measurement (issue 16): in lockstep
the same launch records the same bag at any speed and under any load, and
each pipeline records exactly what its model computes without ROS.

Two pipelines, each launched twice: once on a quiet machine, once with a
busy loop on every core, at different real-time factors (0: as fast as the
nodes go, 1 and 3). Every message of the five recorded topics is compared
byte for byte (header sequence numbers aside: rosbag keeps the publisher's).
"""
from __future__ import annotations

import contextlib
import os
import subprocess
from collections.abc import Iterator

import numpy as np
import pytest
from replay import RECORDED, bag_reports, messages, mil_reports, system_messages
from test_devkit_launch import XDIST_GROUP, launch, launched  # noqa: F401 (XDIST_GROUP: conftest)

pytestmark = pytest.mark.ros

# (plant, path_filter): [(real_time_factor, busy), (real_time_factor, busy)]
PIPELINES = {("sim", "true"): [(0, False), (3, True)],
             ("fmu", "feedback"): [(1, False), (0, True)]}


@contextlib.contextmanager
def busy_cores() -> Iterator[None]:
    """A busy loop on every core, as long as the block runs."""
    # the shell itself loops (no `timeout` in between, whose child would
    # outlive a kill of it)
    loops = [subprocess.Popen(["sh", "-c", "while :; do :; done"])
             for _ in range(os.cpu_count() or 2)]
    try:
        yield
    finally:
        for loop in loops:
            loop.kill()
            loop.wait()


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict[tuple[str, str], list[str]]:
    bags: dict[tuple[str, str], list[str]] = {}
    for (plant, path_filter), variants in PIPELINES.items():
        bags[plant, path_filter] = []
        for factor, busy in variants:
            args = {"plant": plant, "path_filter": path_filter, "profile": "S_TURN",
                    "mass": 250, "real_time_factor": factor}
            if busy:
                with busy_cores():
                    bags[plant, path_filter].append(
                        launch(tmp_path_factory.mktemp(f"{plant}_{path_filter}_{factor}"),
                               **args))
            else:   # the quiet run: the one test_devkit_launch and test_devkit_fmu read too
                bags[plant, path_filter].append(launched(tmp_path_factory, **args))
    return bags


@pytest.mark.parametrize("pipeline", list(PIPELINES), ids=lambda p: f"{p[0]}-{p[1]}")
def test_the_same_launch_records_the_same_bag_at_any_speed_and_load(runs, pipeline):
    quiet, loaded = (messages(path) for path in runs[pipeline])
    for topic in RECORDED:
        assert len(quiet[topic]) == len(loaded[topic]) > 1000, topic
        differ = [i for i, (a, b) in enumerate(zip(quiet[topic], loaded[topic], strict=True)) if a != b]
        assert not differ, f"{topic}: {len(differ)} messages differ, the first at {differ[0]}"


def test_the_engine_sim_pipeline_is_the_mil_run_of_the_launch_schedule(runs):
    bag, mil = bag_reports(runs["sim", "true"][1]), mil_reports("S_TURN", "true", 250)
    np.testing.assert_array_equal(bag["stamp"], mil["stamp"])
    assert np.abs(bag["current"] - mil["current"]).max() <= 1e-9
    assert np.abs(bag["speed"] - mil["speed"]).max() <= 1e-9
    assert np.abs(mil["current"]).max() > 5.0   # the turn was driven, not a standstill


def test_the_fmu_pipeline_is_its_system_run_without_ros(runs):
    bag = messages(runs["fmu", "feedback"][1])
    model = system_messages("S_TURN", "mass:=250", "path_filter:=feedback")
    for topic in RECORDED:
        assert len(bag[topic]) == len(model[topic]), topic
        differ = [i for i, (a, b) in enumerate(zip(bag[topic], model[topic], strict=True)) if a != b]
        assert not differ, f"{topic}: {len(differ)} messages differ, the first at {differ[0]}"
