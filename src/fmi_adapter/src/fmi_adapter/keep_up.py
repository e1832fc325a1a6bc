"""Stepping an FMU to ROS time within a budget of wall time, and saying so
when it cannot keep up.

A node's timer calls :meth:`CatchUp.advance` with the current ROS time. The
FMU is stepped there in chunks of a few thousand steps; after each chunk the
adapter's lock is free (a shutdown closing the adapter gets in) and the
wall time is checked. When one update's budget is spent before ROS time is
reached, the node publishes what it has and goes on at the next update,
rather than vanishing into one call whose length grows without bound (a
1 µs step on a pendulum, say). That the FMU lags is reported, throttled,
with the figures. Plain Python with an injectable clock: tested without ROS.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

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
    """

    def __init__(self, adapter: Any, budget: float, report: Callable[[str], None] | None = None,
                 report_period: float = 5.0, clock: Callable[[], float] = time.monotonic,
                 chunk: int = CHUNK_STEPS):
        if not budget > 0.0:
            raise ValueError(f"budget {budget} must be > 0 s")
        self.adapter, self.budget, self.chunk = adapter, budget, chunk
        self.report, self._report_period, self._clock = report, report_period, clock
        self._last_report: float | None = None
        self.lag = 0.0  # s of ROS time the FMU was behind at the end of the last advance

    def advance(self, target: Any) -> bool:
        """Step toward ROS time `target` (rospy.Time or seconds); True if reached.

        Raises:
            what do_steps_until raises (AdapterStateError once the adapter is closed).
        """
        adapter = self.adapter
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
        if self.report and (self._last_report is None
                             or now - self._last_report >= self._report_period):
            self._last_report = now
            wall = now - start
            rate = stepped / wall if wall > 0 else float("inf")
            step = adapter.get_step_size().to_sec()
            self.report(f"falling behind real time: the FMU is {self.lag:.3f} s behind ROS "
                         f"time; it steps at {rate:.3g} s of FMU time per s of wall time "
                         f"({stepped / step:.0f} steps of {step:g} s in {wall:.3g} s); "
                         "a larger ~step_size keeps up")
        return False
