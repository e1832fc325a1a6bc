"""Named command profiles: trapezoids with 1 s ramps (design note §7.7, §8)."""
import math

import pytest

from as_core.profiles import ProfileError, scenario


def test_s_field_segments_and_ramps():
    p = scenario("S_FIELD")
    assert p.duration == 30.0
    assert [(s.start, s.end, s.v, s.w) for s in p.segments] == [
        (0, 5, 0.3, 0), (6, 11, 0, -0.5), (12, 17, 0.3, 0), (18, 23, -0.3, 0), (24, 29, 0.3, 0)]
    assert p.command(0.5) == pytest.approx((0.15, 0.0))
    assert p.command(2.5) == pytest.approx((0.3, 0.0))
    assert p.command(4.75) == pytest.approx((0.075, 0.0))
    assert p.command(5.5) == (0.0, 0.0)
    assert p.command(6.02) == pytest.approx((0.0, -0.01))   # |w| = 0.01 at 20 ms
    assert p.segments[1].kind == "turn_cw" and p.segments[3].kind == "backward"


def test_s_turn_s_rev_s_bf():
    turn = scenario("S_TURN", direction=+1)
    assert turn.command(8.0) == pytest.approx((0.0, 0.5)) and turn.duration == 13.0
    rev = scenario("S_REV")
    assert rev.command(5.0) == (0.0, 0.0)                   # the zero crossing
    assert rev.command(5.5) == pytest.approx((-0.15, 0.0))
    assert rev.command(6.0) == pytest.approx((-0.3, 0.0))
    bf = scenario("s_bf")
    assert bf.caster_angle == math.pi and bf.filter_phi_init == math.pi
    assert bf.command(2.0) == pytest.approx((-0.3, 0.0))


def test_bad_names_and_parameters():
    with pytest.raises(ProfileError, match="unknown scenario 'S_X'.*S_FIELD"):
        scenario("S_X")
    with pytest.raises(ProfileError, match="direction must be"):
        scenario("S_TURN", direction=0)
    with pytest.raises(ProfileError, match="S_REV.*unexpected keyword"):
        scenario("S_REV", speed=1)


@pytest.mark.parametrize("name", ["S_FIELD", "S_TURN", "S_REV", "S_BF"])
def test_commands_at_many_times_are_command_at_each_bit_for_bit(name):
    import numpy as np
    p = scenario(name)
    t = np.arange(round(p.duration / 0.001) + 3) * 0.001
    many = p.commands(t)
    one = np.array([p.command(float(x)) for x in t])
    assert many.shape == (len(t), 2)
    assert many.tobytes() == one.tobytes()     # sign of zero included
