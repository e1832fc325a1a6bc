"""The ROS shell of the FMI-Adapter: any FMU as a node.

With ``~system``, several FMUs connected in one node, and ROS messages mapped
to their variables by ``~inputs``/``~outputs``: fmi_adapter.system_node.
Otherwise one FMU, with the contract of the C++ ``fmi_adapter_node``:
private params ``~fmu_path`` (required), ``~step_size`` (default: the FMU's), ``~update_period``
(default 0.01 s); one subscriber per FMU input and one publisher per output
in the node's private namespace under the rosified name; every variable
initialised from the private param of its rosified name; a ROS timer that
steps the FMU to the current ROS time. Also:

* ``~interpolate_input`` (true), ``~interface`` ("" = co-simulation where
  offered), ``~honour_stop_time`` (false: on reaching it the node ends).
* ``~clock_master`` (false): the node owns time. It publishes ``/clock``
  and runs its FMU as fast as it can (or at ``~real_time_factor`` times real
  time), so that a launch file of FMU nodes with ``use_sim_time`` runs faster
  than real time.

Each variable travels as the std_msgs type of its width (Real and Float64
as Float64, Float32 as Float32, Integer as Int32, Int8 ... UInt64 as the
message of that name, an Enumeration as Int32, Boolean as Bool:
fmi_adapter.messages.std_message); String, Binary and Clock variables have
no topic (one warning names them). An input its variable cannot hold (NaN,
a value outside its type, its min/max or an Enumeration's items) is refused
with a warning before it reaches the FMU, and the last good value holds. An
FMU that fails a step or a set of its inputs is in its error state: that is
reported once (FATAL) and the node ends with exit status 1. The parameters are
checked at start (one FATAL line and exit status 1 for a bad one); private
parameters that are neither the node's nor an FMU variable's get a warning
with the close names.
"""
from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import rospy

from node_kit.keep_up import CHUNK_STEPS, CatchUp
from node_kit.lockstep import LockstepError
from node_kit.params import Param, read_params, run_node, warn_unknown
from node_kit.ros_time import shutting_down, wait_for_ros_time

from .adapter import FMIAdapter
from .errors import (
    AdapterStateError,
    FMIAdapterError,
    FMUCallError,
    FMUErrorState,
    VariableUsageError,
)
from .messages import std_message
from .timebase import checked_step

PARAMS = (
    Param("fmu_path", None, str, doc="the FMU file to run (required)"),
    Param("step_size", 0.0, float, "s", low=0.0, doc="communication step; 0: the FMU's default"),
    Param("update_period", 0.01, float, "s", low=1e-4, high=3600.0,
          doc="period of the timer that steps the FMU (clock master: of /clock)"),
    Param("interpolate_input", True, bool, doc="interpolate between input samples (false: hold)"),
    Param("interface", "", str, choices=("", "CoSimulation", "ModelExchange"),
          doc="the FMI interface to run; '' = co-simulation where offered"),
    Param("honour_stop_time", False, bool, doc="end the node at the FMU's stop time"),
    Param("clock_master", False, bool, doc="publish /clock and own ROS time"),
    Param("real_time_factor", 0.0, float, low=0.0,
          doc="with clock_master: simulated s per wall s; 0 = as fast as possible"),
)


class FMIAdapterNode:
    """Builds the adapter from private params and wires topics and the timer.

    Raises:
        ParameterError: a parameter of the wrong type or out of range.
        FMIAdapterError: no ~fmu_path, or the adapter's error for the FMU and
            the initial values from the parameters.
    """

    def __init__(self) -> None:
        p = read_params(PARAMS)
        if not p["fmu_path"]:
            raise FMIAdapterError(f"parameter {rospy.resolve_name('~fmu_path')} is required: "
                                  "the FMU file to run")
        self.update_period = p["update_period"]
        self.clock_master = p["clock_master"]
        self.real_time_factor = p["real_time_factor"]
        if p["step_size"] > 0.0:  # 0: the FMU's own; else named as the parameter it is
            checked_step(p["step_size"], f"parameter {rospy.resolve_name('~step_size')} =")
        self.params = p
        self.adapter = self._make_adapter()
        try:
            a = self.adapter
            warn_unknown([spec.name for spec in PARAMS]
                         + sorted(a.rosified_names(a.get_all_variable_names())))
            if self.applied:
                rospy.loginfo("%s: initial values from parameters: %s", rospy.get_name(),
                              self.applied)
            self._wire()
        except BaseException:
            self.adapter.close()
            raise

    def _make_adapter(self) -> FMIAdapter:
        """A new FMIAdapter from the parameters, its variables initialised from
        the private parameters of their names (self.applied says which)."""
        p = self.params
        adapter = FMIAdapter(p["fmu_path"], p["step_size"], p["interpolate_input"],
                             interface=p["interface"] or None,
                             honour_stop_time=p["honour_stop_time"],
                             instance_name=rospy.get_name())
        try:
            self.applied = adapter.initialize_from_ros_parameters("~")
        except BaseException:
            adapter.close()
            raise
        return adapter

    def _wire(self) -> None:
        a = self.adapter
        variables = {name: a.get_variable(name) for name in
                     a.get_input_variable_names() + a.get_output_variable_names()}
        warn_left_out([(None, v.name, v.type_name) for v in variables.values()
                       if v.vtype is None])
        self.outputs = []
        for name in a.get_output_variable_names():
            msg_type = std_message(variables[name])
            if msg_type is None:
                continue
            pub = rospy.Publisher("~" + a.rosify_name(name), msg_type, queue_size=10)
            self.outputs.append((name, a.output_reader(name), pub, msg_type))
        self.subscribers: list = []
        self.timer: rospy.Timer | None = None
        self.failure = RunFailure()

    # ------------------------------------------------------------ callbacks
    def _subscribe_inputs(self) -> None:
        """One subscriber per input, once the FMU runs (a sample needs ROS time)."""
        a = self.adapter
        for name in a.get_input_variable_names():
            msg_type = std_message(a.get_variable(name))
            if msg_type is None:
                continue  # warned at the start
            self.subscribers.append(rospy.Subscriber(
                "~" + a.rosify_name(name), msg_type, self._on_input,
                callback_args=name, queue_size=100))

    def _on_input(self, msg: Any, name: str) -> None:
        try:
            self.adapter.set_input_value(name, rospy.Time.now(), msg.data)
        except VariableUsageError as error:
            rospy.logwarn_throttle(1.0, f"{rospy.get_name()}: {error}; "
                                        "the last good value holds")
        except AdapterStateError:
            pass  # closed at shutdown: the sample has nobody to go to

    def _publish_outputs(self) -> None:
        for _, read, pub, msg_type in self.outputs:
            pub.publish(msg_type(read()[0]))

    def _start(self, start: rospy.Time, subscribe: bool = True) -> None:
        """Leave initialisation at ROS time `start` (and subscribe the inputs,
        the first time); the FMU's refusal names the values that came from
        parameters."""
        try:
            self.adapter.exit_initialization_mode(start)
        except FMUCallError as error:
            source = (f"the initial values from parameters {self.applied}"
                      if self.applied else "its start values")
            raise FMIAdapterError(f"the FMU refused {source}: {error}") from error
        self._publish_outputs()
        if subscribe:
            self._subscribe_inputs()

    # ------------------------------------------------------------------ run
    def run(self) -> None:
        """Step the FMU until shutdown (or its stop time, when honoured).

        Raises:
            FMIAdapterError: the FMU refused its initial values, or (clock
                master) a step failed.
        """
        if self.clock_master:
            self._run_as_clock_master()
            return
        start = wait_for_ros_time()
        if shutting_down():
            return
        self._start(start)
        self.catch_up = CatchUp(self.adapter, self.update_period,
                                report=lambda m: rospy.logwarn("%s: %s", rospy.get_name(), m),
                                restart=self._restart,
                                restarted="the FMU restarted there from its initial values")
        # reset: a clock set back (ROS time reset) must not end the timer thread
        self.timer = rospy.Timer(rospy.Duration.from_sec(self.update_period), self._on_timer,
                                 reset=True)
        self.failure.spin()

    def _on_timer(self, event: Any) -> None:
        timer_tick(self._tick, self.timer, "the FMU", self.failure)

    def _tick(self) -> bool:
        self.catch_up.advance(rospy.Time.now())  # a clock set back: _restart, then on
        self._publish_outputs()
        return self.adapter.reached_stop_time

    def _restart(self, now_ns: int) -> FMIAdapter:
        """ROS time jumped back (a reset clock; CatchUp decides): a fresh FMU
        from the same parameters, started at `now_ns`; the old one is freed.
        Inputs sampled since are lost with it: they belong to the time before
        the reset."""
        old = self.adapter
        self.adapter = self._make_adapter()  # the inputs' callbacks take it from here on
        old.close()
        self.outputs = [(name, self.adapter.output_reader(name), pub, msg_type)
                        for name, _, pub, msg_type in self.outputs]
        self._start(rospy.Time(nsecs=now_ns), subscribe=False)
        return self.adapter

    def _run_as_clock_master(self) -> None:
        from node_kit.lockstep_ros import LockstepClock
        master = LockstepClock(self._advance_to, self.update_period, self.real_time_factor,
                               name=rospy.get_name())
        self._start(rospy.Time(0, master.start_ns))
        master.run()

    def _advance_to(self, t: float) -> bool:
        """The clock's step: the FMU to simulated time `t`; False at the stop time."""
        target = rospy.Time(0, int(round(t * 1e9)))  # as LockstepClock publishes it
        try:
            while not self.adapter.do_steps_until(target, max_steps=CHUNK_STEPS):
                if shutting_down():
                    return False
            self._publish_outputs()
        except AdapterStateError:
            return False
        if self.adapter.reached_stop_time:
            rospy.loginfo("%s: the FMU reached its stop time", rospy.get_name())
            return False
        return True

    def close(self) -> None:
        """Stop the timer and free the FMU (waits for a step in progress)."""
        stop_timer(self.timer, self.update_period)
        self.adapter.close()


def warn_left_out(left_out: list[tuple[str | None, str, str]]) -> None:
    """One warning naming the inputs and outputs of a type the adapter does
    not map, (component or None, variable, FMI type): they have no topic."""
    if left_out:
        names = ", ".join(f"{c + '.' if c else ''}{v} ({t})" for c, v, t in left_out)
        rospy.logwarn("%s: %s: no topic for these variables (the adapter maps numbers and "
                      "Booleans; String, Binary and Clock it leaves out)", rospy.get_name(), names)


class RunFailure:
    """The error that ends a node's run from its stepping timer: an FMU that
    failed a step or a set of its inputs is in its error state (FMI: it may
    only be reset or freed), so another tick would fail again, every second,
    forever. The first such error shuts the node down; :meth:`spin` raises it
    in the main thread, where run_node reports it once (FATAL, exit status 1).
    """

    def __init__(self) -> None:
        self.error: FMIAdapterError | None = None

    def end(self, error: FMIAdapterError, timer: rospy.Timer | None) -> None:
        """Keep the first `error`, stop `timer` and shut the node down."""
        if self.error is None:
            self.error = error
            if timer is not None:
                timer.shutdown()
            rospy.signal_shutdown("an FMU in its error state")

    def spin(self) -> None:
        """rospy.spin(), then the error that ended it, if one did.

        Raises:
            FMUErrorState: the FMU's failure, naming the function, the FMU
                and what it logged.
        """
        rospy.spin()
        if self.error is not None:
            raise FMUErrorState(f"{self.error}; the FMU is in its error state, so the node "
                                "ends") from self.error


def timer_tick(tick: Callable[[], bool], timer: rospy.Timer | None, what: str,
               failure: RunFailure) -> None:
    """One tick of a node's stepping timer: `tick()` steps and publishes and
    says whether the stop time is reached. What a tick may meet is logged,
    throttled, not raised (a closed FMU at shutdown, a publish after the
    topics closed); an FMU's failure ends the node (`failure`); at the stop
    time the node shuts down."""
    try:
        stop = tick()
    except AdapterStateError:
        return  # closed by the shutdown while this tick ran
    except FMUCallError as error:
        failure.end(error, timer)
        return
    except FMIAdapterError as error:
        rospy.logerr_throttle(1.0, f"{rospy.get_name()}: {error}")
        return
    except rospy.ROSException as error:
        if not shutting_down():  # at shutdown: publishers closed, nothing to say
            rospy.logerr_throttle(1.0, f"{rospy.get_name()}: publishing failed: {error}")
        return
    if stop:
        rospy.loginfo("%s: %s reached its stop time", rospy.get_name(), what)
        if timer is not None:
            timer.shutdown()
        rospy.signal_shutdown("FMU stop time reached")


def stop_timer(timer: rospy.Timer | None, update_period: float) -> None:
    """Shut a stepping timer down and let a tick in progress end (it steps at
    most one update period) before the process exits: a daemon thread still
    running while the interpreter tears its modules down prints a traceback."""
    if timer is not None:
        timer.shutdown()
        if timer.is_alive() and timer is not threading.current_thread():
            timer.join(timeout=update_period + 5.0)


def build() -> FMIAdapterNode | Any:
    """One FMU (``~fmu_path``) or a system of FMUs (``~system``, fmi_adapter.system_node).

    Raises:
        ParameterError, FMIAdapterError: what the node's start refuses, named.
    """
    from .system_node import SYSTEM_PARAMS, FMISystemNode
    if not rospy.has_param("~system"):
        for name in ("inputs", "outputs"):
            if rospy.has_param("~" + name):
                raise FMIAdapterError(f"parameter {rospy.resolve_name('~' + name)} maps "
                                      "messages to the FMUs of ~system, which is not set")
        return FMIAdapterNode()
    p = read_params(PARAMS + SYSTEM_PARAMS)
    if p["fmu_path"]:
        raise FMIAdapterError(f"parameters {rospy.resolve_name('~fmu_path')} and "
                              f"{rospy.resolve_name('~system')} are both set: give one (a "
                              "system of one FMU is a system too)")
    if p["step_size"] > 0.0:
        raise FMIAdapterError(f"parameter {rospy.resolve_name('~step_size')} is for one FMU; "
                              "with ~system the steps are the system's (its step_size and its "
                              "components')")
    warn_unknown([spec.name for spec in PARAMS + SYSTEM_PARAMS] + ["system", "inputs", "outputs"])
    return FMISystemNode(p)


def main() -> int:
    """The node's entry point; returns the exit status."""
    return run_node("fmi_adapter_node", build, lambda node: node.run(),
                    errors=(FMIAdapterError, LockstepError),
                    close=lambda node: node.close())
