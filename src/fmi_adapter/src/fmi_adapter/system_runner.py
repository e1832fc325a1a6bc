"""What fmi_adapter_node does with ``~system``, without ROS: an FMISystem
between messages in and messages out, driven by plain calls with explicit
times in nanoseconds of ROS time.

* :meth:`SystemRunner.on_input` for each message of an ``~inputs`` topic:
  its fields become samples of their inputs at its arrival (or its header
  stamp).
* :meth:`SystemRunner.advance` from the node's timer (or its clock master):
  the system steps to the present, stopping at each due time of an
  ``~outputs`` topic with a rate to publish it there, stamped with the FMU
  time reached; outputs without a rate, and the topics of the unconnected
  outputs, are published once at the end of each advance.

A system that cannot keep up steps as far as one update's budget of wall
time allows (:class:`node_kit.keep_up.CatchUp`) and says so; the node's
thread never vanishes into one long call. A ROS time more than
``CLOCK_RESET_NS`` behind the system (a clock set back) restarts it there
(CatchUp's rule, as for one FMU): every FMU instantiated again and
initialised with its parameters at the new time, the connections, mappings
and topics as before, the outputs' schedule from the new start. The node
(fmi_adapter.node) only reads the parameters, wires topics and timers and
calls this.
"""
from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import rospy

from node_kit.keep_up import CHUNK_STEPS, CatchUp
from node_kit.ros_time import feed_time_ns

from .errors import FMIAdapterError, VariableUsageError
from .messages import InputMapping, MessageMappingError, OutputMapping
from .system import FMISystem

Publish = Callable[[Any, Any], None]  # publish(key, message): the node's publisher of `key`


def _unbound() -> Any:
    raise AssertionError("an output reader used before SystemRunner._bind")


@dataclass
class _Scheduled:
    """An output topic with its reader and its next due time."""

    mapping: OutputMapping
    read: Callable[[], Any]
    period_ns: int | None      # None: at every advance
    count: int = 0             # publications so far: the next is due at start + count * period


class SystemRunner:
    """An FMISystem with its message mappings and output schedule.

    Args:
        system: the system (not yet initialised).
        inputs, outputs: the message mappings (fmi_adapter.messages).
        budget: wall seconds one advance may step for (the node's update period).
        report: called with a message when the system lags behind real time.
        clock: the wall clock (tests inject their own).
        restarted: how a restart's warning ends (default: every FMU of the
            system, named, restarted from its parameters).

    Raises:
        MessageMappingError: an output rate faster than the system steps.
    """

    def __init__(self, system: FMISystem, inputs: list[InputMapping],
                 outputs: list[OutputMapping], budget: float,
                 report: Callable[[str], None] | None = None,
                 clock: Callable[[], float] = time.monotonic, restarted: str | None = None):
        self.system = system
        self.inputs = inputs
        base = system.get_step_size().to_nsec()
        for m in outputs:
            if m.rate is not None and round(1e9 / m.rate) < base:
                raise MessageMappingError(
                    f"{m.key}: rate {m.rate:g} Hz is faster than the system steps (every "
                    f"{base * 1e-9:g} s, at most {1e9 / base:g} Hz)")
        self.outputs = [_Scheduled(m, _unbound, round(1e9 / m.rate) if m.rate else None)
                        for m in outputs]
        mapped_in = {v for m in inputs for v in m.variables}
        mapped_out = {v for m in outputs for v in m.variables}
        #: the inputs and outputs that neither a connection nor a mapping takes: topics of their own
        self.free_inputs = [v for v in system.free_inputs if v not in mapped_in]
        self.free_outputs = [v for v in system.free_outputs if v not in mapped_out]
        self._bind()
        names = ", ".join(c.name for c in system.description.components)
        self.catch_up = CatchUp(system, budget, report=report, clock=clock,
                                restart=self._restart,
                                restarted=restarted or f"every FMU of the system ({names}) "
                                                       "restarted there from its parameters")
        self.start_ns = 0

    def _bind(self) -> None:
        """The setters and readers of the mappings, and the readers of the
        free outputs (:attr:`free_readers`), on the current system."""
        system = self.system
        self._setters: list[Any] = [system.input_setter(*i.variables) if i.real_only()
                                    else None for i in self.inputs]
        for out in self.outputs:
            out.read = system.output_reader(*out.mapping.variables)
        #: a reader of each free output, (component, variable) -> read(): (value,)
        self.free_readers = {end: system.output_reader(end) for end in self.free_outputs}

    # ---------------------------------------------------------------- start
    def start(self, start_ns: int, publish: Publish | None) -> None:
        """Initialise the system at ROS time `start_ns` and publish every
        output there (None: later, with :meth:`publish_all`).

        Raises:
            FMUCallError: a component refused its parameters (named).
        """
        self._initialise(start_ns)
        if publish is not None:
            self.publish_all(publish)

    def publish_all(self, publish: Publish) -> None:
        """Publish every output topic now (the start's)."""
        for out in self.outputs:
            self._publish(out, publish)

    def _initialise(self, start_ns: int) -> None:
        self.system.exit_initialization_mode(rospy.Time(nsecs=start_ns))
        self.start_ns = start_ns
        for out in self.outputs:
            out.count = 0  # the schedule runs from the start

    def _restart(self, now_ns: int) -> FMISystem:
        """A clock set back (CatchUp's call): a fresh system started at
        `now_ns`, bound to the mappings; the old one freed. Its outputs at
        the new start are published by the advance that restarted it (they
        are due there). Samples taken before belong to the old time and go
        with the old system."""
        old = self.system
        try:
            fresh = old.fresh()
        except FMIAdapterError as error:
            # an FMU file deleted or rebuilt meanwhile: the old system stays,
            # and the next tick tries again (a file put back restarts it)
            raise FMIAdapterError(
                f"ROS time jumped back from {old.time_ns() / 1e9:.3f} s to {now_ns / 1e9:.3f} s "
                f"and the system cannot restart: {error}; it publishes nothing and tries again "
                "at each update") from error
        self.system = fresh  # the callbacks' samples go to it from here on
        old.close()
        self._bind()
        self._initialise(now_ns)
        return self.system

    def _publish(self, out: _Scheduled, publish: Publish) -> None:
        publish(out.mapping.key, out.mapping.fill(out.read(), self.system.time_ns()))
        out.count += 1

    # --------------------------------------------------------------- inputs
    def on_input(self, index: int, msg: Any, now_ns: int) -> str | None:
        """A message of input mapping `index` arriving at ROS time `now_ns`.

        Returns:
            None, or the warning to give (a value its input cannot take: the
            last good value holds).
        """
        m = self.inputs[index]
        stamp = msg.header.stamp.to_nsec() if m.use_header_stamp else 0
        at_ns, warning = feed_time_ns(m.topic, stamp, now_ns)
        at = rospy.Time(nsecs=at_ns)
        values = m.values(msg)
        try:
            setter = self._setters[index]
            if setter is not None:
                setter(at, *values)
            else:
                for variable, value in zip(m.variables, values, strict=True):
                    self.system.set_input_value(variable, at, value)
        except VariableUsageError as error:
            return f"{m.topic}: {error}; the last good value holds"
        return warning

    # ------------------------------------------------------------- stepping
    def _next_due(self) -> int | None:
        dues = [self.start_ns + out.count * out.period_ns for out in self.outputs
                if out.period_ns is not None]
        return min(dues) if dues else None

    def advance(self, now_ns: int, publish: Publish,
                keep_going: Callable[[], bool] | None = None) -> bool:
        """Step to ROS time `now_ns`, publishing each rated output at its due times.

        Args:
            now_ns: where to step to.
            publish: ``publish(key, message)``.
            keep_going: None to step within one update's wall-time budget
                (real time: a lagging system catches up at the next call);
                else step until `now_ns` is reached while it returns True
                (clock master: the clock waits for the system).

        Returns:
            True when `now_ns` was reached.
        """
        base = self.system.get_step_size().to_nsec()
        reached = True
        while True:
            due = self._next_due()
            target = now_ns if due is None or due > now_ns else due
            if not self._step_to(target, keep_going):
                reached = False
                break
            system = self.system  # a fresh one when the step restarted it (a clock set back)
            t = system.time_ns()
            published = False
            for out in self.outputs:
                if out.period_ns is None:
                    continue
                out_due = self.start_ns + out.count * out.period_ns
                # due: reached, or no whole step is left before it
                if out_due <= t or out_due < t + base:
                    self._publish(out, publish)
                    published = True
            if target == now_ns and not published:
                break
            if system.reached_stop_time:
                break
        for out in self.outputs:
            if out.period_ns is None:
                self._publish(out, publish)
        return reached

    def _step_to(self, target_ns: int, keep_going: Callable[[], bool] | None) -> bool:
        target = rospy.Time(nsecs=target_ns)
        if keep_going is None:
            return self.catch_up.advance(target)
        while not self.system.do_steps_until(target, max_steps=CHUNK_STEPS):
            if not keep_going():
                return False
        return True

    def close(self) -> None:
        """Free the FMUs."""
        self.system.close()
