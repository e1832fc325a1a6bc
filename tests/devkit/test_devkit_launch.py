"""launch/devkit.launch as a user runs it, in simulated time, each launch
under a roscore of its own on a free loopback port."""
from __future__ import annotations

import glob
import os
import signal
import subprocess
import sys

import numpy as np
import pytest
from replay import bag_reports, mil_reports

from conftest import ROOT
from devkit_analysis.bagio import read_bag
from rosharness import free_port

# the modules whose fixtures share launched()'s runs: one pytest-xdist worker
# runs their tests that use them (tests/conftest.py)
XDIST_GROUP = "devkit launches"
# devkit.launch's defaults of the arguments the tests give
DEFAULTS = {"plant": "sim", "path_filter": "true", "real_time_factor": "0"}
_launched: dict[tuple[tuple[str, str], ...], str] = {}


def launched(tmp_path_factory, **args) -> str:
    """launch()'s bag, made once per test process for the same arguments (with
    devkit.launch's defaults filled in): in lockstep a launch records the same
    bag at any speed and load (test_lockstep_runs), so the modules that read
    one run of a pipeline read the same bag, and it is launched once."""
    key = tuple(sorted({**DEFAULTS, **{k: str(v) for k, v in args.items()}}.items()))
    if key not in _launched:
        _launched[key] = launch(tmp_path_factory.mktemp("launched"), **args)
    return _launched[key]


def launch(tmp_path, folder: str = "bags", **args) -> str:
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1",
               ROS_HOSTNAME="127.0.0.1", ROS_HOME=str(tmp_path / "ros_home"))
    bag_dir = tmp_path / folder
    bag_dir.mkdir(exist_ok=True)
    argv = ["roslaunch", "-p", str(port), str(ROOT / "launch/devkit.launch"),
            f"bag_dir:={bag_dir}"] + [f"{k}:={v}" for k, v in args.items()]
    done = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    bags = glob.glob(str(bag_dir / "*.bag"))
    assert len(bags) == 1, (bags, done.stdout[-2000:])
    return bags[0]


@pytest.fixture(scope="module")
def turn_bags(tmp_path_factory):
    return {f: launched(tmp_path_factory, path_filter=f, mass=250, profile="S_TURN")
            for f in ("true", "false", "feedback")}


@pytest.mark.parametrize("path_filter", ["false", "true", "feedback"])
def test_the_run_is_mils_run_of_the_launch_schedule(turn_bags, path_filter):
    # lockstep: the latencies are the model's, so `mil --schedule launch`
    # predicts the bag's engine data exactly
    bag, mil = bag_reports(turn_bags[path_filter]), mil_reports("S_TURN", path_filter, 250)
    np.testing.assert_array_equal(bag["stamp"], mil["stamp"])
    assert np.abs(bag["current"] - mil["current"]).max() <= 1e-9
    assert np.abs(bag["speed"] - mil["speed"]).max() <= 1e-9


def test_a_bag_dir_with_a_space_gets_the_bag(tmp_path):
    # before: rosbag record got `-o .../my` and `bags/devkit_...` and aborted (exit -6)
    bag = launch(tmp_path, folder="my bags", path_filter="false", profile="S_TURN", mass=150)
    assert os.path.dirname(bag) == str(tmp_path / "my bags")
    assert read_bag(bag).problems == []


def test_with_the_filter_the_250_kg_turn_on_the_spot_completes(turn_bags):
    bag = read_bag(turn_bags["true"])
    assert "devkit_250kg_filter-on_" in bag.path
    theta = bag.topics["/sim_truth"]["theta"]
    assert theta[-1] <= -0.9 * 2.5          # S_TURN commands -2.5 rad


def test_with_the_feedback_filter_too_and_never_at_the_torque_limit(turn_bags):
    bag = read_bag(turn_bags["feedback"])
    assert "devkit_250kg_filter-feedback_" in bag.path
    assert bag.topics["/sim_truth"]["theta"][-1] <= -0.95 * 2.5
    engine = bag.topics["/engine_data"]
    # as in MiL: in lockstep its feedback comes with the model's latency,
    # whatever the machine's load
    at_limit = (np.abs(engine["torque_left"]) >= 8.0) | (np.abs(engine["torque_right"]) >= 8.0)
    assert at_limit.sum() == 0, f"{at_limit.sum()} reports at the torque limit"


def test_without_it_the_casters_lock(turn_bags):
    bag = read_bag(turn_bags["false"])
    assert "devkit_250kg_filter-off_" in bag.path
    truth = bag.topics["/sim_truth"]
    assert abs(truth["theta"][-1]) < 0.01
    assert np.abs(truth["w"]).max() < 0.01
    assert "/velDesFil" not in bag.topics


@pytest.mark.parametrize("topic", ["/velDes", "/velDesFil", "/engine_data", "/sim_truth"])
def test_the_bag_has_the_topics_at_their_rates(turn_bags, topic):
    data = read_bag(turn_bags["true"]).topics[topic]
    t = data.t
    rate = (len(t) - 1) / (t[-1] - t[0])
    assert rate == pytest.approx(100.0, rel=0.1), f"{topic}: {rate:.1f} Hz"
    assert t[-1] - t[0] >= 13.0 - 0.5


@pytest.mark.ros
def test_two_launches_started_at_once_on_one_port_leave_one_run_whole(tmp_path):
    # both saw no master and started one: the launch whose master lost ended
    # with a run_id message and took the winning master, the other launch's,
    # down with it, leaving that one waiting for a master for ever
    port = free_port()
    runs = []
    for i in range(2):
        home = tmp_path / f"launch{i}"
        env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}", ROS_IP="127.0.0.1",
                   ROS_HOSTNAME="127.0.0.1", ROS_HOME=str(home / "ros_home"))
        argv = [sys.executable, str(ROOT / "scripts/run_launch.py"), "--done-by",
                "manual_input", "-p", str(port), str(ROOT / "launch/devkit.launch"),
                "profile:=S_TURN", f"bag_dir:={home / 'bags'}"]
        runs.append((subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.PIPE, text=True), home))
    ended = []
    for process, home in runs:
        try:
            _, err = process.communicate(timeout=240)
        except subprocess.TimeoutExpired:
            process.send_signal(signal.SIGINT)
            _, err = process.communicate(timeout=60)
        ended.append((process.returncode, err, glob.glob(str(home / "bags/*.bag"))))
    ended.sort(key=lambda e: e[0])
    (ok, _, bags), (refused, err, none) = ended
    assert ok == 0 and len(bags) == 1, ended
    assert refused == 1 and not none, ended
    assert "already running on" in err and "/engine_sim" in err, err
