"""One running FMU behind one set of calls, whatever its FMI version (2.0, 3.0)
and interface (co-simulation; model exchange integrated here with fmpy's
CVode). Lifecycle calls go through fmpy; the calls made every step (set and
get values, do a step) go straight to the binary's functions with buffers
made once, which is what keeps the adapter as fast as a bare fmpy loop.
"""
from __future__ import annotations

import itertools
import logging
import math
import os
import weakref
from collections import deque
from ctypes import (
    CFUNCTYPE,
    POINTER,
    byref,
    c_bool,
    c_double,
    c_float,
    c_int,
    c_int8,
    c_int16,
    c_int32,
    c_int64,
    c_size_t,
    c_uint,
    c_uint8,
    c_uint16,
    c_uint32,
    c_uint64,
    c_void_p,
    cast,
    sizeof,
)
from dataclasses import dataclass
from typing import Any

from fmpy import platform as fmpy_platform
from fmpy import sharedLibraryExtension
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Model, FMU3Slave

from . import fmu_file
from .errors import FMUCallError, FMUFileError, SimulationTerminated

LOG = logging.getLogger("fmi_adapter.fmu")

REAL, INTEGER, BOOLEAN = "real", "integer", "boolean"

FLOAT32_MAX = 3.4028234663852886e38


@dataclass(frozen=True)
class ValueType:
    """How the values of one FMI variable type travel between Python and the
    FMU: the kind the adapter converts to, the FMI function pair that reads
    and writes them (``fmi<2|3>Get<api>``/``Set<api>``), their C type and the
    range that C type holds.

    FMI 3.0 reads and writes an Enumeration through fmi3GetInt64/SetInt64
    (FMI 3.0, section 2.4.7.5, and fmpy's simulate); FMI 2.0 through
    fmi2GetInteger. The range is the C type's; a variable narrows it with its
    declared min/max or items (fmi_adapter.variables).
    """

    name: str       # as declared: "Real", "Int8", "Enumeration", ...
    kind: str       # REAL, INTEGER or BOOLEAN
    api: str        # the suffix of the FMI get/set functions
    ctype: Any
    low: float
    high: float


def _type(name: str, kind: str, api: str, ctype: Any) -> ValueType:
    if kind == INTEGER:
        bits = 8 * sizeof(ctype)
        signed = ctype(-1).value < 0
        low, high = (-2 ** (bits - 1), 2 ** (bits - 1) - 1) if signed else (0, 2 ** bits - 1)
    elif ctype is c_float:
        low, high = -FLOAT32_MAX, FLOAT32_MAX
    else:
        low, high = -math.inf, math.inf
    return ValueType(name, kind, api, ctype, low, high)


#: The variable types of each standard that the adapter maps, by (FMI 3.0?, type).
VALUE_TYPES: dict[tuple[bool, str], ValueType] = {
    (False, "Real"): _type("Real", REAL, "Real", c_double),
    (False, "Integer"): _type("Integer", INTEGER, "Integer", c_int),
    (False, "Enumeration"): _type("Enumeration", INTEGER, "Integer", c_int),
    (False, "Boolean"): _type("Boolean", BOOLEAN, "Boolean", c_int),
    (True, "Float64"): _type("Float64", REAL, "Float64", c_double),
    (True, "Float32"): _type("Float32", REAL, "Float32", c_float),
    **{(True, name): _type(name, INTEGER, name, ctype) for name, ctype in (
        ("Int8", c_int8), ("UInt8", c_uint8), ("Int16", c_int16), ("UInt16", c_uint16),
        ("Int32", c_int32), ("UInt32", c_uint32), ("Int64", c_int64), ("UInt64", c_uint64))},
    (True, "Enumeration"): _type("Enumeration", INTEGER, "Int64", c_int64),
    (True, "Boolean"): _type("Boolean", BOOLEAN, "Boolean", c_bool),
}
#: What the adapter does not map (no number a ROS message or parameter carries):
#: a variable of one of these is left out, and refused by name where it is used.
UNMAPPED_TYPES = ("String", "Binary", "Clock")


def value_type(fmi3: bool, type_name: str) -> ValueType | None:
    """The ValueType of FMI type `type_name`, or None for String, Binary, Clock."""
    return VALUE_TYPES.get((fmi3, type_name))


_LOG_LEVEL = {0: logging.DEBUG, 1: logging.WARNING, 2: logging.WARNING, 3: logging.ERROR,
              4: logging.CRITICAL}
_FAILED = 2  # fmi2Discard/fmi3Discard and worse
_DISCARD = 2
_FMI2_LAST_SUCCESSFUL_TIME, _FMI2_TERMINATED = 2, 3  # of fmi2StatusKind


def _without_unzip_dir(message: str, unzip_dir: str) -> str:
    """fmpy's message, with the temporary folder (gone by now) left out."""
    return message.replace(unzip_dir + os.sep, "").replace(unzip_dir, "<unpacked FMU>")


# fmpy's proxy that formats FMI 2.0's variadic log messages in C
# (fmpy.logging.addLoggerProxy) keeps ONE logger for the whole process: the
# last one given to it. Each instance handing it a logger of its own left it
# calling that instance's, freed with it (the next message of any other FMU
# crashed the process), and sent an older instance's messages to the newest.
# So every instance gives it the same logger, which lives with the module, and
# its callbacks carry a key of its own as componentEnvironment, by which each
# message finds its instance.
_FMI2_INSTANCES: weakref.WeakValueDictionary[int, FMUInstance] = weakref.WeakValueDictionary()
_FMI2_KEYS = itertools.count(1)


def _route_fmi2_message(env: int | None, name: bytes | None, status: int,
                        category: bytes | None, message: bytes | None) -> None:
    instance = _FMI2_INSTANCES.get(env or 0)
    if instance is not None:
        instance._log(status, category, message)
    else:  # an FMU loaded by other code through the same proxy (fmpy's own callbacks)
        LOG.log(_LOG_LEVEL.get(status, logging.ERROR), "%s: %s",
                (name or b"").decode("utf-8", "replace"),
                (message or b"").decode("utf-8", "replace"))


_FMI2_LOGGER = fmi2CallbackLoggerTYPE(_route_fmi2_message)

# A prototype without argument types: called only with ctypes objects made
# once (the instance pointer, value-reference and value arrays, counts as
# c_size_t), so that ctypes does not convert and check four arguments on
# every call of the hot path (half the cost of a get or set).
_RAW_CALL = CFUNCTYPE(c_int)


class ValueAccess:
    """Raw getter and setter of one value kind, and the C type of its values."""

    __slots__ = ("get", "set", "ctype", "fmi3")

    def __init__(self, dll, prefix: str, suffix: str, ctype, fmi3: bool):
        self.ctype = ctype
        self.fmi3 = fmi3
        self.get = cast(getattr(dll, f"{prefix}Get{suffix}"), _RAW_CALL)
        self.set = cast(getattr(dll, f"{prefix}Set{suffix}"), _RAW_CALL)


class FMUInstance:
    """An instantiated FMU in one of the four (version, interface) flavours.

    Args:
        opened: the unpacked FMU.
        instance_name: the FMI instance name (shown in the FMU's log).
    """

    def __init__(self, opened: fmu_file.OpenedFMU, instance_name: str):
        self.opened = opened
        self.instance_name = instance_name
        md = opened.model_description
        self.fmi3 = opened.fmi_major >= 3
        self.model_exchange = opened.interface == fmu_file.MODEL_EXCHANGE
        self.messages: deque[str] = deque(maxlen=8)
        cls = {(False, False): FMU2Slave, (False, True): FMU2Model,
               (True, False): FMU3Slave, (True, True): FMU3Model}[(self.fmi3, self.model_exchange)]
        # fmpy changes into the binary's folder to load it and changes back only
        # when loading works: a broken binary would leave the process inside the
        # unpacking folder, which is then removed, and every later relative path
        # (the next FMU's, say) would fail.
        cwd = os.getcwd()
        try:
            # fmpy calls the FMI 3.0 instantiation token `guid` too.
            self.fmu = cls(guid=md.guid, unzipDirectory=opened.unzip_dir,
                           modelIdentifier=opened.model_identifier, instanceName=instance_name)
        except Exception as error:  # fmpy raises a bare Exception for a library it cannot load
            binary = f"binaries/{fmpy_platform}/{opened.model_identifier}{sharedLibraryExtension}"
            raise FMUFileError(f"{opened.path}: its binary {binary} cannot be loaded: "
                               f"{_without_unzip_dir(str(error), opened.unzip_dir)}") from error
        finally:
            os.chdir(cwd)
        try:
            self._instantiate()
        except BaseException:
            self.fmu.freeLibrary()
            raise
        dll = self.fmu.dll
        self._access: dict[str, ValueAccess] = {}  # by ValueType.api, made on first use
        self.component = self.fmu.component
        self._raw_do_step = None
        if not self.model_exchange:
            self._raw_do_step = getattr(dll, "fmi3DoStep" if self.fmi3 else "fmi2DoStep")
            if self.fmi3:
                self._raw_do_step.argtypes = [c_void_p, c_double, c_double, c_bool,
                                              POINTER(c_bool), POINTER(c_bool), POINTER(c_bool),
                                              POINTER(c_double)]
                self._step_flags: list[Any] = [c_bool(), c_bool(), c_bool(), c_double()]
                self._step_refs = [byref(f) for f in self._step_flags]
            else:
                self._raw_do_step.argtypes = [c_void_p, c_double, c_double, c_int]
                for name, value_type in (("fmi2GetBooleanStatus", c_int),
                                         ("fmi2GetRealStatus", c_double)):
                    getattr(dll, name).argtypes = [c_void_p, c_int, POINTER(value_type)]
                    getattr(dll, name).restype = c_int
            self._raw_do_step.restype = c_int
        self.solver: Any = None  # CVodeSolver of a Model Exchange FMU, once initialised
        self.next_event_time: float | None = None
        #: the FMU asked to end the simulation (its step or event raised
        #: SimulationTerminated, or, at initialisation, the event update said so)
        self.terminated_by_fmu = False
        self._terminated = False  # fmi2Terminate/fmi3Terminate called
        self.do_step = self._make_do_step()

    # -------------------------------------------------------------- logging
    def _log(self, status: int, category: bytes | None, message: bytes | None) -> None:
        text = (message or b"").decode("utf-8", "replace")
        self.messages.append(text)
        LOG.log(_LOG_LEVEL.get(status, logging.ERROR), "%s: %s", self.opened.path, text)

    def _instantiate(self) -> None:
        if self.fmi3:
            def log_message(env, status, category, message):
                self._log(status, category, message)
            if self.model_exchange:
                def call() -> None:
                    self.fmu.instantiate(logMessage=log_message)
            else:
                def call() -> None:
                    self.fmu.instantiate(logMessage=log_message, eventModeUsed=False)
        else:
            from fmpy import calloc, free
            key = next(_FMI2_KEYS)
            _FMI2_INSTANCES[key] = self  # gone with this instance (a weak reference)
            self._callbacks = fmi2CallbackFunctions()
            self._callbacks.componentEnvironment = key
            self._callbacks.logger = _FMI2_LOGGER
            self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            try:  # formats the variadic message in C, which ctypes cannot
                from fmpy.logging import addLoggerProxy
                addLoggerProxy(byref(self._callbacks))
            except Exception:  # pragma: no cover - fmpy without its logging helper
                pass
            def call() -> None:
                self.fmu.instantiate(callbacks=self._callbacks)
        try:
            call()
        except Exception as error:
            raise FMUCallError("instantiate", 3, list(self.messages) or [str(error)],
                               self.opened.path) from error

    def fail(self, function: str, status: int):
        """Raise FMUCallError for `function` with what the FMU logged.

        Raises:
            FMUCallError: always.
        """
        raise FMUCallError(function, status, list(self.messages), self.opened.path,
                           self.instance_name)

    def _call(self, function: str, call, *args):
        """A lifecycle call through fmpy, its failure turned into FMUCallError."""
        try:
            return call(*args)
        except FMICallException as error:
            self.fail(function, getattr(error, "status", 3))

    # ------------------------------------------------------------ lifecycle
    def enter_initialization(self, start_time: float, stop_time: float | None,
                             tolerance: float | None) -> None:
        """Set up the experiment and enter initialisation mode.

        Raises:
            FMUCallError: the FMU refused.
        """
        if self.fmi3:
            self._call("fmi3EnterInitializationMode", self.fmu.enterInitializationMode,
                       tolerance, start_time, stop_time)
        else:
            self._call("fmi2SetupExperiment", self.fmu.setupExperiment,
                       tolerance, start_time, stop_time)
            self._call("fmi2EnterInitializationMode", self.fmu.enterInitializationMode)

    def exit_initialization(self, start_time: float, step_size: float, tolerance: float) -> None:
        """Leave initialisation mode (model exchange: settle events, make the solver).

        Raises:
            FMUCallError: the FMU refused, e.g. an invalid parameter.
        """
        name = "fmi3ExitInitializationMode" if self.fmi3 else "fmi2ExitInitializationMode"
        self._call(name, self.fmu.exitInitializationMode)
        if self.model_exchange:
            self._settle_events()
            self._call("enterContinuousTimeMode", self.fmu.enterContinuousTimeMode)
            self._make_solver(start_time, step_size, tolerance)

    def terminate(self) -> None:
        """fmi2Terminate/fmi3Terminate, once: for an FMU that asked to end the
        simulation (FMI: the importer then terminates it). Its values stay
        readable (FMI allows the get functions in the terminated state)."""
        if not self._terminated:
            self._terminated = True
            try:
                self.fmu.terminate()
            except Exception as error:
                LOG.warning("%s: terminating it failed: %s", self.opened.path, error)

    def terminate_and_free(self, initialized: bool = True) -> None:
        """Terminate (only an initialised FMU may be, and only once) and free the instance."""
        if initialized and not self._terminated:
            self._terminated = True
            try:
                self.fmu.terminate()
            except Exception:
                pass  # an FMU in error mode may refuse; it is freed all the same
        try:
            self.fmu.freeInstance()
        except Exception as error:  # pragma: no cover
            LOG.warning("%s: freeing the instance failed: %s", self.opened.path, error)

    # -------------------------------------------------------------- stepping
    def _make_do_step(self):
        """do_step(t, h) for this flavour, as a closure over the raw function:
        it runs every step, so it does no more than the call and the check."""
        if self.model_exchange:
            return lambda t, h: self._integrate(t, t + h)
        raw, component, fail = self._raw_do_step, self.component, self.fail
        if self.fmi3:
            refs, flags = self._step_refs, self._step_flags

            def do_step(t: float, h: float) -> None:
                status = raw(component, t, h, True, *refs)
                # terminateSimulation: the FMU asks to end, at lastSuccessfulTime
                # when it returned early (FMI 3.0, fmi3DoStep)
                if flags[1].value and status <= _DISCARD:
                    self._ended(flags[3].value if flags[2].value else t + h)
                if status >= _FAILED:
                    fail("fmi3DoStep", status)
        else:
            def do_step(t: float, h: float) -> None:
                status = raw(component, t, h, 1)
                if status >= _FAILED:
                    if status == _DISCARD:
                        self._fmi2_ended()
                    fail("fmi2DoStep", status)
        return do_step

    def _ended(self, fmu_time: float):
        """The FMU asked to end the simulation at `fmu_time`.

        Raises:
            SimulationTerminated: always (naming the FMU, without ROS time:
                the adapter adds it).
        """
        self.terminated_by_fmu = True
        raise SimulationTerminated(self.opened.path, fmu_time, instance=self.instance_name)

    def _fmi2_ended(self) -> None:
        """After fmi2DoStep returned fmi2Discard: whether the FMU wants to end
        (fmi2GetBooleanStatus(fmi2Terminated), FMI 2.0 section 4.2.3), at its
        fmi2LastSuccessfulTime. A plain discard (a step to retry smaller,
        which the adapter does not do) returns, to be reported as the failure it is.

        Raises:
            SimulationTerminated: the FMU asked to end.
            FMUCallError: it did, but cannot say when.
        """
        dll, terminated, last = self.fmu.dll, c_int(), c_double()
        if dll.fmi2GetBooleanStatus(self.component, _FMI2_TERMINATED, byref(terminated)) != 0 \
                or not terminated.value:
            return
        status = dll.fmi2GetRealStatus(self.component, _FMI2_LAST_SUCCESSFUL_TIME, byref(last))
        if status != 0:
            self.fail("fmi2GetRealStatus(fmi2LastSuccessfulTime) of an FMU that asked to end "
                      "the simulation", status)
        self._ended(last.value)

    def access(self, vtype: ValueType) -> ValueAccess:
        """The raw getter and setter of values of `vtype` (made once per FMI function pair)."""
        access = self._access.get(vtype.api)
        if access is None:
            prefix = "fmi3" if self.fmi3 else "fmi2"
            access = ValueAccess(self.fmu.dll, prefix, vtype.api, vtype.ctype, self.fmi3)
            self._access[vtype.api] = access
        return access

    def make_reader(self, vtype: ValueType, vr: int, what: str):
        """A function returning the current value of one variable of `vtype`."""
        access = self.access(vtype)
        get, component, fail = access.get, c_void_p(self.component), self.fail
        vrs, vals, one = (c_uint * 1)(vr), (access.ctype * 1)(), c_size_t(1)
        if access.fmi3:
            def read():
                status = get(component, vrs, one, vals, one)
                if status >= _FAILED:
                    fail(what, status)
                return vals[0]
        else:
            def read():
                status = get(component, vrs, one, vals)
                if status >= _FAILED:
                    fail(what, status)
                return vals[0]
        return read

    def make_multi_reader(self, vtype: ValueType, vrs_list: list[int], what: str):
        """A function returning the current values of several variables of one
        type (a list), in one FMI call."""
        access = self.access(vtype)
        get, component, fail = access.get, c_void_p(self.component), self.fail
        n = len(vrs_list)
        vrs, vals, count = (c_uint * n)(*vrs_list), (access.ctype * n)(), c_size_t(n)
        args = (component, vrs, count, vals, count) if access.fmi3 else (component, vrs, count,
                                                                          vals)

        def read():
            status = get(*args)
            if status >= _FAILED:
                fail(what, status)
            return vals[:]
        return read

    def make_writer(self, vtype: ValueType, vrs_list: list[int], what: str):
        """A function writing values of `vtype` (a sequence, one per reference)
        in one call; the caller has checked them (Variable.convert)."""
        access = self.access(vtype)
        put, component, fail = access.set, c_void_p(self.component), self.fail
        n = len(vrs_list)
        vrs, vals, count = (c_uint * n)(*vrs_list), (access.ctype * n)(), c_size_t(n)
        if access.fmi3:
            def write(values):
                vals[:] = values
                status = put(component, vrs, count, vals, count)
                if status >= _FAILED:
                    fail(what, status)
        else:
            def write(values):
                vals[:] = values
                status = put(component, vrs, count, vals)
                if status >= _FAILED:
                    fail(what, status)
        return write

    def make_transfer(self, vtype: ValueType, vrs_list: list[int], target: FMUInstance,
                      target_type: ValueType, target_vrs: list[int]):
        """A function moving the values of `vrs_list` (this FMU's, of `vtype`)
        into `target_vrs` of `target` (of `target_type`, whose range holds
        every value of `vtype`: Lockstep.connection checks), one get and one
        set: a connection."""
        source, sink = self.access(vtype), target.access(target_type)
        get, put, fail, target_fail = source.get, sink.set, self.fail, target.fail
        src_c, dst_c = c_void_p(self.component), c_void_p(target.component)
        n = len(vrs_list)
        vrs, to_vrs, count = (c_uint * n)(*vrs_list), (c_uint * n)(*target_vrs), c_size_t(n)
        vals = (source.ctype * n)()
        # the same buffer both ways where the C types agree (not so for Booleans
        # between FMI 2.0, an int, and FMI 3.0, a bool, nor across widths)
        out = vals if sink.ctype is source.ctype else (sink.ctype * n)()
        get_args = (src_c, vrs, count, vals, count) if source.fmi3 else (src_c, vrs, count, vals)
        put_args = (dst_c, to_vrs, count, out, count) if sink.fmi3 else (dst_c, to_vrs, count, out)

        def move() -> None:
            status = get(*get_args)
            if status >= _FAILED:
                fail("reading the outputs of a connection", status)
            if out is not vals:
                out[:] = vals[:]
            status = put(*put_args)
            if status >= _FAILED:
                target_fail("setting the inputs of a connection", status)
        return move

    # ------------------------------------------------ model exchange, CVode
    def _settle_events(self) -> None:
        """Event iteration until the discrete states are settled."""
        update = self.fmu.updateDiscreteStates if self.fmi3 else self.fmu.newDiscreteStates
        for _ in range(1000):
            info = self._call("event update", update)
            needed, terminate, _, _, time_defined, next_time = info
            if terminate:  # the integration raises SimulationTerminated there
                self.terminated_by_fmu = True
            if not needed:
                self.next_event_time = next_time if time_defined else None
                return
        self.fail("event iteration (no end after 1000 rounds)", 3)

    def _make_solver(self, start_time: float, step_size: float, tolerance: float) -> None:
        from fmpy.sundials import CVodeSolver
        md = self.opened.model_description
        fmu = self.fmu
        self.solver = CVodeSolver(
            nx=md.numberOfContinuousStates, nz=md.numberOfEventIndicators,
            get_x=fmu.getContinuousStates, set_x=fmu.setContinuousStates,
            get_dx=fmu.getContinuousStateDerivatives if self.fmi3 else fmu.getDerivatives,
            get_z=fmu.getEventIndicators, get_nominals=fmu.getNominalsOfContinuousStates,
            set_time=fmu.setTime, input=self, startTime=start_time,
            maxStep=step_size, relativeTolerance=tolerance)
        self.apply_inputs = lambda t: None  # the adapter installs its own

    def apply(self, t: float) -> None:
        """CVode's input hook (called from its root function)."""
        self.apply_inputs(t)

    def _integrate(self, t: float, t_end: float) -> None:
        fmu = self.fmu
        while t < t_end - 1e-12 * max(1.0, abs(t_end)):
            t_next = t_end
            if self.next_event_time is not None and self.next_event_time < t_next:
                t_next = self.next_event_time
            try:
                state_event, _, t_reached = self.solver.step(t, t_next)
            except RuntimeError as error:
                raise FMUCallError("CVode", 3, [str(error)], self.opened.path) from error
            fmu.setTime(t_reached)
            step_event, terminate = fmu.completedIntegratorStep()
            time_event = self.next_event_time is not None and t_reached >= self.next_event_time
            if terminate:
                self.terminated_by_fmu = True
            if state_event or step_event or time_event:
                fmu.enterEventMode()
                self._settle_events()
                fmu.enterContinuousTimeMode()
                self.solver.reset(t_reached)
            t = t_reached
            if self.terminated_by_fmu:  # asked at this step or at its events: it ends here
                self._ended(t)
