"""FMIAdapter: an FMU as a part of a ROS node.

The Python counterpart of Bosch's C++ ``fmi_adapter::FMIAdapter`` (ROS 1),
with its functions in PEP 8 names and its times as ``rospy.Time`` and
``rospy.Duration`` (plain seconds are accepted too, for use without ROS).
Beyond it: FMI 3.0, model exchange (integrated here with CVode), Integer and
Boolean variables, and the FMU's stop time honoured on request.

Time: the adapter keeps an FMU time that starts at the FMU's start time and a
fixed offset, set by ``exit_initialization_mode(ros_time)``, between it and
ROS time. Steps land on the grid ``anchor + k * step`` computed by
multiplication, so the FMU time never drifts from the FMU's own
communication points however many steps are taken.
"""
from __future__ import annotations

import difflib
import math
import re
from typing import Union

import rospy

from . import fmu_file
from .errors import (AdapterStateError, FMIAdapterError, StopTimeReached, UnknownVariableError,
                     VariableUsageError)
from .fmu_instance import BOOLEAN, INTEGER, KIND_OF_TYPE, REAL, FMUInstance
from .input_series import InputSeries

TimeLike = Union[rospy.Time, rospy.Duration, float, int]

_NON_ROS_CHARS = re.compile(r"[^A-Za-z0-9_]")
# ROS time has a resolution of 1 ns: a sample stamped within half of it of a
# grid point is at that point (k * step, and k * step after a round trip
# through nanoseconds, may differ in the last bit).
SAME_INSTANT = 0.5e-9


def _nsec(t: TimeLike) -> int:
    """Nanoseconds of a rospy/genpy Time or Duration, or of seconds."""
    if hasattr(t, "to_nsec"):
        return int(t.to_nsec())
    if isinstance(t, (int, float)):
        if not math.isfinite(t):
            raise ValueError(f"time {t} is not finite")
        return int(round(t * 1e9))
    raise TypeError(f"expected rospy.Time, rospy.Duration or seconds, got {type(t).__name__}")


def _seconds(t: TimeLike) -> float:
    return t.to_sec() if hasattr(t, "to_sec") else float(t)


class _Variable:
    """What the adapter needs of one model variable, with its raw reader and writer."""

    __slots__ = ("name", "kind", "causality", "variability", "vr", "start", "read", "write")

    def __init__(self, v, instance: FMUInstance):
        self.name = v.name
        self.kind = KIND_OF_TYPE.get(v.type)
        self.causality = v.causality
        self.variability = v.variability
        self.vr = v.valueReference
        self.start = v.start
        self.read = self.write = None
        if self.kind is not None:
            self.read = instance.make_reader(self.kind, self.vr, f"get_value({self.name!r})")
            self.write = instance.make_writer(self.kind, [self.vr], f"setting {self.name!r}")

    def convert(self, value):
        if self.kind == REAL:
            return float(value)
        if self.kind == INTEGER:
            if isinstance(value, float) and not value.is_integer():
                raise VariableUsageError(f"variable {self.name!r} is an Integer; {value} is not")
            return int(value)
        if self.kind == BOOLEAN:
            if isinstance(value, str):
                if value.lower() not in ("true", "false", "1", "0"):
                    raise VariableUsageError(f"variable {self.name!r} is a Boolean; "
                                             f"{value!r} is not")
                return value.lower() in ("true", "1")
            return bool(value)
        raise VariableUsageError(f"variable {self.name!r} has type {self.kind or 'unsupported'} "
                                 "(Real/Float64, Integer/Int32/Enumeration and Boolean are)")

    def start_value(self):
        if self.start is None:
            return 0.0 if self.kind == REAL else (0 if self.kind == INTEGER else False)
        return self.convert(self.start if self.kind != BOOLEAN else str(self.start))


class FMIAdapter:
    """Loads an FMU, initialises it, feeds it timestamped inputs and steps it.

    Args:
        fmu_path: the .fmu file.
        step_size: the communication step (rospy.Duration or seconds); None
            or zero means the FMU's default experiment step.
        interpolate_input: between two input samples, interpolate linearly
            (True) or hold the earlier one (False). Integer and Boolean
            inputs are always held.
        tmp_path: where to make this instance's unpacking folder.
        interface: "CoSimulation", "ModelExchange", or None for co-simulation
            where offered.
        honour_stop_time: refuse to step past the FMU's default experiment
            stop time (``do_steps_until`` stops there, ``do_step`` raises).
        tolerance: relative tolerance for model exchange (CVode) and for
            ``setupExperiment``; default: the FMU's, else 1e-6.
        instance_name: the FMI instance name.
        coalesce_steps: with held inputs, run a stretch of whole steps in
            which no input changes as one communication step of that length
            (the grid is kept). Only for FMUs whose results do not depend on
            how such a stretch is split, such as FMUs that sub-step at a fixed
            internal step (PathFilter.fmu); it saves the per-step call cost.

    Raises:
        FMUFileError: the file is missing, not an FMU, has no binary for this
            platform or lacks the interface asked for.
        FMUCallError: the FMU failed to instantiate or to enter initialisation.
        FMIAdapterError: no step size could be found.
    """

    def __init__(self, fmu_path: str, step_size: TimeLike | None = None,
                 interpolate_input: bool = True, tmp_path: str | None = None, *,
                 interface: str | None = None, honour_stop_time: bool = False,
                 tolerance: float | None = None, instance_name: str | None = None,
                 coalesce_steps: bool = False):
        self._closed = True
        self._initialized = False          # out of initialisation mode: may be terminated
        self._opened = fmu_file.open_fmu(fmu_path, interface, tmp_path)
        md = self._opened.model_description
        self.fmu_path = self._opened.path
        self.model_description = md
        self.interpolate_input = interpolate_input
        self._honour_stop_time = honour_stop_time
        experiment = md.defaultExperiment
        self._start_time = float(experiment.startTime) if experiment and experiment.startTime else 0.0
        self._stop_time = (float(experiment.stopTime)
                           if experiment and experiment.stopTime is not None else None)
        default_tol = float(experiment.tolerance) if experiment and experiment.tolerance else None
        self._tolerance = tolerance if tolerance is not None else (default_tol or 1e-6)

        step = _seconds(step_size) if step_size is not None else 0.0
        if not (step >= 0.0 and math.isfinite(step)):
            raise FMIAdapterError(f"step size {step_size} is invalid: it must be >= 0")
        if step == 0.0:
            default = self._default_step_seconds()
            if default is None:
                self._opened.remove()
                raise FMIAdapterError(f"{self.fmu_path} gives no DefaultExperiment stepSize; "
                                      "pass a step size")
            step = default
        self._step = step

        try:
            self._instance = FMUInstance(self._opened, instance_name or md.modelName)
        except Exception:
            self._opened.remove()
            raise
        self._closed = False
        if coalesce_steps and (interpolate_input
                               or not self.can_handle_variable_communication_step_size()):
            self.close()
            raise FMIAdapterError("coalesce_steps needs held inputs (interpolate_input=False) "
                                  "and an FMU that can vary its communication step")
        self._coalesce = coalesce_steps
        self._variables = {v.name: _Variable(v, self._instance) for v in md.modelVariables}
        self._inputs: dict[str, InputSeries] = {}
        self._initial_values: dict[str, object] = {}
        self._in_initialization = False
        self._offset_ns = 0               # ROS time minus FMU time
        self._anchor = self._start_time   # FMU time = anchor + steps * step
        self._steps = 0
        self._fmu_time = self._start_time
        self.reached_stop_time = False
        self._feed = None                 # per-kind functions feeding the inputs each step
        self._inputs_set_at = None        # FMU time the inputs were last set for, if still valid
        self._output_readers: dict = {}
        self._slack = 1e-6 * self._step   # "at or before" in do_steps_until
        self._stop_limit = (self._stop_time + 1e-9 * max(1.0, abs(self._stop_time))
                            if honour_stop_time and self._stop_time is not None else math.inf)
        try:
            self._instance.enter_initialization(
                self._start_time, self._stop_time if honour_stop_time else None,
                self._tolerance if self._instance.model_exchange else None)
        except Exception:
            self.close()
            raise
        self._in_initialization = True

    # ------------------------------------------------------------- lifecycle
    def close(self) -> None:
        """Terminate and free the FMU and remove its unpacking folder."""
        if self._closed:
            return
        self._closed = True
        self._instance.terminate_and_free(initialized=self._initialized)
        self._opened.remove()

    def __enter__(self) -> "FMIAdapter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    # ---------------------------------------------------------- description
    @staticmethod
    def rosify_name(name: str) -> str:
        """`name` with every character outside [A-Za-z0-9_] replaced by '_'."""
        return _NON_ROS_CHARS.sub("_", name)

    @property
    def fmi_version(self) -> str:
        return self.model_description.fmiVersion

    @property
    def interface(self) -> str:
        return self._opened.interface

    def can_handle_variable_communication_step_size(self) -> bool:
        cs = self.model_description.coSimulation
        if self._instance.model_exchange:
            return True  # we integrate it ourselves
        return bool(cs and cs.canHandleVariableCommunicationStepSize)

    def _default_step_seconds(self) -> float | None:
        experiment = self.model_description.defaultExperiment
        if experiment is None or experiment.stepSize in (None, ""):
            return None
        step = float(experiment.stepSize)
        return step if step > 0 else None

    def get_default_experiment_step(self) -> rospy.Duration:
        """The FMU's DefaultExperiment stepSize (zero if it gives none)."""
        return rospy.Duration.from_sec(self._default_step_seconds() or 0.0)

    def get_step_size(self) -> rospy.Duration:
        return rospy.Duration.from_sec(self._step)

    def get_all_variable_names(self) -> list[str]:
        return list(self._variables)

    def _names_with(self, causality: str) -> list[str]:
        return [n for n, v in self._variables.items() if v.causality == causality]

    def get_input_variable_names(self) -> list[str]:
        return self._names_with("input")

    def get_output_variable_names(self) -> list[str]:
        return self._names_with("output")

    def get_parameter_names(self) -> list[str]:
        return self._names_with("parameter")

    def get_variable_kind(self, name: str) -> str | None:
        """'real', 'integer', 'boolean', or None for types the adapter does not handle."""
        return self._variable(name).kind

    def _variable(self, name: str) -> _Variable:
        try:
            return self._variables[name]
        except KeyError:
            close = difflib.get_close_matches(name, list(self._variables), n=3, cutoff=0.5)
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            raise UnknownVariableError(
                f"{self.fmu_path} has no variable {name!r}{hint}") from None

    # -------------------------------------------------------- initialisation
    def is_in_initialization_mode(self) -> bool:
        return self._in_initialization

    def set_initial_value(self, name: str, value) -> None:
        """Set a variable's value in initialisation mode (before
        ``exit_initialization_mode``). For an input it is also the value that
        holds before its first sample.

        Raises:
            AdapterStateError: after initialisation.
            UnknownVariableError, VariableUsageError: bad name or value.
        """
        if not self._in_initialization:
            raise AdapterStateError(f"set_initial_value({name!r}) after initialization: "
                                    "initial values can only be set before "
                                    "exit_initialization_mode")
        var = self._variable(name)
        if var.causality == "independent":
            raise VariableUsageError(f"{name!r} is the independent variable (time) "
                                     "and has no value to set")
        value = var.convert(value)
        if var.kind == REAL and not math.isfinite(value):
            raise VariableUsageError(f"refused non-finite initial value {value} for {name!r}")
        self._write(var, value, "set_initial_value")
        self._initial_values[name] = value

    def initialize_from_ros_parameters(self, namespace: str = "~") -> dict[str, object]:
        """Set every variable that has a ROS parameter ``namespace + rosified name``.

        Returns the values set, by variable name.
        """
        if namespace and not namespace.endswith(("/", "~")):
            namespace += "/"
        applied = {}
        for name, var in self._variables.items():
            if var.kind is None or var.causality == "independent":
                continue
            key = namespace + self.rosify_name(name)
            if rospy.has_param(key):
                value = rospy.get_param(key)
                try:
                    self.set_initial_value(name, value)
                except (VariableUsageError, TypeError, ValueError) as error:
                    raise VariableUsageError(f"ROS parameter {key} = {value!r} "
                                             f"cannot set {name!r}: {error}") from error
                applied[name] = value
        return applied

    def exit_initialization_mode(self, ros_time: TimeLike) -> None:
        """Leave initialisation mode; `ros_time` becomes the FMU's start time.

        Raises:
            AdapterStateError: when already initialised.
            FMUCallError: when the FMU refuses, e.g. an invalid parameter;
                the message carries what the FMU logged.
        """
        if not self._in_initialization:
            raise AdapterStateError("exit_initialization_mode called twice")
        self._instance.exit_initialization(self._start_time, self._step, self._tolerance)
        self._in_initialization = False
        self._initialized = True
        self._offset_ns = _nsec(ros_time) - int(round(self._start_time * 1e9))
        self._instance.apply_inputs = self._apply_inputs_at

    # ---------------------------------------------------------------- inputs
    def set_input_value(self, name: str, time: TimeLike, value) -> None:
        """Add a sample of input `name` at ROS `time` (may be in the future).

        Raises:
            UnknownVariableError: no such variable.
            VariableUsageError: `name` is not an input, or `value` is NaN or
                infinite (the last good samples stay).
        """
        self._add_sample(name, self._sample_time(time), value)

    def _sample_time(self, time: TimeLike) -> float:
        """FMU time of a sample, snapped onto the step grid when it is there."""
        t = self._to_fmu_time(time)
        k = round((t - self._anchor) / self._step)
        on_grid = self._anchor + k * self._step
        return on_grid if abs(t - on_grid) <= SAME_INSTANT else t

    def set_input_values(self, time: TimeLike, values: dict) -> None:
        """Samples of several inputs at one ROS `time`; all or none are added.

        Raises:
            as set_input_value.
        """
        t = self._sample_time(time)
        checked = [(name, self._checked_input(name, value)) for name, value in values.items()]
        for name, value in checked:
            self._add_sample(name, t, value, checked=True)

    def input_setter(self, *names: str):
        """A function ``set(time, *values)`` adding one sample to each of the
        Real inputs `names` at ROS `time`: set_input_values without the
        per-call look-ups, for a node's hot path.

        Raises (when called):
            VariableUsageError: a NaN or infinite value (no sample is added).
        """
        for name in names:
            var = self._variable(name)
            if var.causality != "input" or var.kind != REAL:
                raise VariableUsageError(f"{name!r} is not a Real input of {self.fmu_path}")
        series = [self._series(name) for name in names]
        isfinite = math.isfinite

        def set_values(time, *values) -> None:
            for name, value in zip(names, values):
                if not isfinite(value):
                    raise VariableUsageError(f"refused non-finite value {value} for input "
                                             f"{name!r}")
            t = self._sample_time(time)
            for s, value in zip(series, values):
                s.add(t, float(value))
            self._inputs_set_at = None
        return set_values

    def output_reader(self, *names: str):
        """A function returning the current values of the outputs `names`."""
        readers = []
        for name in names:
            self.get_output_value(name)  # checks the name, caches its reader
            readers.append(self._output_readers[name])
        return lambda: tuple(read() for read in readers)

    def _checked_input(self, name: str, value):
        var = self._variable(name)
        if var.causality != "input":
            raise VariableUsageError(f"{name!r} is not an input of {self.fmu_path} "
                                     f"(its causality is {var.causality})")
        value = var.convert(value)
        if var.kind == REAL and not math.isfinite(value):
            raise VariableUsageError(f"refused non-finite value {value} for input {name!r}")
        return value

    def _series(self, name: str) -> InputSeries:
        """The samples of input `name`, made on first use."""
        series = self._inputs.get(name)
        if series is None:
            var = self._variables[name]
            initial = self._initial_values.get(name, var.start_value())
            series = InputSeries(initial, self.interpolate_input and var.kind == REAL)
            self._inputs[name] = series
            self._feed = None
        return series

    def _add_sample(self, name: str, t: float, value, checked: bool = False) -> None:
        if not checked:
            value = self._checked_input(name, value)
        self._series(name).add(t, value)
        self._inputs_set_at = None

    def _build_feed(self):
        """One function per value kind in use that sets all inputs of that
        kind to their values at a time, in one FMI call."""
        feed = []
        for kind in (REAL, INTEGER, BOOLEAN):
            names = [n for n in self._inputs if self._variables[n].kind == kind]
            if not names:
                continue
            write = self._instance.make_writer(kind, [self._variables[n].vr for n in names],
                                               "setting the inputs")
            value_at = [self._inputs[n].value_at for n in names]
            if len(value_at) == 1:
                only = value_at[0]
                feed.append(lambda t, write=write, only=only: write((only(t),)))
            else:
                feed.append(lambda t, write=write, value_at=value_at:
                            write([f(t) for f in value_at]))
        self._feed = feed
        return feed

    def _apply_inputs_at(self, t: float) -> None:
        if self._inputs and self._inputs_set_at != t:
            for feed in (self._feed if self._feed is not None else self._build_feed()):
                feed(t)
            self._inputs_set_at = t

    # --------------------------------------------------------------- stepping
    def _to_fmu_time(self, t: TimeLike) -> float:
        return (_nsec(t) - self._offset_ns) * 1e-9

    def _require_stepping(self, function: str) -> None:
        if self._closed:
            raise AdapterStateError(f"{function} on a closed FMIAdapter")
        if self._in_initialization:
            raise AdapterStateError(f"{function} in initialization mode: "
                                    "call exit_initialization_mode first")

    def do_step(self, step: TimeLike | None = None) -> rospy.Time:
        """One communication step (the adapter's step size unless `step` is
        given), with every input set to its value at the step's start, and
        to its value at the step's end afterwards (for direct feedthrough).

        Returns the new simulation time (ROS time).

        Raises:
            StopTimeReached: the step would pass the stop time (when honoured).
            FMIAdapterError: the step is not positive, or the FMU cannot vary its step.
            FMUCallError: the FMU refused the step.
        """
        self._require_stepping("do_step")
        if step is None:
            h = self._step
        else:
            h = _seconds(step)
            if not h > 0.0:
                raise FMIAdapterError(f"step {h} s is not positive")
            if abs(h - self._step) > 1e-12 and not self.can_handle_variable_communication_step_size():
                raise FMIAdapterError(f"{self.fmu_path} cannot handle a variable communication "
                                      f"step size; it steps by {self._step} s only")
        self._step_once(h)
        self._apply_inputs_at(self._fmu_time)
        return self.get_simulation_time()

    def _step_once(self, h: float) -> None:
        t = self._fmu_time
        if t + h > self._stop_limit:
            self.reached_stop_time = True
            raise StopTimeReached(f"{self.fmu_path}: a step to t = {t + h:.9g} s would pass "
                                  f"the stop time {self._stop_time:g} s")
        self._apply_inputs_at(t)
        self._instance.do_step(t, h)
        if h == self._step:
            self._steps += 1
            self._fmu_time = self._anchor + self._steps * h
        else:  # an odd step: the grid starts anew where it ends
            self._fmu_time = self._anchor = t + h
            self._steps = 0

    def do_steps_until(self, time: TimeLike) -> None:
        """Step (at the step size) as far as ROS `time` allows: the last step
        ends at or before it, within a millionth of a step. Each step takes
        the inputs at its start; at the end they are set to their values at
        the time reached, so that outputs with direct feedthrough are those
        of that time. With the stop
        time honoured, stepping ends there (``reached_stop_time``). Read the
        time reached with ``get_simulation_time``.

        Raises:
            FMIAdapterError: `time` is before the current simulation time.
        """
        if self._in_initialization or self._closed:
            self._require_stepping("do_steps_until")
        target = self._to_fmu_time(time)
        h, slack = self._step, self._slack
        if target < self._fmu_time - slack:  # as is_after
            raise FMIAdapterError(
                f"do_steps_until: time {target:.9f} s (FMU time) is before the simulation time "
                f"{self._fmu_time:.9f} s; the FMU cannot step backwards")
        limit = target + slack
        stopped = limit > self._stop_limit  # the stop time comes first
        if stopped:
            limit = self._stop_limit
        if self._coalesce:
            self._coalesced_steps_until(limit)
        else:
            step_once = self._step_once
            while self._fmu_time + h <= limit:
                step_once(h)
        # Outputs with direct feedthrough then show g(x(t), u(t)) at the time reached.
        self._apply_inputs_at(self._fmu_time)
        if stopped:
            self.reached_stop_time = True

    def _coalesced_steps_until(self, limit: float) -> None:
        """Whole steps up to `limit`, each stretch of held inputs as one doStep."""
        h = self._step
        while self._fmu_time + h <= limit:
            t = self._fmu_time
            # whole steps that fit; at least one, which the loop condition allows
            # even where the division rounds just below 1
            n = max(1, int((limit - t) / h))
            for series in self._inputs.values():
                change = series.next_time_after(t)
                if change is not None and change < t + n * h:
                    # steps starting before the change keep the held value
                    n = max(1, min(n, int(math.ceil((change - t) / h - 1e-6))))
            self._apply_inputs_at(t)
            self._instance.do_step(t, n * h)
            self._steps += n
            self._fmu_time = self._anchor + self._steps * h

    def get_simulation_time(self) -> rospy.Time:
        """The FMU's time as ROS time."""
        return rospy.Time(nsecs=self._offset_ns + int(round(self._fmu_time * 1e9)))

    def is_after(self, time: TimeLike) -> bool:
        """Whether the simulation time is past ROS `time` (by more than the
        slack of do_steps_until), without building a rospy.Time."""
        return self._to_fmu_time(time) < self._fmu_time - self._slack

    def get_fmu_time(self) -> float:
        """The FMU's own time in seconds."""
        return self._fmu_time

    # ---------------------------------------------------------------- values
    def _write(self, var: _Variable, value, function: str) -> None:
        if var.write is None:
            var.convert(value)  # raises the message naming the type
        var.write((value,))

    def get_value(self, name: str):
        """The current value of any variable (float, int or bool)."""
        var = self._variable(name)
        if var.read is None:
            raise VariableUsageError(f"variable {name!r} has a type the adapter does not read")
        value = var.read()
        return bool(value) if var.kind == BOOLEAN else value

    def get_output_value(self, name: str):
        """The current value of output `name`.

        Raises:
            VariableUsageError: `name` is not an output.
        """
        read = self._output_readers.get(name)
        if read is None:
            var = self._variable(name)
            if var.causality != "output":
                raise VariableUsageError(f"{name!r} is not an output of {self.fmu_path} "
                                         f"(its causality is {var.causality}); use get_value")
            if var.read is None:
                raise VariableUsageError(f"output {name!r} has a type the adapter does not read")
            read = var.read if var.kind != BOOLEAN else (lambda r=var.read: bool(r()))
            self._output_readers[name] = read
        return read()
