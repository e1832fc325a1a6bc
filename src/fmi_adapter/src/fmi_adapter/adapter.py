"""FMIAdapter: an FMU as a part of a ROS node.

The Python counterpart of Bosch's C++ ``fmi_adapter::FMIAdapter`` (ROS 1),
with its functions in PEP 8 names and its times as ``rospy.Time`` and
``rospy.Duration`` (plain seconds are accepted too, for use without ROS).
Beyond it: FMI 3.0, model exchange (integrated here with CVode), Integer and
Boolean variables, the FMU's stop time honoured on request, and an FMU
that asks to end the simulation stopped there (SimulationTerminated).

Time: the adapter keeps an FMU time that starts at the FMU's start time and a
fixed offset, set by ``exit_initialization_mode(ros_time)``, between it and
ROS time. Steps land on the grid ``anchor + k * step`` computed by
multiplication, so the FMU time never drifts from the FMU's own
communication points however many steps are taken.

Life cycle: every public call holds one lock, and ``close()`` takes it too,
so a node's timer thread inside ``do_steps_until`` and a shutdown calling
``close()`` never meet inside the FMU. After ``close()`` every call raises
AdapterStateError: the FMU's memory is gone and touching it would crash.
"""
from __future__ import annotations

import difflib
import functools
import logging
import math
import re
import threading
from collections.abc import Callable
from typing import Any, TypeVar

import rospy

from . import fmu_file
from .errors import (
    AdapterStateError,
    FMIAdapterError,
    SimulationTerminated,
    StopTimeReached,
    UnknownVariableError,
    VariableUsageError,
)
from .fmu_instance import BOOLEAN, REAL, FMUInstance
from .input_series import InputSeries
from .timebase import SAME_INSTANT, TimeLike, checked_step, nsec, seconds
from .variables import Variable

__all__ = ["FMIAdapter", "TimeLike", "SAME_INSTANT", "DEFAULT_MAX_STEPS"]

LOG = logging.getLogger("fmi_adapter")
_NON_ROS_CHARS = re.compile(r"[^A-Za-z0-9_]")
# More steps than this in one do_steps_until is a mistake (a step far too
# small for the span, a clock that jumped by hours), not a simulation: at a
# few microseconds per step it would hold the caller for a minute or more.
DEFAULT_MAX_STEPS = 10_000_000

F = TypeVar("F", bound=Callable[..., Any])


def _means_default_step(step_size: object) -> bool:
    """Whether `step_size` asks for the FMU's default experiment step: None,
    or a zero time (0, 0.0, rospy.Duration(0)), as in the C++ adapter."""
    if step_size is None:
        return True
    if isinstance(step_size, bool):
        return False  # refused as not a time by checked_step
    try:
        return seconds(step_size) == 0.0
    except TypeError:
        return False


def _open_only(method: F) -> F:
    """Run `method` under the adapter's lock, and only while it is open."""
    name = method.__name__

    @functools.wraps(method)
    def guarded(self: FMIAdapter, *args: Any, **kwargs: Any) -> Any:
        with self._lock:
            if self._closed:
                raise self._closed_error(name)
            return method(self, *args, **kwargs)
    return guarded  # type: ignore[return-value]


class FMIAdapter:
    """Loads an FMU, initialises it, feeds it timestamped inputs and steps it.

    Args:
        fmu_path: the .fmu file.
        step_size: the communication step (rospy.Duration or seconds); None
            or zero (0, 0.0, rospy.Duration(0)) means the FMU's default
            experiment step, as in the C++ adapter. It must be a whole number
            of nanoseconds, at least 1 ns (ROS time's resolution).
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
        max_steps: the most steps one ``do_steps_until`` may take unless it
            is given its own ``max_steps`` (see there).

    Raises:
        FMUFileError: the file is missing, not an FMU, has no binary for this
            platform (or one that cannot be loaded) or lacks the interface
            asked for.
        FMUCallError: the FMU failed to instantiate or to enter initialisation.
        FMIAdapterError: no usable step size (a negative one; or none given,
            or zero, and the FMU has no default experiment step), tolerance
            or max_steps.

    A failed construction leaves nothing behind: the FMU is freed, its
    unpacking folder removed and the working directory as it was.
    """

    def __init__(self, fmu_path: str, step_size: TimeLike | None = None,
                 interpolate_input: bool = True, tmp_path: str | None = None, *,
                 interface: str | None = None, honour_stop_time: bool = False,
                 tolerance: float | None = None, instance_name: str | None = None,
                 coalesce_steps: bool = False, max_steps: int = DEFAULT_MAX_STEPS):
        # Not re-entrant: no guarded method calls another (they share private helpers).
        self._lock = threading.Lock()
        self._closed = True
        self._initialized = False          # out of initialisation mode: may be terminated
        # None only before the load and once released; every method checks
        # _closed first, so the type says what a caller may rely on.
        self._instance: FMUInstance = None  # type: ignore[assignment]
        self.fmu_path = str(fmu_path)
        self._opened = fmu_file.open_fmu(fmu_path, interface, tmp_path)  # cleans up on failure
        self.fmu_path = self._opened.path
        try:
            self._set_up(step_size, interpolate_input, honour_stop_time, tolerance,
                         instance_name, coalesce_steps, max_steps)
        except BaseException:
            self._release()
            raise

    def _set_up(self, step_size: TimeLike | None, interpolate_input: bool,
                honour_stop_time: bool, tolerance: float | None, instance_name: str | None,
                coalesce_steps: bool, max_steps: int) -> None:
        md = self._opened.model_description
        self.model_description = md
        self.interpolate_input = bool(interpolate_input)
        self._honour_stop_time = honour_stop_time
        experiment = md.defaultExperiment
        self._start_time = float(experiment.startTime) if experiment and experiment.startTime else 0.0
        self._stop_time = (float(experiment.stopTime)
                           if experiment and experiment.stopTime is not None else None)
        default_tol = float(experiment.tolerance) if experiment and experiment.tolerance else None
        if tolerance is not None and not (isinstance(tolerance, (int, float))
                                          and math.isfinite(tolerance) and tolerance > 0.0):
            raise FMIAdapterError(f"tolerance {tolerance!r} is invalid: it must be a number > 0")
        self._tolerance = tolerance if tolerance is not None else (default_tol or 1e-6)
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise FMIAdapterError(f"max_steps {max_steps!r} is invalid: it must be an integer >= 1")
        self._max_steps = max_steps

        if _means_default_step(step_size):
            # The C++ adapter's contract: no step size, or ros::Duration(0),
            # is the FMU's DefaultExperiment stepSize (its test
            # ctorWithExplicitDefaultExperimentStepSize).
            default = self._default_step_seconds()
            if default is None:
                given = "no step size" if step_size is None else f"step size {step_size!r}"
                raise FMIAdapterError(
                    f"{given} means the FMU's default experiment step, but {self.fmu_path} "
                    f"{self._no_default_step()}: pass a step size > 0 (rospy.Duration or "
                    "seconds)")
            self._step = checked_step(default, f"{self.fmu_path}: its DefaultExperiment stepSize",
                                      self._start_time)
        else:
            self._step = checked_step(step_size, "step size", self._start_time)

        self._instance = FMUInstance(self._opened, instance_name or md.modelName)
        self._closed = False
        if coalesce_steps and (interpolate_input
                               or not self._can_vary_step()):
            raise FMIAdapterError("coalesce_steps needs held inputs (interpolate_input=False) "
                                  "and an FMU that can vary its communication step")
        self._coalesce = coalesce_steps
        self._variables = {v.name: Variable(v, self._instance) for v in md.modelVariables}
        self._inputs: dict[str, InputSeries] = {}
        self._direct: set[str] = set()    # inputs a Lockstep connection drives, never sampled
        self._initial_values: dict[str, float | int | bool] = {}
        # samples given in initialisation mode, (input, ROS time in ns, value):
        # they get their FMU time at exit_initialization_mode
        self._pending: list[tuple[str, int, float | int | bool]] = []
        self._in_initialization = False
        self._handed_over = False         # hand_over_stepping: the caller steps the FMU
        self._warned_odd_step = False     # do_step's warning of a step the FMU cannot vary
        self._offset_ns = 0               # ROS time minus FMU time
        self._anchor = self._start_time   # FMU time = anchor + steps * step
        self._steps = 0
        self._fmu_time = self._start_time
        self.reached_stop_time = False
        self._end_time: float | None = None  # FMU time at which the FMU asked to end
        self._feed: list | None = None    # per-kind functions feeding the inputs each step
        self._inputs_set_at: float | None = None  # FMU time the inputs were last set for
        self._output_readers: dict = {}
        self._slack = 1e-6 * self._step   # "at or before" in do_steps_until
        self._max_span = (self._max_steps + 1) * self._step  # FMU seconds in one call, at most
        self._stop_limit = (self._stop_time + 1e-9 * max(1.0, abs(self._stop_time))
                            if honour_stop_time and self._stop_time is not None else math.inf)
        self._instance.enter_initialization(
            self._start_time, self._stop_time if honour_stop_time else None,
            self._tolerance if self._instance.model_exchange else None)
        self._in_initialization = True

    # ------------------------------------------------------------- lifecycle
    def _closed_error(self, function: str) -> AdapterStateError:
        return AdapterStateError(f"{function} on a closed FMIAdapter ({self.fmu_path}): "
                                 "the FMU is freed; make a new FMIAdapter")

    def _release(self) -> None:
        """Free the FMU (terminated first if initialised) and remove its folder."""
        self._closed = True
        instance, self._instance = self._instance, None  # type: ignore[assignment]
        try:
            if instance is not None:
                instance.terminate_and_free(initialized=self._initialized)
        finally:
            self._opened.remove()

    def close(self) -> None:
        """Terminate and free the FMU and remove its unpacking folder.

        Waits for a call in progress in another thread (a step, say) to end.
        Closing twice is harmless; every other call after it raises
        AdapterStateError.
        """
        with self._lock:
            if self._closed:
                return
            self._release()

    @property
    def closed(self) -> bool:
        """Whether close() has been called (or construction failed)."""
        return self._closed

    def __enter__(self) -> FMIAdapter:
        if self._closed:
            raise self._closed_error("with")
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            if not getattr(self, "_closed", True):
                self.close()
        except Exception:
            pass

    # ---------------------------------------------------------- description
    @staticmethod
    def rosify_name(name: str) -> str:
        """`name` with every character outside [A-Za-z0-9_] replaced by '_'."""
        return _NON_ROS_CHARS.sub("_", name)

    @staticmethod
    def rosified_names(names: list[str]) -> dict[str, str]:
        """{rosified name: variable name} of `names`.

        Raises:
            VariableUsageError: two variables with the same rosified name (as
                "a.b" and "a_b"): one topic or parameter would serve both.
        """
        rosified: dict[str, str] = {}
        for name in names:
            ros = _NON_ROS_CHARS.sub("_", name)
            if ros in rosified:
                raise VariableUsageError(f"variables {rosified[ros]!r} and {name!r} have the "
                                         f"same ROS name {ros!r}: their topics and parameters "
                                         "would be one")
            rosified[ros] = name
        return rosified

    @property
    def fmi_version(self) -> str:
        """The FMI version of the model description ("2.0", "3.0")."""
        if self._closed:
            raise self._closed_error("fmi_version")
        return self.model_description.fmiVersion

    @property
    def interface(self) -> str:
        """The interface run: "CoSimulation" or "ModelExchange"."""
        if self._closed:
            raise self._closed_error("interface")
        return self._opened.interface

    def _can_vary_step(self) -> bool:
        cs = self.model_description.coSimulation
        if self._instance is not None and self._instance.model_exchange:
            return True  # we integrate it ourselves
        return bool(cs and cs.canHandleVariableCommunicationStepSize)

    @_open_only
    def can_handle_variable_communication_step_size(self) -> bool:
        """Whether do_step may take a step other than the step size."""
        return self._can_vary_step()

    def _default_step_seconds(self) -> float | None:
        experiment = self.model_description.defaultExperiment
        if experiment is None or experiment.stepSize in (None, ""):
            return None
        step = float(experiment.stepSize)
        return step if step > 0 else None

    def _no_default_step(self) -> str:
        """What is wrong with the FMU's default experiment step (there is none to use)."""
        experiment = self.model_description.defaultExperiment
        if experiment is None or experiment.stepSize in (None, ""):
            return "gives no DefaultExperiment stepSize"
        return f"gives DefaultExperiment stepSize=\"{experiment.stepSize}\", which is not > 0"

    @_open_only
    def get_default_experiment_step(self) -> rospy.Duration:
        """The FMU's DefaultExperiment stepSize (zero if it gives none)."""
        return rospy.Duration.from_sec(self._default_step_seconds() or 0.0)

    @_open_only
    def get_step_size(self) -> rospy.Duration:
        """The communication step size."""
        return rospy.Duration.from_sec(self._step)

    @_open_only
    def get_all_variable_names(self) -> list[str]:
        """Every variable of the model description, in its order."""
        return list(self._variables)

    def _names_with(self, causality: str) -> list[str]:
        return [n for n, v in self._variables.items() if v.causality == causality]

    @_open_only
    def get_input_variable_names(self) -> list[str]:
        """The variables of causality input."""
        return self._names_with("input")

    @_open_only
    def get_output_variable_names(self) -> list[str]:
        """The variables of causality output."""
        return self._names_with("output")

    @_open_only
    def get_parameter_names(self) -> list[str]:
        """The variables of causality parameter."""
        return self._names_with("parameter")

    @_open_only
    def get_variable_kind(self, name: str) -> str | None:
        """'real', 'integer', 'boolean', or None for types the adapter does not handle.

        Raises:
            UnknownVariableError: no such variable.
        """
        return self._variable(name).kind

    @_open_only
    def get_variable(self, name: str) -> Variable:
        """What the adapter knows of variable `name`: its FMI type (``type_name``,
        ``vtype``), causality, the values it takes (``allowed()``, ``items``,
        ``low``/``high``). For reading; set values through the adapter.

        Raises:
            UnknownVariableError: no such variable.
        """
        return self._variable(name)

    def _variable(self, name: str) -> Variable:
        try:
            return self._variables[name]
        except (KeyError, TypeError):
            close = (difflib.get_close_matches(name, list(self._variables), n=3, cutoff=0.5)
                     if isinstance(name, str) else [])
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            raise UnknownVariableError(
                f"{self.fmu_path} has no variable {name!r}{hint}") from None

    # -------------------------------------------------------- initialisation
    @_open_only
    def is_in_initialization_mode(self) -> bool:
        """Whether exit_initialization_mode is still to come."""
        return self._in_initialization

    @_open_only
    def set_initial_value(self, name: str, value: Any) -> None:
        """Set a variable's value in initialisation mode (before
        ``exit_initialization_mode``). For an input it is also the value that
        holds before its first sample.

        Raises:
            AdapterStateError: after initialisation.
            UnknownVariableError: no such variable.
            VariableUsageError: time or a constant, or a value its type
                cannot hold (see ``Variable.convert``).
        """
        self._set_initial_value(name, value)

    def _set_initial_value(self, name: str, value: Any) -> None:
        """set_initial_value under the lock already held."""
        if not self._in_initialization:
            raise AdapterStateError(f"set_initial_value({name!r}) after initialization: "
                                    "initial values can only be set before "
                                    "exit_initialization_mode")
        var = self._variable(name)
        if var.causality == "independent":
            raise VariableUsageError(f"{name!r} is the independent variable (time) "
                                     "and has no value to set")
        if var.variability == "constant":
            raise VariableUsageError(f"{name!r} is a constant of {self.fmu_path} and cannot "
                                     "be set")
        if not var.settable_before_start:
            raise VariableUsageError(
                f"{name!r} is a calculated {var.causality} of {self.fmu_path} (initial="
                f"{var.initial or 'calculated'!r}): the model computes its value, it cannot "
                "be set")
        value = var.convert(value)
        assert var.write is not None  # a variable without a kind was refused above
        var.write((value,))
        self._initial_values[name] = value

    @_open_only
    def initialize_from_ros_parameters(self, namespace: str = "~") -> dict[str, object]:
        """Set every variable that has a ROS parameter ``namespace + rosified name``.

        Returns:
            The values set, by variable name.

        Raises:
            VariableUsageError: a parameter whose value cannot set its
                variable; the message names the parameter and the variable.
        """
        if namespace and not namespace.endswith(("/", "~")):
            namespace += "/"
        applied = {}
        for name, var in self._variables.items():
            if var.causality == "independent" or var.variability == "constant":
                continue  # (a variable of an unmapped type is refused by name when set)
            key = namespace + self.rosify_name(name)
            if rospy.has_param(key):
                given = rospy.get_param(key)
                value = var.parameter_value(given)  # `1e6` as every node reads it
                try:
                    self._set_initial_value(name, value)
                except VariableUsageError as error:
                    raise VariableUsageError(f"ROS parameter {rospy.resolve_name(key)} = "
                                             f"{given!r} cannot set {name!r}: {error}") from error
                if type(value) is not type(given):  # the number it was read as, as read_params
                    rospy.set_param(key, value)
                applied[name] = value
        return applied

    @_open_only
    def exit_initialization_mode(self, ros_time: TimeLike) -> None:
        """Leave initialisation mode; `ros_time` becomes the FMU's start time.

        The value each input has now (its initial or start value) becomes its
        sample at the start time, as in the C++ adapter: a later sample is
        interpolated from it. Samples given before (set_input_value in
        initialisation mode) take their place in FMU time now; an input with
        one at or before `ros_time` starts from that instead, as in the C++
        adapter.

        Raises:
            AdapterStateError: when already initialised.
            FMUCallError: when the FMU refuses, e.g. an invalid parameter;
                the message carries what the FMU logged.
        """
        if not self._in_initialization:
            raise AdapterStateError("exit_initialization_mode called twice")
        offset_ns = nsec(ros_time) - int(round(self._start_time * 1e9))
        self._instance.exit_initialization(self._start_time, self._step, self._tolerance)
        self._in_initialization = False
        self._initialized = True
        self._offset_ns = offset_ns
        self._place_pending(nsec(ros_time))
        self._instance.apply_inputs = self._apply_inputs_at
        if self._instance.terminated_by_fmu:  # model exchange: its first event update said so
            self._end(self._start_time)

    def _place_pending(self, start_ns: int) -> None:
        """The input series at the start: each input's value there as its
        sample at the start time, unless a sample given before the start is
        at or before it (the C++ adapter's exitInitializationMode), and the
        samples given before the start in FMU time."""
        pending, self._pending = self._pending, []
        early = {name for name, ns, _ in pending if ns <= start_ns}
        # the inputs with samples: series made before the start (by
        # input_setter) hold none yet, and their initial value may have been
        # set since
        for name in dict.fromkeys([*self._inputs, *(name for name, _, _ in pending)]):
            series = self._inputs.get(name)
            if series is None:  # (not `or`: a series without samples is falsy)
                series = self._new_series(name)
            series.initial = self._initial_values.get(name, self._variables[name].start_value())
            if name not in early:
                series.add(self._start_time, series.initial)
        for name, ns, value in pending:
            self._inputs[name].add(self._snap((ns - self._offset_ns) * 1e-9), value)
        self._feed = None
        self._inputs_set_at = None

    # ---------------------------------------------------------------- inputs
    def _require_samples(self, function: str) -> None:
        if self._handed_over:
            raise self._handed_over_error(function)
        if self._end_time is not None:
            raise self._terminated_error()  # the samples would go nowhere

    def _handed_over_error(self, function: str) -> AdapterStateError:
        return AdapterStateError(f"{function}: the stepping of {self.fmu_path} was handed over "
                                 "(hand_over_stepping), so the adapter no longer knows its "
                                 "time or inputs; read values with get_value, or make a new "
                                 "FMIAdapter")

    @_open_only
    def fmu_log(self) -> list[str]:
        """What the FMU logged last (up to 8 messages), oldest first: for a
        caller that calls the FMU itself (hand_over_stepping) and must say
        why a call failed."""
        return list(self._instance.messages)

    @_open_only
    def set_input_value(self, name: str, time: TimeLike, value: Any) -> None:
        """Add a sample of input `name` at ROS `time` (may be in the future).
        In initialisation mode too, as in the C++ adapter: ROS time has no
        FMU time yet, so the sample takes its place at
        exit_initialization_mode.

        Raises:
            AdapterStateError: after hand_over_stepping.
            SimulationTerminated: the FMU has ended the simulation.
            UnknownVariableError: no such variable.
            VariableUsageError: `name` is not an input, or `value` is one its
                type cannot hold (NaN, 2.5 for a Boolean...); the last good
                samples stay.
        """
        self._require_samples("set_input_value")
        value = self._checked_input(name, value)
        if self._in_initialization:
            self._pending.append((name, nsec(time), value))
            return
        self._add_sample(name, self._sample_time(time), value)

    def _sample_time(self, time: TimeLike) -> float:
        """FMU time of a sample, snapped onto the step grid when it is there."""
        return self._snap(self._to_fmu_time(time))

    def _snap(self, t: float) -> float:
        """FMU time `t`, or the grid point within SAME_INSTANT of it."""
        k = round((t - self._anchor) / self._step)
        on_grid = self._anchor + k * self._step
        return on_grid if abs(t - on_grid) <= SAME_INSTANT else t

    @_open_only
    def set_input_values(self, time: TimeLike, values: dict) -> None:
        """Samples of several inputs at one ROS `time`; all or none are added.

        Raises:
            as set_input_value.
        """
        self._require_samples("set_input_values")
        checked = [(name, self._checked_input(name, value)) for name, value in values.items()]
        if self._in_initialization:
            ns = nsec(time)
            self._pending.extend((name, ns, value) for name, value in checked)
            return
        t = self._sample_time(time)
        for name, value in checked:
            self._add_sample(name, t, value)

    @_open_only
    def input_setter(self, *names: str) -> Callable[..., None]:
        """A function ``set(time, *values)`` adding one sample to each of the
        Real inputs `names` at ROS `time`: set_input_values without the
        per-call look-ups, for a node's hot path.

        Raises:
            UnknownVariableError, VariableUsageError: a name that is not a Real input.
            (when called) VariableUsageError: a NaN or infinite value (no
            sample is added); AdapterStateError: after close() or
            hand_over_stepping. In initialisation mode the samples wait for
            exit_initialization_mode, as set_input_value's.
        """
        for name in names:
            var = self._variable(name)
            if var.causality != "input" or var.kind != REAL:
                raise VariableUsageError(f"{name!r} is not a Real input of {self.fmu_path}")
            self._refuse_direct(name)
        series = [self._series(name) for name in names]
        isfinite, lock = math.isfinite, self._lock

        def set_values(time: TimeLike, *values: float) -> None:
            if len(values) != len(names):
                raise VariableUsageError(f"input_setter of {', '.join(names)} got "
                                         f"{len(values)} values for {len(names)} inputs")
            for name, value in zip(names, values, strict=True):
                if not isfinite(value):
                    raise VariableUsageError(f"refused non-finite value {value} for input "
                                             f"{name!r}")
            with lock:
                if self._closed:
                    raise self._closed_error("input_setter's function")
                if self._in_initialization or self._handed_over or self._end_time is not None:
                    self._require_samples("input_setter's function")
                    ns = nsec(time)
                    self._pending.extend((name, ns, float(value))
                                         for name, value in zip(names, values, strict=True))
                    return
                t = self._sample_time(time)
                for s, value in zip(series, values, strict=True):
                    s.add(t, float(value))
                self._inputs_set_at = None
        return set_values

    @_open_only
    def output_reader(self, *names: str) -> Callable[[], tuple]:
        """A function returning the current values of the outputs `names`.

        Raises:
            UnknownVariableError, VariableUsageError: a name that is not an output.
            (when called) AdapterStateError: after close().
        """
        readers = [self._output_read(name) for name in names]
        lock = self._lock
        if len(names) > 1:
            # one FMI call per type of value, not one per variable
            by_type: dict[Any, list[int]] = {}
            for k, name in enumerate(names):
                vtype = self._variables[name].vtype
                assert vtype is not None  # _output_read refused the others
                by_type.setdefault(vtype, []).append(k)
            calls = [(self._instance.make_multi_reader(
                vtype, [self._variables[names[k]].vr for k in positions],
                f"reading {', '.join(names[k] for k in positions)}"), positions,
                vtype.kind == BOOLEAN) for vtype, positions in by_type.items()]
            if len(calls) == 1 and not calls[0][2]:
                read_many = calls[0][0]

                def read_one_kind() -> tuple:
                    with lock:
                        if self._closed:
                            raise self._closed_error("output_reader's function")
                        return tuple(read_many())
                return read_one_kind
            count = len(names)

            def read_kinds() -> tuple:
                values: list[Any] = [None] * count
                with lock:
                    if self._closed:
                        raise self._closed_error("output_reader's function")
                    for read, positions, boolean in calls:
                        for k, value in zip(positions, read(), strict=True):
                            values[k] = bool(value) if boolean else value
                return tuple(values)
            return read_kinds

        def read_all() -> tuple:
            with lock:
                if self._closed:
                    raise self._closed_error("output_reader's function")
                return tuple(read() for read in readers)
        return read_all

    def _checked_input(self, name: str, value: Any) -> float | int | bool:
        var = self._variable(name)
        if var.causality != "input":
            raise VariableUsageError(f"{name!r} is not an input of {self.fmu_path} "
                                     f"(its causality is {var.causality})")
        self._refuse_direct(name)
        return var.convert(value)

    def _refuse_direct(self, name: str) -> None:
        if name in self._direct:
            raise VariableUsageError(f"input {name!r} of {self.fmu_path} is driven by a "
                                     "connection (another FMU's output); it takes no samples")

    # ------------------------------------ inputs as a master of FMUs steps them
    def _series(self, name: str) -> InputSeries:
        """The samples of input `name`, made on first use with the value it
        has at the start (its initial or start value) as its sample there:
        the C++ adapter stores that sample at exit_initialization_mode, and a
        series made later must interpolate from it the same way. (Made in
        initialisation mode, it gets that sample at the start:
        _place_pending.)"""
        series = self._inputs.get(name)
        if series is None:
            series = self._new_series(name)
            if not self._in_initialization:
                series.add(self._start_time, series.initial)
        return series

    def _new_series(self, name: str) -> InputSeries:
        var = self._variables[name]
        series = InputSeries(self._initial_values.get(name, var.start_value()),
                             self.interpolate_input and var.kind == REAL)
        self._inputs[name] = series
        self._feed = None
        return series

    def _add_sample(self, name: str, t: float, value: float | int | bool) -> None:
        self._series(name).add(t, value)
        self._inputs_set_at = None

    def _build_feed(self) -> list:
        """One function per value kind in use that sets all inputs of that
        kind to their values at a time, in one FMI call."""
        feed = []
        by_type: dict[Any, list[str]] = {}  # one FMI call per type of value
        for n in self._inputs:
            by_type.setdefault(self._variables[n].vtype, []).append(n)
        for vtype, names in by_type.items():
            write = self._instance.make_writer(vtype, [self._variables[n].vr for n in names],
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
        return (nsec(t) - self._offset_ns) * 1e-9

    def _require_stepping(self, function: str) -> None:
        if self._in_initialization:
            raise AdapterStateError(f"{function} in initialization mode: "
                                    "call exit_initialization_mode first")
        if self._handed_over:
            raise self._handed_over_error(function)
        if self._end_time is not None:
            raise self._terminated_error()

    # ------------------------------------------- an FMU that ends the simulation
    def _end(self, fmu_time: float) -> SimulationTerminated:
        """The FMU asked to end the simulation at `fmu_time`: terminate it (FMI
        asks that of the importer), keep the adapter's time there; the error
        saying so, for the caller to raise."""
        self._fmu_time = self._anchor = fmu_time
        self._steps = 0
        self._end_time = fmu_time
        self._instance.terminate()
        return self._terminated_error()

    def _terminated_error(self) -> SimulationTerminated:
        assert self._end_time is not None
        return SimulationTerminated(self.fmu_path, self._end_time,
                                    self._offset_ns + int(round(self._end_time * 1e9)),
                                    self._instance.instance_name)

    @property
    def terminated_at(self) -> rospy.Time | None:
        """The ROS time at which the FMU asked to end the simulation (it was
        terminated there and steps no more: SimulationTerminated), or None
        while it runs."""
        if self._end_time is None:
            return None
        return rospy.Time(nsecs=self._offset_ns + int(round(self._end_time * 1e9)))

    @_open_only
    def do_step(self, step: TimeLike | None = None) -> rospy.Time:
        """One communication step (the adapter's step size unless `step` is
        given), with every input set to its value at the step's start, and
        to its value at the step's end afterwards (for direct feedthrough).

        Returns:
            The new simulation time (ROS time).

        A `step` other than the step size goes to the FMU even when it
        declares canHandleVariableCommunicationStepSize="false", as in the
        C++ adapter (the FMU's own checks decide); that is logged once, as a
        warning.

        Raises:
            StopTimeReached: the step would pass the stop time (when honoured).
            SimulationTerminated: the FMU asked to end the simulation in this
                step (the time is where it ended: get_simulation_time) or
                before it.
            FMIAdapterError: the step is not a positive whole number of
                nanoseconds.
            FMUCallError: the FMU refused the step.
        """
        self._require_stepping("do_step")
        if step is None:
            h = self._step
        else:
            h = checked_step(step, "do_step: step", self._fmu_time)
            if abs(h - self._step) > 1e-12 and not self._warned_odd_step \
                    and not self._can_vary_step():
                self._warned_odd_step = True
                LOG.warning("%s declares canHandleVariableCommunicationStepSize=\"false\" but "
                            "do_step was given %g s (its step size is %g s): passed on to it, "
                            "as the C++ adapter does", self.fmu_path, h, self._step)
        self._step_once(h)
        self._apply_inputs_at(self._fmu_time)
        return self._simulation_time()

    def _step_once(self, h: float) -> None:
        t = self._fmu_time
        if t + h > self._stop_limit:
            self.reached_stop_time = True
            raise StopTimeReached(f"{self.fmu_path}: a step to t = {t + h:.9g} s would pass "
                                  f"the stop time {self._stop_time:g} s")
        self._apply_inputs_at(t)
        try:
            self._instance.do_step(t, h)
        except SimulationTerminated as ended:
            raise self._end(ended.fmu_time) from None
        if h == self._step:
            self._steps += 1
            self._fmu_time = self._anchor + self._steps * h
        else:  # an odd step: the grid starts anew where it ends
            self._fmu_time = self._anchor = t + h
            self._steps = 0

    def do_steps_until(self, time: TimeLike, max_steps: int | None = None) -> bool:
        """Step (at the step size) as far as ROS `time` allows: the last step
        ends at or before it, within a millionth of a step. Each step takes
        the inputs at its start; at the end they are set to their values at
        the time reached, so that outputs with direct feedthrough are those
        of that time. With the stop time honoured, stepping ends there
        (``reached_stop_time``). Read the time reached with
        ``get_simulation_time``.

        Args:
            time: the ROS time to step to.
            max_steps: take at most this many steps and return False if
                `time` is not reached yet (call again to go on): a node keeps
                its thread responsive this way. Without it, a call that
                would take more than the adapter's ``max_steps`` is refused.

        Returns:
            True when there is nothing left to step to `time` (also at the
            stop time); False when `max_steps` ended it earlier.

        Raises:
            SimulationTerminated: the FMU asked to end the simulation in one
                of the steps (the time is where it ended: get_simulation_time)
                or before this call.
            FMIAdapterError: `time` is more than half a step before the
                current simulation time (less is the current communication
                point, as in the C++ adapter: nothing is stepped), or it would
                take more than the adapter's ``max_steps`` steps.
        """
        # The guard of _open_only, inline: this runs once per step in a node.
        with self._lock:
            if self._closed:
                raise self._closed_error("do_steps_until")
            if self._in_initialization or self._handed_over or self._end_time is not None:
                self._require_stepping("do_steps_until")
            target = (nsec(time) - self._offset_ns) * 1e-9  # as _to_fmu_time
            h, slack = self._step, self._slack
            # Within half a step behind, the time is the current communication
            # point, as in the C++ adapter (its doStepsUntil rounds to the
            # nearest point): nothing to step. Further back is a mistake.
            if target < self._fmu_time - 0.5 * h:
                raise FMIAdapterError(
                    f"do_steps_until: time {target:.9f} s (FMU time) is before the simulation time "
                    f"{self._fmu_time:.9f} s; the FMU cannot step backwards")
            limit = target + slack
            stopped = limit > self._stop_limit  # the stop time comes first
            if stopped:
                limit = self._stop_limit
            reached = True
            if max_steps is None:
                if limit - self._fmu_time > self._max_span:  # no division on the hot path
                    steps_needed = (limit - self._fmu_time) / h
                    raise FMIAdapterError(
                        f"do_steps_until: reaching FMU time {target:.9g} s from {self._fmu_time:.9g} s "
                        f"takes {int(steps_needed)} steps of {h:g} s, more than max_steps = "
                        f"{self._max_steps} of {self.fmu_path}; step in parts (max_steps=...) or "
                        "use a larger step size")
            elif isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
                raise FMIAdapterError(f"do_steps_until: max_steps {max_steps!r} must be an "
                                      "integer >= 1")
            elif (limit - self._fmu_time) / h >= max_steps + 1:
                # exactly max_steps more steps fit below this limit
                limit = self._anchor + (self._steps + max_steps + 0.5) * h
                reached = stopped = False
            try:
                if self._coalesce:
                    self._coalesced_steps_until(limit)
                else:
                    # _step_once inlined for whole steps: limit is at or before
                    # the stop limit, so no step here can pass the stop time.
                    apply, do_step = self._apply_inputs_at, self._instance.do_step
                    anchor, steps, t = self._anchor, self._steps, self._fmu_time
                    while t + h <= limit:
                        apply(t)
                        do_step(t, h)
                        steps += 1
                        t = anchor + steps * h
                        self._steps, self._fmu_time = steps, t  # as far as it got
            except SimulationTerminated as ended:
                # the FMU's end, not an error of it: no inputs are set any more
                raise self._end(ended.fmu_time) from None
            # Outputs with direct feedthrough then show g(x(t), u(t)) at the time reached.
            self._apply_inputs_at(self._fmu_time)
            if stopped:
                self.reached_stop_time = True
            return reached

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

    def _simulation_time(self) -> rospy.Time:
        return rospy.Time(nsecs=self._offset_ns + int(round(self._fmu_time * 1e9)))

    @_open_only
    def get_simulation_time(self) -> rospy.Time:
        """The FMU's time as ROS time."""
        return self._simulation_time()

    @_open_only
    def is_after(self, time: TimeLike) -> bool:
        """Whether the simulation time is past ROS `time` (by more than the
        slack of do_steps_until), without building a rospy.Time."""
        return self._to_fmu_time(time) < self._fmu_time - self._slack

    @_open_only
    def get_fmu_time(self) -> float:
        """The FMU's own time in seconds."""
        return self._fmu_time

    # ---------------------------------------------------------------- values
    @_open_only
    def get_value(self, name: str) -> float | int | bool:
        """The current value of any variable (float, int or bool).

        Raises:
            UnknownVariableError: no such variable.
            VariableUsageError: a type the adapter does not read.
        """
        var = self._variable(name)
        if var.read is None:
            raise VariableUsageError(f"variable {name!r} of {self.fmu_path} is "
                                     f"{var.describe()}")
        value = var.read()
        return bool(value) if var.kind == BOOLEAN else value

    def _output_read(self, name: str) -> Callable[[], Any]:
        """The cached reader of output `name`."""
        read = self._output_readers.get(name)
        if read is None:
            var = self._variable(name)
            if var.causality != "output":
                raise VariableUsageError(f"{name!r} is not an output of {self.fmu_path} "
                                         f"(its causality is {var.causality}); use get_value")
            if var.read is None:
                raise VariableUsageError(f"output {name!r} of {self.fmu_path} is "
                                         f"{var.describe()}")
            read = var.read if var.kind != BOOLEAN else (lambda r=var.read: bool(r()))
            self._output_readers[name] = read
        return read

    def get_output_value(self, name: str) -> float | int | bool:
        """The current value of output `name`.

        Raises:
            UnknownVariableError: no such variable.
            VariableUsageError: `name` is not an output.
            AdapterStateError: after close().
        """
        # The guard of _open_only, inline: this runs once per step in a node.
        with self._lock:
            if self._closed:
                raise self._closed_error("get_output_value")
            read = self._output_readers.get(name) or self._output_read(name)
            return read()
