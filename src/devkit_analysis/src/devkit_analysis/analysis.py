"""Segments of a DevKit profile and the metrics of each, from bag arrays.

Pure numpy: the measured vehicle state comes from the motor speeds through
the driven-wheel kinematics (paper §5.1, as_core.kinematics); segments are
found from the commands on /velDes alone, so a real DevKit bag works too.

A number is given only for a segment the bag holds whole (`check_segment`):
its start and its end are in the bag, and every topic the run needs speaks
throughout the segment's window. The topics a run needs are /velDes and the
engine data, and /velDesFil in a run with the Path Filter. A run is taken as
filtered when its name says `filter-on` (the DevKit launch names its bags so),
or, when the name says neither `filter-on` nor `filter-off`, when it holds
/velDesFil at all: the filter publishes from its first command on, so a filter
that dies mid-run leaves /velDesFil stopping inside a segment, which makes the
segment incomplete instead of a run "without the filter".
"""
from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np

from as_core.kinematics import body_motion_from_wheels
from as_core.motion import (
    STILL,
    command_segments,
    current_metrics,
    flip_directions,
    flip_times,
    turn_metrics,
)
from as_sim.params import PlantParams

from .bagio import COMMAND, ENGINE, FILTERED, GAP_FACTOR, TRUTH, BagData
from .errors import VehicleError

CASTERS = ("LF", "RF", "LB", "RB")
FILTER_TAG = r"filter-(on|off|feedback)(?![A-Za-z0-9])"  # in a bag's name, as the launch writes it
# The filter of a run by its tag: none, the paper's Path Filter, the feedback filter.
FILTER_KINDS = {"off": "none", "on": "paper", "feedback": "feedback"}
SIDES = ("off", "on", "feedback")  # a run's side in a comparison, as its tag says
TAIL = 1.0
"""s after the last segment's return to rest that its window runs on: the
vehicle stops, and its currents settle, within it."""
MAX_GAP = 0.25
"""s: a needed topic silent for longer inside a segment's window (or for longer
than GAP_FACTOR of its median periods, when that is longer) makes the segment
incomplete. Half the DevKit engine driver's command hold (its cmd_timeout,
0.5 s): a shorter silence of the command cannot have stopped the vehicle,
and a rospy hiccup under load (tens of ms, more in fast simulated time) is
not mistaken for a dead node."""

_PLANT = PlantParams()


@dataclass(frozen=True)
class Vehicle:
    """What the analysis needs of the vehicle; the defaults are the simulated
    DevKit's (as_sim.PlantParams), the command line overrides them for a
    real vehicle.

    Raises:
        VehicleError: a constant that is not a finite number > 0.
    """

    gear: float = _PLANT.N_g                      # motor to wheel, N_g
    wheel_radius: float = _PLANT.r_w              # m
    gauge: float = _PLANT.gauge                   # m
    torque_limit: float = _PLANT.T_max            # N m at the wheel
    torque_per_ampere: float = _PLANT.K_I         # N m at the wheel per motor A

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise VehicleError(f.name, value)

    @property
    def current_limit(self) -> float:
        """The motor current at the torque limit, A (the plateau of Fig. 12's peaks)."""
        return self.torque_limit / self.torque_per_ampere


@dataclass
class Segment:
    """One motion segment of the commands on /velDes.

    `start` is the first moving command, `end` the first command back at rest,
    `until` the end of the window the metrics look at (the next segment's
    start, or `end` + TAIL). `starts_in_bag`/`ends_in_bag` are False when the
    bag's first (last) command is already (still) moving.
    """

    kind: str            # forward, backward, turn_cw, turn_ccw, arc
    start: float
    end: float
    v: float             # plateau command
    w: float
    after: str = ""      # kind of the segment before, "" for the first
    until: float = 0.0
    starts_in_bag: bool = True
    ends_in_bag: bool = True

    def label(self) -> str:
        """`kind after kind` for messages."""
        return self.kind + (f" after {self.after}" if self.after else "")


@dataclass
class SegmentMetrics:
    """The numbers of one segment; all None when the segment is incomplete."""

    run: str
    index: int
    kind: str
    after: str
    start_s: float
    complete: bool
    peak_current_left_A: float | None = None
    peak_current_right_A: float | None = None
    rms_current_A: float | None = None
    time_at_torque_limit_s: float | None = None
    time_to_command_s: float | None = None
    oscillation_amplitude: float | None = None
    oscillation_decay: float | None = None
    flip_times_s: dict = field(default_factory=dict)
    flip_directions: dict = field(default_factory=dict)
    yaw_fraction: float | None = None
    centre_travel_m: float | None = None
    incomplete: list[str] = field(default_factory=list)


def measured_state(bag: BagData, vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, v, w) of the vehicle from the engine data's motor speeds (rpm).

    Args:
        bag: a bag with engine data.
        vehicle: gear, wheel radius and gauge.
    """
    e = bag.topics[ENGINE]
    to_wheel = 2.0 * math.pi / 60.0 / vehicle.gear
    # the kinematics are written for floats and hold for arrays element-wise
    left: Any = e["speed_left"] * to_wheel
    right: Any = e["speed_right"] * to_wheel
    v, w = body_motion_from_wheels(left, right, vehicle.gauge, vehicle.wheel_radius)
    return e.t, np.asarray(v), np.asarray(w)


def find_segments(bag: BagData) -> list[Segment]:
    """Motion segments from the commands: spans of |v| or |w| above STILL.

    Args:
        bag: a bag with /velDes.
    """
    c = bag.topics[COMMAND]
    segments: list[Segment] = []
    for kind, first, stop, v_p, w_p in command_segments(c["v"], c["w"]):
        last = min(stop, len(c) - 1)
        segments.append(Segment(kind, float(c.t[first]), float(c.t[last]), v_p, w_p,
                                segments[-1].kind if segments else "",
                                starts_in_bag=first > 0, ends_in_bag=stop < len(c)))
    following_of: list[Segment | None] = [*segments[1:], None] if segments else []
    for seg, following in zip(segments, following_of, strict=True):
        seg.until = following.start if following is not None else seg.end + TAIL
    return segments


def run_facts(bag: BagData) -> dict:
    """Mass and filter of a run: from its name where it tells, else (the
    filter) from whether it holds /velDesFil at all (see the module's doc).

    Args:
        bag: the run.

    Returns:
        {"mass_kg": float or None, "filter": bool, "side": "off", "on" or
        "feedback" (SIDES), "filter_kind": "none", "paper" or "feedback"}; a
        run whose name does not tell, with /velDesFil, counts as the paper's.
    """
    m = re.search(r"(\d+(?:\.\d+)?)kg", bag.name)
    on = re.search(FILTER_TAG, bag.name)
    side = on.group(1) if on else ("on" if FILTERED in bag.topics else "off")
    return {"mass_kg": float(m.group(1)) if m else None, "filter": side != "off",
            "side": side, "filter_kind": FILTER_KINDS[side]}


def filter_notes(bag: BagData, facts: dict) -> list[str]:
    """Lines saying how the run's filter was told where that is not plain.

    Args:
        bag: the run.
        facts: its run_facts.
    """
    has = FILTERED in bag.topics
    said = re.search(FILTER_TAG, bag.name)
    if said and facts["filter"] and not has:
        return [(f"{bag.path}: named filter-{facts['side']} but holds no {FILTERED}: the Path "
                 f"Filter published nothing, so no segment of it has the filtered command")]
    if said and not facts["filter"] and has:
        return [(f"{bag.path}: named filter-off but holds {FILTERED}: taken as a run without "
                 f"the Path Filter, as its name says")]
    if not said and not has:
        return [f"{bag.path}: no {FILTERED}: taken as a run without the Path Filter"]
    if not said:
        return [f"{bag.path}: holds {FILTERED}: taken as a run with the Path Filter"]
    return []


def needed_topics(facts: dict) -> tuple[str, ...]:
    """The topics a run's segments must have throughout to be analysed.

    Args:
        facts: the run's run_facts.
    """
    return (COMMAND, FILTERED, ENGINE) if facts["filter"] else (COMMAND, ENGINE)


def silent_spans(t: np.ndarray, t0: float, t1: float, limit: float) -> list[tuple[float, float]]:
    """The spans of [t0, t1] longer than `limit` in which no message was stamped.

    Args:
        t: a topic's stamps, sorted.
        t0, t1: the window, s.
        limit: the longest silence that is no gap, s.

    Returns:
        (from, to) of each gap, the window's edges counting as its ends.
    """
    inside = t[(t >= t0) & (t <= t1)]
    points = np.concatenate(([t0], inside, [t1]))
    gaps = np.flatnonzero(np.diff(points) > limit)
    return [(float(points[k]), float(points[k + 1])) for k in gaps]


def gap_limit(t: np.ndarray, max_gap: float) -> float:
    """The silence that makes a gap for a topic: max_gap, or GAP_FACTOR of its
    median period for a slow topic.

    Args:
        t: the topic's stamps, sorted.
        max_gap: see MAX_GAP.
    """
    period = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    return max(max_gap, GAP_FACTOR * period)


def check_segment(bag: BagData, seg: Segment, needed: tuple[str, ...],
                  max_gap: float = MAX_GAP) -> list[str]:
    """Why the segment's numbers cannot be given; [] when it is whole.

    Args:
        bag: the run.
        seg: one of its segments.
        needed: the topics it must have throughout its window (needed_topics).
        max_gap: see MAX_GAP.

    Returns:
        One reason per missing piece, naming the topic and the time span.
    """
    reasons = []
    if not seg.starts_in_bag:
        reasons.append(f"{COMMAND} is already moving at its first message ({seg.start:.3f} s): "
                       f"the segment's start is not in the bag")
    if not seg.ends_in_bag:
        reasons.append(f"{COMMAND} is still moving at its last message ({seg.end:.3f} s): the "
                       f"segment's end is not in the bag")
    for topic in needed:
        data = bag.topics.get(topic)
        if data is None or not len(data):
            reasons.append(f"{topic}: no message in the whole bag")
            continue
        gaps = silent_spans(data.t, seg.start, seg.until, gap_limit(data.t, max_gap))
        for a, b in gaps:
            edge = f" (its last message is at {data.t[-1]:.3f} s)" if a >= data.t[-1] else \
                f" (its first message is at {data.t[0]:.3f} s)" if b <= data.t[0] else ""
            reasons.append(f"{topic}: no message from {a:.3f} to {b:.3f} s{edge}")
        inside = _window(data.t, seg.start, seg.until)
        if not gaps and not inside.any():
            reasons.append(f"{topic}: no message in the segment's window")
        bad = inside & ~np.all([np.isfinite(x) for x in data.fields.values()], axis=0)
        if bad.any():
            reasons.append(f"{topic}: {int(bad.sum())} messages with values that are not finite "
                           f"(NaN or inf) from {data.t[bad][0]:.3f} to {data.t[bad][-1]:.3f} s")
    return reasons


def _window(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    return (t >= t0) & (t < t1)


def _numbers(bag: BagData, seg: Segment, vehicle: Vehicle, measured: tuple) -> dict:
    """The metrics of one whole segment over [seg.start, seg.until)."""
    e = bag.topics[ENGINE]
    t_m, v_m, w_m = measured
    sel = _window(e.t, seg.start, seg.until)
    period = float(np.median(np.diff(e.t))) if len(e.t) > 1 else 0.0
    currents = current_metrics(e["current_left"][sel], e["current_right"][sel],
                               e["torque_left"][sel], e["torque_right"][sel],
                               vehicle.torque_limit, period)
    turning = seg.kind.startswith("turn")
    target = seg.w if turning else seg.v
    in_window = _window(t_m, seg.start, seg.until)
    signal, ts = (w_m if turning else v_m)[in_window], t_m[in_window]
    reach = np.flatnonzero(np.abs(signal - target) <= 0.1 * abs(target)) \
        if target else np.array([], dtype=int)
    amplitude = decay = None
    if reach.size:
        excess = signal[reach[0]:] * math.copysign(1.0, target) - abs(target)
        amplitude = float(max(0.0, excess.max()))
        peaks = [k for k in range(1, len(excess) - 1)
                 if excess[k] > excess[k - 1] and excess[k] >= excess[k + 1] and excess[k] > 0]
        if len(peaks) >= 2:
            decay = float(excess[peaks[1]] / excess[peaks[0]])
    flips: dict[str, float | None] = {}
    ways: dict[str, int | None] = {}
    turn: dict[str, float | None] = {}
    if TRUTH in bag.topics:
        g = bag.topics[TRUTH]
        gs = _window(g.t, seg.start, seg.until)
        if gs.any():
            phi = np.column_stack([g[f"phi_{c}"][gs] for c in CASTERS])
            times = flip_times(g.t[gs], phi)
            flips = {c: (x - seg.start if x is not None else None)
                     for c, x in zip(CASTERS, times, strict=True)}
            ways = dict(zip(CASTERS, flip_directions(g.t[gs], phi), strict=True))
            if turning:
                c = bag.topics[COMMAND]
                cs = _window(c.t, seg.start, seg.until)
                turn = turn_metrics(c.t[cs], c["w"][cs], g["x"][gs], g["y"][gs], g["theta"][gs])
    return {
        **currents,
        "time_to_command_s": float(ts[reach[0]] - seg.start) if reach.size else None,
        "oscillation_amplitude": amplitude, "oscillation_decay": decay, "flip_times_s": flips,
        "flip_directions": ways, "yaw_fraction": turn.get("yaw_fraction"),
        "centre_travel_m": turn.get("centre_travel_m")}


def segment_metrics(bag: BagData, segments: list[Segment], vehicle: Vehicle,
                    needed: tuple[str, ...] = (COMMAND, ENGINE),
                    max_gap: float = MAX_GAP) -> list[SegmentMetrics]:
    """The metrics of each segment, None for those the bag does not hold whole.

    Args:
        bag: the run (with /velDes and engine data).
        segments: its segments (find_segments).
        vehicle: the vehicle constants.
        needed: the topics each segment must have throughout (needed_topics).
        max_gap: see MAX_GAP.

    Returns:
        One SegmentMetrics per segment, in order; `incomplete` holds one line per
        reason, naming the bag, the segment, the topic and the time span.
    """
    measured = measured_state(bag, vehicle)
    out = []
    for i, seg in enumerate(segments):
        reasons = check_segment(bag, seg, needed, max_gap)
        m = SegmentMetrics(bag.name, i, seg.kind, seg.after, round(seg.start, 4), not reasons)
        if reasons:
            m.incomplete = [f"{bag.path}: segment {i} ({seg.label()}, {seg.start:.3f}-"
                            f"{seg.until:.3f} s) incomplete, left out: {r}" for r in reasons]
        else:
            for key, value in _numbers(bag, seg, vehicle, measured).items():
                setattr(m, key, value)
        out.append(m)
    return out


@dataclass
class RunAnalysis:
    """One bag analysed: its facts, segments and their metrics."""

    bag: BagData
    facts: dict
    segments: list[Segment]
    metrics: list[SegmentMetrics]

    @property
    def complete(self) -> list[SegmentMetrics]:
        """The metrics of the segments the bag holds whole."""
        return [m for m in self.metrics if m.complete]

    def problems(self) -> list[str]:
        """Every line that keeps a number of this run from being given."""
        return self.bag.problems + [line for m in self.metrics for line in m.incomplete]


def analyse_run(bag: BagData, vehicle: Vehicle, max_gap: float = MAX_GAP) -> RunAnalysis:
    """Facts, segments and metrics of one bag; a bag without /velDes or engine
    data (see its problems) gets none.

    Args:
        bag: as read_bag gives it.
        vehicle: the vehicle constants.
        max_gap: see MAX_GAP.
    """
    facts = run_facts(bag)
    bag.notes.extend(filter_notes(bag, facts))
    if COMMAND not in bag.topics or ENGINE not in bag.topics:
        return RunAnalysis(bag, facts, [], [])
    segments = find_segments(bag)
    if not segments:
        bag.notes.append(f"{bag.path}: {COMMAND} never asks for motion (|v| and |w| at most "
                         f"{STILL:g}): no segment")
    metrics = segment_metrics(bag, segments, vehicle, needed_topics(facts), max_gap)
    return RunAnalysis(bag, facts, segments, metrics)


METRIC_KEYS = ("peak_current_left_A", "peak_current_right_A", "rms_current_A",
               "time_at_torque_limit_s", "time_to_command_s", "oscillation_amplitude")


def ratios(with_filter: list[SegmentMetrics], without: list[SegmentMetrics]) -> list[dict]:
    """filter / no-filter for each metric of segments that match in order,
    kind and the kind before, and that both runs hold whole.

    Args:
        with_filter, without: the metrics of the two runs, in segment order.
    """
    out = []
    # not strict: a run cut short has fewer segments, and pairs end with it
    for a, b in zip(with_filter, without, strict=False):
        if (a.kind, a.after) != (b.kind, b.after) or not (a.complete and b.complete):
            continue
        row: dict = {"index": a.index, "kind": a.kind, "after": a.after}
        for key in METRIC_KEYS:
            x, y = getattr(a, key), getattr(b, key)
            row[key] = round(x / y, 4) if x is not None and y not in (None, 0.0) else None
        out.append(row)
    return out


def as_dict(m: SegmentMetrics) -> dict:
    """The metrics as a dict for the tables, floats rounded to 5 decimals.

    Args:
        m: one segment's metrics.
    """
    d = asdict(m)
    for key, value in d.items():
        if isinstance(value, float):
            d[key] = round(value, 5)
    return d
