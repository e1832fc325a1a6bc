"""The engine-driver simulator's core: held commands, timeout, reports, and
the node's parameters, all without a master."""
from __future__ import annotations

import math

import pytest

from as_sim import CommandError, PlantParameterError, PlantParams, SettingError
from as_sim.engine_sim import NODE_PARAMS, EngineSimConfig, EngineSimulator, known_param_names
from node_kit.params import ParameterError, check_params


def test_a_command_drives_the_wheels_and_reports_rpm_and_current():
    sim = EngineSimulator(PlantParams(m=150), start=100.0)
    for k in range(31):                 # a command every 0.1 s, as a tracker sends them
        sim.set_command(0.3, 0.0, 100.0 + 0.1 * k)
    sim.advance_to(103.0)
    r = sim.report()
    assert sim.time == pytest.approx(103.0)
    # 0.3 m/s on a 0.1 m wheel is 3 rad/s, 20:1 gear: 573 rpm at the motor
    assert r.speed_left == pytest.approx(3.0 * 20 * 60 / (2 * math.pi), rel=1e-3)
    assert r.speed_right == pytest.approx(r.speed_left, rel=1e-6)
    # steady drive friction b_w * Omega = 0.15 N m is 0.34 A at 0.44 N m/A
    assert r.current_left == pytest.approx(0.05 * 3.0 / 0.44, rel=0.05)


def test_a_stale_command_stops_the_vehicle():
    sim = EngineSimulator(PlantParams(m=150), start=0.0, cmd_timeout=0.5)
    sim.set_command(0.3, 0.0, 0.0)
    sim.advance_to(2.0)
    assert sim.timed_out
    sim.advance_to(6.0)
    assert abs(sim.plant.measured_motion()[0]) < 1e-3


def test_a_clock_set_back_keeps_the_vehicle_and_stops_it_until_a_new_command():
    sim = EngineSimulator(PlantParams(m=150), start=100.0, cmd_timeout=0.5)
    for k in range(21):
        sim.set_command(0.3, 0.0, 100.0 + 0.1 * k)
    sim.advance_to(102.0)
    moving = sim.plant.measured_motion()[0]
    assert moving == pytest.approx(0.3, rel=0.05)
    x_before, t_plant = sim.plant.state.X, sim.plant.t
    # the clock restarts at 50 s: the vehicle neither jumps nor waits 52 s for its old time
    sim.advance_to(50.0)
    assert sim.clock_reset == (pytest.approx(102.0), 50.0)
    assert sim.time == pytest.approx(50.0) and sim.plant.t == pytest.approx(t_plant)
    assert sim.plant.state.X == pytest.approx(x_before)
    sim.advance_to(51.0)          # one second on the new clock: plant time goes on by 1 s
    assert sim.plant.t == pytest.approx(t_plant + 1.0)
    # the old command (from 102 s, "in the future" now) would never time out: it is dropped
    assert abs(sim.plant.measured_motion()[0]) < 0.05
    sim.set_command(0.3, 0.0, 51.0)
    sim.advance_to(51.4)
    assert sim.plant.measured_motion()[0] > 0.1
    sim.advance_to(53.0)          # and the new one times out on the new clock
    assert sim.timed_out


def test_nan_commands_are_refused_and_the_old_one_holds():
    sim = EngineSimulator(PlantParams(m=150), start=0.0)
    sim.set_command(0.2, 0.0, 0.0)
    with pytest.raises(CommandError, match="non-finite"):
        sim.set_command(float("nan"), 0.0, 0.1)
    assert sim.command == (0.2, 0.0)


# ------------------------------------------------------------ timeout notice

def test_the_timeout_is_told_once_then_counted_and_throttled():
    sim = EngineSimulator(PlantParams(m=150), start=0.0, cmd_timeout=0.5)
    assert sim.timeout_notice(now=0.0) is None                  # nothing commanded yet
    sim.set_command(0.3, 0.0, 0.0)
    sim.advance_to(0.4)
    assert sim.timeout_notice(now=0.4) is None                  # still fresh
    sim.advance_to(0.6)
    assert sim.timeout_notice(now=0.6) == "no command for 0.50 s: stopping"
    assert sim.timeout_notice(now=0.7) is None                  # told once
    for k in (1, 2):                                            # a publisher at 1 Hz
        sim.set_command(0.3, 0.0, float(k))
        sim.advance_to(k + 0.9)
    assert sim.timeout_notice(now=3.0) is None                  # within 5 s of the first
    assert sim.timeout_notice(now=5.6) == \
        "no command for 0.50 s: stopping (again: 2 times since the last message)"
    assert sim.timeout_notice(now=20.0) is None                 # nothing new


# ------------------------------------------------------------ report schedule

@pytest.mark.parametrize("rate, count", [(100.0, 100), (300.0, 300), (1000.0, 1000), (1.0, 1)])
def test_reports_come_at_the_rate_of_plant_time(rate, count):
    sim = EngineSimulator(PlantParams(m=150), start=5.0, rate=rate)
    times = []
    sim.advance_to(6.0, on_report=lambda: times.append(sim.plant.t))
    assert len(times) == count                                  # 1 s of plant time
    for k, t in enumerate(times, start=1):
        # the first step at or after k / rate (steps of h = 1 ms)
        assert k / rate - 1e-9 <= t < k / rate + 0.001


def test_reports_keep_their_schedule_across_calls():
    sim = EngineSimulator(PlantParams(m=150), start=0.0, rate=100.0)
    times = []
    for now in (0.0035, 0.0123, 0.0124, 0.05):                  # ticks of any length
        sim.advance_to(now, on_report=lambda: times.append(round(sim.plant.t, 6)))
    assert times == [0.01, 0.02, 0.03, 0.04, 0.05]


def test_a_capped_advance_falls_behind_and_says_how_far():
    sim = EngineSimulator(PlantParams(m=150), start=0.0)
    assert sim.advance_to(10.0, max_steps=100) == 100
    assert sim.time == pytest.approx(0.1)
    assert sim.behind(10.0) == pytest.approx(9.9)
    assert sim.advance_to(0.05) == 0                            # the past: nothing to do
    assert sim.behind(0.05) == 0.0


def test_truth_and_measured_motion_report_the_plant():
    sim = EngineSimulator(PlantParams(m=150), start=2.0, caster_angle=0.5)
    truth = sim.truth()
    assert truth.t == 2.0 and truth.caster_angle == [0.5] * 4
    assert sum(truth.normal_force) == pytest.approx(150 * 9.81)
    assert sim.measured() == (0.0, 0.0)


@pytest.mark.parametrize("kwargs, words", [
    ({"cmd_timeout": 0.0}, "cmd_timeout = 0.0 s must be > 0"),
    ({"cmd_timeout": -1.0}, "cmd_timeout = -1.0 s must be > 0"),
    ({"rate": 0.0}, r"rate = 0.0 Hz must lie in \(0, 1/h = 1000\]"),
    ({"rate": 2000.0}, "rate = 2000.0 Hz"),
    ({"rate": math.nan}, "rate = nan Hz"),
    ({"seed": -1}, "seed = -1 must be an integer >= 0"),
])
def test_the_core_refuses_bad_settings(kwargs, words):
    with pytest.raises(SettingError, match=words):
        EngineSimulator(PlantParams(), start=0.0, **kwargs)


# ------------------------------------------------------------ the node's parameters, no master

def config(**given):
    values = check_params(list(NODE_PARAMS) + PlantParams.specs(), given)
    values.update({k: v for k, v in given.items() if k in ("caster_x", "caster_y")})
    return EngineSimConfig.from_values(values)


def test_defaults_and_the_mass_alias():
    c = config()
    assert (c.rate, c.cmd_timeout, c.seed, c.publish_clock, c.clock_period,
            c.real_time_factor) == (100.0, 0.5, 1, False, 0.01, 10.0)
    assert c.params == PlantParams()
    assert config(mass=150).params.m == 150.0
    assert config(m=200).params.m == 200.0


@pytest.mark.parametrize("given, words", [
    ({"rate": 0}, r"~rate = 0 is invalid: it must be a number in \(0, 1000\] Hz"),
    ({"rate": -10}, "~rate = -10 is invalid"),
    ({"rate": 600, "h": 0.002}, ("~rate = 600.0 is invalid: it must be at most the plant's step "
                                "rate 1/h = 500 Hz")),
    ({"cmd_timeout": -1}, r"~cmd_timeout = -1 is invalid: it must be a number in \(0, 3600\] s"),
    ({"seed": "abc"}, r"~seed = 'abc' is invalid: it must be an integer in \[0, 2147483647\]"),
    ({"seed": 1.5}, "~seed = 1.5 is invalid"),
    ({"mass": "abc"}, r"~mass = 'abc' is invalid: it must be a number in \(0, 2000\] kg"),
    ({"mass": -5}, "~mass = -5 is invalid"),
    ({"mass": 150, "m": 200}, "~mass = 150.0 is invalid: it must be unset or equal to ~m = 200.0"),
    ({"clock_period": 0}, "~clock_period = 0 is invalid"),
    ({"clock_period": 0.0005}, ("~clock_period = 0.0005 is invalid: it must be at least the "
                               "plant step h = 0.001 s")),
    ({"real_time_factor": -1}, (r"~real_time_factor = -1 is invalid: it must be a number in "
                               r"\[0, 1000\]")),
    ({"caster_angle": math.nan}, "~caster_angle = nan is invalid"),
    ({"publish_clock": "maybe"}, "~publish_clock = 'maybe' is invalid: it must be true or false"),
    ({"wait_for_command_publisher": -1}, "~wait_for_command_publisher = -1 is invalid"),
    ({"mu_A": 3}, r"~mu_A = 3 is invalid: it must be a number in \[0, 2\]"),
    ({"h": 0}, r"~h = 0 is invalid: it must be a number in \[1e-05, 0.005\] s"),
    ({"pgs_sweeps": 2.5}, "~pgs_sweeps = 2.5 is invalid: it must be an integer"),
])
def test_each_bad_node_parameter_is_named(given, words):
    with pytest.raises(ParameterError, match=words):
        config(**given)


@pytest.mark.parametrize("given, words", [
    ({"x_G": 1.5}, "x_G = 1.5, y_G = 0 m: the centre of gravity must lie inside"),
    ({"caster_x": [1, 2]}, "caster_x = .* must be 4 numbers"),
    ({"s_adh": 0.5}, "s_adh must not exceed s_slide"),
])
def test_plant_combinations_are_named(given, words):
    with pytest.raises(PlantParameterError, match=words):
        config(**given)


def test_every_parameter_the_node_knows():
    names = known_param_names()
    assert {"mass", "rate", "cmd_timeout", "seed", "caster_angle", "publish_clock",
            "clock_period", "real_time_factor", "wait_for_command_publisher",
            "frame_id"} <= set(names)
    assert set(PlantParams.names()) <= set(names)
