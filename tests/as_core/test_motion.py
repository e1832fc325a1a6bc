"""as_core.motion: the one home of segment kinds, motion spans and caster flips."""
from __future__ import annotations

import math

import numpy as np
import pytest

from as_core.motion import STILL, flip_times, motion_kind, motion_spans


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
