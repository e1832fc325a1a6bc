"""as_mil.mil's RecordedCommand (a recorded command series as the profile of
a MiL run, held between its samples as the engine driver holds them) and the
engine driver's readings of a run (reported currents, motor speeds), which a
calibration compares with a bag's engine data."""
from __future__ import annotations

import numpy as np
import pytest

from as_core.profiles import scenario
from as_mil.errors import MilError
from as_mil.mil import RecordedCommand, motor_speeds, reported_currents, run_mil
from as_sim import Plant, PlantParams


def test_a_command_recorded_at_every_step_replays_the_profiles_run_bit_for_bit():
    profile = scenario("S_TURN")
    params = PlantParams(m=200.0)
    h = params.h
    n = round(profile.duration / h)
    t = np.arange(n) * h
    samples = profile.commands(t)
    recorded = RecordedCommand("S_TURN as recorded", t, samples[:, 0], samples[:, 1],
                               duration=profile.duration)
    a = run_mil(profile, params, seed=3)
    b = run_mil(recorded, params, seed=3)
    assert np.array_equal(a.cmd, b.cmd)
    assert np.array_equal(a.state["I"], b.state["I"])
    assert np.array_equal(a.state["Omega"], b.state["Omega"])


def test_each_sample_is_held_until_the_next_and_rest_comes_before_the_first():
    rec = RecordedCommand("r", np.array([0.01, 0.02, 0.05]), np.array([0.1, 0.2, 0.3]),
                          np.array([-1.0, 0.0, 1.0]), duration=0.1)
    got = rec.commands(np.array([0.0, 0.0099, 0.01, 0.015, 0.0201, 0.049, 0.05, 0.09]))
    assert got[:, 0].tolist() == [0.0, 0.0, 0.1, 0.1, 0.2, 0.2, 0.3, 0.3]
    assert got[:, 1].tolist() == [0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 1.0, 1.0]
    assert rec.command(0.03) == (0.2, 0.0)


def test_a_timeout_stops_a_command_held_too_long_as_the_engine_driver_does():
    rec = RecordedCommand("r", np.array([0.0, 1.0]), np.array([0.3, 0.2]), np.zeros(2),
                          duration=2.0, timeout=0.5)
    got = rec.commands(np.array([0.2, 0.5, 0.51, 0.99, 1.0, 1.4, 1.6]))[:, 0]
    assert got.tolist() == [0.3, 0.3, 0.0, 0.0, 0.2, 0.2, 0.0]


def test_the_duration_defaults_to_the_last_sample():
    rec = RecordedCommand("r", np.array([0.0, 2.5]), np.zeros(2), np.zeros(2))
    assert rec.duration == 2.5


@pytest.mark.parametrize("t, v, w, words", [
    ([0.0, 1.0], [0.1], [0.0, 0.0], "one length"),
    ([1.0, 0.5], [0.1, 0.1], [0.0, 0.0], "not in order"),
    ([0.0, 1.0], [0.1, float("nan")], [0.0, 0.0], "not finite"),
    ([0.0], [0.1], [0.0], "duration"),
])
def test_a_series_it_cannot_hold_is_refused_naming_it(t, v, w, words):
    with pytest.raises(MilError, match=words) as error:
        RecordedCommand("bag_x", np.array(t), np.array(v), np.array(w))
    assert "bag_x" in str(error.value)


def test_the_reported_currents_of_a_run_are_the_engine_drivers_bit_for_bit():
    # the low-pass over the recorded steps against the plant's own, step by step
    params = PlantParams(m=250.0, tau_I=0.005)
    profile = scenario("S_REV")
    run = run_mil(profile, params, seed=2, duration=6.0)
    plant = Plant(params, 2, profile.caster_angle)
    want = np.empty((len(run.t), 2))
    speeds = np.empty((len(run.t), 2))
    for k, (v, w) in enumerate(run.cmd.tolist()):
        plant.step(v, w)
        want[k] = plant.reported_currents()
        speeds[k] = plant.motor_speeds()
    assert np.array_equal(reported_currents(run), want)
    assert np.array_equal(motor_speeds(run), speeds)
    # the low-pass lags the controller's current: not the same numbers
    assert not np.array_equal(want, run.state["I"])


def test_without_the_low_pass_the_reported_current_is_the_controllers():
    run = run_mil(scenario("S_REV"), PlantParams(tau_I=0.0), duration=2.0)
    assert np.array_equal(reported_currents(run), run.state["I"])


def test_with_compliance_the_motor_speeds_are_the_motors_not_the_wheels():
    params = PlantParams(compliance=1)
    run = run_mil(scenario("S_REV"), params, duration=3.0)
    plant = Plant(params, 1)
    for v, w in run.cmd.tolist():
        plant.step(v, w)
    assert motor_speeds(run)[-1].tolist() == list(plant.motor_speeds())
    assert not np.array_equal(motor_speeds(run), run.state["Omega"])
