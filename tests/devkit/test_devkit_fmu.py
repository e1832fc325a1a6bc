"""launch/devkit.launch plant:=fmu: the Path Filter and the vehicle as FMUs
in one generic fmi_adapter_node, against the engine_sim_node pipeline. Each
launch under a roscore of its own on a free loopback port, in simulated time
in lockstep: one run of each pipeline is its result (test_lockstep_runs
holds that a second gives the same bag).

The two pipelines differ in their schedule: in the FMU node the filter's
output reaches the plant at every plant step (1 ms) and the feedback filter
gets the measured motion there too, under engine_sim_node the filter answers
each 100 Hz command and gets the engine data at 100 Hz. So they agree within
2 %, not exactly; each is exactly its own model (test_lockstep_runs,
test_devkit_launch).

The peak currents are those of the 100 Hz engine data, which report the
engine driver's low-pass of the current (plant parameter tau_I, 5 ms), as a
real driver's anti-aliasing filter does.
"""
from __future__ import annotations

import json
import statistics
import subprocess

import numpy as np
import pytest
from test_devkit_launch import XDIST_GROUP, launch, launched  # noqa: F401 (XDIST_GROUP: conftest)

from devkit_analysis.bagio import read_bag

pytestmark = [pytest.mark.slow, pytest.mark.ros]
RUNS = 1
PEAKS = ("peak_current_left_A", "peak_current_right_A")


@pytest.fixture(scope="module")
def turn_bags(tmp_path_factory):
    # the first run of each pipeline is launched()'s, which test_devkit_launch
    # reads too (the engine_sim pipeline's); any further one is a launch of its own
    return {plant: [launched(tmp_path_factory, plant=plant, mass=250, profile="S_TURN")] +
            [launch(tmp_path_factory.mktemp(f"{plant}{k}"), plant=plant, mass=250,
                    profile="S_TURN") for k in range(1, RUNS)]
            for plant in ("fmu", "sim")}


def analyse(bags: dict[str, list[str]], out) -> dict[str, list[dict]]:
    """analyze_bags' runs of the bags of each pipeline, by pipeline."""
    done = subprocess.run(["rosrun", "devkit_analysis", "analyze_bags",
                           *(bag for paths in bags.values() for bag in paths), "--out",
                           str(out)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    runs = json.loads((out / "summary.json").read_text())["runs"]
    return {plant: [r for r in runs if r["bag"] in bags[plant]] for plant in bags}


def assert_same_table(analysis: dict[str, list[dict]], runs: int, rel: float = 0.02) -> None:
    """The same segments in every run of both pipelines, all complete, and
    the medians of the peak currents of each segment within `rel` (issue
    11: 2 %)."""
    def table(plant: str) -> list[list[tuple]]:
        return [[(s["index"], s["kind"], s["after"], s["complete"]) for s in run["segments"]]
                for run in analysis[plant]]
    assert len(analysis["fmu"]) == len(analysis["sim"]) == runs
    assert table("fmu") == table("sim")
    assert all(s["complete"] for run in analysis["fmu"] for s in run["segments"])
    for k, segment in enumerate(analysis["sim"][0]["segments"]):
        for key in PEAKS:
            fmu = statistics.median(run["segments"][k][key] for run in analysis["fmu"])
            sim = statistics.median(run["segments"][k][key] for run in analysis["sim"])
            assert fmu == pytest.approx(sim, rel=rel), (segment["kind"], key, fmu, sim)


def assert_topics_at_their_rates(path: str) -> None:
    """Every recorded topic at 100 Hz of header stamps over the whole profile
    (rosbag's own reader: the analysis reads no /measured_velocity)."""
    import rosbag
    stamps: dict[str, list[float]] = {}
    with rosbag.Bag(path) as bag:
        for topic, msg, _ in bag.read_messages():
            stamps.setdefault(topic, []).append(msg.header.stamp.to_sec())
    for topic in ("/velDes", "/velDesFil", "/engine_data", "/measured_velocity", "/sim_truth"):
        t = stamps[topic]
        assert (len(t) - 1) / (t[-1] - t[0]) == pytest.approx(100.0, rel=0.1), topic
        assert t[-1] - t[0] >= 13.0 - 0.5


@pytest.fixture(scope="module")
def analysis(turn_bags, tmp_path_factory):
    return analyse(turn_bags, tmp_path_factory.mktemp("analysis"))


def test_the_bag_is_named_and_holds_the_same_topics_at_their_rates(turn_bags):
    assert "devkit_250kg_filter-on_fmu_" in turn_bags["fmu"][0]
    assert_topics_at_their_rates(turn_bags["fmu"][0])


def test_with_the_filter_the_250_kg_turn_on_the_spot_completes(turn_bags):
    for path in turn_bags["fmu"]:
        assert read_bag(path).topics["/sim_truth"]["theta"][-1] <= -0.9 * 2.5


def test_analyze_bags_gives_the_same_table_as_the_engine_sim_pipeline(analysis):
    assert_same_table(analysis, RUNS)


def test_without_the_filter_the_casters_lock(tmp_path):
    bag = read_bag(launch(tmp_path, plant="fmu", path_filter="false", mass=250,
                          profile="S_TURN"))
    assert "devkit_250kg_filter-off_fmu_" in bag.path
    truth = bag.topics["/sim_truth"]
    assert abs(truth["theta"][-1]) < 0.01 and abs(truth["w"]).max() < 0.01
    assert "/velDesFil" not in bag.topics


# ------------------------------------------ path_filter:=feedback (estimator 1)

@pytest.fixture(scope="module")
def feedback_bags(tmp_path_factory):
    """One run of each pipeline with the feedback filter: in the FMU node the
    filter gets the plant's measured motion through the system's connection
    at every plant step, under engine_sim_node over /measured_velocity at
    100 Hz."""
    return {plant: [launched(tmp_path_factory, plant=plant, path_filter="feedback", mass=250,
                             profile="S_TURN")]
            for plant in ("fmu", "sim")}


def test_with_the_feedback_filter_the_turn_completes_and_the_bag_has_its_topics(feedback_bags):
    path = feedback_bags["fmu"][0]
    assert "devkit_250kg_filter-feedback_fmu_" in path
    assert_topics_at_their_rates(path)
    bag = read_bag(path)
    assert bag.topics["/sim_truth"]["theta"][-1] <= -0.95 * 2.5   # as under engine_sim_node
    engine = bag.topics["/engine_data"]
    assert np.abs(engine["torque_left"]).max() < 8.0 and np.abs(engine["torque_right"]).max() < 8.0


def test_with_the_feedback_filter_analyze_bags_gives_the_same_table(feedback_bags,
                                                                   tmp_path_factory):
    # the feedback reaches the filter at every plant step in the FMU node and
    # at 100 Hz under engine_sim_node: another schedule, the same 2 % as the
    # feed-forward filter's (in lockstep no machine's latency adds to it)
    assert_same_table(analyse(feedback_bags, tmp_path_factory.mktemp("feedback_analysis")), 1)
