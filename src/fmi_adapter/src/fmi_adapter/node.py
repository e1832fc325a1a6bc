"""The ROS shell of the FMI-Adapter: any FMU, or a system of FMUs, as a node.

One node class for both: ``~fmu_path`` runs one FMU as a system of one
component, ``~system`` several FMUs connected (fmi_adapter.system); the
logic without ROS is fmi_adapter.system_runner's, and this module reads the
parameters and wires topics, timers and the clock.

With ``~fmu_path`` the node has the contract of the C++ ``fmi_adapter_node``:
``~step_size`` (0: the FMU's default experiment step), ``~update_period``
(default 0.01 s); one subscriber per FMU input and one publisher per output
in the node's private namespace under the rosified name; every variable
initialised from the private param of its rosified name; a ROS timer that
steps the FMU to the current ROS time.

With ``~system`` (an SSP System Structure Description: the path of an
``.ssd`` or ``.ssp`` file, of a YAML file of the same content, or that
content as rosparam YAML: fmi_adapter.system_description) its FMUs step in
lockstep with the connections between them. ``~inputs`` and ``~outputs``
map ROS messages of any installed type to FMU variables field by field
(fmi_adapter.messages); outputs with a ``rate`` are published at their due
times, stamped with the FMU time. Every input that neither a connection nor
``~inputs`` drives, and every output that feeds no connection and no
``~outputs`` topic, is a topic of its own, ``~<component>/<variable>``
(``~free_topics``: false leaves them out).

Both: ``~interpolate_input`` (true), ``~interface`` ("" = co-simulation
where offered), ``~honour_stop_time`` (false: on reaching it the node ends),
``~clock_master`` (false: with true the node owns time, publishes
``/clock`` and steps as fast as it can, or at ``~real_time_factor`` times
real time; in a lockstep run it is the run's master, node_kit.lockstep_ros)
and, as clock master with ``~inputs``, ``~wait_for_inputs``: hold time at
its start until every ``~inputs`` topic has a publisher.

Each variable travels as the std_msgs type of its width (Real and Float64
as Float64, Float32 as Float32, Integer as Int32, Int8 ... UInt64 as the
message of that name, an Enumeration as Int32, Boolean as Bool:
fmi_adapter.messages.std_message); String, Binary and Clock variables have
no topic (one warning names them). An input its variable cannot hold (NaN,
a value outside its type, its min/max or an Enumeration's items) is refused
with a warning before it reaches the FMU, and the last good value holds. An
FMU that fails a step or a set of its inputs is in its error state: that is
reported once (FATAL) and the node ends with exit status 1. An FMU that asks
to end the simulation (fmi2Terminate requested, terminateSimulation in FMI
3.0; in a system, any component's) is no failure: the node says so once (a
warning naming the FMU, or the component, and the time), publishes the
outputs at that time and then steps no more and publishes nothing new (a
subscriber sees the model has stopped, not a frozen signal that looks
alive), and drops its inputs; it stays up, so that a launch and its other
nodes go on. As clock master, time ends with the last period the FMUs
completed, as at the stop time. When ROS time is
set back by more than ``CLOCK_RESET_NS`` (not as clock master: then the
node owns time), every FMU restarts at the new time from its parameters,
with a warning. The parameters are checked at start (one FATAL line and exit
status 1 for a bad one, naming the parameter, topic, field, component or
variable); private parameters that are neither the node's nor an FMU
variable's get a warning with the close names.
"""
from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Any

import rospy

from node_kit.lockstep import LockstepError
from node_kit.lockstep_ros import FreeRunning, LockstepClock
from node_kit.params import Param, read_params, run_node, warn_unknown
from node_kit.ros_time import shutting_down, wait_for_ros_time

from .adapter import FMIAdapter
from .errors import (
    AdapterStateError,
    FMIAdapterError,
    FMUCallError,
    FMUErrorState,
    SimulationTerminated,
)
from .messages import check_distinct_topics, read_inputs, read_outputs, std_message
from .system import FMISystem
from .system_description import Component, SystemDescription, read_system
from .system_runner import SystemRunner
from .timebase import checked_step

PARAMS = (
    Param("fmu_path", None, str, doc="the FMU file to run (one FMU; else ~system)"),
    Param("step_size", 0.0, float, "s", low=0.0,
          doc="one FMU's communication step; 0: the FMU's default experiment step"),
    Param("update_period", 0.01, float, "s", low=1e-4, high=3600.0,
          doc="period of the timer that steps the FMUs (clock master: of /clock)"),
    Param("interpolate_input", True, bool, doc="interpolate between input samples (false: hold)"),
    Param("interface", "", str, choices=("", "CoSimulation", "ModelExchange"),
          doc="the FMI interface to run; '' = co-simulation where offered"),
    Param("honour_stop_time", False, bool, doc="end the node at the FMU's stop time"),
    Param("clock_master", False, bool, doc="publish /clock and own ROS time"),
    Param("real_time_factor", 0.0, float, low=0.0,
          doc="with clock_master: simulated s per wall s; 0 = as fast as possible"),
    Param("wait_for_inputs", 30.0, float, "s", 0.0, 3600.0,
          doc="with clock_master: hold time until each ~inputs topic has a publisher"),
    Param("free_topics", True, bool,
          doc="with ~system: a topic for each input and output no connection or mapping takes"),
)
# the structured parameters of a system, read by their own readers
SYSTEM_KEYS = ("system", "inputs", "outputs")


class FMIAdapterNode:
    """An FMU (``~fmu_path``) or a system of FMUs (``~system``) as a node:
    the ROS shell around a SystemRunner.

    Raises:
        ParameterError: a parameter of the wrong type or out of range.
        SystemDescriptionError, MessageMappingError, FMIAdapterError: at
            start, for run_node to report in one line (no FMU, both ~fmu_path
            and ~system, a mapping without ~system, the FMU's own refusal).
    """

    def __init__(self) -> None:
        p = read_params(PARAMS)
        self.name = rospy.get_name()
        self.one_fmu = self._check_mode(p)
        self.what = "the FMU" if self.one_fmu else "the system"
        self.update_period = p["update_period"]
        self.wait_for_inputs = p["wait_for_inputs"]
        # as clock master its topics are the master's part of a lockstep run
        self.clock = LockstepClock(self._advance_to, self.update_period, p["real_time_factor"],
                                   name=self.name) if p["clock_master"] else None
        self.kit = self.clock.kit if self.clock is not None else FreeRunning()
        description = self._one_fmu(p) if self.one_fmu else \
            read_system(rospy.get_param("~system"), rospy.resolve_name("~system"))
        system = FMISystem(description, p["interpolate_input"], interface=p["interface"] or None,
                           honour_stop_time=p["honour_stop_time"],
                           instance_prefix=rospy.get_namespace() if self.one_fmu
                           else self.name.rstrip("/") + "/", name_components=not self.one_fmu)
        try:
            self.applied: dict[str, object] = {}
            known = [spec.name for spec in PARAMS] + list(SYSTEM_KEYS)
            if self.one_fmu:
                (component,) = description.components
                adapter = system.components[component.name]
                # the initial values from parameters are the component's: a restart applies them
                self.applied = system.initialize_from_ros_parameters(component.name, "~")
                known += sorted(adapter.rosified_names(adapter.get_all_variable_names()))
                if self.applied:
                    rospy.loginfo("%s: initial values from parameters: %s", self.name,
                                  self.applied)
            warn_unknown(known)
            inputs = read_inputs(rospy.get_param("~inputs", None), system,
                                 rospy.resolve_name("~inputs"))
            outputs = read_outputs(rospy.get_param("~outputs", None), system,
                                   rospy.resolve_name("~outputs"))
            check_distinct_topics(inputs, outputs, rospy.resolve_name,
                                  (rospy.resolve_name("~inputs"), rospy.resolve_name("~outputs")))
            restarted = ("the FMU restarted there from its initial values" if self.one_fmu
                         else None)
            self.runner = SystemRunner(system, inputs, outputs, self.update_period,
                                       report=lambda m: rospy.logwarn("%s: %s", self.name, m),
                                       restarted=restarted)
            self._wire(p["free_topics"] or self.one_fmu)
        except BaseException:
            system.close()
            raise
        self.now_ns = self.kit.now_ns  # the master's tick in lockstep, else ROS time
        self.timer: rospy.Timer | None = None
        self.failure = RunFailure()
        self.subscribers: list = []
        if not self.one_fmu:
            rospy.loginfo("%s: %s: %s; inputs %s; outputs %s", self.name, description.origin,
                          ", ".join(f"{c.name} ({c.path})" for c in description.components),
                          ", ".join(rospy.resolve_name(m.topic) for m in inputs) or "none",
                          ", ".join(rospy.resolve_name(m.topic) for m in outputs) or "none")

    @staticmethod
    def _check_mode(p: dict[str, Any]) -> bool:
        """True for one FMU (``~fmu_path``), False for ``~system``; the
        combinations that mean nothing refused, named."""
        resolve = rospy.resolve_name
        if not rospy.has_param("~system"):
            for name in ("inputs", "outputs"):
                if rospy.has_param("~" + name):
                    raise FMIAdapterError(f"parameter {resolve('~' + name)} maps messages to "
                                          "the FMUs of ~system, which is not set")
            if not p["fmu_path"]:
                raise FMIAdapterError(f"parameter {resolve('~fmu_path')} is required: the FMU "
                                      f"file to run (or {resolve('~system')}: a system of FMUs)")
            if p["step_size"] > 0.0:  # 0: the FMU's own; else named as the parameter it is
                checked_step(p["step_size"], f"parameter {resolve('~step_size')} =")
            return True
        if p["fmu_path"]:
            raise FMIAdapterError(f"parameters {resolve('~fmu_path')} and {resolve('~system')} "
                                  "are both set: give one (a system of one FMU is a system too)")
        if p["step_size"] > 0.0:
            raise FMIAdapterError(f"parameter {resolve('~step_size')} is for one FMU; with "
                                  "~system the steps are the system's (its step_size and its "
                                  "components')")
        return False

    def _one_fmu(self, p: dict[str, Any]) -> SystemDescription:
        """The system of the one FMU of ``~fmu_path``: a component named as
        the node (its FMI instance name is the node's name)."""
        name = self.name.rsplit("/", 1)[-1]
        return SystemDescription(
            name=name, components=(Component(name, p["fmu_path"], p["fmu_path"],
                                              step_size=p["step_size"] or None),),
            origin=f"parameter {rospy.resolve_name('~fmu_path')}")

    def _topic(self, end: tuple[str, str]) -> str:
        """The private topic of a free input or output: ``~<variable>`` for
        one FMU (as the C++ node), ``~<component>/<variable>`` in a system."""
        variable = FMIAdapter.rosify_name(end[1])
        return f"~{variable}" if self.one_fmu else f"~{end[0]}/{variable}"

    def _wire(self, free_topics: bool) -> None:
        r = self.runner
        self.publishers = {out.mapping.key: self.kit.publisher(out.mapping.topic,
                                                               out.mapping.cls, queue_size=10)
                           for out in r.outputs}
        self.free_outputs = []
        self.free_inputs = []
        if not free_topics:
            return
        warn_left_out([(None if self.one_fmu else c, v, t) for c, v, t in r.system.left_out])
        for end in r.free_outputs:
            msg_type = std_message(r.system.variable(end))
            self.free_outputs.append((end, self.kit.publisher(self._topic(end), msg_type,
                                                              queue_size=10), msg_type))
        self.free_inputs = [(end, std_message(r.system.variable(end))) for end in r.free_inputs]

    # ------------------------------------------------------------ callbacks
    def _publish(self, key: str, msg: Any) -> None:
        self.publishers[key].publish(msg)

    def _publish_free(self) -> None:
        readers = self.runner.free_readers  # the runner's: a restart binds them anew
        for end, pub, msg_type in self.free_outputs:
            # one FMU publishes always, as the C++ node; a system's many free outputs
            # only where someone listens
            if self.one_fmu or pub.get_num_connections():
                pub.publish(msg_type(readers[end]()[0]))

    def _on_input(self, msg: Any, index: int) -> None:
        try:
            # in lockstep at its stamp when that is after the tick (it came first)
            header = getattr(msg, "header", None)
            now = self.now_ns(header.stamp) if header is not None else self.now_ns()
            warning = self.runner.on_input(index, msg, now)
        except AdapterStateError:
            return  # closed at shutdown, or the FMU has ended: the sample has nobody to go to
        if warning:
            rospy.logwarn_throttle(1.0, f"{self.name}: {warning}")

    def _on_free_input(self, msg: Any, end: tuple[str, str]) -> None:
        try:
            self.runner.system.set_input_value(end, rospy.Time(nsecs=self.now_ns()), msg.data)
        except AdapterStateError:
            return  # closed at shutdown, or the FMU has ended: the sample has nobody to go to
        except FMIAdapterError as error:
            where = "" if self.one_fmu else f"{'.'.join(end)}: "
            rospy.logwarn_throttle(1.0, f"{self.name}: {where}{error}; the last good value "
                                        "holds")

    def _start(self, start_ns: int, publish: bool = True) -> None:
        """Initialise the FMUs, publish their outputs there (unless `publish`
        is false: in lockstep once the run's nodes are connected, see
        :meth:`_publish_start`) and subscribe their inputs (a sample needs
        ROS time). The FMU's refusal names the values that came from parameters."""
        try:
            self.runner.start(start_ns, self._publish if publish else None)
        except FMUCallError as error:
            if self.one_fmu:
                source = (f"the initial values from parameters {self.applied}"
                          if self.applied else "its start values")
                raise FMIAdapterError(f"the FMU refused {source}: {error}") from error
            raise FMIAdapterError(f"the system refused its parameters: {error}") from error
        if publish:
            self._publish_free()
        for index, m in enumerate(self.runner.inputs):
            self.subscribers.append(self.kit.subscriber(m.topic, m.cls, self._on_input,
                                                        callback_args=index, queue_size=100,
                                                        tcp_nodelay=True))
        for end, msg_type in self.free_inputs:
            self.subscribers.append(self.kit.subscriber(
                self._topic(end), msg_type, self._on_free_input, callback_args=end,
                queue_size=100))

    # ------------------------------------------------------------------ run
    def run(self) -> None:
        """Step until shutdown (or the stop time, when honoured).

        Raises:
            FMIAdapterError: the FMUs refused their parameters, or (clock
                master) a step failed.
        """
        if self.clock is not None:
            self._start(self.clock.start_ns, publish=False)
            # without lockstep: held until every ~inputs topic has a publisher
            hold = self._inputs_awaited if self.wait_for_inputs > 0 and self.runner.inputs \
                else None
            self.clock.run(hold=hold, hold_for=self.wait_for_inputs,
                           started=self._publish_start)
            if self.clock.lockstep:
                rospy.spin()  # time has ended: the run ends with the launch
            return
        start = wait_for_ros_time()
        if shutting_down():
            return
        self._start(start.to_nsec())
        self.timer = rospy.Timer(rospy.Duration.from_sec(self.update_period), self._on_timer,
                                 reset=True)  # a clock set back must not end the timer thread
        self.failure.spin()

    def _publish_start(self) -> None:
        """The outputs at the start, once the clock's subscribers are there
        (in lockstep a message nobody could receive would never be handled)."""
        with self.kit.lock:
            self.runner.publish_all(self._publish)
            self._publish_free()

    def _inputs_awaited(self) -> str | None:
        """What the clock still waits for: the input topics without a publisher."""
        missing = [s.resolved_name for s in self.subscribers[:len(self.runner.inputs)]
                   if s.get_num_connections() == 0]
        return "publisher on " + ", ".join(missing) if missing else None

    def _on_timer(self, event: Any) -> None:
        timer_tick(self._tick, self.timer, self.what, self.failure)

    def _tick(self) -> bool:
        try:
            self.runner.advance(self.now_ns(), self._publish)  # a clock set back: restart, then on
        except SimulationTerminated:
            self._publish_ended()
            raise  # timer_tick says so and stops the timer
        self._publish_free()
        return self.runner.system.reached_stop_time

    def _advance_to(self, t: float) -> bool:
        """The clock's step: to simulated time `t`; False at the end."""
        with self.kit.lock:  # no input callback in between
            return self._advance_locked(t)

    def _advance_locked(self, t: float) -> bool:
        try:
            if not self.runner.advance(int(round(t * 1e9)), self._publish,
                                       keep_going=lambda: not shutting_down()):
                return False
            self._publish_free()
        except SimulationTerminated as ended:
            if self.failure.ended is None:
                self._publish_ended()
                self.failure.simulation_ended(ended, None, TIME_ENDS)
            return ended_with_period(ended, int(round(t * 1e9)))
        except AdapterStateError:
            return False
        if self.runner.system.reached_stop_time:
            rospy.loginfo("%s: %s reached its stop time", self.name, self.what)
            return False
        return True

    def _publish_ended(self) -> None:
        """Every output where an FMU ended the simulation: the last ones."""
        self.runner.publish_all(self._publish)
        self._publish_free()

    def close(self) -> None:
        """Stop the timer and free the FMUs (after a tick in progress)."""
        stop_timer(self.timer, self.update_period)
        self.runner.close()


def warn_left_out(left_out: list[tuple[str | None, str, str]]) -> None:
    """One warning naming the inputs and outputs of a type the adapter does
    not map, (component or None, variable, FMI type): they have no topic."""
    if left_out:
        names = ", ".join(f"{c + '.' if c else ''}{v} ({t})" for c, v, t in left_out)
        rospy.logwarn("%s: %s: no topic for these variables (the adapter maps numbers and "
                      "Booleans; String, Binary and Clock it leaves out)", rospy.get_name(), names)


#: What a node whose FMU ended the simulation does from then on (the log line's end).
PUBLISHES_NOTHING_NEW = ("the node publishes nothing new (its outputs at that time were the "
                         "last) and stays up")
#: ... and as clock master.
TIME_ENDS = ("time ends with the last period it completed, as at a stop time (its outputs at "
             "that time were the last)")


def ended_with_period(ended: SimulationTerminated, period_end_ns: int) -> bool:
    """A clock master's answer for the period to `period_end_ns` in which
    (or before which) its FMU ended: True (its /clock goes out) only when
    the FMU completed it, ending right at its end; then time ends."""
    return ended.ros_time_ns is not None and ended.ros_time_ns >= period_end_ns


class RunFailure:
    """The error that ends a node's run from its stepping timer: an FMU that
    failed a step or a set of its inputs is in its error state (FMI: it may
    only be reset or freed), so another tick would fail again, every second,
    forever. The first such error shuts the node down; :meth:`spin` raises it
    in the main thread, where run_node reports it once (FATAL, exit status 1).
    """

    def __init__(self) -> None:
        self.error: FMIAdapterError | None = None
        self.ended: SimulationTerminated | None = None

    def end(self, error: FMIAdapterError, timer: rospy.Timer | None) -> None:
        """Keep the first `error`, stop `timer` and shut the node down."""
        if self.error is None:
            self.error = error
            if timer is not None:
                timer.shutdown()
            rospy.signal_shutdown("an FMU in its error state")

    def simulation_ended(self, ended: SimulationTerminated, timer: rospy.Timer | None,
                         after: str = PUBLISHES_NOTHING_NEW) -> None:
        """The FMU (a system's component) asked to end the simulation: say so
        once (one warning naming the FMU and the time, then `after`: what the
        node does now) and stop `timer`. No failure: the node stays up."""
        if self.ended is None:
            self.ended = ended
            if timer is not None:
                timer.shutdown()
            rospy.logwarn("%s: %s; %s", rospy.get_name(), ended, after)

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
    topics closed); an FMU's failure ends the node (`failure`); an FMU that
    ends the simulation stops the timer, said once (`failure`); at the stop
    time the node shuts down."""
    try:
        stop = tick()
    except SimulationTerminated as ended:  # (an AdapterStateError: first)
        failure.simulation_ended(ended, timer)
        return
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


def main() -> int:
    """The node's entry point; returns the exit status."""
    return run_node("fmi_adapter_node", FMIAdapterNode, lambda node: node.run(),
                    errors=(FMIAdapterError, LockstepError),
                    close=lambda node: node.close())
