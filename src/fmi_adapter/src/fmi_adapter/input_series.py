"""Timestamped input samples of one FMU input, and the value they give at a time.

Samples may lie in the future (a trajectory). Between two samples the value
is interpolated linearly or held (zero-order hold); after the last sample it
holds; before the first sample the variable's start or initial value holds.
Samples that time has passed are dropped now and then, except the newest of
them, which a later sample still interpolates from.
"""
from __future__ import annotations

import bisect


class InputSeries:
    """The samples of one input variable, in FMU time (seconds)."""

    __slots__ = ("initial", "interpolate", "_times", "_values", "_cursor")

    def __init__(self, initial: float, interpolate: bool):
        self.initial = initial
        self.interpolate = interpolate
        self._times: list[float] = []
        self._values: list[float] = []
        self._cursor = 0  # index of the newest sample at or before the last query

    def __len__(self) -> int:
        return len(self._times)

    def add(self, time: float, value: float) -> None:
        """Add a sample; a sample at the same time as an earlier one replaces it."""
        times = self._times
        if not times or time > times[-1]:
            times.append(time)
            self._values.append(value)
            return
        k = bisect.bisect_left(times, time)
        if times[k] == time:
            self._values[k] = value
        else:
            times.insert(k, time)
            self._values.insert(k, value)
            self._cursor = -1  # out-of-order samples are rare: seek afresh next time

    def next_time_after(self, time: float) -> float | None:
        """The time of the first sample after `time`, None if there is none."""
        k = bisect.bisect_right(self._times, time)
        return self._times[k] if k < len(self._times) else None

    def value_at(self, time: float) -> float:
        """The input's value at `time`.

        Steps move time forward a little at a time, so the sample found last
        time, or the one after it, is the answer nearly always; anything else
        is found by bisection. Queries may go back in time only as far as the
        sample that held at the latest query: older ones may have been dropped.
        """
        times = self._times
        n = len(times)
        if n == 0 or time < times[0]:
            return self.initial
        k = self._cursor
        if 0 <= k < n and times[k] <= time:
            if k + 1 < n and times[k + 1] <= time:
                k += 1
                if k + 1 < n and times[k + 1] <= time:
                    k = bisect.bisect_right(times, time) - 1
        else:
            k = bisect.bisect_right(times, time) - 1
        if k > 256:
            # Samples that time has passed, but the newest of them, are not
            # needed again: drop them now and then, not at every step.
            del times[:k]
            del self._values[:k]
            n -= k
            k = 0
        self._cursor = k
        if k + 1 == n or not self.interpolate:
            return self._values[k]
        t0 = times[k]
        w = (time - t0) / (times[k + 1] - t0)
        v0 = self._values[k]
        return v0 + w * (self._values[k + 1] - v0)
