"""Conformance with the C++ fmi_adapter: the cases of its own unit test,
FMIAdapterTest.cpp (boschresearch/fmi_adapter, branch melodic_and_noetic,
fmi_adapter/test/fmi_adapter/), ported one test per C++ TEST_F, on its
TransportDelay.fmu as those tests know it, built here from our C sources
(src/fmi_adapter/test_fmus/transport_delay_cpp: the variables x, y and d in
that order, d = 2 s, a default experiment step of 1 ms, a fixed
communication step).

Each port asserts what its C++ case asserts, with the C++ case's tolerance
(EPSILON = 0.01) and its start time, ros::Time::now(): the wall clock, as
for a node without /use_sim_time. The C++ adapter's names map onto ours in
PEP 8 (getStepSize -> get_step_size, doStepsUntil -> do_steps_until, ...).

After them: the places where our adapter once refused what the C++ adapter
accepts, each with the meaning the C++ adapter (FMIAdapter.cpp) gives it,
which ours now gives too.
"""
from __future__ import annotations

import logging
import time

import pytest
import rospy

from conftest import built_fmu
from fmi_adapter import FMIAdapter, FMIAdapterError

TRANSPORT_DELAY = built_fmu("fmi_adapter", "fmus/cpp_conformance/TransportDelay.fmu")
EPSILON = 0.01  # the C++ test's tolerance
DELAY = rospy.Duration(2.0)  # the FMU's delay d, as the C++ test names it


def now() -> rospy.Time:
    """ros::Time::now() of a node without /use_sim_time: the wall clock."""
    return rospy.Time.from_sec(time.time())


def seconds(s: float) -> rospy.Duration:
    return rospy.Duration.from_sec(s)


# ---------------------------------------------------------------- the C++ cases

def test_ctor_with_implicit_default_experiment_step_size():
    """FMIAdapterTest.ctorWithImplicitDefaultExperimentStepSize: without a
    step size the adapter steps by the FMU's default experiment step."""
    with FMIAdapter(TRANSPORT_DELAY) as wrapper:
        assert wrapper.get_step_size() == rospy.Duration(0.001)


def test_ctor_with_explicit_default_experiment_step_size():
    """FMIAdapterTest.ctorWithExplicitDefaultExperimentStepSize: a step size
    of ros::Duration(0.0) means the FMU's default experiment step."""
    with FMIAdapter(TRANSPORT_DELAY, rospy.Duration(0.0)) as wrapper:
        assert wrapper.get_step_size() == rospy.Duration(0.001)


def test_ctor_with_explicit_step_size():
    """FMIAdapterTest.ctorWithExplicitStepSize: a step size given is the step size."""
    with FMIAdapter(TRANSPORT_DELAY, rospy.Duration(0.004)) as wrapper:
        assert wrapper.get_step_size() == rospy.Duration(0.004)


def test_can_handle_variable_communication_step_size():
    """FMIAdapterTest.canHandleVariableCommunicationStepSize: the FMU's
    capability flag, false for TransportDelay.fmu."""
    with FMIAdapter(TRANSPORT_DELAY) as wrapper:
        assert wrapper.can_handle_variable_communication_step_size() is False


def test_get_default_experiment_step():
    """FMIAdapterTest.getDefaultExperimentStep: the FMU's DefaultExperiment stepSize."""
    with FMIAdapter(TRANSPORT_DELAY) as wrapper:
        assert wrapper.get_default_experiment_step() == rospy.Duration(0.001)


def test_get_all_variable_names():
    """FMIAdapterTest.getAllVariableNames: after initialisation, every
    variable's name in the model description's order."""
    with FMIAdapter(TRANSPORT_DELAY) as wrapper:
        wrapper.exit_initialization_mode(now())
        expected_names = ["x", "y", "d"]
        assert wrapper.get_all_variable_names() == expected_names


def started_with_three_samples(interpolate_input: bool) -> tuple[FMIAdapter, rospy.Time]:
    """The set-up of the C++ doStepsUntil cases: x = 2 initially, samples
    2 at +4 s, 3 at +7 s and -1 at +9 s (all in the future)."""
    wrapper = FMIAdapter(TRANSPORT_DELAY, rospy.Duration(0.001), interpolate_input)
    wrapper.set_initial_value("x", 2.0)
    start_time = now()
    wrapper.exit_initialization_mode(start_time)
    wrapper.set_input_value("x", start_time + seconds(4.0), 2.0)
    wrapper.set_input_value("x", start_time + seconds(7.0), 3.0)
    wrapper.set_input_value("x", start_time + seconds(9.0), -1.0)
    return wrapper, start_time


def test_do_steps_until_with_interpolation():
    """FMIAdapterTest.doStepsUntil_withInterpolation: y(t) = x(t - 2 s) with
    x interpolated linearly between its samples (2 until +4 s, then toward
    3 at +7 s and -1 at +9 s)."""
    wrapper, start_time = started_with_three_samples(interpolate_input=True)
    with wrapper:
        wrapper.do_steps_until(start_time + DELAY + seconds(0.5))
        assert wrapper.get_output_value("y") == pytest.approx(2.0, abs=EPSILON)
        wrapper.do_steps_until(start_time + DELAY + seconds(4.5))
        assert wrapper.get_output_value("y") == pytest.approx(2.167, abs=EPSILON)
        wrapper.do_steps_until(start_time + DELAY + seconds(7.0))
        assert wrapper.get_output_value("y") == pytest.approx(3.0, abs=EPSILON)
        wrapper.do_steps_until(start_time + DELAY + seconds(8.5))
        assert wrapper.get_output_value("y") == pytest.approx(0.0, abs=EPSILON)
        wrapper.do_steps_until(start_time + DELAY + seconds(9.5))
        assert wrapper.get_output_value("y") == pytest.approx(-1.0, abs=EPSILON)


def test_do_steps_until_without_interpolation():
    """FMIAdapterTest.doStepsUntil_withoutInterpolation: the same samples
    held (zero-order hold), so y jumps at +2 s after each sample."""
    wrapper, start_time = started_with_three_samples(interpolate_input=False)
    with wrapper:
        wrapper.do_steps_until(start_time + DELAY + seconds(0.5))
        assert wrapper.get_output_value("y") == pytest.approx(2.0, abs=EPSILON)
        wrapper.do_steps_until(start_time + DELAY + seconds(4.5))
        assert wrapper.get_output_value("y") == pytest.approx(2.0, abs=EPSILON)
        wrapper.do_steps_until(start_time + DELAY + seconds(7.1))
        assert wrapper.get_output_value("y") == pytest.approx(3.0, abs=EPSILON)
        wrapper.do_steps_until(start_time + DELAY + seconds(8.5))
        assert wrapper.get_output_value("y") == pytest.approx(3.0, abs=EPSILON)
        wrapper.do_steps_until(start_time + DELAY + seconds(9.5))
        assert wrapper.get_output_value("y") == pytest.approx(-1.0, abs=EPSILON)


def test_do_steps_until_interpolation_after_extrapolation():
    """FMIAdapterTest.doStepsUntil_interpolationAfterExtrapolation: x holds
    its initial 2 while it is the only sample; a sample (1 at +4 s) added
    later is interpolated from the start's (2 at +0 s) for the steps still
    to come, and what the FMU has recorded already stays."""
    with FMIAdapter(TRANSPORT_DELAY) as wrapper:
        wrapper.set_initial_value("x", 2.0)
        start_time = now()
        wrapper.exit_initialization_mode(start_time)
        wrapper.do_steps_until(start_time + DELAY + seconds(1.0))
        assert wrapper.get_output_value("y") == pytest.approx(2.0, abs=EPSILON)
        wrapper.set_input_value("x", start_time + seconds(4.0), 1.0)
        wrapper.do_steps_until(start_time + DELAY + seconds(2.9))
        assert wrapper.get_output_value("y") == pytest.approx(2.0, abs=EPSILON)
        wrapper.do_steps_until(start_time + DELAY + seconds(3.5))
        assert wrapper.get_output_value("y") == pytest.approx(1.125, abs=EPSILON)


# ------------------------------------- what the C++ adapter accepts, ours too

def test_a_sample_set_before_the_start_is_a_sample_as_in_the_cpp_adapter():
    """FMIAdapter.cpp keeps samples by ROS time (setInputValue checks no
    mode) and takes them at exitInitializationMode: a sample set before the
    start counts. Ours once refused it (AdapterStateError)."""
    with FMIAdapter(TRANSPORT_DELAY) as wrapper:
        wrapper.set_initial_value("x", 2.0)
        start_time = now()
        wrapper.set_input_value("x", start_time + seconds(4.0), 1.0)
        wrapper.exit_initialization_mode(start_time)
        wrapper.do_steps_until(start_time + DELAY + seconds(3.5))  # x(3.5) = 2 - 3.5 / 4
        assert wrapper.get_output_value("y") == pytest.approx(1.125, abs=EPSILON)


def test_a_time_within_half_a_step_behind_is_the_current_point_as_in_the_cpp_adapter():
    """FMIAdapter.cpp's doStepsUntil refuses a time only more than half a
    step before the simulation time (less rounds to the current point).
    Ours once refused anything more than a millionth of a step before it."""
    with FMIAdapter(TRANSPORT_DELAY) as wrapper:
        start_time = now()
        wrapper.exit_initialization_mode(start_time)
        assert wrapper.do_step() == start_time + seconds(0.001)
        assert wrapper.do_steps_until(start_time + seconds(0.0006)) is True
        assert wrapper.get_simulation_time() == start_time + seconds(0.001)
        with pytest.raises(FMIAdapterError, match="cannot step backwards"):
            wrapper.do_steps_until(start_time + seconds(0.0004))


def test_do_step_of_another_size_goes_to_the_fmu_as_in_the_cpp_adapter(caplog):
    """FMIAdapter.cpp's doStep(stepSize) passes any positive step to the FMU,
    whatever its canHandleVariableCommunicationStepSize says. Ours once
    refused it; it passes it on now, with one warning."""
    with FMIAdapter(TRANSPORT_DELAY) as wrapper:
        start_time = now()
        wrapper.exit_initialization_mode(start_time)
        with caplog.at_level(logging.WARNING, logger="fmi_adapter"):
            assert wrapper.do_step(rospy.Duration(0.004)) == start_time + seconds(0.004)
            assert wrapper.do_step(rospy.Duration(0.002)) == start_time + seconds(0.006)
        warnings = [r.getMessage() for r in caplog.records if r.name == "fmi_adapter"]
        assert len(warnings) == 1, warnings
        assert 'TransportDelay.fmu declares canHandleVariableCommunicationStepSize="false" ' \
               "but do_step was given 0.004 s" in warnings[0]


@pytest.mark.parametrize("step", [rospy.Duration(-0.001), -0.001])
def test_a_negative_step_size_is_refused_as_in_the_cpp_adapter(step):
    """FMIAdapter.cpp refuses a negative step size ("Step size must be
    positive!"); ours too, naming it."""
    with pytest.raises(FMIAdapterError, match="step size .* is invalid: it must be a finite "
                                              "time > 0 s"):
        FMIAdapter(TRANSPORT_DELAY, step)
