"""Command profiles: the scenarios of the design note (§7.7, §8) and the
paper's field-test sequence (§5.1), as named, parameterised trapezoids.

A segment ramps linearly from 0 to its (v, w) over `ramp` seconds from its
start, holds, and ramps back to 0 by its end. Segments do not overlap.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import pairwise

import numpy as np

from .motion import motion_kind


class ProfileError(ValueError):
    """An unknown profile name or an invalid profile parameter."""


@dataclass(frozen=True)
class Segment:
    """One trapezoid of the command: (v, w) held on [start + ramp, end - ramp]."""

    start: float
    end: float
    v: float = 0.0
    w: float = 0.0
    ramp: float = 1.0
    kind: str = ""  # "forward", "backward", "turn_cw", "turn_ccw", "arc"

    def gain(self, t: float) -> float:
        """The share of the segment's command in force at `t`: 0 outside, 1 on
        the plateau, a linear ramp of `ramp` s at either end."""
        if t <= self.start or t >= self.end:
            return 0.0
        if self.ramp <= 0.0:
            return 1.0
        return min(1.0, (t - self.start) / self.ramp, (self.end - t) / self.ramp)


@dataclass(frozen=True)
class Profile:
    """A command profile: (v, w) as a function of time.

    Attributes:
        name: the scenario name.
        segments: the trapezoids, in time order.
        duration: how long to run it, s.
        caster_angle: the casters' angle at the start (the plant's initial state).
        filter_phi_init: the Path Filter's phi_hat_init consistent with it.
    """

    name: str
    segments: tuple[Segment, ...]
    duration: float
    caster_angle: float = 0.0
    filter_phi_init: float = 0.0
    params: dict = field(default_factory=dict)

    def command(self, t: float) -> tuple[float, float]:
        """The commanded (v, w) at time `t`, in m/s and rad/s (0 between segments)."""
        for s in self.segments:
            if s.start < t < s.end:
                g = s.gain(t)
                return g * s.v, g * s.w
        return 0.0, 0.0

    def commands(self, t: np.ndarray) -> np.ndarray:
        """`command` at each of the times `t`, as an (n, 2) array of (v, w):
        the same numbers (min picks one of its arguments, as in Segment.gain)."""
        t = np.asarray(t, dtype=float)
        out = np.zeros((len(t), 2))
        for s in self.segments:
            inside = (t > s.start) & (t < s.end)
            ti = t[inside]
            if s.ramp <= 0.0:
                g = np.ones_like(ti)
            else:
                g = np.minimum(np.minimum(1.0, (ti - s.start) / s.ramp), (s.end - ti) / s.ramp)
            out[inside, 0] = g * s.v
            out[inside, 1] = g * s.w
        return out

    def knots(self) -> list[float]:
        """The times where the command changes its slope, with 0 and the
        duration: it is linear between two of them, so these times and the
        command there describe it whole (an FMI importer's input table)."""
        times = {0.0, self.duration}
        for s in self.segments:
            times.update((s.start, s.start + s.ramp, s.end - s.ramp, s.end))
        return sorted(t for t in times if 0.0 <= t <= self.duration)


class ProfilePlayer:
    """Plays a profile on the grid of its command period, in ns of any clock.

    Sample k is the command k periods after the start, due at start + k
    periods; the start is the first grid point (a multiple of the period) at
    or after the time the player is made. So the commands of a run fall on
    the same times whenever it starts, and two runs see the same samples.
    A player that falls behind skips to the latest due sample, as rospy.Rate
    does, instead of sending a burst of stale ones.

    Args:
        profile: what to play.
        rate: samples per second (> 0).
        now_ns: the time it is made.
    """

    def __init__(self, profile: Profile, rate: float, now_ns: int):
        self.profile = profile
        self.period_ns = max(1, round(1e9 / rate))
        self.start_ns = -(-now_ns // self.period_ns) * self.period_ns
        self.k = 0

    def due_ns(self) -> int:
        """When the next sample is due."""
        return self.start_ns + self.k * self.period_ns

    def rebase(self, now_ns: int) -> None:
        """The clock was set back (a simulator started again, a bag looped):
        go on where the profile left off, the next sample due at the first
        grid point at or after `now_ns` (none played twice, none skipped)."""
        first = -(-now_ns // self.period_ns) * self.period_ns
        self.start_ns = first - self.k * self.period_ns

    def take(self, now_ns: int) -> tuple[int, float, float] | None:
        """The sample to send at `now_ns`: (its due time, v, w); None once played."""
        latest = (now_ns - self.start_ns) // self.period_ns
        if latest > self.k:
            self.k = latest
        t = self.k * self.period_ns / 1e9  # correctly rounded: k / rate
        if t > self.profile.duration:
            return None
        due = self.due_ns()
        self.k += 1
        v, w = self.profile.command(t)
        return due, v, w


def _segments(spec, ramp: float) -> tuple[Segment, ...]:
    out = []
    for start, end, v, w in spec:
        if end - start < 2.0 * ramp:
            raise ProfileError(f"segment [{start}, {end}] is shorter than its two {ramp} s ramps")
        out.append(Segment(start, end, v, w, ramp, motion_kind(v, w)))
    for a, b in pairwise(out):
        if b.start < a.end:
            raise ProfileError(f"segments [{a.start}, {a.end}] and [{b.start}, {b.end}] overlap")
    return tuple(out)


def s_field(v: float = 0.3, w: float = 0.5, hold: float = 5.0, gap: float = 1.0,
            ramp: float = 1.0) -> Profile:
    """The paper's field test (§5.1) and Fig. 9: forward, CW turn on the spot,
    forward, backward, forward, with a standstill gap between segments."""
    t, spec = 0.0, []
    for sv, sw in ((v, 0.0), (0.0, -w), (v, 0.0), (-v, 0.0), (v, 0.0)):
        spec.append((t, t + hold, sv, sw))
        t += hold + gap
    return Profile("S_FIELD", _segments(spec, ramp), duration=t, params=dict(
        v=v, w=w, hold=hold, gap=gap, ramp=ramp))


def s_turn(direction: int = -1, v: float = 0.3, w: float = 0.5, ramp: float = 1.0) -> Profile:
    """Forward on [0, 4], standstill, turn on the spot on [5, 11] (CW for
    direction -1), end at 13 s (§8)."""
    if direction not in (-1, 1):
        raise ProfileError(f"direction must be -1 (CW) or +1 (CCW), not {direction}")
    spec = [(0.0, 4.0, v, 0.0), (5.0, 11.0, 0.0, direction * w)]
    return Profile("S_TURN", _segments(spec, ramp), duration=13.0, params=dict(
        direction=direction, v=v, w=w, ramp=ramp))


def s_rev(v: float = 0.3, ramp: float = 1.0) -> Profile:
    """Forward on [0, 5], then straight backward on [5, 13]: a direct
    reversal through zero at 5 s; end at 14 s (§8, paper Fig. 7)."""
    spec = [(0.0, 5.0, v, 0.0), (5.0, 13.0, -v, 0.0)]
    return Profile("S_REV", _segments(spec, ramp), duration=14.0, params=dict(v=v, ramp=ramp))


def s_bf(v: float = 0.3, ramp: float = 1.0) -> Profile:
    """Backward on [0, 4] with the casters trailing backward (phi = pi), then
    forward on [5, 10]; end at 11 s (§8, paper Fig. 13)."""
    spec = [(0.0, 4.0, -v, 0.0), (5.0, 10.0, v, 0.0)]
    return Profile("S_BF", _segments(spec, ramp), duration=11.0, caster_angle=math.pi,
                   filter_phi_init=math.pi, params=dict(v=v, ramp=ramp))


SCENARIOS: dict[str, Callable[..., Profile]] = {"S_FIELD": s_field, "S_TURN": s_turn, "S_REV": s_rev, "S_BF": s_bf}


def scenario(name: str, **params) -> Profile:
    """The named scenario with its parameters overridden by keyword.

    Raises:
        ProfileError: an unknown name or parameter.
    """
    try:
        make = SCENARIOS[name.upper()]
    except KeyError:
        raise ProfileError(f"unknown scenario {name!r}; known: {', '.join(SCENARIOS)}") from None
    import inspect
    own = list(inspect.signature(make).parameters)
    for given in params:
        if given not in own:  # else Python's TypeError about a function's keyword argument
            takers = [n for n, f in SCENARIOS.items() if given in inspect.signature(f).parameters]
            raise ProfileError(
                f"scenario {name.upper()} has no parameter {given!r} ("
                + (f"its parameters: {', '.join(own)}" if own else "it takes none")
                + (f"; {' and '.join(takers)} {'has' if len(takers) == 1 else 'have'} it"
                   if takers else "") + ")")
    return make(**params)
