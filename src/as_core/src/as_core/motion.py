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
    angles = np.asarray(phi, dtype=float)
    if angles.ndim == 1:
        angles = angles[:, None]
    out: list[float | None] = []
    for column in angles.T:
        if not column.size:
            out.append(None)
            continue
        behind = np.abs(column) > math.pi / 2
        crossed = np.flatnonzero(behind != behind[0])
        out.append(float(t[crossed[0]]) if crossed.size else None)
    return out
