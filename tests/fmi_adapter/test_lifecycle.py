"""The adapter's life cycle: nothing after close(), closing against a
stepping thread, loads that fail without leaving anything behind, and step
counts that cannot be done."""
from __future__ import annotations

import gc
import os
import re
import subprocess
import sys
import threading
import zipfile

import pytest
import rospy

from conftest import built_fmu
from fmi_adapter import (
    AdapterStateError,
    FMIAdapter,
    FMIAdapterError,
    FMUCallError,
    FMUFileError,
    VariableUsageError,
)

DELAY = {v: built_fmu("fmi_adapter", f"fmus/fmi{v}/TransportDelay.fmu") for v in (2, 3)}
PENDULUM = {v: built_fmu("fmi_adapter", f"fmus/fmi{v}/DampedPendulum.fmu") for v in (2, 3)}
SELECTOR2 = built_fmu("fmi_adapter", "fmus/fmi2/Selector.fmu")
T0 = rospy.Time(1_700_000_000, 0)


def at(seconds: float) -> rospy.Time:
    return T0 + rospy.Duration.from_sec(seconds)


# Every public call of an adapter, with arguments that would be valid while open.
CALLS = {
    "get_value": lambda a: a.get_value("y"),
    "get_output_value": lambda a: a.get_output_value("y"),
    "set_input_value": lambda a: a.set_input_value("x", at(1.0), 1.0),
    "set_input_values": lambda a: a.set_input_values(at(1.0), {"x": 1.0}),
    "set_initial_value": lambda a: a.set_initial_value("d", 1.0),
    "do_step": lambda a: a.do_step(),
    "do_steps_until": lambda a: a.do_steps_until(at(1.0)),
    "exit_initialization_mode": lambda a: a.exit_initialization_mode(T0),
    "get_simulation_time": lambda a: a.get_simulation_time(),
    "get_fmu_time": lambda a: a.get_fmu_time(),
    "is_after": lambda a: a.is_after(T0),
    "get_step_size": lambda a: a.get_step_size(),
    "get_default_experiment_step": lambda a: a.get_default_experiment_step(),
    "get_all_variable_names": lambda a: a.get_all_variable_names(),
    "get_input_variable_names": lambda a: a.get_input_variable_names(),
    "get_output_variable_names": lambda a: a.get_output_variable_names(),
    "get_parameter_names": lambda a: a.get_parameter_names(),
    "get_variable_kind": lambda a: a.get_variable_kind("x"),
    "is_in_initialization_mode": lambda a: a.is_in_initialization_mode(),
    "initialize_from_ros_parameters": lambda a: a.initialize_from_ros_parameters("/none/"),
    "can_handle_variable_communication_step_size":
        lambda a: a.can_handle_variable_communication_step_size(),
    "input_setter": lambda a: a.input_setter("x"),
    "output_reader": lambda a: a.output_reader("y"),
    "fmi_version": lambda a: a.fmi_version,
    "interface": lambda a: a.interface,
    "with": lambda a: a.__enter__(),
}


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("initialised", [False, True])
def test_every_call_after_close_raises_adapter_state_error(version, initialised):
    a = FMIAdapter(DELAY[version], 0.001)
    if initialised:
        a.exit_initialization_mode(T0)
    a.close()
    assert a.closed
    for call in CALLS.values():
        with pytest.raises(AdapterStateError, match="closed FMIAdapter"):
            call(a)
    a.close()  # twice is harmless


@pytest.mark.parametrize("version", [2, 3])
def test_functions_made_before_close_refuse_after_it(version):
    with FMIAdapter(DELAY[version], 0.001) as a:
        a.exit_initialization_mode(T0)
        set_x, read_y = a.input_setter("x"), a.output_reader("y")
        set_x(at(0.5), 1.0)
        assert read_y() == (0.0,)
    with pytest.raises(AdapterStateError, match="closed"):
        set_x(at(1.0), 2.0)
    with pytest.raises(AdapterStateError, match="closed"):
        read_y()


READ_AFTER_WITH = """
import sys
from fmi_adapter import FMIAdapter, AdapterStateError
with FMIAdapter(sys.argv[1], 0.001) as a:
    a.exit_initialization_mode(0.0)
    a.do_steps_until(0.01)
try:
    a.get_value("steps")
except AdapterStateError as error:
    print("refused:", error)
"""


@pytest.mark.parametrize("version", [2, 3])
def test_reading_after_a_with_block_is_refused_not_a_segfault(version):
    # In a child process: a use-after-free would kill it (exit -11), not the suite.
    run = subprocess.run([sys.executable, "-c", READ_AFTER_WITH, DELAY[version]],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "refused: get_value on a closed FMIAdapter" in run.stdout


RACE = """
import sys, threading
from fmi_adapter import FMIAdapter, AdapterStateError
for _ in range(int(sys.argv[3])):
    a = FMIAdapter(sys.argv[1], 1e-6)
    a.set_initial_value("h_int", 1e-6)
    a.exit_initialization_mode(0.0)
    stepping = threading.Event()
    outcome = []
    def timer():
        t = 0.0
        try:
            while True:
                t += 0.01
                a.do_steps_until(t, max_steps=int(sys.argv[2]))
                stepping.set()
                a.get_output_value("theta")
        except AdapterStateError:
            outcome.append("refused")
    thread = threading.Thread(target=timer)
    thread.start()
    stepping.wait(30)
    a.close()           # the shutdown, while the timer thread steps
    thread.join(30)
    print(outcome[0] if outcome else "thread did not end")
"""


@pytest.mark.parametrize("version", [2, 3])
def test_close_while_another_thread_steps_is_clean(version):
    # The node's Ctrl-C case: the timer thread is inside do_steps_until when
    # the shutdown closes the adapter. The lock makes close() wait for the
    # call to end; the thread's next call is refused.
    run = subprocess.run([sys.executable, "-c", RACE, PENDULUM[version], "500", "5"],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["refused"] * 5


def broken_binary_fmu(tmp_path, garbage: bytes = b"this is no shared library") -> str:
    dst = tmp_path / "Broken.fmu"
    with zipfile.ZipFile(DELAY[2]) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename.endswith(".so"):
                data = garbage
            zout.writestr(item, data)
    return str(dst)


def test_a_broken_binary_is_a_file_error_and_leaves_the_process_as_it_was(tmp_path):
    bad = broken_binary_fmu(tmp_path)
    unpack = tmp_path / "unpack"
    unpack.mkdir()
    cwd = os.getcwd()
    with pytest.raises(FMUFileError, match=r"Broken.fmu: its binary "
                                           r"binaries/linux64/TransportDelay.so cannot be loaded"):
        FMIAdapter(bad, 0.001, tmp_path=str(unpack))
    assert os.getcwd() == cwd
    assert os.listdir(unpack) == []
    # A later FMU by a relative path still loads: the process is not poisoned.
    os.chdir(os.path.dirname(DELAY[2]))
    try:
        with FMIAdapter(os.path.basename(DELAY[2]), 0.001) as good:
            good.exit_initialization_mode(T0)
            good.do_steps_until(at(0.005))
            assert good.get_value("steps") == 5
    finally:
        os.chdir(cwd)


def test_a_failed_initialisation_removes_the_unpack_folder(tmp_path):
    with pytest.raises(FMIAdapterError, match="coalesce_steps needs held inputs"):
        FMIAdapter(DELAY[2], 0.001, interpolate_input=True, coalesce_steps=True,
                   tmp_path=str(tmp_path))
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("step, message", [
    (1e-12, r"step size 1e-12 s is below 1 ns, the resolution of ROS time"),
    (1.5e-9, r"step size 1.5e-09 s is not a whole number of nanoseconds.*nearest is 2e-09 s"),
    (-0.001, r"step size -0.001 is invalid: it must be a finite time > 0 s"),
    (float("nan"), r"step size nan is invalid"),
    (float("inf"), r"step size inf is invalid"),
    ("abc", r"step size 'abc' is not a time"),
    (True, r"step size True is not a time"),
])
def test_step_sizes_ros_time_cannot_represent_are_refused(step, message, tmp_path):
    with pytest.raises(FMIAdapterError, match=message):
        FMIAdapter(DELAY[2], step, tmp_path=str(tmp_path))
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("step", [None, 0, 0.0, rospy.Duration(0)])
def test_no_step_or_a_zero_step_is_the_fmus_default_step(step):
    # The C++ adapter's contract (FMIAdapter.h: "If the step-size argument is
    # zero, the default experiment step-size given in the FMU is used").
    with FMIAdapter(DELAY[2], step) as a:
        assert a.get_step_size() == rospy.Duration.from_sec(0.001)


@pytest.mark.parametrize("attribute, problem", [
    ("", "gives no DefaultExperiment stepSize"),
    ('stepSize="0"', 'gives DefaultExperiment stepSize="0", which is not > 0'),
])
def test_a_zero_step_without_a_default_step_names_the_fmu_and_the_fix(attribute, problem,
                                                                      tmp_path):
    path = tmp_path / "NoStep.fmu"
    with zipfile.ZipFile(DELAY[2]) as zin, zipfile.ZipFile(path, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'stepSize="0.001"', attribute.encode())
            zout.writestr(item, data)
    unpack = tmp_path / "unpack"
    unpack.mkdir()
    for step, given in ((rospy.Duration(0), r"step size rospy.Duration\[0\]"),
                        (None, "no step size")):
        with pytest.raises(FMIAdapterError,
                           match=rf"^{given} means the FMU's default experiment step, but "
                                 rf".*NoStep\.fmu {re.escape(problem)}: pass a step size > 0"):
            FMIAdapter(str(path), step, tmp_path=str(unpack))
    assert os.listdir(unpack) == []
    with FMIAdapter(str(path), rospy.Duration.from_sec(0.002)) as a:  # the fix
        assert a.get_step_size() == rospy.Duration.from_sec(0.002)


def test_the_smallest_step_ros_time_has_is_accepted():
    with FMIAdapter(DELAY[2], 1e-9) as a:
        assert a.get_step_size() == rospy.Duration(0, 1)
        a.exit_initialization_mode(T0)
        a.do_steps_until(T0 + rospy.Duration(0, 10))
        assert a.get_value("steps") == 10


def test_odd_steps_are_checked_as_the_step_size():
    with FMIAdapter(DELAY[3], 0.001) as a:
        a.exit_initialization_mode(T0)
        with pytest.raises(FMIAdapterError, match="do_step: step 1e-12 s is below 1 ns"):
            a.do_step(1e-12)


def test_an_absurd_number_of_steps_is_refused_with_the_figures():
    with FMIAdapter(DELAY[2], 1e-6, max_steps=1000) as a:
        a.exit_initialization_mode(T0)
        a.do_steps_until(at(0.001))  # 1000 steps: allowed
        with pytest.raises(FMIAdapterError, match=r"from 0.001 s takes 2000 steps of 1e-06 s, more than "
                                                  r"max_steps = 1000"):
            a.do_steps_until(at(0.003))  # 2000 more
        assert a.get_value("steps") == 1000  # nothing was stepped


def test_stepping_in_parts_with_max_steps():
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.exit_initialization_mode(T0)
        # 10 steps to go, 4 at a time: 4, 8, then the last 2
        assert a.do_steps_until(at(0.01), max_steps=4) is False
        assert a.get_simulation_time() == at(0.004)
        assert a.do_steps_until(at(0.01), max_steps=4) is False
        assert a.get_simulation_time() == at(0.008)
        assert a.do_steps_until(at(0.01), max_steps=4) is True
        assert a.get_simulation_time() == at(0.010)
        with pytest.raises(FMIAdapterError, match="max_steps 0 must be an integer >= 1"):
            a.do_steps_until(at(0.02), max_steps=0)


@pytest.mark.parametrize("kwargs, message", [
    ({"tolerance": -1.0}, "tolerance -1.0 is invalid"),
    ({"tolerance": float("nan")}, "tolerance nan is invalid"),
    ({"max_steps": 0}, "max_steps 0 is invalid"),
    ({"max_steps": 2.5}, "max_steps 2.5 is invalid"),
])
def test_bad_constructor_arguments(kwargs, message, tmp_path):
    with pytest.raises(FMIAdapterError, match=message):
        FMIAdapter(DELAY[2], 0.001, tmp_path=str(tmp_path), **kwargs)
    assert os.listdir(tmp_path) == []


def test_samples_before_initialisation_wait_for_the_start_as_in_the_cpp_adapter():
    # The C++ adapter keeps samples by ROS time and takes them at
    # exitInitializationMode: a sample set before it is a sample all the same.
    # With d = 0 the output is x now.
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.set_initial_value("d", 0.0)
        a.set_input_value("x", at(1.0), 4.0)
        a.exit_initialization_mode(T0)
        a.do_steps_until(at(0.5))   # from x's start value 0 at T0 toward 4.0 at T0 + 1 s
        assert a.get_output_value("y") == pytest.approx(2.0, abs=1e-9)
    # A sample at or before the start replaces the start value there (C++:
    # the FMU's value becomes a sample only when every sample is later).
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.set_initial_value("d", 0.0)
        a.set_initial_value("x", 100.0)
        a.set_input_values(at(-1.0), {"x": 6.0})
        a.set_input_value("x", at(1.0), 8.0)
        a.exit_initialization_mode(T0)
        assert a.get_output_value("y") == pytest.approx(100.0)  # the FMU's own, not stepped
        a.do_steps_until(at(0.5))   # between (T0 - 1, 6) and (T0 + 1, 8)
        assert a.get_output_value("y") == pytest.approx(7.5, abs=1e-9)
    # The hot-path setter made before the start: its samples wait too, and an
    # initial value set after it is still the value the input starts from.
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.set_initial_value("d", 0.0)
        set_x = a.input_setter("x")
        set_x(at(2.0), 6.0)
        a.set_initial_value("x", 2.0)
        a.exit_initialization_mode(T0)
        a.do_steps_until(at(1.0))   # between (T0, 2) and (T0 + 2, 6)
        assert a.get_output_value("y") == pytest.approx(4.0, abs=1e-9)
        set_x(at(1.5), 9.0)         # and after the start it feeds the same input
        a.do_steps_until(at(1.5))
        assert a.get_output_value("y") == pytest.approx(9.0, abs=1e-9)
        with pytest.raises(VariableUsageError, match="refused non-finite value nan"):
            set_x(at(3.0), float("nan"))


def test_the_lock_serialises_two_threads_on_one_adapter():
    # Two threads setting inputs and stepping one adapter: every step sees a
    # consistent adapter, so the FMU's own clock check (doStep must start where
    # the last ended) never fails and the step count is exact.
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.exit_initialization_mode(T0)
        errors: list = []

        def feed() -> None:
            try:
                for k in range(2000):
                    a.set_input_value("x", at(k * 0.001), float(k))
            except Exception as error:  # pragma: no cover - the failure reported below
                errors.append(error)
        thread = threading.Thread(target=feed)
        thread.start()
        for k in range(1, 201):
            a.do_steps_until(at(k * 0.01))
        thread.join()
        assert errors == []
        assert a.get_value("steps") == 2000


@pytest.mark.parametrize("call, message", [
    (lambda a: a.set_input_value("x", float("nan"), 1.0), "time nan is not finite"),
    (lambda a: a.do_steps_until("abc"), "'abc' is not a time"),
    (lambda a: a.do_steps_until(None), "None is not a time"),
    (lambda a: a.is_after(float("inf")), "time inf is not finite"),
    (lambda a: a.do_step(rospy.Duration(0)), "do_step: step .* must be a finite time > 0"),
])
def test_bad_times_are_the_librarys_errors(call, message):
    with FMIAdapter(DELAY[2], 0.001) as a:
        a.exit_initialization_mode(T0)
        with pytest.raises(FMIAdapterError, match=message):
            call(a)
        assert a.get_simulation_time() == T0


def test_a_bad_start_time_leaves_initialisation_mode_untouched():
    with FMIAdapter(DELAY[2], 0.001) as a:
        with pytest.raises(FMIAdapterError, match="time nan is not finite"):
            a.exit_initialization_mode(float("nan"))
        assert a.is_in_initialization_mode()
        a.exit_initialization_mode(T0)   # still possible


def test_variables_whose_ros_names_collide_are_refused():
    assert FMIAdapter.rosified_names(["a.b", "c"]) == {"a_b": "a.b", "c": "c"}
    with pytest.raises(FMIAdapterError, match=r"variables 'a.b' and 'a_b' have the same ROS "
                                              r"name 'a_b'"):
        FMIAdapter.rosified_names(["a.b", "a_b"])


def test_an_fmus_messages_reach_its_own_error_whatever_became_of_newer_adapters():
    # fmpy's C proxy for FMI 2.0's messages keeps one logger per process: an
    # adapter made later and freed before this FMU spoke left it calling freed
    # memory (the process crashed), and one still open took the messages.
    with FMIAdapter(SELECTOR2, 0.001) as a:
        a.set_initial_value("fail_at", 0.005)
        with FMIAdapter(DELAY[2], 0.001):
            pass
        gc.collect()
        with FMIAdapter(DELAY[2], 0.001) as newer:
            a.exit_initialization_mode(T0)
            with pytest.raises(FMUCallError, match=r"Selector\.fmu: fail_at = 0\.005 s reached: "
                                                   r"the model fails here on purpose"):
                a.do_steps_until(at(0.01))
            assert newer.fmu_log() == []
