"""The clock master's holds (engine_sim_node as clock master), without ROS:
time starts once the recorder listens, and it does not run away from a
commander that stalls (fmi_adapter.ros_time.CommandTether)."""
from __future__ import annotations

import pytest

from as_sim.engine_sim import COMMAND_LEAD, NODE_PARAMS, clock_awaits
from fmi_adapter.ros_time import CommandTether


class WallClock:
    """A wall clock that moves only when slept on; `on_sleep` may act meanwhile."""

    def __init__(self, on_sleep=None):
        self.now = 0.0
        self.on_sleep = on_sleep

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += seconds
        if self.on_sleep:
            self.on_sleep(self.now)


def tether(clock: WallClock, lead=0.25, patience=1.0) -> CommandTether:
    return CommandTether(lead, patience, clock=clock, sleep=clock.sleep, poll=0.01)


def test_before_the_first_command_time_runs_free():
    clock = WallClock()
    t = tether(clock)
    assert not t.holds(100.0)
    assert t.wait(100.0) is False and clock.now == 0.0


def test_time_runs_up_to_the_lead_past_the_last_command_without_waiting():
    clock = WallClock()
    t = tether(clock, lead=0.25)
    t.arrived(2.0)
    assert not t.holds(2.25)            # exactly the lead: allowed
    assert t.holds(2.255)               # one clock period more: waits
    assert t.wait(2.25) is False and clock.now == 0.0


def test_a_stalled_commander_is_waited_for_until_its_next_command():
    # the commander's next command comes 0.3 wall s later: time waits that long, not more
    t: CommandTether

    def command_late(now: float) -> None:
        if now >= 0.3 - 1e-9:
            t.arrived(2.26)

    clock = WallClock(command_late)
    t = tether(clock, lead=0.25, patience=1.0)
    t.arrived(2.0)
    assert t.wait(2.3) is False
    assert clock.now == pytest.approx(0.3, abs=0.011)
    assert t.gave_up == 0 and t.waited == pytest.approx(clock.now)


def test_a_commander_that_ended_does_not_freeze_time():
    clock = WallClock()
    t = tether(clock, lead=0.25, patience=1.0)
    t.arrived(2.0)
    assert t.wait(2.3) is True                       # waited out the patience ...
    assert clock.now == pytest.approx(1.0, abs=0.011)
    assert t.gave_up == 1
    for step in range(1, 200):                       # ... then time runs free
        assert t.wait(2.3 + step * 0.005) is False
    assert clock.now == pytest.approx(1.0, abs=0.011)
    t.arrived(5.0)                                   # a commander back: held again
    assert t.holds(5.3)


def test_a_stop_ends_the_wait_at_once():
    clock = WallClock()
    t = tether(clock)
    t.arrived(2.0)
    assert t.wait(3.0, stop=lambda: True) is False and clock.now == 0.0


@pytest.mark.parametrize("lead, patience", [(0.0, 1.0), (float("nan"), 1.0), (0.25, -1.0),
                                            (0.25, float("inf"))])
def test_a_bad_lead_or_patience_is_refused(lead, patience):
    with pytest.raises(ValueError, match="lead|patience"):
        CommandTether(lead, patience)


def test_the_lead_is_within_the_engine_drivers_timeout():
    # held within the timeout, a stalled commander is waited for before its
    # command looks stale to the engine driver
    assert 0.0 < COMMAND_LEAD < 1.0
    defaults = {p.name: p.default for p in NODE_PARAMS}
    assert defaults["wait_for_commands"] > 0.0 and defaults["wait_for_recorder"] is False


def test_the_clock_waits_for_the_command_publisher_and_the_recorded_topics():
    heard = {"/engine_data": 0, "/sim_truth": 0}
    awaited = clock_awaits("/velDesFil", 1, heard)
    assert awaited is not None and "/engine_data" in awaited and "/sim_truth" in awaited
    assert "/velDesFil" not in awaited
    assert "/velDesFil" in (clock_awaits("/velDesFil", 0, {}) or "")
    assert clock_awaits("/velDesFil", 1, {"/engine_data": 1, "/sim_truth": 0}) \
        == "subscriber of /sim_truth"
    assert clock_awaits("/velDesFil", 1, {"/engine_data": 1, "/sim_truth": 2}) is None
    assert clock_awaits("/velDesFil", 1, {}) is None      # without a recorder: the publisher


def test_the_launch_makes_the_clock_wait_for_the_recorder_when_it_records(tmp_path):
    import subprocess

    from conftest import ROOT
    for record, expected in (("true", "True"), ("false", "False")):
        out = subprocess.run(["roslaunch", "--dump-params", str(ROOT / "launch/devkit.launch"),
                              f"record:={record}", f"bag_dir:={tmp_path}"],
                             capture_output=True, text=True, timeout=60, check=True).stdout
        assert f"/engine_sim/wait_for_recorder: {expected.lower()}" in out.lower(), out
