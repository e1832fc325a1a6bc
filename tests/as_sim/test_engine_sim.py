"""The engine-driver simulator's core: held commands, timeout, reports."""
import math

import pytest

from as_sim import PlantParams
from as_sim.engine_sim import EngineSimulator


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


def test_nan_commands_are_refused_and_the_old_one_holds():
    sim = EngineSimulator(PlantParams(m=150), start=0.0)
    sim.set_command(0.2, 0.0, 0.0)
    with pytest.raises(ValueError, match="non-finite"):
        sim.set_command(float("nan"), 0.0, 0.1)
    assert sim.command == (0.2, 0.0)
