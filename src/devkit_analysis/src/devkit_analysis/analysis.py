"""Segments of a DevKit profile and the metrics of each, from bag arrays.

Pure numpy: the measured vehicle state comes from the motor speeds through
the driven-wheel kinematics (paper §5.1, as_core.kinematics); segments are
found from the commands on /velDes alone, so a real DevKit bag works too.
"""
from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, field

import numpy as np

from as_core.kinematics import body_motion_from_wheels

from .bagio import COMMAND, ENGINE, FILTERED, TRUTH, BagData

ACTIVE = 0.01          # |v| m/s or |w| rad/s above which a command is motion
CASTERS = ("LF", "RF", "LB", "RB")


@dataclass(frozen=True)
class Vehicle:
    """What the analysis needs of the vehicle (the DevKit's values, design note §5)."""

    gear: float = 20.0
    wheel_radius: float = 0.10
    gauge: float = 0.40
    torque_limit: float = 8.0
    torque_per_ampere: float = 0.44


@dataclass
class Segment:
    kind: str            # forward, backward, turn_cw, turn_ccw, arc
    start: float
    end: float
    v: float             # plateau command
    w: float
    after: str = ""      # kind of the segment before, "" for the first


@dataclass
class SegmentMetrics:
    run: str
    index: int
    kind: str
    after: str
    start_s: float
    peak_current_left_A: float
    peak_current_right_A: float
    rms_current_A: float
    time_at_torque_limit_s: float
    time_to_command_s: float | None
    oscillation_amplitude: float | None
    oscillation_decay: float | None
    flip_times_s: dict = field(default_factory=dict)


def measured_state(bag: BagData, vehicle: Vehicle) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, v, w) of the vehicle from the engine data's motor speeds."""
    e = bag.topics[ENGINE]
    to_wheel = 2.0 * math.pi / 60.0 / vehicle.gear
    v, w = body_motion_from_wheels(e["speed_left"] * to_wheel, e["speed_right"] * to_wheel,
                                   vehicle.gauge, vehicle.wheel_radius)
    return e.t, v, w


def find_segments(bag: BagData) -> list[Segment]:
    """Motion segments from the commands: runs of |v| or |w| above ACTIVE."""
    c = bag.topics[COMMAND]
    active = (np.abs(c["v"]) > ACTIVE) | (np.abs(c["w"]) > ACTIVE)
    edges = np.flatnonzero(np.diff(active.astype(int)))
    starts = list(edges[~active[edges]] + 1) if edges.size else []
    if active.size and active[0]:
        starts = [0] + starts
    segments = []
    for k in starts:
        stop = k + np.argmax(~active[k:]) if np.any(~active[k:]) else len(active) - 1
        v = c["v"][k:stop + 1]
        w = c["w"][k:stop + 1]
        v_p = v[np.argmax(np.abs(v))]
        w_p = w[np.argmax(np.abs(w))]
        if abs(v_p) <= ACTIVE:
            kind = "turn_cw" if w_p < 0 else "turn_ccw"
        elif abs(w_p) <= ACTIVE:
            kind = "forward" if v_p > 0 else "backward"
        else:
            kind = "arc"
        segments.append(Segment(kind, float(c.t[k]), float(c.t[stop]), float(v_p), float(w_p),
                                segments[-1].kind if segments else ""))
    return segments


def _window(t, t0, t1):
    return (t >= t0) & (t < t1)


def segment_metrics(bag: BagData, segments: list[Segment], vehicle: Vehicle) -> list[SegmentMetrics]:
    e = bag.topics[ENGINE]
    t_m, v_m, w_m = measured_state(bag, vehicle)
    out = []
    for i, seg in enumerate(segments):
        end = segments[i + 1].start if i + 1 < len(segments) else seg.end + 1.0
        sel = _window(e.t, seg.start, end)
        il, ir = e["current_left"][sel], e["current_right"][sel]
        if not sel.any():
            continue
        torque = np.abs(np.column_stack([e["torque_left"][sel], e["torque_right"][sel]]))
        at_limit = np.any(torque >= vehicle.torque_limit - 1e-6, axis=1)
        period = float(np.median(np.diff(e.t))) if len(e.t) > 1 else 0.0
        turning = seg.kind.startswith("turn")
        target = seg.w if turning else seg.v
        signal = (w_m if turning else v_m)[_window(t_m, seg.start, end)]
        ts = t_m[_window(t_m, seg.start, end)]
        reach = np.flatnonzero(np.abs(signal - target) <= 0.1 * abs(target)) \
            if target else np.array([])
        time_to = float(ts[reach[0]] - seg.start) if reach.size else None
        amplitude = decay = None
        if reach.size:
            after = signal[reach[0]:] * math.copysign(1.0, target)
            excess = after - abs(target)
            amplitude = float(max(0.0, excess.max()))
            peaks = [k for k in range(1, len(excess) - 1)
                     if excess[k] > excess[k - 1] and excess[k] >= excess[k + 1] and excess[k] > 0]
            if len(peaks) >= 2 and excess[peaks[0]] > 0:
                decay = float(excess[peaks[1]] / excess[peaks[0]])
        flips = {}
        if TRUTH in bag.topics:
            g = bag.topics[TRUTH]
            gs = _window(g.t, seg.start, end)
            for name in CASTERS:
                phi = g[f"phi_{name}"][gs]
                if phi.size:
                    crossed = np.flatnonzero((np.abs(phi) > math.pi / 2) != (abs(phi[0]) > math.pi / 2))
                    flips[name] = float(g.t[gs][crossed[0]] - seg.start) if crossed.size else None
        out.append(SegmentMetrics(
            bag.name, i, seg.kind, seg.after, round(seg.start, 4),
            float(np.abs(il).max()), float(np.abs(ir).max()),
            float(np.sqrt(np.mean((il ** 2 + ir ** 2) / 2.0))),
            float(at_limit.sum() * period), time_to, amplitude, decay, flips))
    return out


def run_facts(bag: BagData) -> dict:
    """Mass and filter of a run, from its name and topics where they tell."""
    m = re.search(r"(\d+(?:\.\d+)?)kg", bag.name)
    on = re.search(r"filter-(on|off)", bag.name)
    if on:
        filtered = on.group(1) == "on"
    elif FILTERED in bag.topics and COMMAND in bag.topics:
        f, c = bag.topics[FILTERED], bag.topics[COMMAND]
        n = min(len(f), len(c))
        filtered = bool(n and np.max(np.abs(f["v"][:n] - c["v"][:n])) > 1e-9)
    else:
        filtered = False
    return {"mass_kg": float(m.group(1)) if m else None, "filter": filtered}


METRIC_KEYS = ("peak_current_left_A", "peak_current_right_A", "rms_current_A",
               "time_at_torque_limit_s", "time_to_command_s", "oscillation_amplitude")


def ratios(with_filter: list[SegmentMetrics], without: list[SegmentMetrics]) -> list[dict]:
    """filter / no-filter for each metric of segments that match in order and kind."""
    out = []
    for a, b in zip(with_filter, without):
        if a.kind != b.kind:
            continue
        row = {"index": a.index, "kind": a.kind, "after": a.after}
        for key in METRIC_KEYS:
            x, y = getattr(a, key), getattr(b, key)
            row[key] = round(x / y, 4) if x is not None and y not in (None, 0.0) else None
        out.append(row)
    return out


def as_dict(m: SegmentMetrics) -> dict:
    d = asdict(m)
    for key, value in d.items():
        if isinstance(value, float):
            d[key] = round(value, 5)
    return d
