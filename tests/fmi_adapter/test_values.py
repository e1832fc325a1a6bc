"""Values the variable's type cannot hold are refused with the library's
VariableUsageError naming the variable; the C++ adapter's conformance test
of interpolation after extrapolation; the catch-up of a node's timer."""
from __future__ import annotations

import math

import numpy as np
import pytest
import rospy

from conftest import built_fmu
from fmi_adapter import FMIAdapter, VariableUsageError
from node_kit.keep_up import CatchUp

DELAY = {v: built_fmu("fmi_adapter", f"fmus/fmi{v}/TransportDelay.fmu") for v in (2, 3)}
T0 = rospy.Time(1_700_000_000, 0)


def at(seconds: float) -> rospy.Time:
    return T0 + rospy.Duration.from_sec(seconds)


# TransportDelay: d is a Real parameter, bypass a Boolean input, steps an Integer.
REFUSED = [
    ("d", "abc"), ("d", None), ("d", [1.0]), ("d", True), ("d", math.nan), ("d", math.inf),
    ("d", -math.inf), ("d", "1.0"), ("d", {"a": 1}),
    ("bypass", 2.5), ("bypass", 2), ("bypass", -1), ("bypass", "yes"), ("bypass", None),
    ("bypass", [True]), ("bypass", math.nan),
    ("steps", "abc"), ("steps", 2.5), ("steps", 2**40), ("steps", -2**31 - 1), ("steps", None),
    ("steps", True), ("steps", math.nan), ("steps", math.inf), ("steps", [3]),
]


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("name, value", REFUSED)
def test_initial_values_the_type_cannot_hold_are_refused(version, name, value):
    with FMIAdapter(DELAY[version], 0.001) as a:
        with pytest.raises(VariableUsageError, match=f"{name!r}"):
            a.set_initial_value(name, value)


@pytest.mark.parametrize("value, expected", [
    (True, True), (False, False), (1, True), (0, False), (1.0, True), ("true", True),
    ("False", False), ("1", True), (np.bool_(True), True),
])
def test_what_a_boolean_accepts(value, expected):
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.set_initial_value("bypass", value)
        assert a.get_value("bypass") is expected


def test_integers_and_reals_take_exact_numbers_only():
    # PathFilter.fmu's estimator: an Integer parameter (TransportDelay has none to set)
    with FMIAdapter(built_fmu("path_filter", "PathFilter.fmu"), 0.001) as a:
        a.set_initial_value("estimator", 1.0)  # a float with a whole value is that integer
        assert a.get_value("estimator") == 1
        a.set_initial_value("estimator", np.int64(2**31 - 1))
        assert a.get_value("estimator") == 2**31 - 1
    with FMIAdapter(DELAY[3], 0.001) as a:
        a.set_initial_value("d", np.float32(0.5))
        assert a.get_value("d") == 0.5
        a.set_initial_value("d", 3)
        assert a.get_value("d") == 3.0


@pytest.mark.parametrize("version", [2, 3])
def test_a_calculated_output_cannot_be_set(version):
    # FMI: only inputs, parameters and variables with initial exact/approx may
    # be set before the start; the FMU would ignore the value without a word.
    with FMIAdapter(DELAY[version], 0.001) as a:
        for name in ("y", "steps"):
            with pytest.raises(VariableUsageError, match=f"'{name}' is a calculated output of "
                               ".*TransportDelay.fmu.*cannot be set"):
                a.set_initial_value(name, 3)


@pytest.mark.parametrize("version", [2, 3])
def test_input_samples_the_type_cannot_hold_are_refused_and_the_last_good_holds(version):
    with FMIAdapter(DELAY[version], 0.001) as a:
        a.set_initial_value("d", 0.0)
        a.exit_initialization_mode(T0)
        a.set_input_value("x", at(0.0), 4.0)
        for bad in (2.5, "maybe", None):
            with pytest.raises(VariableUsageError, match="variable 'bypass' is a Boolean"):
                a.set_input_value("bypass", at(0.001), bad)
        for bad in (math.nan, "abc", None, [1.0]):
            with pytest.raises(VariableUsageError, match="'x'"):
                a.set_input_values(at(0.001), {"bypass": True, "x": bad})
        a.do_steps_until(at(0.01))
        assert a.get_output_value("y") == 4.0
        assert a.get_value("bypass") is False  # set_input_values added none of its samples


def test_the_message_says_what_is_allowed():
    with FMIAdapter(DELAY[2], 0.001) as a:
        with pytest.raises(VariableUsageError,
                           match=r"variable 'bypass' is a Boolean; 2.5 is not true or false"):
            a.set_initial_value("bypass", 2.5)
    # an Integer that may be set: PathFilter.fmu's estimator (TransportDelay's steps is a
    # calculated output, refused before its value is looked at)
    with FMIAdapter(built_fmu("path_filter", "PathFilter.fmu"), 0.001) as a:
        with pytest.raises(VariableUsageError,
                           match=r"variable 'estimator' is an Integer; 2.5 is not a whole number "
                                 r"in \[-2147483648, 2147483647\]"):
            a.set_initial_value("estimator", 2.5)
    with FMIAdapter(DELAY[2], 0.001) as a:
        with pytest.raises(VariableUsageError, match=r"variable 'd' is a Real; 'abc' is not "
                                                     r"a finite number"):
            a.set_initial_value("d", "abc")


@pytest.mark.parametrize("version", [2, 3])
def test_interpolation_after_extrapolation_as_the_cpp_adapters_test(version):
    """The C++ fmi_adapter's doStepsUntil_interpolationAfterExtrapolation, call
    for call. Its TransportDelay.fmu delays by DELAY = 2 s; ours by its
    parameter d (1 s by default), so d is set to 2 s first.

    Why 1.125, by hand: exit_initialization_mode(t0) makes x's initial value
    2.0 its sample at t0. Stepping to t0 + 3 s, that is the only sample, so x
    holds 2.0 (extrapolation) and the FMU records x = 2.0 at every
    communication point up to t0 + 2.999 s. Then x = 1.0 is set for t0 + 4 s:
    from t0 + 3 s on, x is interpolated between (t0, 2.0) and (t0 + 4, 1.0),
    x(t0 + s) = 2 - s / 4. The past is not rewritten:
    y(t0 + 4.9) = x(t0 + 2.9) = 2.0 (recorded before the new sample; the
    interpolation would give 1.275). y(t0 + 5.5) = x(t0 + 3.5) = 2 - 3.5 / 4
    = 1.125, recorded at the communication point t0 + 3.5 s. Without the
    sample at t0, x would hold 2.0 until t0 + 4 s and y(t0 + 5.5) would be 2.0.
    """
    a = FMIAdapter(DELAY[version])   # the FMU's default step, as the C++ test
    with a:
        a.set_initial_value("d", 2.0)
        a.set_initial_value("x", 2.0)
        a.exit_initialization_mode(T0)
        a.do_steps_until(at(2.0 + 1.0))
        assert a.get_output_value("y") == pytest.approx(2.0, abs=1e-9)
        a.set_input_value("x", at(4.0), 1.0)
        a.do_steps_until(at(2.0 + 2.9))
        assert a.get_output_value("y") == pytest.approx(2.0, abs=1e-9)
        a.do_steps_until(at(2.0 + 3.5))
        assert a.get_output_value("y") == pytest.approx(1.125, abs=1e-9)


def test_an_input_without_initial_value_interpolates_from_its_start_value():
    # x's start value is 0 (modelDescription). With d = 0 the output is x now:
    # between (t0, 0) and (t0 + 2, 4.0) it is 2 s * 2 / s at t0 + 1 s.
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.set_initial_value("d", 0.0)
        a.exit_initialization_mode(T0)
        a.set_input_value("x", at(2.0), 4.0)
        a.do_steps_until(at(1.0))
        assert a.get_output_value("y") == pytest.approx(2.0, abs=1e-9)


class FakeClock:
    """A wall clock that moves `per_call` seconds each time it is read."""

    def __init__(self, per_call: float):
        self.t, self.per_call = 0.0, per_call

    def __call__(self) -> float:
        self.t += self.per_call
        return self.t


def test_catch_up_steps_in_chunks_within_its_budget_and_reports_the_lag():
    reports: list[str] = []
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.exit_initialization_mode(T0)
        # Each clock read moves 0.1 s. The first read (0.1 s) starts the
        # budget of 0.15 s: deadline 0.25 s. After each chunk of 10 steps one
        # read: 0.2 s goes on, 0.3 s is past the deadline. So 2 chunks =
        # 20 steps in 0.2 s of wall time per advance.
        keep = CatchUp(a, 0.15, report=reports.append, report_period=1.0,
                       clock=FakeClock(0.1), chunk=10)
        assert keep.advance(at(1.0)) is False
        assert a.get_simulation_time() == at(0.020)
        assert keep.lag == pytest.approx(0.980)
        assert len(reports) == 1
        assert reports[0].startswith("falling behind real time: the FMU is 0.980 s behind "
                                     "ROS time")
        assert "20 steps of 0.001 s in 0.2 s" in reports[0]
        assert keep.advance(at(1.0)) is False   # reads 0.4 .. 0.6 s: 0.3 s after the report
        assert len(reports) == 1                # throttled (report_period 1 s)
        assert keep.advance(at(0.05)) is True   # 40 -> 50 steps: one chunk, reached
        assert keep.lag == 0.0
        assert a.get_simulation_time() == at(0.050)


def test_catch_up_behind_the_model_waits_for_ros_time_and_says_so_once_a_period():
    # a clock set back by less than a restart's second: nothing to step, no error
    reports: list[str] = []
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.exit_initialization_mode(T0)
        keep = CatchUp(a, 0.15, report=reports.append, report_period=1.0,
                       clock=FakeClock(0.1), restart=lambda ns: a)
        assert keep.advance(at(0.5)) is True
        assert keep.advance(at(0.2)) is False          # 0.3 s back: waits
        assert a.get_simulation_time() == at(0.5)
        assert len(reports) == 1 and "is 0.300 s behind the model, which cannot step back: " \
            "it waits until ROS time is there again" in reports[0]
        assert keep.advance(at(0.3)) is False and len(reports) == 1  # throttled
        assert keep.advance(at(0.5004)) is True        # within half a step: there
        assert keep.advance(at(0.6)) is True and a.get_simulation_time() == at(0.6)
