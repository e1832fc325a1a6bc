"""FMISystem: several FMUs in lockstep on one clock, with connections.

The master of a :class:`~fmi_adapter.system_description.SystemDescription`:
one :class:`~fmi_adapter.adapter.FMIAdapter` per component, all started at
the same ROS time, stepped on one grid, with each connection's value moved
from its output to its input between the steps. Times are ROS times (a
rospy.Time or Duration, or seconds) as for FMIAdapter, so that a node drives
a system the way it drives one FMU (``do_steps_until``, ``input_setter``,
``output_reader``; :class:`node_kit.keep_up.CatchUp` takes either).

**Step sizes.** The master steps by the system's ``step_size``, or else by
the smallest of the components' steps (a component's own ``step_size``,
else the system's, else its FMU's default experiment step). Each
component's step must be a whole multiple of the master's: a component of
10 ms in a 1 ms system steps at every tenth communication point, and its
outputs hold in between.

**Order at a communication point t.** (1) Every component due at t (its grid
has a point at t) whose outputs feed a connection takes its inputs' samples
(topics) at t. (2) The connections move their values in the order of the
direct-feedthrough graph: an output is read only after every connected input
it depends on directly (the FMU's ModelStructure; no dependency list means
all inputs) has been set for t. A chain of FMUs with feedthrough so passes a
command through all of them within the same step, as the single MiL loop of
as_sim does (filter output at t into the plant at t). (3) Every component due
at t steps from t by its step, its samples taken at t. After the last step
of a ``do_steps_until``, (1) and (2) run once more at the time reached, so
that outputs with feedthrough show the inputs of that time.

**Algebraic loops.** A cycle of connections in which every FMU feeds the
connected input through to the connected output directly has no order and
no solution without iteration: it is refused at construction, naming the
cycle. A cycle that passes through an output without direct feedthrough (a
plant whose outputs come from its state) is no loop: that output is read
first.

**Errors at construction** name what is wrong: an unknown component or
variable in a connection or a parameter (with the close names), a
connection from an input or into an output (an output connected to an
output), a type mismatch, an input connected twice, a step that is not a
multiple of the master's. Plain Python: tested without a master.
"""
from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import Any

import rospy

from .adapter import DEFAULT_MAX_STEPS, FMIAdapter
from .errors import (
    AdapterStateError,
    FMIAdapterError,
    FMUCallError,
    SimulationTerminated,
    StopTimeReached,
    UnknownVariableError,
    VariableUsageError,
    close_names,
)
from .fmu_instance import BOOLEAN, INTEGER, REAL
from .master import lockstep
from .system_description import Component, SystemDescription, SystemDescriptionError
from .timebase import TimeLike, checked_step, nsec
from .variables import Variable, carries

__all__ = ["FMISystem", "SystemDescriptionError", "qualified"]

KIND_WORD = {REAL: "Real", INTEGER: "Integer", BOOLEAN: "Boolean"}  # SSP's names of the kinds
MAX_PATTERN = 100_000  # communication points before the pattern of due components repeats


def qualified(name: str | tuple[str, str]) -> tuple[str, str]:
    """("component", "variable") of "component.variable" or of such a pair.

    Raises:
        SystemDescriptionError: neither.
    """
    if isinstance(name, tuple) and len(name) == 2:
        return name
    if isinstance(name, str) and "." in name:
        component, _, variable = name.partition(".")
        if component and variable:
            return component, variable
    raise SystemDescriptionError(f"{name!r} is not <component>.<variable>")


def _named(component: str, named: bool) -> str:
    """How an FMU error's message names its component: by name (a system of
    components), or not at all (one FMU run as a node: its messages are the
    FMU's, as the C++ adapter's are)."""
    return f"component {component!r}: " if named else ""


@dataclass
class _Member:
    """One component while the system runs."""

    name: str
    adapter: FMIAdapter
    ratio: int          # its step in master steps
    inputs: list[str]
    outputs: list[str]
    parameters: list[str]


class FMISystem:
    """The FMUs of `description`, connected, stepped in lockstep.

    Args:
        description: the system (fmi_adapter.system_description).
        interpolate_input: for the sampled (unconnected) inputs, as FMIAdapter's.
        tmp_path: where the FMUs are unpacked.
        interface: as FMIAdapter's, for every component.
        honour_stop_time: stop at the first component's stop time.
        instance_prefix: put before each component's name as its FMI instance name.
        name_components: whether an FMU's errors name their component (False
            for one FMU run as a node: fmi_adapter_node with ~fmu_path).

    Raises:
        SystemDescriptionError: a connection, connector, parameter or step
            size that does not fit the FMUs (module docstring), or an
            algebraic loop.
        FMIAdapterError: an FMU that cannot be loaded (the message names the
            component).
    """

    def __init__(self, description: SystemDescription, interpolate_input: bool = True,
                 tmp_path: str | None = None, *, interface: str | None = None,
                 honour_stop_time: bool = False, instance_prefix: str = "",
                 name_components: bool = True):
        self.description = description
        self._options = (interpolate_input, tmp_path, interface, honour_stop_time,
                         instance_prefix, name_components)  # for fresh()
        self._named = name_components
        self._lock = threading.Lock()
        self._closed = False
        self._members: dict[str, _Member] = {}
        self.reached_stop_time = False
        #: a component's FMU asked to end the simulation: the system steps no more
        self.terminated: SimulationTerminated | None = None
        try:
            for c in description.components:
                self._members[c.name] = self._load(c, description, interpolate_input, tmp_path,
                                                   interface, honour_stop_time, instance_prefix,
                                                   name_components)
            self._base_ns = self._master_step_ns()
            self._check_connections()
            self._check_connectors()
            for c in description.components:
                self._check_declared(c)
                self._apply_parameters(c)
            self._transfers = self._transfer_order()
        except BaseException:
            self.close()
            raise
        connected = {conn.target for conn in description.connections}
        sources = {conn.source for conn in description.connections}
        #: the inputs and outputs of a type the adapter does not map (String,
        #: Binary, Clock), (component, variable, type): no topic, no reader
        self.left_out = [(m.name, v, m.adapter.get_variable(v).type_name)
                         for m in self._members.values() for v in m.inputs + m.outputs
                         if m.adapter.get_variable(v).vtype is None]
        unmapped = {(c, v) for c, v, _ in self.left_out}
        #: the inputs no connection drives, (component, variable): topics in a node
        self.free_inputs = [(m.name, v) for m in self._members.values() for v in m.inputs
                            if (m.name, v) not in connected and (m.name, v) not in unmapped]
        #: the outputs that feed no connection, (component, variable)
        self.free_outputs = [(m.name, v) for m in self._members.values() for v in m.outputs
                             if (m.name, v) not in sources and (m.name, v) not in unmapped]
        self._started = False
        self._ticks = 0
        self._start_ns = 0
        self._locksteps: dict[str, Any] = {}
        self._calls: dict[int, list[Callable[[], Any]]] = {}
        self._settle: dict[int, list[Callable[[], Any]]] = {}
        self._pattern = 1

    # ---------------------------------------------------------- construction
    @staticmethod
    def _load(c: Component, d: SystemDescription, interpolate_input: bool,
              tmp_path: str | None, interface: str | None, honour_stop_time: bool,
              prefix: str, named: bool) -> _Member:
        step = c.step_size if c.step_size is not None else d.step_size
        try:
            adapter = FMIAdapter(c.path, step, interpolate_input, tmp_path, interface=interface,
                                 honour_stop_time=honour_stop_time, instance_name=prefix + c.name)
        except FMUCallError as error:
            raise FMUCallError(f"{_named(c.name, named)}{error.function}", error.status,
                               error.fmu_messages, c.path) from error
        except FMIAdapterError as error:
            raise type(error)(f"{d.origin}: {_named(c.name, named)}{error}") from error
        try:
            return _Member(c.name, adapter, 1, adapter.get_input_variable_names(),
                           adapter.get_output_variable_names(), adapter.get_parameter_names())
        except BaseException:
            adapter.close()
            raise

    def _master_step_ns(self) -> int:
        d = self.description
        steps = {name: round(m.adapter.get_step_size().to_sec() * 1e9)
                 for name, m in self._members.items()}
        if d.step_size is not None:
            checked_step(d.step_size, f"{d.origin}: the system's step_size")
            base = round(d.step_size * 1e9)
        else:
            base = min(steps.values())
        for name, ns in steps.items():
            if ns % base:
                raise SystemDescriptionError(
                    f"{d.origin}: component {name!r} steps by {ns * 1e-9:g} s, which is not a "
                    f"whole multiple of the master step {base * 1e-9:g} s")
            self._members[name].ratio = ns // base
        return base

    def _member(self, name: str, where: str) -> _Member:
        member = self._members.get(name)
        if member is None:
            hint = close_names(name, self._members)
            raise SystemDescriptionError(f"{where}: no component {name!r}{hint} (the components "
                                         f"are {', '.join(self._members)})")
        return member

    def _variable(self, end: tuple[str, str], role: str, where: str) -> Variable:
        """The variable `end`, which must be an input or an output as `role` says."""
        member = self._member(end[0], where)
        a, (component, variable) = member.adapter, end
        wanted = member.outputs if role == "output" else member.inputs
        if variable not in a.get_all_variable_names():
            hint = close_names(variable, wanted)
            raise SystemDescriptionError(
                f"{where}: component {component!r} ({a.fmu_path}) has no variable "
                f"{variable!r}{hint} (its {role}s: {', '.join(wanted) or 'none'})")
        if variable not in wanted:
            causality = next(v.causality for v in a.model_description.modelVariables
                             if v.name == variable)
            if role == "input" and causality == "output":
                raise SystemDescriptionError(
                    f"{where}: {component}.{variable} is an output: an output connected to an "
                    "output; a connection goes from an output to an input")
            raise SystemDescriptionError(f"{where}: {component}.{variable} is not an {role} "
                                         f"(its causality is {causality})")
        return a.get_variable(variable)

    def _check_connections(self) -> None:
        for conn in self.description.connections:
            where = f"{self.description.origin}: connection {conn}"
            source = self._variable(conn.source, "output", where)
            target = self._variable(conn.target, "input", where)
            problem = carries(source, target, ('.'.join(conn.source), '.'.join(conn.target)))
            if problem:
                raise SystemDescriptionError(f"{where}: {problem}")

    def _check_connectors(self) -> None:
        for connector in self.description.connectors:
            where = f"{self.description.origin}: system connector {connector.name!r}"
            member = self._member(connector.component, where)
            names = member.inputs + member.outputs + member.parameters
            if connector.variable not in names:
                hint = close_names(connector.variable, names)
                raise SystemDescriptionError(
                    f"{where}: component {connector.component!r} has no input, output or "
                    f"parameter {connector.variable!r}{hint}")
            causality = ("input" if connector.variable in member.inputs else
                         "output" if connector.variable in member.outputs else "parameter")
            if connector.kind is not None and connector.kind != causality:
                raise SystemDescriptionError(
                    f"{where} is declared {connector.kind} but "
                    f"{connector.component}.{connector.variable} is an {causality}")

    def _check_declared(self, c: Component) -> None:
        """An SSD's connectors of component `c` against its FMU: the
        variable, its causality and its type (a declaration that lies about
        them ran as if it were right)."""
        member = self._members[c.name]
        md = member.adapter.model_description
        causalities = {v.name: v.causality for v in md.modelVariables}
        for name, kind, type_name in c.declared:
            where = f"{self.description.origin}: component {c.name!r} connector {name!r}"
            if name not in causalities:
                hint = close_names(name, causalities)
                raise SystemDescriptionError(f"{where}: {member.adapter.fmu_path} has no "
                                             f"variable {name!r}{hint}")
            causality = causalities[name]
            if kind in ("input", "output", "parameter") and kind != causality:
                raise SystemDescriptionError(f"{where} is declared {kind} but {c.name}.{name} "
                                             f"is an {causality}")
            kind_of = member.adapter.get_variable_kind(name)
            actual = KIND_WORD[kind_of] if kind_of is not None else "unmapped"
            if type_name in ("Real", "Integer", "Boolean") and type_name != actual:
                raise SystemDescriptionError(f"{where} is declared {type_name} but "
                                             f"{c.name}.{name} is {actual}")

    def _apply_parameters(self, c: Component) -> None:
        member = self._members[c.name]
        for name, value in c.parameters.items():
            where = f"{self.description.origin}: component {c.name!r} parameter {name!r}"
            try:
                # a YAML form's value as a ROS parameter's: `1e6` is a number
                value = member.adapter.get_variable(name).parameter_value(value)
                member.adapter.set_initial_value(name, value)
            except UnknownVariableError:
                hint = close_names(name, member.parameters)
                raise SystemDescriptionError(f"{where}: {member.adapter.fmu_path} has no such "
                                             f"variable{hint}") from None
            except VariableUsageError as error:
                raise SystemDescriptionError(f"{where}: {error}") from None

    def _feedthrough(self, member: _Member) -> dict[str, set[str]]:
        """{output: the inputs it depends on directly}, from the ModelStructure."""
        md = member.adapter.model_description
        deps: dict[str, set[str]] = {name: set(member.inputs) for name in member.outputs}
        for unknown in md.outputs:
            if unknown.dependencies is not None:
                deps[unknown.variable.name] = {v.name for v in unknown.dependencies
                                               if v.causality == "input"}
        return deps

    def _transfer_order(self) -> list:
        """The connections in an order in which each output is read after
        every connected input it feeds through from (Kahn's algorithm)."""
        conns = list(self.description.connections)
        by_target = {conn.target: conn for conn in conns}
        feeds = {name: self._feedthrough(m) for name, m in self._members.items()}
        # an output waits for the connected inputs it depends on
        waits = {conn.source: {(conn.source[0], i) for i in
                               feeds[conn.source[0]].get(conn.source[1], set())
                               if (conn.source[0], i) in by_target} for conn in conns}
        order: list = []
        done_inputs: set[tuple[str, str]] = set()
        pending = list(conns)
        while pending:
            ready = [c for c in pending if not waits[c.source] - done_inputs]
            if not ready:
                raise SystemDescriptionError(self._loop_message(pending, waits, by_target,
                                                                done_inputs))
            for conn in ready:
                order.append(conn)
                done_inputs.add(conn.target)
                pending.remove(conn)
        return order

    def _loop_message(self, pending: list, waits: dict, by_target: dict,
                      done: set[tuple[str, str]]) -> str:
        # Each pending output waits for a connected input not yet set, which
        # another pending connection feeds: follow that round to the cycle.
        def blocker(output: tuple[str, str]) -> tuple[str, str]:
            return sorted(waits[output] - done)[0]

        path = [pending[0].source]
        while True:
            nxt = by_target[blocker(path[-1])].source
            if nxt in path:
                cycle = path[path.index(nxt):] + [nxt]
                break
            path.append(nxt)
        links = [str(by_target[blocker(a)]) for a in cycle[:-1]]
        return (f"{self.description.origin}: algebraic loop: {'; '.join(reversed(links))}: "
                "each of these outputs depends directly on the connected input before it (the "
                "FMUs' ModelStructure), so no order computes them; break the loop with an FMU "
                "whose output does not feed through (a delay, a state)")

    # ------------------------------------------------------------ description
    @property
    def components(self) -> dict[str, FMIAdapter]:
        """The FMIAdapter of each component, by name (for reading; the system steps them)."""
        return {name: m.adapter for name, m in self._members.items()}

    @property
    def closed(self) -> bool:
        """Whether close() has been called."""
        return self._closed

    def adapter_of(self, name: str | tuple[str, str]) -> tuple[FMIAdapter, str]:
        """The adapter and variable of "component.variable".

        Raises:
            SystemDescriptionError: not a component's variable (with close names).
        """
        component, variable = qualified(name)
        member = self._member(component, f"{self.description.origin}")
        if variable not in member.adapter.get_all_variable_names():
            names = member.adapter.get_all_variable_names()
            hint = close_names(variable, names)
            raise SystemDescriptionError(f"component {component!r} ({member.adapter.fmu_path}) "
                                         f"has no variable {variable!r}{hint}")
        return member.adapter, variable

    def get_step_size(self) -> rospy.Duration:
        """The master step."""
        return rospy.Duration(nsecs=self._base_ns)

    def initialize_from_ros_parameters(self, name: str, namespace: str = "~") -> dict[str, object]:
        """FMIAdapter.initialize_from_ros_parameters for component `name`;
        the values become the component's parameters, so that a
        :meth:`fresh` system (a restart) starts from them too.

        Returns:
            The values set, by variable name.

        Raises:
            VariableUsageError: a parameter whose value cannot set its variable.
        """
        applied = self._member(name, "initialize_from_ros_parameters").adapter \
            .initialize_from_ros_parameters(namespace)
        self.description = replace(self.description, components=tuple(
            replace(c, parameters={**c.parameters, **applied}) if c.name == name
            else c for c in self.description.components))
        return applied

    def fresh(self) -> FMISystem:
        """A new system of the same description and options: every FMU
        instantiated again with its parameters, in initialisation mode (a
        restart; this one stays as it is, for the caller to close).

        Raises:
            as the constructor (an FMU that can no longer be loaded).
        """
        interpolate_input, tmp_path, interface, honour_stop_time, prefix, named = self._options
        return FMISystem(self.description, interpolate_input, tmp_path, interface=interface,
                         honour_stop_time=honour_stop_time, instance_prefix=prefix,
                         name_components=named)

    # ---------------------------------------------------------------- start
    def exit_initialization_mode(self, ros_time: TimeLike) -> None:
        """Start every component at ROS `ros_time` and settle the connections there.

        Raises:
            FMUCallError: a component refused its parameters (named).
            AdapterStateError: started already.
        """
        with self._lock:
            self._require_open("exit_initialization_mode")
            if self._started:
                raise AdapterStateError("exit_initialization_mode called twice on the system")
            for name, m in self._members.items():
                try:
                    m.adapter.exit_initialization_mode(ros_time)
                except FMUCallError as error:
                    raise FMUCallError(f"{_named(name, self._named)}{error.function}",
                                       error.status, error.fmu_messages,
                                       m.adapter.fmu_path) from error
            self._start_ns = nsec(ros_time)
            self._build_calls()
            self._started = True
            with self._holding("exit_initialization_mode"):
                for call in self._settle_calls(0):
                    call()

    def _build_calls(self) -> None:
        """The per-step calls: each component's Lockstep, and one move per
        run of connections between the same two components (one FMI get and
        one set for all of them)."""
        self._locksteps = {name: lockstep(m.adapter) for name, m in self._members.items()}
        groups: list[tuple[str, str, list]] = []
        for conn in self._transfers:
            src, dst = conn.source[0], conn.target[0]
            # one FMI get and set per run of connections of the same two value types
            types = (self._members[src].adapter.get_variable(conn.source[1]).vtype,
                     self._members[dst].adapter.get_variable(conn.target[1]).vtype)
            if groups and groups[-1][:2] == (src, dst) and groups[-1][2][0][2] == types:
                groups[-1][2].append((conn.source[1], conn.target[1], types))
            else:
                groups.append((src, dst, [(conn.source[1], conn.target[1], types)]))
        self._groups = [(src, dst, self._locksteps[src].connection(
            [p[0] for p in pairs], self._locksteps[dst], [p[1] for p in pairs]))
            for src, dst, pairs in groups]
        feeding = {src for src, _, _ in self._groups}
        self._appliers = {name: ls.apply_inputs for name, ls in self._locksteps.items()
                          if name in feeding}
        self._steppers = {name: ls.step for name, ls in self._locksteps.items()}
        self._pattern = 1
        for m in self._members.values():
            self._pattern = self._pattern * m.ratio // math.gcd(self._pattern, m.ratio)
        if self._pattern > MAX_PATTERN:
            raise SystemDescriptionError(f"{self.description.origin}: the components' steps "
                                         f"repeat their pattern only every {self._pattern} "
                                         "master steps; choose steps with a common multiple")

    @contextlib.contextmanager
    def _holding(self, function: str) -> Iterator[None]:
        """Every component's lock, in declaration order (nobody else takes
        two), and every component still open: the Lockstep calls need both."""
        held = []
        try:
            for ls in self._locksteps.values():
                ls.lock.acquire()
                held.append(ls.lock)
            for name, ls in self._locksteps.items():
                if ls.closed:
                    raise AdapterStateError(f"{function}: component {name!r} of "
                                            f"{self.description.origin} was closed")
            yield
        finally:
            for lock in reversed(held):
                lock.release()

    def _due(self, tick: int) -> list[str]:
        return [name for name, m in self._members.items() if tick % m.ratio == 0]

    def _settle_calls(self, tick: int) -> list[Callable[[], Any]]:
        """(1) and (2) of the order at master step `tick`: samples and connections."""
        key = tick % self._pattern
        calls = self._settle.get(key)
        if calls is None:
            due = set(self._due(tick))
            calls = [apply for name, apply in self._appliers.items() if name in due]
            calls += [move for _, dst, move in self._groups if dst in due]
            self._settle[key] = calls
        return calls

    def _tick_calls(self, tick: int) -> list[Callable[[], Any]]:
        """All of one communication point: settle, then the due components' steps."""
        key = tick % self._pattern
        calls = self._calls.get(key)
        if calls is None:
            due = set(self._due(tick))
            calls = self._settle_calls(tick) + [step for name, step in self._steppers.items()
                                                if name in due]
            self._calls[key] = calls
        return calls

    # -------------------------------------------------------------- stepping
    def _require_open(self, function: str) -> None:
        if self._closed:
            raise AdapterStateError(f"{function} on a closed FMISystem "
                                    f"({self.description.origin})")

    def _require_started(self, function: str) -> None:
        self._require_open(function)
        if not self._started:
            raise AdapterStateError(f"{function} before exit_initialization_mode")

    def do_steps_until(self, time: TimeLike, max_steps: int | None = None) -> bool:
        """Step the system as far as ROS `time` allows (FMIAdapter's semantics:
        the last step ends at or before it, within a millionth of a step).

        Args:
            time: the ROS time to reach.
            max_steps: at most this many master steps (False if `time` is not
                reached yet); without it, more than DEFAULT_MAX_STEPS are refused.

        Returns:
            True when there is nothing left to step to `time` (also at the
            stop time); False when `max_steps` ended it earlier.

        Raises:
            SimulationTerminated: a component's FMU asked to end the
                simulation (in this call or before it): the system steps no
                more, its time stays at the last whole master step.
            FMIAdapterError: `time` more than half a master step before the
                system's time, too many steps, or a component's step failed
                (FMUCallError, naming the FMU).
        """
        with self._lock:
            self._require_started("do_steps_until")
            base, now = self._base_ns, self._start_ns + self._ticks * self._base_ns
            target = nsec(time)
            slack = base // 1_000_000
            if target < now - base // 2:  # less: the current point, as FMIAdapter's
                raise FMIAdapterError(f"do_steps_until: time {target * 1e-9:.9f} s is before the "
                                      f"system's time {now * 1e-9:.9f} s; it cannot step back")
            n = max(0, (target - now + slack) // base)
            reached = True
            if max_steps is None:
                if n > DEFAULT_MAX_STEPS:
                    raise FMIAdapterError(f"do_steps_until: {n} steps of {base * 1e-9:g} s to "
                                          f"{target * 1e-9:.9g} s, more than {DEFAULT_MAX_STEPS}"
                                          "; step in parts (max_steps=...)")
            elif isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
                raise FMIAdapterError(f"do_steps_until: max_steps {max_steps!r} must be an "
                                      "integer >= 1")
            elif n > max_steps:
                n, reached = max_steps, False
            if self.reached_stop_time:
                return True
            if self.terminated is not None:
                raise self._terminated_again()
            tick_calls, ticks = self._tick_calls, self._ticks
            with self._holding("do_steps_until"):
                try:
                    if self._pattern == 1:  # every component at every step: one list
                        calls = tick_calls(0)
                        for _ in range(n):
                            for call in calls:
                                call()
                            ticks += 1
                            self._ticks = ticks
                    else:
                        for _ in range(n):
                            for call in tick_calls(ticks):
                                call()
                            ticks += 1
                            self._ticks = ticks
                    for call in self._settle_calls(self._ticks):
                        call()
                except StopTimeReached:
                    self.reached_stop_time = True
                    return True
                except SimulationTerminated as ended:
                    # the others cannot step on without it: the system ends there
                    self.terminated = self._of_terminated(ended)
                    raise self._terminated_again() from None
                except FMUCallError as error:
                    raise self._of_component(error) from error
            return reached

    def _of_terminated(self, ended: SimulationTerminated) -> SimulationTerminated:
        """`ended` naming the component whose FMU asked to end (by instance
        name), unless the system names no components (one FMU as a node)."""
        prefix = self._options[4]
        component = next((name for name in self._members if ended.instance == prefix + name),
                         None) if self._named else None
        return SimulationTerminated(ended.fmu_path, ended.fmu_time, ended.ros_time_ns,
                                    ended.instance, component)

    def _terminated_again(self) -> SimulationTerminated:
        """A new error for each call (one raised twice would grow its traceback)."""
        e = self.terminated
        assert e is not None
        return SimulationTerminated(e.fmu_path, e.fmu_time, e.ros_time_ns, e.instance,
                                    e.component)

    def _of_component(self, error: FMUCallError) -> FMUCallError:
        """`error` naming the component whose FMU failed (by its instance name:
        two components may share an FMU file)."""
        prefix = self._options[4]
        for name in self._members:
            if error.instance == prefix + name:
                return FMUCallError(f"{_named(name, self._named)}{error.function}",
                                    error.status, error.fmu_messages, error.fmu_path,
                                    error.instance)
        return error

    def get_fmu_time(self) -> float:
        """Seconds of system time since the start (the master's steps)."""
        return self._ticks * self._base_ns * 1e-9

    def get_simulation_time(self) -> rospy.Time:
        """The system's time as ROS time."""
        return rospy.Time(nsecs=self._start_ns + self._ticks * self._base_ns)

    def time_ns(self) -> int:
        """The system's time as ROS time in ns (without building a rospy.Time)."""
        return self._start_ns + self._ticks * self._base_ns

    def is_after(self, time: TimeLike) -> bool:
        """Whether the system's time is past ROS `time` (by more than the slack)."""
        return nsec(time) < self.time_ns() - self._base_ns // 1_000_000

    # ---------------------------------------------------------------- values
    def input_setter(self, *names: str | tuple[str, str]) -> Callable[..., None]:
        """A function ``set(time, *values)`` adding one sample at ROS `time`
        to each of the Real inputs `names` ("component.variable"): the
        components' own input_setter, grouped.

        Raises:
            SystemDescriptionError: not a component's variable.
            VariableUsageError: not a Real input, or one a connection drives.
        """
        ends = [qualified(n) for n in names]
        for component, variable in ends:
            self.adapter_of((component, variable))
            if (component, variable) in {c.target for c in self.description.connections}:
                raise VariableUsageError(f"input {component}.{variable} is driven by a "
                                         "connection; it takes no samples")
        order: dict[str, list[int]] = {}
        for k, (component, _) in enumerate(ends):
            order.setdefault(component, []).append(k)
        setters = [(self._members[c].adapter.input_setter(*(ends[k][1] for k in ks)), ks)
                   for c, ks in order.items()]
        if len(setters) == 1:
            return setters[0][0]

        def set_values(time: TimeLike, *values: float) -> None:
            if len(values) != len(ends):
                raise VariableUsageError(f"input_setter of {len(ends)} inputs got "
                                         f"{len(values)} values")
            for setter, ks in setters:
                setter(time, *(values[k] for k in ks))
        return set_values

    def set_input_value(self, name: str | tuple[str, str], time: TimeLike, value: Any) -> None:
        """One sample of an unconnected input (any kind), as FMIAdapter's.

        Raises:
            as FMIAdapter.set_input_value; SystemDescriptionError for an unknown name.
        """
        adapter, variable = self.adapter_of(name)
        adapter.set_input_value(variable, time, value)

    def output_reader(self, *names: str | tuple[str, str]) -> Callable[[], tuple]:
        """A function returning the current values of the outputs `names`, in order.

        Raises:
            SystemDescriptionError, VariableUsageError: not a component's output.
        """
        ends = [self.adapter_of(name) for name in names]
        by_component: dict[str, list[int]] = {}
        for k, name in enumerate(names):
            by_component.setdefault(qualified(name)[0], []).append(k)
        readers = [(ends[ks[0]][0].output_reader(*(ends[k][1] for k in ks)), ks)
                   for ks in by_component.values()]
        if len(readers) == 1:
            return readers[0][0]  # in the order asked: one component's, as given
        count = len(names)

        def read_all() -> tuple:
            values: list[Any] = [None] * count
            for read, ks in readers:
                for k, value in zip(ks, read(), strict=True):
                    values[k] = value
            return tuple(values)
        return read_all

    def get_value(self, name: str | tuple[str, str]) -> float | int | bool:
        """The current value of any variable of a component."""
        adapter, variable = self.adapter_of(name)
        return adapter.get_value(variable)

    def variable_kind(self, name: str | tuple[str, str]) -> str | None:
        """'real', 'integer', 'boolean' or None, as FMIAdapter.get_variable_kind."""
        adapter, variable = self.adapter_of(name)
        return adapter.get_variable_kind(variable)

    def variable(self, name: str | tuple[str, str]) -> Variable:
        """A component's variable, as FMIAdapter.get_variable."""
        adapter, variable = self.adapter_of(name)
        return adapter.get_variable(variable)

    def causality(self, name: str | tuple[str, str]) -> str:
        """The causality of a component's variable ("input", "output", ...)."""
        adapter, variable = self.adapter_of(name)
        return next(v.causality for v in adapter.model_description.modelVariables
                    if v.name == variable)

    # ---------------------------------------------------------------- close
    def close(self) -> None:
        """Free every FMU (waits for a step in progress). Closing twice is harmless."""
        with self._lock:
            self._closed = True
            for m in self._members.values():
                m.adapter.close()

    def __enter__(self) -> FMISystem:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
