"""fmi_adapter_node with ``~system``: several FMUs in one node.

``~system`` holds an SSP System Structure Description (the path of an
``.ssd`` or ``.ssp`` file), the path of a YAML file of the same content, or
that content itself as rosparam YAML (fmi_adapter.system_description). All
its FMUs step in lockstep on the node's ROS clock with the connections
between them (fmi_adapter.system: the order and the algebraic-loop rule).

``~inputs`` and ``~outputs`` map ROS messages of any installed type to FMU
variables field by field (fmi_adapter.messages); outputs with a ``rate`` are
published at their due times, stamped with the FMU time. Every input that
neither a connection nor ``~inputs`` drives, and every output that feeds no
connection and no ``~outputs`` topic, is a topic of its own,
``~<component>/<variable>`` (the std_msgs type of its width, as for one FMU:
fmi_adapter.messages.std_message; ``~free_topics``: false leaves them out).
String, Binary and Clock variables have no topic (one warning names them)
and are refused, naming the component, the variable and the type, where a
connection, a mapping or a parameter uses them. A component that fails a
step or a set of its inputs ends the node once (FATAL, exit status 1).

The node's other parameters are those of the one-FMU node (``~update_period``,
``~interpolate_input``, ``~interface``, ``~honour_stop_time``,
``~clock_master``, ``~real_time_factor``), plus ``~wait_for_inputs``: as clock
master, hold time at its start until every ``~inputs`` topic has a publisher
(at most that many seconds of wall time), so that no command is missed.
Start-up errors are one FATAL line naming the parameter, topic, field,
component or variable. When ROS time is set back by more than
``CLOCK_RESET_NS`` (not as clock master: then the node owns time), every FMU
of the system restarts at the new time with its parameters, with a warning,
as the one-FMU node's FMU does. The logic is fmi_adapter.system_runner's: this module
reads parameters and wires topics, timers and the clock.
"""
from __future__ import annotations

from typing import Any

import rospy

from node_kit.lockstep_ros import FreeRunning, LockstepClock
from node_kit.params import Param
from node_kit.ros_time import shutting_down, wait_for_ros_time

from .errors import AdapterStateError, FMIAdapterError, FMUCallError
from .messages import check_distinct_topics, read_inputs, read_outputs, std_message
from .node import RunFailure, stop_timer, timer_tick, warn_left_out
from .system import FMISystem
from .system_description import read_system
from .system_runner import SystemRunner

SYSTEM_PARAMS = (
    Param("wait_for_inputs", 30.0, float, "s", 0.0, 3600.0,
          doc="with clock_master: hold time until each ~inputs topic has a publisher"),
    Param("free_topics", True, bool,
          doc="a topic for each input and output that no connection or mapping takes"),
)


class FMISystemNode:
    """The ROS shell around a SystemRunner.

    Args:
        p: the node's checked parameters (fmi_adapter.node.PARAMS and SYSTEM_PARAMS).

    Raises:
        SystemDescriptionError, MessageMappingError, FMIAdapterError: at start,
            for run_node to report in one line.
    """

    def __init__(self, p: dict[str, Any]):
        self.name = rospy.get_name()
        self.update_period = p["update_period"]
        self.clock_master = p["clock_master"]
        self.real_time_factor = p["real_time_factor"]
        self.wait_for_inputs = p["wait_for_inputs"]
        # as clock master its topics are the master's part of a lockstep run
        self.clock = LockstepClock(self._advance_to, self.update_period, self.real_time_factor,
                                   name=self.name) if self.clock_master else None
        self.kit = self.clock.kit if self.clock is not None else FreeRunning()
        description = read_system(rospy.get_param("~system"), rospy.resolve_name("~system"))
        system = FMISystem(description, p["interpolate_input"], interface=p["interface"] or None,
                           honour_stop_time=p["honour_stop_time"],
                           instance_prefix=self.name.rstrip("/") + "/")
        try:
            inputs = read_inputs(rospy.get_param("~inputs", None), system,
                                 rospy.resolve_name("~inputs"))
            outputs = read_outputs(rospy.get_param("~outputs", None), system,
                                   rospy.resolve_name("~outputs"))
            check_distinct_topics(inputs, outputs, rospy.resolve_name,
                                  (rospy.resolve_name("~inputs"), rospy.resolve_name("~outputs")))
            self.runner = SystemRunner(system, inputs, outputs, self.update_period,
                                       report=lambda m: rospy.logwarn("%s: %s", self.name, m))
            self._wire(p["free_topics"])
        except BaseException:
            system.close()
            raise
        self.now_ns = self.kit.now_ns  # the master's tick in lockstep, else ROS time
        self.timer: rospy.Timer | None = None
        self.failure = RunFailure()
        self.subscribers: list = []
        rospy.loginfo("%s: %s: %s; inputs %s; outputs %s", self.name, description.origin,
                      ", ".join(f"{c.name} ({c.path})" for c in description.components),
                      ", ".join(rospy.resolve_name(m.topic) for m in inputs) or "none",
                      ", ".join(rospy.resolve_name(m.topic) for m in outputs) or "none")

    def _wire(self, free_topics: bool) -> None:
        r = self.runner
        self.publishers = {out.mapping.key: self.kit.publisher(out.mapping.topic,
                                                               out.mapping.cls, queue_size=10)
                           for out in r.outputs}
        self.free_outputs = []
        self.free_inputs = []
        if not free_topics:
            return
        warn_left_out(list(r.system.left_out))
        for component, variable in r.free_outputs:
            msg_type = std_message(r.system.variable((component, variable)))
            pub = self.kit.publisher(f"~{component}/{_rosify(variable)}", msg_type,
                                     queue_size=10)
            self.free_outputs.append(((component, variable), pub, msg_type))
        self.free_inputs = [(end, std_message(r.system.variable(end))) for end in r.free_inputs]

    # ------------------------------------------------------------ callbacks
    def _publish(self, key: str, msg: Any) -> None:
        self.publishers[key].publish(msg)

    def _publish_free(self) -> None:
        readers = self.runner.free_readers  # the runner's: a restart binds them anew
        for end, pub, msg_type in self.free_outputs:
            if pub.get_num_connections():
                pub.publish(msg_type(readers[end]()[0]))

    def _on_input(self, msg: Any, index: int) -> None:
        try:
            # in lockstep at its stamp when that is after the tick (it came first)
            header = getattr(msg, "header", None)
            now = self.now_ns(header.stamp) if header is not None else self.now_ns()
            warning = self.runner.on_input(index, msg, now)
        except AdapterStateError:
            return  # closed at shutdown
        if warning:
            rospy.logwarn_throttle(1.0, f"{self.name}: {warning}")

    def _on_free_input(self, msg: Any, end: tuple[str, str]) -> None:
        try:
            self.runner.system.set_input_value(end, rospy.Time(nsecs=self.now_ns()), msg.data)
        except AdapterStateError:
            return
        except FMIAdapterError as error:
            rospy.logwarn_throttle(1.0, f"{self.name}: {'.'.join(end)}: {error}; the last good "
                                        "value holds")

    def _start(self, start_ns: int, publish: bool = True) -> None:
        """Initialise the system, publish its outputs there (unless `publish`
        is false: in lockstep once the run's nodes are connected, see
        :meth:`_publish_start`) and subscribe its inputs."""
        try:
            self.runner.start(start_ns, self._publish if publish else None)
        except FMUCallError as error:
            raise FMIAdapterError(f"the system refused its parameters: {error}") from error
        if publish:
            self._publish_free()
        for index, m in enumerate(self.runner.inputs):
            self.subscribers.append(self.kit.subscriber(m.topic, m.cls, self._on_input,
                                                        callback_args=index, queue_size=100,
                                                        tcp_nodelay=True))
        for end, msg_type in self.free_inputs:
            self.subscribers.append(self.kit.subscriber(
                f"~{end[0]}/{_rosify(end[1])}", msg_type, self._on_free_input,
                callback_args=end, queue_size=100))

    # ------------------------------------------------------------------ run
    def run(self) -> None:
        """Step the system until shutdown (or its stop time, when honoured).

        Raises:
            FMIAdapterError: the system refused its parameters, or (clock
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
        timer_tick(self._tick, self.timer, "the system", self.failure)

    def _tick(self) -> bool:
        self.runner.advance(self.now_ns(), self._publish)
        self._publish_free()
        return self.runner.system.reached_stop_time

    def _advance_to(self, t: float) -> bool:
        """The clock's step: the system to simulated time `t`; False at the end."""
        with self.kit.lock:  # no input callback in between
            return self._advance_locked(t)

    def _advance_locked(self, t: float) -> bool:
        try:
            if not self.runner.advance(int(round(t * 1e9)), self._publish,
                                       keep_going=lambda: not shutting_down()):
                return False
            self._publish_free()
        except AdapterStateError:
            return False
        if self.runner.system.reached_stop_time:
            rospy.loginfo("%s: the system reached its stop time", self.name)
            return False
        return True

    def close(self) -> None:
        """Stop the timer and free the FMUs (after a tick in progress)."""
        stop_timer(self.timer, self.update_period)
        self.runner.close()


def _rosify(name: str) -> str:
    from .adapter import FMIAdapter
    return FMIAdapter.rosify_name(name)
