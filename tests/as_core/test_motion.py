"""as_core.motion: the one home of segment kinds, motion spans and caster flips."""
from __future__ import annotations

import math

import numpy as np
import pytest

from as_core.motion import (
    STILL,
    command_segments,
    current_metrics,
    flip_directions,
    flip_times,
    motion_kind,
    motion_spans,
    turn_metrics,
)


@pytest.mark.parametrize("v, w, still, kind", [
    (0.3, 0.0, 0.0, "forward"), (-0.3, 0.0, 0.0, "backward"),
    (0.0, -0.5, 0.0, "turn_cw"), (0.0, 0.5, 0.0, "turn_ccw"), (0.3, 0.5, 0.0, "arc"),
    # a sampled command: a residue within `still` is zero ...
    (0.3, 0.005, STILL, "forward"), (0.008, -0.5, STILL, "turn_cw"),
    # ... but not for an exact profile
    (0.3, 0.005, 0.0, "arc"), (0.3, 0.02, STILL, "arc")])
def test_kind_of_a_plateau(v, w, still, kind):
    assert motion_kind(v, w, still) == kind


def test_spans_of_a_sampled_command():
    v = np.array([0.0, 0.2, 0.3, 0.0, 0.005, 0.0, 0.0, -0.3])
    w = np.array([0.0, 0.0, 0.0, 0.0, 0.0, -0.5, 0.0, 0.0])
    # samples 1-2 move (rest again at 3), 4 is within STILL, 5 turns, 7 moves to the end
    assert motion_spans(v, w) == [(1, 3), (5, 6), (7, 8)]
    assert motion_spans(np.zeros(4), np.zeros(4)) == []
    assert motion_spans(np.full(3, 0.3), np.zeros(3)) == [(0, 3)]
    # a NaN sample is no rest: it neither ends a span nor starts one
    assert motion_spans(np.array([0.0, 0.3, np.nan, 0.3, 0.0]), np.zeros(5)) == [(1, 4)]


def test_flip_times_per_caster():
    t = np.arange(6) * 0.1
    ahead, behind = 0.2, math.pi - 0.2
    phi = np.array([[ahead, behind, ahead, -ahead],
                    [ahead, behind, 1.6, -ahead],      # LB passes pi/2 at 0.1 s
                    [ahead, 1.5, 1.6, -ahead],         # RF comes forward at 0.2 s
                    [ahead, 1.5, ahead, -1.58],        # RB at 0.3 s (|phi| > pi/2)
                    [ahead, behind, ahead, -ahead],
                    [ahead, behind, ahead, -ahead]])
    assert flip_times(t, phi) == [None, pytest.approx(0.2), pytest.approx(0.1),
                                  pytest.approx(0.3)]
    assert flip_times(t, phi[:, 2]) == [pytest.approx(0.1)]
    assert flip_times(t[:0], phi[:0]) == [None] * 4


def test_flip_directions_say_which_way_each_caster_swung():
    t = np.arange(4) * 0.1
    phi = np.array([[0.1, -0.1, math.pi - 0.1, -math.pi + 0.1],
                    [1.7, -0.5, math.pi - 0.5, -math.pi + 0.1],
                    [2.5, -1.7, 1.5, -math.pi + 0.1],    # RF through -pi/2, LB from pi down
                    [3.0, -2.5, 0.5, -math.pi + 0.1]])
    assert flip_directions(t, phi) == [1, -1, 1, None]
    assert flip_directions(t[:0], phi[:0]) == [None] * 4


def test_current_metrics_of_a_hand_made_stretch():
    il = np.array([1.0, -3.0, 2.0, 0.0])
    ir = np.array([-1.0, 1.0, -4.0, 0.0])
    tl = np.array([0.0, -8.0, 7.9999995, 1.0])           # at the limit within 1e-6 N m
    tr = np.array([8.0, 0.0, 0.0, 0.0])
    m = current_metrics(il, ir, tl, tr, torque_limit=8.0, period=0.01)
    assert m["peak_current_left_A"] == 3.0 and m["peak_current_right_A"] == 4.0
    assert m["rms_current_A"] == pytest.approx(math.sqrt((1 + 9 + 4 + 0 + 1 + 1 + 16 + 0) / 8))
    assert m["time_at_torque_limit_s"] == pytest.approx(0.03)


def test_turn_metrics_of_a_quarter_turn_and_a_short_drive():
    t = np.linspace(0.0, 2.0, 201)
    w = np.full_like(t, -math.pi / 4)                   # -pi/2 commanded over 2 s
    theta = np.linspace(0.0, -math.pi / 2 * 0.9, 201)   # 90 % of it reached
    x = np.linspace(0.0, 0.03, 201)                     # 3 cm forward, 4 cm aside
    y = np.linspace(0.0, -0.04, 201)
    m = turn_metrics(t, w, x, y, theta)
    assert m["yaw_fraction"] == pytest.approx(0.9)
    assert m["centre_travel_m"] == pytest.approx(0.05)
    assert turn_metrics(t, np.zeros_like(t), x, y, theta)["yaw_fraction"] is None


def test_command_segments_give_kind_and_plateau():
    v = np.array([0.0, 0.2, 0.3, 0.0, 0.0, 0.0, -0.3, np.nan, -0.3, 0.0])
    w = np.array([0.0, 0.0, 0.0, 0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert command_segments(v, w) == [("forward", 1, 3, 0.3, 0.0), ("turn_cw", 4, 5, 0.0, -0.5),
                                      ("backward", 6, 9, -0.3, 0.0)]
