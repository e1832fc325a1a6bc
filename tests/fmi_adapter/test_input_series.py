"""InputSeries: the timestamped-input semantics, by hand-computed values."""
import pytest

from fmi_adapter.input_series import InputSeries


def series(interpolate=True, initial=2.0):
    s = InputSeries(initial, interpolate)
    for t, v in ((4.0, 2.0), (7.0, 3.0), (9.0, -1.0)):
        s.add(t, v)
    return s


def test_initial_value_holds_before_the_first_sample():
    s = series()
    assert s.value_at(0.0) == 2.0
    assert s.value_at(3.999) == 2.0


@pytest.mark.parametrize("t, expected", [(4.0, 2.0), (5.5, 2.5), (7.0, 3.0), (8.0, 1.0),
                                         (9.0, -1.0), (12.0, -1.0)])
def test_linear_interpolation_between_samples_and_hold_after_the_last(t, expected):
    assert series().value_at(t) == pytest.approx(expected, abs=1e-15)


@pytest.mark.parametrize("t, expected", [(4.5, 2.0), (6.999, 2.0), (7.0, 3.0), (8.9, 3.0),
                                         (9.1, -1.0)])
def test_zero_order_hold(t, expected):
    assert series(interpolate=False).value_at(t) == expected


def test_a_late_sample_interpolates_from_the_last_one_passed():
    # 2.0 from the start, time reaches 3 s, then 1.0 for 4 s: at 3.5 s,
    # 2 + (1 - 2) * 3.5 / 4 = 1.125.
    s = InputSeries(0.0, True)
    s.add(0.0, 2.0)
    assert s.value_at(3.0) == 2.0
    s.add(4.0, 1.0)
    assert s.value_at(3.5) == pytest.approx(1.125, abs=1e-15)


def test_out_of_order_samples_are_sorted_and_same_time_replaces():
    s = InputSeries(0.0, True)
    s.add(2.0, 2.0)
    assert s.value_at(1.0) == 0.0
    s.add(0.0, 1.0)           # behind the cursor
    assert s.value_at(1.0) == pytest.approx(1.5)
    s.add(2.0, 4.0)           # replaces
    assert s.value_at(1.0) == pytest.approx(2.5)
    assert len(s) == 2


def test_passed_samples_are_dropped_but_the_newest_of_them():
    s = InputSeries(0.0, True)
    for k in range(2000):
        s.add(k * 0.01, float(k))
    for k in range(1000):
        assert s.value_at(k * 0.01 + 0.005) == pytest.approx(k + 0.5)
    assert len(s) < 1300                      # most of the first 1000 are gone
    assert s.value_at(9.995) == pytest.approx(999.5)


def test_far_jumps_are_found_by_bisection():
    s = InputSeries(0.0, True)
    for k in range(1000):
        s.add(float(k), float(k) * 2)
    assert s.value_at(0.5) == pytest.approx(1.0)
    assert s.value_at(500.25) == pytest.approx(1000.5)


def test_past_the_last_sample_after_dropping_holds_it():
    s = InputSeries(0.0, True)
    for k in range(300):
        s.add(float(k), float(k))
    assert s.value_at(299.5) == 299.0
    assert s.value_at(400.0) == 299.0
