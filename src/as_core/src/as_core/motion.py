"""What a motion is and what its casters did: the one home of the facts that
the command profiles, the MiL runner and the bag analysis all judge by.

- The kind of a motion segment (forward, backward, turn on the spot CW or
  CCW, arc) from its plateau command (paper §5.1's segments).
- The stretches of a sampled command trace in which the vehicle is told to move.
- The caster flip: a caster swings round when its wheel's rolling direction
  passes from ahead of the swivel axis to behind it, |phi| through pi/2
  (design note §2.4); the time of the first flip is what Fig. 13 and the
  acceptance tests look at.

Plain numpy, no ROS.
"""
from __future__ import annotations

import math

import numpy as np

STILL = 0.01
"""|v| in m/s or |w| in rad/s at or below which a sampled command is rest:
the commands of a recorded run are never exactly zero when ramping, and a
DevKit's joystick dead band is about this wide."""


def motion_kind(v: float, w: float, still: float = 0.0) -> str:
    """The kind of a segment whose plateau command is (v, w).

    Args:
        v: linear command, m/s (REP 103: positive forward).
        w: angular command, rad/s (positive CCW).
        still: |v| or |w| at or below it counts as zero; 0 for exact profiles,
            STILL for sampled commands.

    Returns:
        "turn_cw" or "turn_ccw" when v is zero (on the spot), "forward" or
        "backward" when w is zero, else "arc".
    """
    if abs(v) <= still:
        return "turn_cw" if w < 0 else "turn_ccw"
    if abs(w) <= still:
        return "forward" if v > 0 else "backward"
    return "arc"


def motion_spans(v: np.ndarray, w: np.ndarray,
                 still: float = STILL) -> list[tuple[int, int]]:
    """The index spans of a sampled command in which it asks for motion.

    Args:
        v, w: the command samples, in time order.
        still: the rest threshold (see STILL).

    Returns:
        (first, stop) per span: first is the first moving sample, stop the
        first sample at rest after it, or len(v) when the trace ends moving.
        A sample that is not finite (NaN) is no rest: it would otherwise end a
        segment and start a new one in the middle of a motion.
    """
    v, w = np.asarray(v, dtype=float), np.asarray(w, dtype=float)
    moving = ~((np.abs(v) <= still) & (np.abs(w) <= still))
    step = np.diff(np.concatenate(([0], moving.astype(np.int8), [0])))
    return list(zip(np.flatnonzero(step == 1).tolist(), np.flatnonzero(step == -1).tolist(), strict=True))


def command_segments(v: np.ndarray, w: np.ndarray,
                     still: float = STILL) -> list[tuple[str, int, int, float, float]]:
    """The motion segments of a sampled command, with their kind and plateau.

    Args:
        v, w: the command samples, in time order.
        still: the rest threshold (see STILL).

    Returns:
        (kind, first, stop, v_plateau, w_plateau) per span of motion_spans
        that asks for motion with finite values: the plateau is the largest
        |v| and |w| of the span (NaN and infinite samples count as 0 there).
    """
    v, w = np.asarray(v, dtype=float), np.asarray(w, dtype=float)
    out = []
    for first, stop in motion_spans(v, w, still):
        last = min(stop, len(v) - 1)
        vs = np.nan_to_num(v[first:last + 1], nan=0.0, posinf=0.0, neginf=0.0)
        ws = np.nan_to_num(w[first:last + 1], nan=0.0, posinf=0.0, neginf=0.0)
        if not (np.any(np.abs(vs) > still) or np.any(np.abs(ws) > still)):
            continue    # NaN commands at rest: no motion
        v_p, w_p = float(vs[np.argmax(np.abs(vs))]), float(ws[np.argmax(np.abs(ws))])
        out.append((motion_kind(v_p, w_p, still), first, stop, v_p, w_p))
    return out


def _first_flips(phi: np.ndarray) -> list[int | None]:
    """Per column of `phi`, the first sample whose |phi| lies on the other
    side of pi/2 than the first sample's, or None."""
    angles = np.asarray(phi, dtype=float)
    if angles.ndim == 1:
        angles = angles[:, None]
    out: list[int | None] = []
    for column in angles.T:
        if not column.size:
            out.append(None)
            continue
        behind = np.abs(column) > math.pi / 2
        crossed = np.flatnonzero(behind != behind[0])
        out.append(int(crossed[0]) if crossed.size else None)
    return out


def flip_times(t: np.ndarray, phi: np.ndarray) -> list[float | None]:
    """The first time each caster flips.

    Args:
        t: sample times, s, increasing.
        phi: caster angles, rad, one row per sample and one column per caster
            (a 1-D array for a single caster).

    Returns:
        Per caster, the first t at which |phi| lies on the other side of pi/2
        than at the first sample, or None when it never does (or there is no
        sample).
    """
    return [None if k is None else float(t[k]) for k in _first_flips(phi)]

def flip_directions(t: np.ndarray, phi: np.ndarray) -> list[int | None]:
    """The way each caster swings at its first flip (see flip_times).

    Args:
        t: sample times, s, increasing (as for flip_times; not needed here).
        phi: caster angles, rad, one row per sample and one column per caster.

    Returns:
        Per caster, the sign of its angle at the first sample past the flip
        (+1: it swung round through +pi/2, -1: through -pi/2), or None when it
        never flips. A caster leaving 0 at +1 turned CCW; one leaving +-pi at
        +1 turned CW.
    """
    angles = np.asarray(phi, dtype=float)
    if angles.ndim == 1:
        angles = angles[:, None]
    return [None if k is None else int(math.copysign(1.0, angles[k, i]))
            for i, k in enumerate(_first_flips(angles))]

def current_metrics(current_left: np.ndarray, current_right: np.ndarray,
                    torque_left: np.ndarray, torque_right: np.ndarray, torque_limit: float,
                    period: float) -> dict[str, float]:
    """The motor-current figures of a stretch of engine data (paper Fig. 12).

    Args:
        current_left, current_right: motor currents, A.
        torque_left, torque_right: wheel torques, N m.
        torque_limit: the drives' limit at the wheel, N m.
        period: s per sample.

    Returns:
        peak_current_left_A, peak_current_right_A (peak |I| per side),
        rms_current_A (over both sides) and time_at_torque_limit_s (samples
        where either wheel is at the limit, within 1e-6 N m, times `period`).
    """
    il, ir = np.asarray(current_left, dtype=float), np.asarray(current_right, dtype=float)
    torque = np.abs(np.column_stack([torque_left, torque_right]))
    at_limit = np.any(torque >= torque_limit - 1e-6, axis=1)
    return {"peak_current_left_A": float(np.abs(il).max()),
            "peak_current_right_A": float(np.abs(ir).max()),
            "rms_current_A": float(np.sqrt(np.mean((il ** 2 + ir ** 2) / 2.0))),
            "time_at_torque_limit_s": float(at_limit.sum() * period)}


def turn_metrics(t_command: np.ndarray, w_command: np.ndarray, x: np.ndarray, y: np.ndarray,
                 theta: np.ndarray) -> dict[str, float | None]:
    """How a turn on the spot went: the yaw reached as a share of the yaw
    commanded, and how far the vehicle's centre travelled meanwhile.

    Args:
        t_command, w_command: the commanded yaw rate over the turn's window.
        x, y, theta: the vehicle's pose (world frame) over the same window.

    Returns:
        yaw_fraction (theta's change over the commanded integral of w, None
        when nothing was commanded) and centre_travel_m (the path length of
        the reference point O, m).
    """
    commanded = float(np.trapezoid(w_command, t_command)) if len(t_command) > 1 else 0.0
    theta = np.asarray(theta, dtype=float)
    reached = float(theta[-1] - theta[0]) if theta.size else 0.0
    travel = float(np.sum(np.hypot(np.diff(x), np.diff(y)))) if len(x) > 1 else 0.0
    return {"yaw_fraction": reached / commanded if commanded else None,
            "centre_travel_m": travel}
