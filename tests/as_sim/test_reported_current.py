"""The engine driver's reported current (plant parameter tau_I): a
first-order low-pass of the controller's current I = T/K_I in the plant's
run (csrc/plant_run.c), which as_sim.Plant, engine_sim's reports and
DevKitPlant.fmu share. Checked against the closed form of the low-pass, for
independence of the plant step, and for leaving the model's physics (and so
every figure of the acceptance tests, which read the controller's current)
untouched."""
from __future__ import annotations

import math
import shutil
import tempfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from as_core.profiles import scenario
from as_sim import Plant, PlantParams
from as_sim.engine_sim import EngineSimulator
from as_sim.plant import CState
from conftest import built_fmu

TORQUE = 4.4            # N m at each wheel: 10 A at K_I = 20 * 0.022 N m/A
TAU = 0.005             # s


def torque_step(h: float, tau: float, steps: int) -> list[tuple[float, float]]:
    """The reported currents after each step of a torque step from rest."""
    plant = Plant(PlantParams(h=h, tau_I=tau, sigma_rel=0.0))
    out = []
    for _ in range(steps):
        plant.step_torque(TORQUE, -TORQUE)
        out.append(plant.reported_currents())
    return out


@pytest.mark.parametrize("n", [1, 2, 5, 10, 40])
def test_a_current_step_reaches_the_closed_form_of_the_low_pass(n):
    # the step holds I = T/K_I = +-10 A from the first step on (no controller,
    # I_0 = 0); from I_rep = 0 the low-pass gives I (1 - e^(-t/tau)) at t = n h
    i = TORQUE / (20.0 * 0.022)
    want = i * (1.0 - math.exp(-n * 0.001 / TAU))
    left, right = torque_step(0.001, TAU, n)[-1]
    assert left == pytest.approx(want, rel=1e-12)
    assert right == pytest.approx(-want, rel=1e-12)
    assert n != 5 or left == pytest.approx(10.0 * (1.0 - math.exp(-1.0)), rel=1e-12)


def test_the_low_pass_adds_no_dependence_on_the_plant_step():
    # at the same times (every 2 ms up to 20 ms) the steps 0.5, 1 and 2 ms
    # report the same current: the discretisation is exact for a held current
    times = np.arange(1, 11) * 0.002
    runs = {h: torque_step(h, TAU, round(0.02 / h)) for h in (0.0005, 0.001, 0.002)}
    for h, currents in runs.items():
        at = [currents[round(t / h) - 1][0] for t in times]
        want = [10.0 * (1.0 - math.exp(-t / TAU)) for t in times]
        assert at == pytest.approx(want, rel=1e-12), h


def test_tau_zero_reports_the_controllers_current_bit_for_bit():
    plant = Plant(PlantParams(m=200.0, tau_I=0.0))
    profile = scenario("S_TURN")
    h = plant.params.h
    for k in range(round(profile.duration / h)):
        plant.step(*profile.command(k * h))
        assert plant.reported_currents() == (plant.state.I[0], plant.state.I[1]), k


def states(tau: float) -> tuple[np.ndarray, list]:
    plant = Plant(PlantParams(m=200.0, tau_I=tau))
    profile = scenario("S_TURN")
    h = plant.params.h
    n = round(profile.duration / h)
    record = np.zeros(n, dtype=plant.view.dtype)
    reported = []
    for k in range(n):
        plant.step(*profile.command(k * h))
        record[k] = plant.view[0]
        reported.append(plant.reported_currents())
    return record, reported


def test_the_filter_changes_only_the_report_not_the_physics():
    plain, plain_reported = states(0.0)
    filtered, reported = states(TAU)
    for name, _ in CState._fields_:  # the controller's current I among them
        assert np.array_equal(plain[name], filtered[name]), name
    # at the turn's start the right drive jumps to its limit (-18.2 A); its
    # report lags by about tau, and the filtered peak stays within the limit
    current = plain["I"][:, 1]
    k = int(np.argmax(np.abs(np.diff(current))))   # the largest step-to-step jump
    right = np.array(reported)[:, 1]
    assert abs(right[k + 1] - right[k]) < abs(current[k + 1] - current[k])
    assert np.abs(right).max() <= np.abs(current).max()
    assert np.array_equal(np.array(plain_reported)[:, 1], current)


def test_engine_data_report_the_filtered_current_and_the_commanded_torque():
    sim = EngineSimulator(PlantParams(m=150.0), start=0.0)
    sim.set_command(0.3, 0.0, 0.0)
    sim.advance_to(0.02)
    r, s = sim.report(), sim.plant.state
    assert (r.current_left, r.current_right) == sim.plant.reported_currents()
    assert r.current_left != s.I[0]                 # 20 ms into a start: still lagging
    assert (r.torque_left, r.torque_right) == (s.T[0], s.T[1])


def test_the_fmus_saved_state_holds_the_filter():
    # DevKitPlant.fmu's saved state is its whole PlantRun: restored, the
    # reported current goes on exactly as it went the first time
    fmu = built_fmu("as_sim", "DevKitPlant.fmu")
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = tempfile.mkdtemp()
    try:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu, folder),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="p")
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        read = [vr["I_rep_L"], vr["I_rep_R"], vr["I_L"]]

        def run(t0: float, n: int) -> list:
            out = []
            for k in range(n):
                slave.setReal([vr["v_cmd"], vr["w_cmd"]], [0.3 if t0 + k * 1e-3 < 0.1 else 0.0,
                                                            0.0])
                slave.doStep(t0 + k * 1e-3, 1e-3)
                out.append(slave.getReal(read))
            return out
        run(0.0, 90)
        saved = slave.getFMUstate()
        first = run(0.09, 30)        # across the command's stop at 0.1 s
        slave.setFMUstate(saved)
        again = run(0.09, 30)
        assert again == first
        assert first[-1][0] != first[-1][2]   # the filter is at work in this stretch
        slave.freeFMUstate(saved)
        slave.terminate()
        slave.freeInstance()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
