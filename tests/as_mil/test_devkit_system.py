"""The DevKit as a system of FMUs: devkit_system.ssd and .yaml describe the
same system, FMISystem runs it as `as_mil mil --filter fmu` does (bit for
bit), and the container DevKitMiL.fmu that the build makes from the SSD runs
under `fmpy simulate`: the 250 kg turn on the spot locks without the filter
and turns with it."""
from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import TwistStamped

from as_core.profiles import scenario
from as_mil.mil import run_mil
from conftest import ROOT, built_fmu
from fmi_adapter.messages import read_inputs, read_outputs
from fmi_adapter.system import FMISystem
from fmi_adapter.system_description import read_system
from fmi_adapter.system_runner import SystemRunner

CONFIG = ROOT / "src/as_mil/config"
MIL = built_fmu("as_mil", "DevKitMiL.fmu")
PLANT = built_fmu("as_sim", "DevKitPlant.fmu")
S_TURN_CSV = built_fmu("as_mil", "profiles/S_TURN.csv")


def test_the_ssd_and_the_yaml_are_one_system():
    ssd = read_system(str(CONFIG / "devkit_system.ssd"))
    yaml_form = read_system(str(CONFIG / "devkit_system.yaml"))
    assert ssd.name == yaml_form.name == "DevKitMiL"
    assert ssd.components == yaml_form.components
    assert ssd.connections == yaml_form.connections
    assert ssd.stop_time == yaml_form.stop_time == 13.0
    assert [(c.name, c.component, c.variable) for c in ssd.connectors] == \
        [(c.name, c.component, c.variable) for c in yaml_form.connectors]


def test_the_system_runs_as_the_mil_loop_does_bit_for_bit():
    profile = scenario("S_TURN")
    mil = run_mil(profile, filter="fmu")
    with FMISystem(read_system(str(CONFIG / "devkit_system.yaml")), interpolate_input=False) as s:
        s.exit_initialization_mode(0.0)
        command = s.input_setter("filter.v_des", "filter.w_des")
        read = s.output_reader("plant.theta", "plant.I_L", "plant.I_R", "plant.phi_RF")
        h = mil.params.h
        for k in range(len(mil.t)):
            command(k * h, *profile.command(k * h))
            s.do_steps_until((k + 1) * h)
            state = mil.state[k]
            assert read() == (state["theta"], state["I"][0], state["I"][1], state["phi"][1]), k
    assert mil.state["theta"][-1] < -0.9 * 2.5  # it turned: the comparison saw all of it


def test_the_system_closes_the_feedback_filters_loop_through_the_plants_measured_motion():
    # estimator 1 steers by filter.v_meas, w_meas, which the system connects to the
    # plant's; at 250 kg the feedback filter turns on the spot as it does in `mil`
    desc = yaml.safe_load((CONFIG / "devkit_system.yaml").read_text())
    settings = yaml.safe_load((ROOT / "src/path_filter/config/feedback.yaml").read_text())
    settings["estimator"] = 1  # the FMU's Integer for 'measured'
    desc["components"]["filter"]["parameters"] = settings
    desc["components"]["plant"]["parameters"] = {"m": 250.0}
    profile = scenario("S_TURN")
    with FMISystem(read_system(desc), interpolate_input=False) as s:
        s.exit_initialization_mode(0.0)
        command = s.input_setter("filter.v_des", "filter.w_des")
        measured = s.output_reader("plant.v_meas", "plant.w_meas")

        def fed():
            return s.get_value("filter.v_meas"), s.get_value("filter.w_meas")
        h, fed_moving = 0.001, 0
        for k in range(round(profile.duration / h)):
            command(k * h, *profile.command(k * h))
            s.do_steps_until((k + 1) * h)
            fed_moving += fed() != (0.0, 0.0)
            assert fed() == measured(), k   # the connection moved the value at this point
        theta = s.get_value("plant.theta")
    assert fed_moving > 1000
    assert theta < -0.9 * 2.5, theta   # it turned (the paper's filter does too; none locks)


def fmpy_simulate(fmu: str, tmp_path, *args: str) -> dict[str, np.ndarray]:
    out = tmp_path / "out.csv"
    # at the plant's step: fmpy's own choice of the communication step is coarser
    done = subprocess.run([sys.executable, "-m", "fmpy", "simulate", fmu, "--input-file",
                           S_TURN_CSV, "--output-interval", "0.001", "--output-file", str(out),
                           *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    columns = np.array(rows[1:], dtype=float).T
    return dict(zip(rows[0], columns, strict=True))


def test_fmpy_simulate_turns_the_250_kg_devkit_with_the_filter(tmp_path):
    result = fmpy_simulate(MIL, tmp_path)
    assert result["time"][-1] == pytest.approx(13.0)
    assert np.diff(result["time"]) == pytest.approx(0.001)
    assert result["theta"][-1] < -0.9 * 2.5       # S_TURN commands -2.5 rad
    mil = run_mil(scenario("S_TURN"), filter="fmu")
    # the importer interpolates the profile between its knots: the same command
    # to the last bits or so, and so the same run
    assert result["theta"][-1] == pytest.approx(mil.state["theta"][-1], abs=0.01)
    peak = np.abs(result["I_L"]).max()
    assert peak == pytest.approx(np.abs(mil.state["I"][:, 0]).max(), rel=0.01)


def test_fmpy_simulate_locks_the_250_kg_devkit_without_the_filter(tmp_path):
    result = fmpy_simulate(PLANT, tmp_path, "--stop-time", "13")
    mil = run_mil(scenario("S_TURN"), filter="off")
    assert abs(result["theta"][-1]) < 0.01 and abs(mil.state["theta"][-1]) < 0.01
    assert np.abs(result["w"]).max() < 0.01


def test_the_container_is_valid_and_shows_the_systems_connectors():
    done = subprocess.run([sys.executable, "-m", "fmpy", "validate", MIL], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0 and "No problems found" in done.stdout, done.stdout
    import fmpy
    md = fmpy.read_model_description(MIL)
    variables = {v.name: v for v in md.modelVariables}
    ssd = read_system(str(CONFIG / "devkit_system.ssd"))
    assert set(variables) == {"time"} | {c.name for c in ssd.connectors}
    assert variables["v_des"].causality == "input"
    assert variables["m"].causality == "parameter" and float(variables["m"].start) == 250.0
    assert variables["seed"].type == "Int32"
    assert variables["I_L"].causality == "output" and variables["I_L"].unit == "A"
    assert md.defaultExperiment.stopTime == "13.0"


def test_a_clock_set_back_restarts_every_fmu_there_with_its_parameters():
    # fmi_adapter_node's ~system logic (SystemRunner, no master): ROS time set
    # back by more than CLOCK_RESET_NS restarts the filter and the plant at the
    # new time with their parameters (here m = 150 kg, not the FMU's 250),
    # connected as before: from there the run is a fresh system's, bit for bit
    desc = yaml.safe_load((CONFIG / "devkit_system.yaml").read_text())
    desc["components"]["plant"]["parameters"] = {"m": 150.0, "seed": 3}
    ns = 1_000_000_000
    inputs = {"cmd": {"type": "geometry_msgs/TwistStamped",
                      "fields": {"twist.linear.x": "filter.v_des",
                                 "twist.angular.z": "filter.w_des"}}}
    outputs = {"motion": {"type": "geometry_msgs/TwistStamped", "rate": 100.0,
                          "fields": {"twist.linear.x": "plant.v", "twist.angular.z": "plant.w"}}}

    def runner(reports: list) -> SystemRunner:
        s = FMISystem(read_system(desc), interpolate_input=False)
        return SystemRunner(s, read_inputs(inputs, s), read_outputs(outputs, s), budget=60.0,
                            report=reports.append)

    def turn() -> TwistStamped:
        msg = TwistStamped()
        msg.twist.angular.z = -0.5
        return msg

    def drive(r: SystemRunner, start_ns: int, sent: list) -> None:
        def publish(key, msg):
            sent.append((msg.header.stamp.to_nsec(), msg.twist.linear.x, msg.twist.angular.z))
        r.advance(start_ns, publish)           # the node's first tick at that time
        r.on_input(0, turn(), start_ns)
        r.advance(start_ns + 2 * ns, publish)
        r.advance(start_ns + 2 * ns, publish)  # nothing more is due there

    reports: list = []
    restarted = runner(reports)
    fresh = runner([])
    try:
        before: list = []
        restarted.start(100 * ns, lambda key, msg: None)
        drive(restarted, 100 * ns, before)
        old = restarted.system
        assert old.get_value("plant.theta") < -0.5 and old.time_ns() == 102 * ns
        after: list = []
        drive(restarted, 50 * ns, after)            # the clock set back to 50 s
        assert reports == ["ROS time jumped back from 102.000 s to 50.000 s: every FMU of "
                           "the system (filter, plant) restarted there from its parameters"]
        assert old.closed and restarted.system is not old
        assert restarted.system.get_value("plant.m") == 150.0
        assert after[0] == (50 * ns, 0.0, 0.0)      # at rest at the new start, published there
        expected: list = []
        fresh.start(50 * ns, lambda key, msg: expected.append(
            (msg.header.stamp.to_nsec(), msg.twist.linear.x, msg.twist.angular.z)))
        drive(fresh, 50 * ns, expected)
        assert after == expected and len(after) == 201  # 50.00 ... 52.00 s at 100 Hz
        assert restarted.system.get_value("plant.theta") == fresh.system.get_value("plant.theta")
    finally:
        restarted.close()
        fresh.close()
