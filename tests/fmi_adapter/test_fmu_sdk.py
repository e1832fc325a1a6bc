"""The C FMU SDK called directly through ctypes, out of order and with NULL
pointers: every such call returns an error status with a logged message
naming the function and the mode (call_states.h), and nothing crashes."""
from __future__ import annotations

import pathlib
import re
from ctypes import POINTER, byref, c_bool, c_double, c_int, c_size_t, c_uint, c_void_p

import fmpy
import pytest
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave

from conftest import built_fmu

DELAY = {v: built_fmu("fmi_adapter", f"fmus/fmi{v}/TransportDelay.fmu") for v in (2, 3)}
SDK = pathlib.Path(__file__).resolve().parents[2] / "src/fmi_adapter/fmu_sdk"
OK, ERROR = 0, 3
VR_X, VR_Y = 0, 1


def unpacked(cls, version: int, tmp_path):
    """fmpy's low-level object for the TransportDelay binary (not instantiated)."""
    md = fmpy.read_model_description(DELAY[version])
    unzipped = fmpy.extract(DELAY[version], unzipdir=str(tmp_path / f"fmu{version}"))
    return cls(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="TransportDelay",
               instanceName=f"raw{version}")


class FMI2:
    """A raw FMI 2.0 TransportDelay instance with its log."""

    def __init__(self, tmp_path):
        self.fmu = unpacked(FMU2Slave, 2, tmp_path)
        self.log: list[tuple[int, str]] = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(
            lambda env, name, status, category, message:
            self.log.append((status, message.decode())))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        from fmpy.logging import addLoggerProxy
        addLoggerProxy(byref(cb))
        self.callbacks = cb
        self.fmu.instantiate(callbacks=cb)
        self.c = self.fmu.component
        dll = self.dll = self.fmu.dll
        for name in ("fmi2GetReal", "fmi2SetReal"):
            getattr(dll, name).argtypes = [c_void_p, POINTER(c_uint), c_size_t, POINTER(c_double)]
        dll.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, c_int]
        dll.fmi2NewDiscreteStates.argtypes = [c_void_p, c_void_p]
        dll.fmi2GetRealStatus.argtypes = [c_void_p, c_int, c_void_p]
        dll.fmi2GetFMUstate.argtypes = [c_void_p, c_void_p]
        dll.fmi2SetupExperiment.argtypes = [c_void_p, c_int, c_double, c_double, c_int, c_double]
        for name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
                     "fmi2Terminate", "fmi2Reset"):
            getattr(dll, name).argtypes = [c_void_p]
        dll.fmi2FreeInstance.argtypes = [c_void_p]
        for f in (dll.fmi2GetReal, dll.fmi2SetReal, dll.fmi2DoStep, dll.fmi2Terminate):
            f.restype = c_int

    def initialise(self) -> None:
        assert self.dll.fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0) == OK
        assert self.dll.fmi2EnterInitializationMode(self.c) == OK
        assert self.dll.fmi2ExitInitializationMode(self.c) == OK

    def last(self) -> str:
        return self.log[-1][1] if self.log else "(nothing logged)"

    def close(self) -> None:
        self.dll.fmi2FreeInstance(self.c)


@pytest.fixture
def fmi2(tmp_path):
    raw = FMI2(tmp_path)
    yield raw
    raw.close()


VR = (c_uint * 1)(VR_X)
VALUE = (c_double * 1)(1.5)


def test_fmi2_out_of_order_calls_are_refused_with_the_function_and_mode(fmi2):
    d = fmi2.dll
    assert d.fmi2DoStep(fmi2.c, 0.0, 0.001, 1) == ERROR
    assert fmi2.last() == "fmi2DoStep must not be called in instantiated"
    assert d.fmi2GetReal(fmi2.c, VR, 1, VALUE) == ERROR  # nothing computed yet
    assert fmi2.last() == "fmi2GetReal must not be called in instantiated"
    assert d.fmi2ExitInitializationMode(fmi2.c) == ERROR
    assert fmi2.last() == "fmi2ExitInitializationMode must not be called in instantiated"
    fmi2.initialise()
    assert d.fmi2SetupExperiment(fmi2.c, 0, 0.0, 0.0, 0, 0.0) == ERROR
    assert fmi2.last() == "fmi2SetupExperiment must not be called in step mode"
    assert d.fmi2NewDiscreteStates(fmi2.c, None) == ERROR  # model exchange in a co-simulation
    assert fmi2.last() == "fmi2NewDiscreteStates must not be called in step mode"
    assert d.fmi2DoStep(fmi2.c, 0.0, 0.001, 1) == OK
    assert d.fmi2Terminate(fmi2.c) == OK
    assert d.fmi2DoStep(fmi2.c, 0.001, 0.001, 1) == ERROR
    assert fmi2.last() == "fmi2DoStep must not be called in terminated"
    assert d.fmi2SetReal(fmi2.c, VR, 1, VALUE) == ERROR
    assert fmi2.last() == "fmi2SetReal must not be called in terminated"
    assert d.fmi2Terminate(fmi2.c) == ERROR
    # The standard lets an importer read the final values after terminate.
    out = (c_double * 1)()
    assert d.fmi2GetReal(fmi2.c, (c_uint * 1)(VR_Y), 1, out) == OK
    assert d.fmi2Reset(fmi2.c) == OK   # back to instantiated
    assert d.fmi2DoStep(fmi2.c, 0.0, 0.001, 1) == ERROR
    assert all(status == ERROR for status, _ in fmi2.log)


def test_fmi2_null_pointers_are_refused_by_name(fmi2):
    d = fmi2.dll
    fmi2.initialise()
    assert d.fmi2SetReal(fmi2.c, None, 1, VALUE) == ERROR
    assert fmi2.last() == "fmi2SetReal: argument vr must not be NULL (in step mode)"
    assert d.fmi2GetReal(fmi2.c, VR, 1, None) == ERROR
    assert fmi2.last() == "fmi2GetReal: argument value must not be NULL (in step mode)"
    assert d.fmi2GetRealStatus(fmi2.c, 2, None) == ERROR  # fmi2LastSuccessfulTime
    assert fmi2.last() == "fmi2GetRealStatus: argument value must not be NULL (in step mode)"
    assert d.fmi2GetFMUstate(fmi2.c, None) == ERROR
    assert fmi2.last() == "fmi2GetFMUstate: argument state must not be NULL (in step mode)"
    n = len(fmi2.log)
    assert d.fmi2SetReal(fmi2.c, None, 0, None) == OK   # no elements: nothing to point at
    assert d.fmi2GetReal(fmi2.c, None, 0, None) == OK
    assert len(fmi2.log) == n
    # A NULL instance: nothing to log through, an error all the same.
    assert d.fmi2DoStep(None, 0.0, 0.001, 1) == ERROR
    assert d.fmi2GetReal(None, VR, 1, VALUE) == ERROR
    d.fmi2FreeInstance(None)


def test_fmi2_instantiate_without_callbacks_or_name_returns_null(fmi2):
    d = fmi2.dll
    d.fmi2Instantiate.restype = c_void_p
    d.fmi2Instantiate.argtypes = [c_void_p, c_int, c_void_p, c_void_p, c_void_p, c_int, c_int]
    guid = fmpy.read_model_description(DELAY[2]).guid.encode()
    assert d.fmi2Instantiate(b"x", 1, guid, None, None, 0, 0) is None
    assert d.fmi2Instantiate(None, 1, guid, None, byref(fmi2.callbacks), 0, 0) is None
    assert fmi2.last() == "fmi2Instantiate: argument instanceName must not be NULL"


class FMI3:
    """A raw FMI 3.0 TransportDelay co-simulation instance with its log."""

    def __init__(self, tmp_path):
        self.fmu = unpacked(FMU3Slave, 3, tmp_path)
        self.log: list[tuple[int, str]] = []
        self.fmu.instantiate(logMessage=lambda env, status, category, message:
                             self.log.append((status, message.decode())))
        self.c = self.fmu.component
        dll = self.dll = self.fmu.dll
        for name in ("fmi3GetFloat64", "fmi3SetFloat64"):
            getattr(dll, name).argtypes = [c_void_p, POINTER(c_uint), c_size_t,
                                           POINTER(c_double), c_size_t]
        dll.fmi3DoStep.argtypes = [c_void_p, c_double, c_double, c_bool] + [c_void_p] * 4
        dll.fmi3EnterInitializationMode.argtypes = [c_void_p, c_bool, c_double, c_double,
                                                    c_bool, c_double]
        dll.fmi3UpdateDiscreteStates.argtypes = [c_void_p] * 7
        for name in ("fmi3ExitInitializationMode", "fmi3Terminate"):
            getattr(dll, name).argtypes = [c_void_p]
        dll.fmi3FreeInstance.argtypes = [c_void_p]
        self.flags = [c_bool(), c_bool(), c_bool(), c_double()]

    def do_step(self, t: float, h: float) -> int:
        return self.dll.fmi3DoStep(self.c, t, h, True, *[byref(f) for f in self.flags])

    def last(self) -> str:
        return self.log[-1][1] if self.log else "(nothing logged)"


@pytest.fixture
def fmi3(tmp_path):
    raw = FMI3(tmp_path)
    yield raw
    raw.dll.fmi3FreeInstance(raw.c)


def test_fmi3_out_of_order_calls_and_null_pointers(fmi3):
    d = fmi3.dll
    assert fmi3.do_step(0.0, 0.001) == ERROR
    assert fmi3.last() == "fmi3DoStep must not be called in instantiated"
    assert d.fmi3EnterInitializationMode(fmi3.c, False, 0.0, 0.0, False, 0.0) == OK
    assert fmi3.do_step(0.0, 0.001) == ERROR
    assert fmi3.last() == "fmi3DoStep must not be called in initialization mode"
    assert d.fmi3ExitInitializationMode(fmi3.c) == OK
    assert d.fmi3DoStep(fmi3.c, 0.0, 0.001, True, None, None, None, None) == ERROR
    assert fmi3.last() == ("fmi3DoStep: argument eventHandlingNeeded must not be NULL "
                           "(in step mode)")
    assert d.fmi3SetFloat64(fmi3.c, VR, 1, None, 1) == ERROR
    assert fmi3.last() == "fmi3SetFloat64: argument values must not be NULL (in step mode)"
    flags = [byref(c_bool()) for _ in range(5)] + [byref(c_double())]
    assert d.fmi3UpdateDiscreteStates(fmi3.c, *flags) == ERROR
    assert fmi3.last() == "fmi3UpdateDiscreteStates must not be called in step mode"
    assert fmi3.do_step(0.0, 0.001) == OK
    assert d.fmi3Terminate(fmi3.c) == OK
    assert fmi3.do_step(0.001, 0.001) == ERROR
    assert fmi3.last() == "fmi3DoStep must not be called in terminated"
    out = (c_double * 1)()
    assert d.fmi3GetFloat64(fmi3.c, (c_uint * 1)(VR_Y), 1, out, 1) == OK
    assert d.fmi3DoStep(None, 0.0, 0.001, True, None, None, None, None) == ERROR
    assert all(status == ERROR for status, _ in fmi3.log)


def test_the_sdk_logs_only_through_the_callback():
    # No printf, puts or stderr anywhere in the SDK's C: a message that the
    # importer's logger does not get is lost to it (and garbles a node's output).
    for source in sorted(SDK.glob("*.[ch]")):
        code = re.sub(r"/\*.*?\*/", "", source.read_text(), flags=re.S)
        assert not re.search(r"\b(f?printf|puts|fputs|perror)\s*\(|\bstd(err|out)\b",
                             code.replace("format(printf", "")), source.name


def test_one_table_holds_the_modes_of_every_checked_function():
    # Every function checked by REQUIRE has its row in call_states.h, and the
    # wrappers spell no mode bits of their own.
    table = (SDK / "call_states.h").read_text()
    for wrapper in ("fmi2_wrapper.c", "fmi3_wrapper.c"):
        code = (SDK / wrapper).read_text()
        assert "MODE_BIT" not in code, wrapper
        for fn in set(re.findall(r"REQUIRE\(c, (fmi[23]\w+)\)", code)):
            assert f"#define MASK_{fn} " in table, fn
