"""FMIAdapter on the workspace's own FMUs (built from C by the build)."""
from __future__ import annotations

import math
import os

import pytest
import rospy

from conftest import built_fmu
from fmi_adapter import (
    AdapterStateError,
    FMIAdapter,
    FMIAdapterError,
    FMUCallError,
    StopTimeReached,
    UnknownVariableError,
    VariableUsageError,
)

DELAY = {v: built_fmu("fmi_adapter", f"fmus/fmi{v}/TransportDelay.fmu") for v in (2, 3)}
PENDULUM = {v: built_fmu("fmi_adapter", f"fmus/fmi{v}/DampedPendulum.fmu") for v in (2, 3)}
T0 = rospy.Time(1_700_000_000, 250_000_000)  # a realistic wall-clock epoch


def at(seconds: float) -> rospy.Time:
    return T0 + rospy.Duration.from_sec(seconds)


def delayed(version, interpolate):
    a = FMIAdapter(DELAY[version], rospy.Duration.from_sec(0.001), interpolate)
    a.set_initial_value("d", 2.0)
    a.set_initial_value("x", 2.0)
    a.exit_initialization_mode(T0)
    a.set_input_value("x", at(4), 2.0)
    a.set_input_value("x", at(7), 3.0)
    a.set_input_value("x", at(9), -1.0)
    return a


@pytest.mark.parametrize("version", [2, 3])
def test_transport_delay_with_interpolation(version):
    with delayed(version, True) as a:
        a.do_steps_until(at(2.5))
        assert a.get_output_value("y") == pytest.approx(2.0, abs=1e-9)
        a.do_steps_until(at(6.5))   # x(4.5) = 2 + 0.5 / 3
        assert a.get_output_value("y") == pytest.approx(2.0 + 0.5 / 3.0, abs=1e-9)
        a.do_steps_until(at(9.0))   # x(7)
        assert a.get_output_value("y") == pytest.approx(3.0, abs=1e-9)


@pytest.mark.parametrize("version", [2, 3])
def test_transport_delay_with_zero_order_hold(version):
    with delayed(version, False) as a:
        a.do_steps_until(at(6.5))
        assert a.get_output_value("y") == pytest.approx(2.0, abs=1e-12)
        a.do_steps_until(at(9.1))
        assert a.get_output_value("y") == pytest.approx(3.0, abs=1e-12)


@pytest.mark.parametrize("version", [2, 3])
def test_a_sample_after_the_last_one_passed_interpolates_from_it(version):
    with FMIAdapter(DELAY[version], 0.001) as a:
        a.set_initial_value("d", 2.0)
        a.exit_initialization_mode(T0)
        a.set_input_value("x", T0, 2.0)
        a.do_steps_until(at(3.0))
        a.set_input_value("x", at(4.0), 1.0)
        a.do_steps_until(at(5.5))   # y(5.5) = x(3.5) = 2 - 3.5 / 4
        assert a.get_output_value("y") == pytest.approx(1.125, abs=1e-9)


def test_default_step_and_simulation_time_follow_ros_time():
    with FMIAdapter(DELAY[2]) as a:
        assert a.get_default_experiment_step() == rospy.Duration.from_sec(0.001)
        assert a.get_step_size() == rospy.Duration.from_sec(0.001)
        assert a.is_in_initialization_mode()
        a.exit_initialization_mode(T0)
        assert not a.is_in_initialization_mode()
        assert a.get_simulation_time() == T0
        a.do_steps_until(at(0.0105))   # ten whole steps fit, not eleven
        assert a.get_simulation_time() == at(0.010)
        assert a.get_value("steps") == 10
        assert a.do_step() == at(0.011)


def test_fmu_time_stays_on_its_grid_over_many_steps():
    # A float sum of 0.001 drifts by ~1e-10 s per 1e5 steps; the FMU checks
    # each step's start against its own clock to 1e-9 s and would refuse.
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.exit_initialization_mode(T0)
        a.do_steps_until(at(200.0))
        assert a.get_value("steps") == 200_000
        assert a.get_fmu_time() == 200_000 * 0.001
        assert a.get_simulation_time() == at(200.0)


def test_variable_steps_and_stepping_into_the_past():
    with FMIAdapter(DELAY[3], 0.01) as a:
        assert a.can_handle_variable_communication_step_size()
        a.exit_initialization_mode(T0)
        assert a.do_step(rospy.Duration.from_sec(0.0025)) == at(0.0025)
        a.do_steps_until(at(0.05))
        assert a.get_simulation_time() == at(0.0425)
        with pytest.raises(FMIAdapterError, match="cannot step backwards"):
            a.do_steps_until(at(0.01))
        with pytest.raises(FMIAdapterError, match="must be a finite time > 0"):
            a.do_step(-0.001)


def test_names_and_rosify():
    assert FMIAdapter.rosify_name("der(theta)") == "der_theta_"
    assert FMIAdapter.rosify_name("a.b[1]-c") == "a_b_1__c"
    with FMIAdapter(DELAY[2]) as a:
        assert a.get_input_variable_names() == ["x", "bypass"]
        assert a.get_output_variable_names() == ["y", "steps"]
        assert a.get_parameter_names() == ["d"]
        assert set(a.get_all_variable_names()) == {"x", "y", "d", "steps", "bypass"}
    with FMIAdapter(PENDULUM[3]) as a:
        assert "der(theta)" in a.get_all_variable_names()
        assert a.get_parameter_names() == ["l", "m", "g", "c", "theta_start", "omega_start",
                                           "h_int"]


@pytest.mark.parametrize("version", [2, 3])
def test_integer_and_boolean_variables(version):
    with FMIAdapter(DELAY[version], 0.1) as a:
        a.set_initial_value("d", 1.0)
        a.exit_initialization_mode(T0)
        a.set_input_value("x", T0, 0.0)
        a.set_input_value("x", at(0.5), 5.0)
        a.do_steps_until(at(0.6))
        assert a.get_output_value("y") == pytest.approx(0.0)
        assert a.get_value("steps") == 6 and isinstance(a.get_value("steps"), int)
        a.set_input_value("bypass", at(0.6), True)
        a.do_step()
        assert a.get_value("bypass") is True
        assert a.get_output_value("y") == pytest.approx(5.0)


def test_errors_for_variables_and_modes():
    with FMIAdapter(DELAY[2]) as a:
        with pytest.raises(UnknownVariableError, match=r"no variable 'xx'.*did you mean 'x'"):
            a.get_value("xx")
        with pytest.raises(VariableUsageError, match="not an input"):
            a.exit_initialization_mode(T0) or a.set_input_value("y", T0, 1.0)
        with pytest.raises(AdapterStateError, match="after initialization"):
            a.set_initial_value("d", 3.0)
        with pytest.raises(VariableUsageError, match="non-finite"):
            a.set_input_value("x", T0, float("nan"))
        with pytest.raises(VariableUsageError, match="not an output"):
            a.get_output_value("d")
    with FMIAdapter(DELAY[2]) as a:
        with pytest.raises(AdapterStateError, match="initialization mode"):
            a.do_step()


def test_invalid_parameter_fails_at_exit_with_the_fmus_message():
    with FMIAdapter(PENDULUM[2]) as a:
        a.set_initial_value("l", -1.0)
        with pytest.raises(FMUCallError, match=r"fmi2ExitInitializationMode.*parameter l = -1"):
            a.exit_initialization_mode(T0)


def test_stop_time_is_honoured_when_asked():
    with FMIAdapter(DELAY[2], 0.5, honour_stop_time=True) as a:  # stopTime = 10 s
        a.exit_initialization_mode(T0)
        a.do_steps_until(at(5.0))
        assert not a.reached_stop_time
        a.do_steps_until(at(30.0))
        assert a.get_simulation_time() == at(10.0)
        assert a.reached_stop_time
        with pytest.raises(StopTimeReached, match="stop time 10"):
            a.do_step()
    with FMIAdapter(DELAY[2], 0.5) as a:
        a.exit_initialization_mode(T0)
        a.do_steps_until(at(30.0))
        assert a.get_simulation_time() == at(30.0) and not a.reached_stop_time


def test_instances_are_independent_and_clean_up(tmp_path):
    a = FMIAdapter(DELAY[2], 0.001, tmp_path=str(tmp_path))
    b = FMIAdapter(DELAY[2], 0.001, tmp_path=str(tmp_path))
    assert len(os.listdir(tmp_path)) == 2
    a.exit_initialization_mode(T0)
    b.exit_initialization_mode(T0)
    a.do_steps_until(at(1.0))
    assert a.get_value("steps") == 1000 and b.get_value("steps") == 0
    a.close()
    b.close()
    assert os.listdir(tmp_path) == []


def small_angle_theta(t, theta0=0.01, length=1.0, g=9.81, c=0.5, m=1.0):
    """The linearised damped pendulum, theta0 released at rest (by hand)."""
    w0 = math.sqrt(g / length)
    zeta = c / (2.0 * m * length ** 2 * w0)
    wd = w0 * math.sqrt(1.0 - zeta ** 2)
    return theta0 * math.exp(-zeta * w0 * t) * (math.cos(wd * t)
                                                + zeta * w0 / wd * math.sin(wd * t))


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("interface", ["ModelExchange", "CoSimulation"])
def test_pendulum_matches_the_linearised_solution(version, interface):
    # CVode at a tight tolerance: its absolute tolerance is tolerance x nominal (1 rad)
    with FMIAdapter(PENDULUM[version], 0.01, interface=interface, tolerance=1e-9) as a:
        assert a.interface == interface
        a.set_initial_value("theta_start", 0.01)
        a.exit_initialization_mode(0.0)
        for t in (0.5, 1.3, 2.0, 4.0):
            a.do_steps_until(t)
            # sin(0.01) vs 0.01 makes a relative error of ~2e-5
            assert a.get_output_value("theta") == pytest.approx(small_angle_theta(t), abs=2e-7)


def test_model_exchange_follows_its_input():
    # A constant torque tau holds the pendulum at sin(theta) = tau / (m g l).
    with FMIAdapter(PENDULUM[2], 0.05, interface="ModelExchange") as a:
        a.set_initial_value("theta_start", 0.0)
        a.set_initial_value("c", 4.0)
        a.exit_initialization_mode(0.0)
        a.set_input_value("tau", 0.0, 4.905)
        a.do_steps_until(20.0)
        assert a.get_output_value("theta") == pytest.approx(math.asin(0.5), abs=1e-5)


def test_coalescing_needs_held_inputs():
    with pytest.raises(FMIAdapterError, match="coalesce_steps needs held inputs"):
        FMIAdapter(DELAY[2], 0.001, interpolate_input=True, coalesce_steps=True)


def test_hot_path_setter_and_reader_equal_the_plain_calls():
    with FMIAdapter(PENDULUM[2], 0.01) as a, FMIAdapter(PENDULUM[2], 0.01) as b:
        for f in (a, b):
            f.exit_initialization_mode(T0)
        set_tau = b.input_setter("tau")
        read = b.output_reader("theta", "omega")
        for k in range(1, 50):
            a.set_input_value("tau", at(k * 0.01), 0.1 * k)
            set_tau(at(k * 0.01), 0.1 * k)
            a.do_steps_until(at(k * 0.01))
            b.do_steps_until(at(k * 0.01))
            assert read() == (a.get_output_value("theta"), a.get_output_value("omega"))
        with pytest.raises(VariableUsageError, match="non-finite"):
            set_tau(at(1.0), float("nan"))
        with pytest.raises(VariableUsageError, match="not a Real input"):
            b.input_setter("theta")


def test_closing_before_initialisation_logs_no_fmu_error(caplog):
    import logging
    with caplog.at_level(logging.WARNING, logger="fmi_adapter.fmu"):
        with FMIAdapter(PENDULUM[2]) as a:
            a.set_initial_value("l", -1.0)
            with pytest.raises(FMUCallError):
                a.exit_initialization_mode(T0)
        FMIAdapter(DELAY[3]).close()
    assert [r.getMessage() for r in caplog.records if "must not be called" in r.getMessage()] == []
