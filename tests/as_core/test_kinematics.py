"""The kinematic maps against the design note's hand-computed cases (§2.1, §2.6)."""
import math
import random

import pytest

from as_core.kinematics import (
    body_motion_from_caster,
    body_motion_from_wheels,
    caster_steady_state,
    swivel_velocity,
    wheel_speeds,
    wrap_angle,
)

RF = (0.40, -0.25)
R_C, TRAIL = 0.05, 0.04


def test_driven_wheels_cw_turn_on_the_spot():
    # §2.1: w = -0.5, g = 0.40, r_w = 0.10: left +1 rad/s, right -1 rad/s.
    assert wheel_speeds(0.0, -0.5, 0.40, 0.10) == pytest.approx((1.0, -1.0))
    assert body_motion_from_wheels(1.0, -1.0, 0.40, 0.10) == pytest.approx((0.0, -0.5))
    assert body_motion_from_wheels(*wheel_speeds(0.3, 0.2, 0.4, 0.1), 0.4, 0.1) == \
        pytest.approx((0.3, 0.2))


# §2.6: (v, w) -> v_S, phi trail-free, wC trail-free, phi exact, wC exact
TABLE = [
    ((+0.3, 0.0), (+0.300, 0.0), 0.0, 6.000, 0.0, 6.000),
    ((-0.3, 0.0), (-0.300, 0.0), -math.pi, 6.000, -math.pi, 6.000),
    ((0.0, -0.5), (-0.125, -0.200), -2.1294, 4.717, -2.0445, 4.700),
    ((0.0, +0.5), (+0.125, +0.200), +1.0122, 4.717, +0.9273, 4.700),
    ((+0.3, -0.5), (+0.175, -0.200), -0.8520, 5.315, -0.7766, 5.300),
]


@pytest.mark.parametrize("motion, v_s, phi, w_c, phi_exact, w_c_exact", TABLE)
def test_caster_steady_state_of_the_rf_caster(motion, v_s, phi, w_c, phi_exact, w_c_exact):
    assert swivel_velocity(*motion, *RF) == pytest.approx(v_s, abs=1e-12)
    got_phi, got_wc = caster_steady_state(*motion, *RF, R_C)
    assert wrap_angle(got_phi) == pytest.approx(phi, abs=1e-4)
    assert got_wc == pytest.approx(w_c, abs=1e-3)
    got_phi, got_wc = caster_steady_state(*motion, *RF, R_C, TRAIL)
    assert wrap_angle(got_phi) == pytest.approx(phi_exact, abs=1e-4)
    assert got_wc == pytest.approx(w_c_exact, abs=1e-3)


@pytest.mark.parametrize("motion", [row[0] for row in TABLE])
@pytest.mark.parametrize("trail", [0.0, TRAIL])
def test_inverse_returns_each_row_exactly(motion, trail):
    phi, w_c = caster_steady_state(*motion, *RF, R_C, trail)
    assert body_motion_from_caster(phi, w_c, *RF, R_C, trail) == pytest.approx(motion, abs=1e-15)


def test_all_four_casters_in_a_cw_turn_on_the_spot():
    expected = {(0.4, 0.25): -0.9273, (0.4, -0.25): -2.0445, (-0.4, 0.25): 1.0971,
                (-0.4, -0.25): 2.2143}
    for (x, y), phi in expected.items():
        got, _ = caster_steady_state(0.0, -0.5, x, y, R_C, TRAIL)
        assert wrap_angle(got) == pytest.approx(phi, abs=1e-4)


@pytest.mark.parametrize("trail", [0.0, TRAIL])
def test_round_trip_for_random_motion(trail):
    rng = random.Random(7)
    for _ in range(2000):
        v, w = rng.uniform(-1, 1), rng.uniform(-1, 1)
        phi, w_c = caster_steady_state(v, w, *RF, R_C, trail)
        back = body_motion_from_caster(phi, w_c, *RF, R_C, trail)
        assert back == pytest.approx((v, w), abs=1e-12)
        if trail == 0.0:  # trail-free, the other branch gives the same motion
            assert body_motion_from_caster(phi + math.pi, -w_c, *RF, R_C) == \
                pytest.approx((v, w), abs=1e-12)


def test_standstill_holds_the_angle():
    assert caster_steady_state(0.0, 0.0, *RF, R_C, phi_hold=1.25) == (1.25, 0.0)


@pytest.mark.parametrize("a, wrapped", [(math.pi, -math.pi), (-math.pi, -math.pi),
                                        (3 * math.pi / 2, -math.pi / 2), (-7.0, -7.0 + 2 * math.pi),
                                        (0.5, 0.5)])
def test_wrap_is_floor_based_into_minus_pi_to_pi(a, wrapped):
    assert wrap_angle(a) == pytest.approx(wrapped, abs=1e-15)
    assert -math.pi <= wrap_angle(a) < math.pi
