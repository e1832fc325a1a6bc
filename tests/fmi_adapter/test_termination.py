"""An FMU that asks to end the simulation (FMI 2.0: fmi2DoStep returns
fmi2Discard and fmi2GetBooleanStatus(fmi2Terminated) says true; FMI 3.0:
fmi3DoStep's terminateSimulation) is stopped where it ended: the C FMU SDK
says so as the standards ask, and FMIAdapter and FMISystem step it no more
(SimulationTerminated). The test FMU Terminating asks at its parameter t_end.
"""
from __future__ import annotations

import logging
import re
from ctypes import POINTER, byref, c_bool, c_double, c_int, c_void_p

import fmpy
import pytest
import rospy
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.logging import addLoggerProxy

from conftest import built_fmu
from fmi_adapter import AdapterStateError, FMIAdapter, SimulationTerminated
from fmi_adapter.system import FMISystem
from fmi_adapter.system_description import from_mapping

TERMINATING = {v: built_fmu("fmi_adapter", f"fmus/fmi{v}/Terminating.fmu") for v in (2, 3)}
DELAY2 = built_fmu("fmi_adapter", "fmus/fmi2/TransportDelay.fmu")
PENDULUM2 = built_fmu("fmi_adapter", "fmus/fmi2/DampedPendulum.fmu")
T0 = rospy.Time(1_700_000_000, 250_000_000)
VR_U, VR_T_END = 0, 2
DISCARD, ERROR = 2, 3
# the SDK's refusal of a step after the end (the time in %.17g: 0.010500000000000001)
ENDED_LOG = re.compile(r"doStep after the model ended the simulation at t = 0\.0105\d*: "
                       r"terminate it$")


def at(seconds: float) -> rospy.Time:
    return T0 + rospy.Duration.from_sec(seconds)


def ending_at(version: int, t_end: float) -> FMIAdapter:
    a = FMIAdapter(TERMINATING[version], 0.001)
    a.set_initial_value("t_end", t_end)
    a.exit_initialization_mode(T0)
    return a


# ------------------------------------------------------------ the C FMU SDK

class RawSlave:
    """fmpy's low-level object for the Terminating binary, instantiated with
    a logger of our own (its messages in :attr:`log`) and initialised with
    t_end. (fmpy's freeInstance unloads the library too: :meth:`close` once.)"""

    def __init__(self, version: int, tmp_path, t_end: float):
        md = fmpy.read_model_description(TERMINATING[version])
        unzipped = fmpy.extract(TERMINATING[version], unzipdir=str(tmp_path / f"fmu{version}"))
        cls = FMU2Slave if version == 2 else FMU3Slave
        self.fmu = fmu = cls(guid=md.guid, unzipDirectory=unzipped,
                             modelIdentifier="Terminating", instanceName=f"raw{version}")
        self.log: list[str] = []
        if version == 2:
            cb = fmi2CallbackFunctions()
            cb.logger = fmi2CallbackLoggerTYPE(
                lambda env, name, status, category, message: self.log.append(message.decode()))
            cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
            cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
            addLoggerProxy(byref(cb))  # formats the variadic message in C, which ctypes cannot
            self.callbacks = cb  # kept: the FMU calls it
            fmu.instantiate(callbacks=cb)
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.setReal([VR_T_END], [t_end])
        else:
            fmu.instantiate(logMessage=lambda env, status, category, message:
                            self.log.append(message.decode()))
            fmu.enterInitializationMode()
            fmu.setFloat64([VR_T_END], [t_end])
        fmu.exitInitializationMode()

    def close(self) -> None:
        self.fmu.freeInstance()


def test_the_fmi2_sdk_asks_to_end_by_discard_and_the_terminated_status(tmp_path):
    raw = RawSlave(2, tmp_path, t_end=0.0105)
    dll, c = raw.fmu.dll, raw.fmu.component
    dll.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
    dll.fmi2GetBooleanStatus.argtypes = [c_void_p, c_int, POINTER(c_int)]
    dll.fmi2GetRealStatus.argtypes = [c_void_p, c_int, POINTER(c_double)]
    terminated, last = c_int(), c_double()
    try:
        assert dll.fmi2DoStep(c, 0.0, 0.01, 1) == 0            # to 0.01: on
        assert dll.fmi2GetBooleanStatus(c, 3, byref(terminated)) == 0
        assert terminated.value == 0
        assert dll.fmi2DoStep(c, 0.01, 0.001, 1) == DISCARD    # reaches t_end within it
        assert dll.fmi2GetBooleanStatus(c, 3, byref(terminated)) == 0  # fmi2Terminated
        assert terminated.value == 1
        assert dll.fmi2GetRealStatus(c, 2, byref(last)) == 0   # fmi2LastSuccessfulTime
        assert last.value == pytest.approx(0.0105, abs=1e-15)
        assert raw.fmu.getReal([3]) == [pytest.approx(0.0105)]  # elapsed: computed to the end
        assert raw.log == []
        assert dll.fmi2DoStep(c, 0.0105, 0.001, 1) == ERROR    # refused: it has ended
        assert len(raw.log) == 1 and ENDED_LOG.match(raw.log[0]), raw.log
        raw.fmu.terminate()
        assert raw.fmu.getReal([3]) == [pytest.approx(0.0105)]  # readable when terminated
    finally:
        raw.close()


def test_the_fmi3_sdk_asks_to_end_by_terminate_simulation(tmp_path):
    raw = RawSlave(3, tmp_path, t_end=0.0105)
    dll, c = raw.fmu.dll, raw.fmu.component
    dll.fmi3DoStep.argtypes = [c_void_p, c_double, c_double, c_bool] + [POINTER(c_bool)] * 3 \
        + [POINTER(c_double)]
    flags = [c_bool(), c_bool(), c_bool()]
    last = c_double()

    def do_step(t: float, h: float) -> int:
        return dll.fmi3DoStep(c, t, h, True, *(byref(f) for f in flags), byref(last))
    try:
        assert do_step(0.0, 0.01) == 0
        assert [f.value for f in flags] == [False, False, False]
        assert do_step(0.01, 0.001) == 0
        event, terminate, early = (f.value for f in flags)
        assert terminate and early and not event
        assert last.value == pytest.approx(0.0105, abs=1e-15)
        assert do_step(0.01, 0.0005) == ERROR  # not where it is (0.0105)
        assert do_step(0.0105, 0.001) == ERROR  # where it is, but it has ended
        assert ENDED_LOG.match(raw.log[-1]), raw.log
        raw.fmu.terminate()
    finally:
        raw.close()


# ------------------------------------------------------------------ FMIAdapter

@pytest.mark.parametrize("version", [2, 3])
def test_an_fmu_that_ends_within_a_step_is_stopped_there(version, caplog):
    a = ending_at(version, 0.0105)
    with a, caplog.at_level(logging.WARNING, logger="fmi_adapter"):
        a.set_input_value("u", at(0.0), 3.0)
        assert a.terminated_at is None
        with pytest.raises(SimulationTerminated,
                           match=r"Terminating\.fmu asked to end the simulation at t = 0\.0105 s "
                                 r"\(ROS time 1700000000\.261 s\) and was terminated there: it "
                                 r"steps no more") as ended:
            a.do_steps_until(at(1.0))
        assert isinstance(ended.value, AdapterStateError)  # a call its state no longer allows
        assert ended.value.fmu_time == pytest.approx(0.0105)
        assert ended.value.ros_time_ns == at(0.0105).to_nsec()
        assert ended.value.fmu_path == a.fmu_path
        assert a.get_simulation_time() == at(0.0105)
        assert a.terminated_at == at(0.0105)
        assert a.get_value("steps") == 11
        # its outputs where it ended stay readable
        assert a.get_output_value("elapsed") == pytest.approx(0.0105)
        assert a.get_output_value("y") == 3.0
        # and nothing steps it or feeds it any more: the same error, no FMU call
        with pytest.raises(SimulationTerminated, match="at t = 0.0105 s"):
            a.do_steps_until(at(2.0))
        with pytest.raises(SimulationTerminated, match="at t = 0.0105 s"):
            a.do_step()
        with pytest.raises(SimulationTerminated):
            a.set_input_value("u", at(0.02), 1.0)
        with pytest.raises(SimulationTerminated):
            a.input_setter("u")(at(0.02), 1.0)
        assert a.get_value("steps") == 11
        assert a.get_simulation_time() == at(0.0105)
    # the FMU was terminated when it ended: close() frees it without a second
    # fmiXTerminate (which the terminated FMU would refuse, logging an error)
    assert not [r for r in caplog.records if r.levelno >= logging.WARNING], caplog.text


@pytest.mark.parametrize("version", [2, 3])
def test_do_step_reaching_the_end_on_the_grid_raises_and_keeps_that_time(version):
    with ending_at(version, 0.5) as a:
        for _ in range(499):
            a.do_step()
        assert a.get_simulation_time() == at(0.499)
        with pytest.raises(SimulationTerminated, match=r"at t = 0\.5 s"):
            a.do_step()
        assert a.get_simulation_time() == at(0.5)
        assert a.get_value("steps") == 500


def test_an_end_at_the_start_ends_the_first_step_where_it_begins():
    with ending_at(2, 0.0) as a:
        with pytest.raises(SimulationTerminated, match=r"at t = 0 s"):
            a.do_steps_until(at(0.1), max_steps=10)
        assert a.get_simulation_time() == T0


def test_a_model_exchange_fmu_that_asks_to_end_is_stopped_where_its_integrator_step_ends():
    # The SDK's model-exchange models have no events, so the FMU's answer to
    # fmi2CompletedIntegratorStep is replaced by one that asks to end.
    with FMIAdapter(PENDULUM2, 0.01, interface="ModelExchange") as a:
        a.exit_initialization_mode(T0)
        a.do_steps_until(at(0.1))
        fmu = a._instance.fmu
        fmu.completedIntegratorStep = lambda *args: (False, True)
        with pytest.raises(SimulationTerminated, match=r"DampedPendulum\.fmu asked to end"):
            a.do_steps_until(at(1.0))
        end = a.terminated_at
        assert end is not None and at(0.1) < end <= at(0.11)
        with pytest.raises(SimulationTerminated):
            a.do_step()
        assert a.terminated_at == end


# -------------------------------------------------------------------- FMISystem

def test_a_system_stops_when_one_component_ends_and_names_it():
    data = {"components": {"ends": {"fmu": TERMINATING[3], "parameters": {"t_end": 0.05}},
                           "delay": {"fmu": DELAY2, "parameters": {"d": 0.0}}},
            "connections": ["ends.y -> delay.x"]}
    with FMISystem(from_mapping(data, origin="test"), instance_prefix="/sys/") as s:
        s.exit_initialization_mode(T0)
        s.input_setter("ends.u")(T0, 2.0)
        with pytest.raises(SimulationTerminated,
                           match=r"^component 'ends' \(.*Terminating\.fmu\) asked to end the "
                                 r"simulation at t = 0\.05 s") as ended:
            s.do_steps_until(at(1.0))
        assert ended.value.component == "ends"
        assert s.terminated is not None and s.terminated.fmu_time == pytest.approx(0.05)
        # the system's time: its last whole step, the one before the end
        assert s.get_simulation_time() == at(0.049)
        delay_steps = s.get_value("delay.steps")
        with pytest.raises(SimulationTerminated, match="component 'ends'"):
            s.do_steps_until(at(2.0))
        assert s.get_value("delay.steps") == delay_steps  # nobody stepped on
        assert s.output_reader("delay.y")() == (2.0,)
