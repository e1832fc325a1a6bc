"""Keeping simulated time to a real-time factor, without ROS."""
from __future__ import annotations

import time
from collections.abc import Callable


class Pacer:
    """Keeps simulated time at `real_time_factor` times wall time and tells
    when it cannot.

    Args:
        real_time_factor: > 0: simulated seconds per wall second; 0: no pacing.
        clock: the wall clock (time.monotonic; tests inject their own).
        sleep: how to wait (time.sleep).
        report: called with a message when the loop falls behind, at most
            every `report_period` wall seconds.

    Raises:
        ValueError: a negative or NaN factor.
    """

    def __init__(self, real_time_factor: float, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep,
                 report: Callable[[str], None] | None = None, report_period: float = 5.0):
        if not real_time_factor >= 0.0:
            raise ValueError(f"real_time_factor {real_time_factor} must be >= 0")
        self.real_time_factor = real_time_factor
        self._clock, self._sleep, self._report = clock, sleep, report
        self._report_period = report_period
        self._wall_start = clock()
        self._sim_start: float | None = None
        self._last_report = self._wall_start
        self.behind = 0.0  # s of wall time behind the asked pace, at the last check

    def pace(self, sim_time: float) -> None:
        """Wait until wall time allows `sim_time`; report when behind."""
        if self._sim_start is None:
            self._sim_start = sim_time
        if self.real_time_factor <= 0.0:
            return
        elapsed_sim = sim_time - self._sim_start
        now = self._clock()
        ahead = elapsed_sim / self.real_time_factor - (now - self._wall_start)
        if ahead > 0.0:
            self.behind = 0.0
            self._sleep(ahead)
            return
        self.behind = -ahead
        # behind by more than a tenth of the elapsed wall time: it cannot keep up
        wall = now - self._wall_start
        if self._report and wall > 1.0 and self.behind > 0.1 * wall \
                and now - self._last_report >= self._report_period:
            self._last_report = now
            achieved = elapsed_sim / wall if wall > 0 else 0.0
            self._report(f"falling behind: {achieved:.2f}x real time instead of "
                         f"{self.real_time_factor:g}x ({self.behind:.1f} s behind after "
                         f"{wall:.1f} s)")
