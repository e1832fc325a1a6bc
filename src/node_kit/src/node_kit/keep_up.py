"""Stepping an FMU to ROS time within a budget of wall time, and saying so
when it cannot keep up.

A node's timer calls :meth:`CatchUp.advance` with the current ROS time. The
FMU is stepped there in chunks of a few thousand steps; after each chunk the
adapter's lock is free (a shutdown closing the adapter gets in) and the
wall time is checked. When one update's budget is spent before ROS time is
reached, the node publishes what it has and goes on at the next update,
rather than vanishing into one call whose length grows without bound (a
1 µs step on a pendulum, say). That the FMU lags is reported, throttled,
with the figures.

A ROS time more than ``CLOCK_RESET_NS`` behind the FMU is a clock set back
(a simulator started again, ``rosbag play --loop``): the FMU cannot step
back, so with a ``restart`` the CatchUp asks for a fresh one started there,
steps that from then on and says so; the one-FMU node and the ``~system``
node (fmi_adapter.system_runner) both restart so. Plain Python with an
injectable clock: tested without ROS.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from .ros_time import CLOCK_RESET_NS


def _ns(t: Any) -> int:
    """Nanoseconds of a rospy Time (what nodes pass) or of seconds (what tests pass);
    the adapter has checked the times it returns, the node's clock gives finite ones."""
    return int(t.to_nsec()) if hasattr(t, "to_nsec") else int(round(float(t) * 1e9))


CHUNK_STEPS = 2000  # steps between two looks at the clock (and two chances to close)


class CatchUp:
    """Steps `adapter` toward ROS times, each call within `budget` wall seconds.

    Args:
        adapter: the FMIAdapter (after exit_initialization_mode).
        budget: wall seconds one advance may step for (a node: its update period).
        report: called with a message when the FMU lags behind, at most
            every `report_period` wall seconds.
        clock: the wall clock (time.monotonic; tests inject their own).
        chunk: steps per do_steps_until call.
        restart: for a clock set back: called with the new ROS time in ns, it
            returns a fresh model (an FMIAdapter or FMISystem) started there
            with its initial values, which this CatchUp steps from then on
            (the caller frees the old one); None: no restart (a model ahead
            of ROS time waits for it).
        restarted: what became of the model, the end of the warning given
            through `report` ("the FMU restarted there from its initial values").
    """

    def __init__(self, adapter: Any, budget: float, report: Callable[[str], None] | None = None,
                 report_period: float = 5.0, clock: Callable[[], float] = time.monotonic,
                 chunk: int = CHUNK_STEPS, restart: Callable[[int], Any] | None = None,
                 restarted: str = "the FMU restarted there"):
        if not budget > 0.0:
            raise ValueError(f"budget {budget} must be > 0 s")
        self.adapter, self.budget, self.chunk = adapter, budget, chunk
        self.report, self._report_period, self._clock = report, report_period, clock
        self.restart, self.restarted = restart, restarted
        self._last_report: float | None = None
        self.lag = 0.0  # s of ROS time the FMU was behind at the end of the last advance

    def advance(self, target: Any) -> bool:
        """Step toward ROS time `target` (rospy.Time or seconds); True if reached.
        A `target` more than CLOCK_RESET_NS behind the model restarts it there
        first (with `restart`; the warning goes to `report`).

        Raises:
            what do_steps_until raises (AdapterStateError once the adapter is
            closed), and what `restart` raises.
        """
        target_ns = _ns(target)
        if self.restart is not None:
            self._restart_if_set_back(target_ns)
        adapter = self.adapter
        ahead_ns = _ns(adapter.get_simulation_time()) - target_ns
        if ahead_ns > adapter.get_step_size().to_nsec() // 2:
            # ROS time set back by less than a restart's CLOCK_RESET_NS (or with no
            # restart): the model cannot step back, so it waits for ROS time
            self._say(self._clock(), lambda: (
                f"ROS time {target_ns / 1e9:.3f} s is {ahead_ns / 1e9:.3f} s behind the "
                "model, which cannot step back: it waits until ROS time is there again (a "
                f"clock set back by more than {CLOCK_RESET_NS / 1e9:g} s restarts it)"))
            self.lag = 0.0
            return False
        start = self._clock()
        deadline = start + self.budget
        sim_start = adapter.get_fmu_time()
        while True:
            if adapter.do_steps_until(target, max_steps=self.chunk):
                self.lag = 0.0
                return True
            now = self._clock()
            if now >= deadline:
                break
        stepped = adapter.get_fmu_time() - sim_start
        target_s = target.to_sec() if hasattr(target, "to_sec") else float(target)
        self.lag = target_s - adapter.get_simulation_time().to_sec()
        wall = now - start

        def falling_behind() -> str:
            rate = stepped / wall if wall > 0 else float("inf")
            step = adapter.get_step_size().to_sec()
            return (f"falling behind real time: the FMU is {self.lag:.3f} s behind ROS time; "
                    f"it steps at {rate:.3g} s of FMU time per s of wall time "
                    f"({stepped / step:.0f} steps of {step:g} s in {wall:.3g} s); "
                    "a larger ~step_size keeps up")
        self._say(now, falling_behind)
        return False

    def _say(self, now: float, message: Callable[[], str]) -> None:
        """Report `message()` unless one was reported within the report period
        (made only when said: the figures cost a little)."""
        if self.report and (self._last_report is None
                            or now - self._last_report >= self._report_period):
            self._last_report = now
            self.report(message())

    def _restart_if_set_back(self, target_ns: int) -> None:
        model_ns = _ns(self.adapter.get_simulation_time())
        if model_ns - target_ns <= CLOCK_RESET_NS:
            return  # a little behind: a race between callbacks, nothing to step
        assert self.restart is not None
        self.adapter = self.restart(target_ns)
        self.lag = 0.0
        if self.report:
            self.report(f"ROS time jumped back from {model_ns * 1e-9:.3f} s to "
                        f"{target_ns * 1e-9:.3f} s: {self.restarted}")
