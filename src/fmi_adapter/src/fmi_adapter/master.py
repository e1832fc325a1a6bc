"""What a master of FMUs needs of an FMIAdapter beyond the C++ adapter's API.

* :func:`lockstep`: an adapter's per-step calls without its lock and checks,
  for FMISystem, which steps several FMUs at a step every millisecond and
  moves values between them (:class:`Lockstep`).
* :func:`hand_over_stepping`: an FMI 2.0 co-simulation FMU handed over to a
  loop in C that calls fmi2SetReal, fmi2GetReal and fmi2DoStep itself (the
  MiL loop, as_mil.mil; :class:`RawStepping`).

Both work on the adapter's own state: this module is its friend, and the
adapter's methods go on as if it had stepped itself (lockstep) or refuse to
step once it is handed over.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from ctypes import c_void_p, cast
from dataclasses import dataclass

from .adapter import FMIAdapter
from .errors import (
    AdapterStateError,
    FMIAdapterError,
    SimulationTerminated,
    StopTimeReached,
    VariableUsageError,
)
from .fmu_instance import REAL
from .variables import carries


@dataclass(frozen=True)
class RawStepping:
    """An FMI 2.0 co-simulation FMU handed over to a caller that steps it
    itself, from C (see :func:`hand_over_stepping`).

    Attributes:
        component: the fmi2Component (an address).
        set_real, get_real, do_step: the addresses of the FMU's fmi2SetReal,
            fmi2GetReal and fmi2DoStep.
        start_time: the FMU time the caller's first step starts at.
        value_references: the value reference of each Real variable, by name.
    """

    component: int
    set_real: int
    get_real: int
    do_step: int
    start_time: float
    value_references: dict[str, int]


def lockstep(adapter: FMIAdapter) -> Lockstep:
    """`adapter`'s per-step calls for a master that steps several FMUs and
    moves values between them (FMISystem); see :class:`Lockstep`.

    Raises:
        AdapterStateError: in initialisation mode or after close().
        SimulationTerminated: the FMU has ended the simulation.
    """
    with adapter._lock:
        if adapter._closed:
            raise adapter._closed_error("lockstep")
        adapter._require_stepping("lockstep")
        return Lockstep(adapter)


class Lockstep:
    """An FMIAdapter's per-step calls for a master of several FMUs (FMISystem).

    None of them takes the adapter's lock, which costs as much as the call
    itself at a step every millisecond: the master holds :attr:`lock` around
    a run of them and checks :attr:`closed` first (a freed FMU must never be
    called). They keep the adapter's own time and grid, so that its other
    methods go on as if it had stepped itself.

    Attributes:
        lock: the adapter's lock.
        apply_inputs: ``apply_inputs()`` sets the sampled inputs to their
            values at the adapter's current time (before reading outputs
            with direct feedthrough).
        step: ``step()`` makes one step at the step size, the samples taken
            at its start (do_step without the checks and the rospy.Time).
            Raises StopTimeReached (when honoured), SimulationTerminated
            (the FMU asked to end: the adapter is stopped there, as by
            do_step) or FMUCallError.
    """

    def __init__(self, adapter: FMIAdapter):
        self._adapter = a = adapter
        self.lock = a._lock
        apply_at, do_step, h, stop = a._apply_inputs_at, a._instance.do_step, a._step, a._stop_limit

        def apply_inputs() -> None:
            apply_at(a._fmu_time)

        def step() -> None:
            t = a._fmu_time
            if t + h > stop:
                a.reached_stop_time = True
                raise StopTimeReached(f"{a.fmu_path}: a step to t = {t + h:.9g} s would pass "
                                      f"the stop time {a._stop_time:g} s")
            apply_at(t)
            try:
                do_step(t, h)
            except SimulationTerminated as ended:
                raise a._end(ended.fmu_time) from None
            a._steps += 1
            a._fmu_time = a._anchor + a._steps * h
        self.apply_inputs = apply_inputs
        self.step = step

    @property
    def closed(self) -> bool:
        """Whether the adapter is closed (its FMU freed)."""
        return self._adapter._closed

    def connection(self, outputs: Sequence[str], target: Lockstep,
                   inputs: Sequence[str]) -> Callable[[], None]:
        """A function ``move()`` putting the current values of this adapter's
        `outputs` into `target`'s `inputs`, one FMI call each way. Those
        inputs take no samples afterwards (set_input_value refuses them).

        Raises:
            UnknownVariableError: no such variable.
            VariableUsageError: not as many outputs as inputs, outputs of
                one type, inputs of one type, each input holding every value
                of its output (variables.carries); or an input that has
                samples already.
        """
        src, dst = self._adapter, target._adapter
        with dst._lock:
            out_vars = [src._variable(name) for name in outputs]
            in_vars = [dst._variable(name) for name in inputs]
            if len(out_vars) != len(in_vars) or len({v.vtype for v in out_vars}) != 1 \
                    or len({v.vtype for v in in_vars}) != 1:
                raise VariableUsageError(f"connection {list(outputs)} -> {list(inputs)}: "
                                         "outputs of one type and inputs of one type, as many "
                                         "of each")
            for out_var, in_var in zip(out_vars, in_vars, strict=True):
                problem = carries(out_var, in_var)
                if problem:
                    raise VariableUsageError(f"connection {out_var.name} -> {in_var.name}: "
                                             f"{problem}")
            for var in out_vars:
                if var.causality != "output":
                    raise VariableUsageError(f"{var.name!r} is not an output of {src.fmu_path}")
            for var in in_vars:
                if var.causality != "input":
                    raise VariableUsageError(f"{var.name!r} is not an input of {dst.fmu_path}")
                if var.name in dst._inputs:
                    raise VariableUsageError(f"input {var.name!r} of {dst.fmu_path} has samples "
                                             "already; a connection cannot drive it too")
            source_type, target_type = out_vars[0].vtype, in_vars[0].vtype
            assert source_type is not None and target_type is not None  # carries() said so
            move = src._instance.make_transfer(source_type, [v.vr for v in out_vars],
                                               dst._instance, target_type,
                                               [v.vr for v in in_vars])
            dst._direct.update(inputs)
        return move


def hand_over_stepping(adapter: FMIAdapter) -> RawStepping:
    """Hand the stepping of `adapter`'s FMU to the caller, for a loop in C that calls
    fmi2SetReal, fmi2GetReal and fmi2DoStep itself (as_mil.mil's MiL
    loop): the adapter's per-call cost is what such a loop saves.

    The inputs are set to their values at the current FMU time first.
    Afterwards the adapter steps and feeds nothing (AdapterStateError);
    get_value and the parameters' values still read the FMU, and close()
    frees it as always. The caller must not use the addresses after close().

    Raises:
        AdapterStateError: before exit_initialization_mode, handed over
            already, or after close().
        SimulationTerminated: the FMU has ended the simulation.
        FMIAdapterError: the FMU is not FMI 2.0 co-simulation.
    """
    with adapter._lock:  # as every public call of the adapter: close() waits for it
        if adapter._closed:
            raise adapter._closed_error("hand_over_stepping")
        return _hand_over(adapter)


def _hand_over(a: FMIAdapter) -> RawStepping:
    if a._in_initialization:
        raise AdapterStateError("hand_over_stepping in initialization mode: call "
                                "exit_initialization_mode first")
    if a._handed_over:
        raise a._handed_over_error("hand_over_stepping")
    if a._end_time is not None:
        raise a._terminated_error()
    instance = a._instance
    if instance.fmi3 or instance.model_exchange:
        raise FMIAdapterError(f"hand_over_stepping needs an FMI 2.0 co-simulation FMU; "
                              f"{a.fmu_path} runs as FMI {a.fmi_version} {a.interface}")
    a._apply_inputs_at(a._fmu_time)
    a._handed_over = True
    dll = instance.fmu.dll

    def address(function: str) -> int:
        return int(cast(getattr(dll, function), c_void_p).value or 0)
    vrs = {name: var.vr for name, var in a._variables.items() if var.kind == REAL}
    return RawStepping(int(instance.component), address("fmi2SetReal"),
                       address("fmi2GetReal"), address("fmi2DoStep"), a._fmu_time, vrs)
