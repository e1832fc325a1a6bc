"""Named command profiles: trapezoids with 1 s ramps (design note §7.7, §8)."""
import itertools
import math

import pytest

from as_core.profiles import SCENARIOS, ProfileError, ProfilePlayer, scenario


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
    with pytest.raises(ProfileError, match=r"scenario S_REV has no parameter .speed. \(its "
                                           r"parameters: v, ramp\)"):
        scenario("S_REV", speed=1)


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_the_command_is_linear_between_its_knots(name):
    p = scenario(name)
    knots = p.knots()
    assert knots[0] == 0.0 and knots[-1] == p.duration and knots == sorted(set(knots))
    for a, b in itertools.pairwise(knots):
        for share in (0.25, 0.5, 0.75):
            t = a + share * (b - a)
            v_a, w_a = p.command(a)
            v_b, w_b = p.command(b)
            v, w = p.command(t)
            assert v == pytest.approx(v_a + share * (v_b - v_a), abs=1e-12)
            assert w == pytest.approx(w_a + share * (w_b - w_a), abs=1e-12)


def test_the_player_starts_on_the_grid_of_its_period_and_plays_the_profile_there():
    p = scenario("S_TURN")
    player = ProfilePlayer(p, 100.0, now_ns=1_003_000_000)
    assert player.start_ns == 1_010_000_000 and player.due_ns() == 1_010_000_000
    samples = [player.take(player.due_ns()) for _ in range(200)]
    assert [s[0] for s in samples] == [1_010_000_000 + k * 10_000_000 for k in range(200)]
    assert [s[1:] for s in samples] == [p.command(k / 100) for k in range(200)]
    # the same profile from another start: the same samples, shifted by whole periods
    other = ProfilePlayer(p, 100.0, now_ns=7_000_000_000)
    assert other.start_ns == 7_000_000_000
    assert other.take(other.due_ns())[1:] == samples[0][1:]


def test_a_player_behind_skips_to_the_latest_due_sample_and_ends_after_the_profile():
    p = scenario("S_TURN")
    player = ProfilePlayer(p, 100.0, now_ns=0)
    player.take(0)
    due, v, w = player.take(1_234_000_000)        # late: 123 periods at once
    assert due == 1_230_000_000 and (v, w) == p.command(1.23)
    assert player.due_ns() == 1_240_000_000
    assert player.take(13_000_000_000)[0] == 13_000_000_000     # t = duration: still played
    assert player.take(13_010_000_000) is None


def test_a_player_whose_clock_is_set_back_goes_on_where_it_left_off():
    p = scenario("S_TURN")
    player = ProfilePlayer(p, 100.0, now_ns=5_000_000_000)
    for _ in range(50):
        player.take(player.due_ns())
    player.rebase(1_234_000_000)                       # the clock is back at 1.234 s
    assert player.due_ns() == 1_240_000_000             # the next grid point
    due, v, w = player.take(player.due_ns())
    assert due == 1_240_000_000 and (v, w) == p.command(0.5)  # sample 50, not 0 again


@pytest.mark.parametrize("name", ["S_FIELD", "S_TURN", "S_REV", "S_BF"])
def test_commands_at_many_times_are_command_at_each_bit_for_bit(name):
    import numpy as np
    p = scenario(name)
    t = np.arange(round(p.duration / 0.001) + 3) * 0.001
    many = p.commands(t)
    one = np.array([p.command(float(x)) for x in t])
    assert many.shape == (len(t), 2)
    assert many.tobytes() == one.tobytes()     # sign of zero included
