"""What path_filter_node does, without ROS: the FMU on timestamped commands.

:class:`PathFilterRunner` holds PathFilter.fmu (through FMIAdapter) and the
node's logic around it, driven by plain calls with explicit times in
nanoseconds of ROS time:

* :meth:`~PathFilterRunner.command` for each command on ``velDes``: the FMU
  gets it at its arrival (or header stamp) and runs to the present; the
  answer is what to publish on ``velDesFil`` (per-command mode).
* :meth:`~PathFilterRunner.tick` from the node's timer: the watchdog (no
  command for ``timeout``: zero once, said once, the filter brought to
  standstill), keeping the FMU near the present, and the output of the
  fixed-rate mode.
* :meth:`~PathFilterRunner.reconfigure`: the A/B switch (disabled passes the
  commands through while the filter keeps running on them) and a new tuning,
  checked and refused with a message (the last good one stays), or applied
  by restarting the filter from its initial estimates (the feedback filter
  keeps its caster estimate, which it tracks from the measured motion).
* :meth:`~PathFilterRunner.measured_velocity` for each message on
  ``measured_velocity`` when the filter's estimator is ``measured``: the
  FMU's v_meas, w_meas. Without one for ``measured_timeout`` the filter cannot
  see the vehicle: it says so once and publishes zero (and holds its FMU at
  rest) until measurements come again, which it says too.

Output stamps never go backwards. ROS time a second or more behind the
filter is a reset clock (a restarted simulation): the filter restarts there
from rest, and the stamps start anew with the clock.

The node (path_filter.node) only reads the parameters, wires topics and
timers and calls this; the tests drive it with plain pytest.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from fmi_adapter import FMIAdapter, FMIAdapterError
from node_kit.params import Param, ParameterError, check_value
from node_kit.ros_time import CLOCK_RESET_NS, FUTURE_STAMP_NS

from .parameters import (
    ESTIMATORS,
    MEASURED,
    PARAMETERS,
    TUNING,
    PathFilterError,
    check,
    step_limit,
)

NS = 1_000_000_000
THROTTLE_NS = NS       # a repeated warning at most once per second of ROS time
MIN_STEP_SIZE = 1e-6   # s: a communication step ROS time (1 ns) represents well
# The largest motion (command on velDes, measurement on measured_velocity) the
# filter is fed: a physical bound far above the paper's commands (0.3 m/s,
# 0.5 rad/s) and an AGV's top speed (about 2 m/s), so that no real command is
# refused, and low enough that the filter stays finite; beyond it the
# caster maps overflow (v = 1e308 gave v_fil = inf; v = 1e160, w = 0.5 gave
# w_fil = 5e144). A motion beyond it is refused as a non-finite one is.
V_BOUND = 10.0         # m/s, |twist.linear.x|
W_BOUND = 10.0         # rad/s, |twist.angular.z|
# ~use_header_stamp: a stamp more than ~timeout behind ROS time or more than
# FUTURE_STAMP_NS (node_kit.ros_time) ahead is no latency but another clock:
# the message is fed at its arrival instead, with a warning. Fed at such a
# stamp, a past one would land in a stretch the filter has run already and a
# future one would wait there: the node published zero as long as it ran and
# said nothing.

# The node's own parameters (those of the FMU follow, from path_filter.parameters).
NODE_PARAMS: tuple[Param, ...] = (
    Param("fmu_path", "", str, doc="the FMU; empty: the build's PathFilter.fmu"),
    Param("step_size", 0.0, float, "s", 0.0, 1.0,
          doc=f"communication step; 0: the FMU's own (else >= {MIN_STEP_SIZE:g} s)"),
    Param("interpolate_input", False, bool, doc="interpolate between commands"),
    Param("use_header_stamp", False, bool, doc="feed commands at their header stamp"),
    Param("timeout", 0.5, float, "s", 0.01, 1e6,
          doc="no command for that long: publish zero once"),
    Param("rate", 0.0, float, "Hz", 0.0, 1000.0, doc="> 0: publish at that rate; 0: per command"),
    Param("enabled", True, bool, doc="false: pass velDes through (the A/B test)"),
    Param("measured_timeout", 0.1, float, "s", 0.001, 60.0,
          doc="estimator measured: no measured_velocity for that long: publish zero"),
)
# The FMU's parameters, as the FMU takes them (estimator an Integer, 0 or 1).
FILTER_PARAMS: tuple[Param, ...] = tuple(
    Param(p.name, p.default, p.kind, p.unit, p.low, p.high, low_open=p.low_open,
          high_open=p.high_open, choices=tuple(ESTIMATORS.values()) if p.kind is int else None,
          doc=p.description)
    for p in PARAMETERS)
FILTER_SPEC: dict[str, Param] = {spec.name: spec for spec in FILTER_PARAMS}
# The node's ~estimator takes the estimators' names; ROS_FILTER_PARAMS are the
# FMU's parameters as the node reads them (estimator_code maps the name).
ESTIMATOR_PARAM = Param("estimator", "paper", str, choices=tuple(ESTIMATORS),
                        doc="paper: the two first-order lags; measured: the caster kinematics "
                            "driven by measured_velocity (the feedback filter)")
ROS_FILTER_PARAMS: tuple[Param, ...] = tuple(
    ESTIMATOR_PARAM if spec.name == "estimator" else spec for spec in FILTER_PARAMS)

Log = Callable[[str, str], None]  # log(level, message), level "info", "warn" or "error"
Output = tuple  # (v, w, stamp_ns): what to publish


class Instant:
    """A time in ns of ROS time, as FMIAdapter takes it (it reads ``to_nsec``)."""

    __slots__ = ("ns",)

    def __init__(self, ns: int):
        self.ns = ns

    def to_nsec(self) -> int:
        """The time in nanoseconds."""
        return self.ns

    def to_sec(self) -> float:
        """The time in seconds."""
        return self.ns * 1e-9


@dataclass(frozen=True)
class RunnerSettings:
    """The node's parameters that are set once at start (see NODE_PARAMS).

    Raises:
        ParameterError: (from :meth:`check`) a step size FMI time and ROS time
            cannot represent.
    """

    fmu_path: str
    step_size: float = 0.0
    interpolate_input: bool = False
    use_header_stamp: bool = False
    timeout: float = 0.5
    rate: float = 0.0
    enabled: bool = True
    measured_timeout: float = 0.1
    instance_name: str = "path_filter"
    param_prefix: str = "~"  # how messages name the parameters (the node's resolved name)

    def check(self) -> RunnerSettings:
        """The rule the Param specs cannot say: 0, or a step of at least 1 us.

        Raises:
            ParameterError: naming ~step_size.
        """
        for spec in NODE_PARAMS:
            if spec.name in ("fmu_path",):
                continue
            check_value(spec, getattr(self, spec.name), self.param_prefix + spec.name)
        if 0.0 < self.step_size < MIN_STEP_SIZE:
            raise ParameterError(self.param_prefix + "step_size", self.step_size,
                                 f"0 (the FMU's own step) or a number in [{MIN_STEP_SIZE:g}, 1] s")
        return self

    def timer_period(self) -> float:
        """Seconds between ticks: the rate's period, else often enough for the watchdog."""
        return 1.0 / self.rate if self.rate > 0.0 else min(0.05, self.timeout / 5.0)


def _refusal(what: str, v: float, w: float) -> str | None:
    """Why the motion (v, w) is not fed to the filter (the warning), or None."""
    if not (math.isfinite(v) and math.isfinite(w)):
        return f"refused a non-finite {what} (v={v}, w={w})"
    if not (abs(v) <= V_BOUND and abs(w) <= W_BOUND):
        return (f"refused a {what} beyond the physical bound (v={v:g} m/s, w={w:g} rad/s; "
                f"allowed |v| <= {V_BOUND:g} m/s, |w| <= {W_BOUND:g} rad/s)")
    return None


def _describe(tuning: Mapping[str, float]) -> str:
    return ", ".join(f"{name}={value:g}" for name, value in tuning.items())


class PathFilterRunner:
    """PathFilter.fmu between commands and filtered commands, with the node's logic.

    Not thread-safe: the node serialises the calls (its callbacks run in
    several threads).

    Args:
        settings: the node's parameters (checked here).
        values: all the FMU's parameters by name (path_filter.parameters;
            estimator as the FMU's Integer).
        start_ns: ROS time at which the filter starts (not zero).
        log: called with (level, message) for what the node should say.

    Raises:
        ParameterError: a setting out of its range.
        PathFilterError: a parameter breaking a rule of the filter.
        FMIAdapterError: the FMU cannot be loaded or refuses to start.
    """

    def __init__(self, settings: RunnerSettings, values: Mapping[str, float], start_ns: int,
                 log: Log | None = None):
        self.settings = settings.check()
        self.log: Log = log if log is not None else (lambda level, message: None)
        self._throttled: dict[str, int] = {}
        unknown, missing = set(values) - set(FILTER_SPEC), set(FILTER_SPEC) - set(values)
        if unknown or missing:
            raise PathFilterError(f"the Path Filter parameters are {', '.join(FILTER_SPEC)}; "
                                  f"unknown: {sorted(unknown)}, missing: {sorted(missing)}")
        for name, value in values.items():
            check_value(FILTER_SPEC[name], value, settings.param_prefix + name)
        check(values)
        self.values = {name: (int(values[name]) if spec.kind is int else float(values[name]))
                       for name, spec in FILTER_SPEC.items()}
        self.measured = self.values["estimator"] == MEASURED
        self.measured_timeout_ns = int(round(settings.measured_timeout * NS))
        self.last_measured_ns: int | None = None
        self.blind = False  # estimator measured, and no recent measured_velocity
        self.timeout_ns = int(round(settings.timeout * NS))
        self.rate_mode = settings.rate > 0.0
        self.enabled = settings.enabled
        self.use_header_stamp = settings.use_header_stamp
        # A held command repeated at its arrival adds nothing the FMU does not
        # hold already: skip the sample (the output is the same bit for bit;
        # x * +0.0 and x * -0.0 differ only in zeros that the kinematics add
        # to 0.0 first). Interpolated or stamped commands are always fed.
        self._skip_repeats = not settings.interpolate_input and not settings.use_header_stamp
        self.last_command_ns: int | None = None
        self.last_v = self.last_w = 0.0
        self.frame_id = ""
        self.stale = False
        self.last_stamp_ns = 0
        self.closed = False
        self._start(start_ns)

    # ------------------------------------------------------------- the FMU
    @property
    def tuning(self) -> dict[str, float]:
        """The tuning constants in force."""
        return {name: self.values[name] for name in TUNING}

    def _start(self, start_ns: int) -> None:
        """A fresh FMU instance with self.values, initialised at `start_ns`."""
        s = self.settings
        adapter = FMIAdapter(s.fmu_path, s.step_size, s.interpolate_input,
                             instance_name=s.instance_name,
                             coalesce_steps=not s.interpolate_input)
        try:
            step_limit(self.values["h_int"], adapter.get_step_size().to_sec(),
                       f"{s.param_prefix}step_size" if s.step_size
                       else "the FMU's communication step (~step_size 0)")
            for name, value in self.values.items():
                adapter.set_initial_value(name, value)
            adapter.exit_initialization_mode(Instant(start_ns))
            # the per-command calls, with their look-ups done once
            set_command = adapter.input_setter("v_des", "w_des")
            set_measured = adapter.input_setter("v_meas", "w_meas")
            read_output = adapter.output_reader("v_fil", "w_fil")
        except BaseException:
            adapter.close()
            raise
        self.filter = adapter
        self._target_ns = start_ns  # the last time the FMU was stepped to
        # ROS time = FMU time + this (FMIAdapter's own mapping, fixed at
        # exit_initialization_mode): a stamp without building a rospy.Time
        self._offset_ns = start_ns - round(adapter.get_fmu_time() * 1e9)
        self._set_command = set_command
        self._set_measured = set_measured
        self._read_output = read_output
        self._fed = (adapter.get_value("v_des"), adapter.get_value("w_des"))  # held now

    def _restart(self, values: dict[str, float], now_ns: int, why: str,
                 keep_estimate: bool = False) -> None:
        """Replace the FMU by a fresh one from `values`; the old one stays on
        failure. `keep_estimate`: the feedback filter starts from the caster
        angle it has tracked (it measures it; the paper's filter guesses it)."""
        old, old_values = self.filter, self.values
        old_calls = (self._set_command, self._set_measured, self._read_output)
        self.values = values
        start_values = values
        if keep_estimate and self.measured:
            start_values = {**values, "phi_hat_init": old.get_value("phi_hat")}
        try:
            self.values = start_values
            self._start(now_ns)
            self.values = values
        except BaseException:
            self.filter, self.values = old, old_values
            self._set_command, self._set_measured, self._read_output = old_calls
            raise
        old.close()
        self.log("warn", f"filter restarted ({why})")

    def _catch_up(self, now: Instant) -> bool:
        """Whether the FMU may step to `now`. A `now` a little behind the FMU is
        a race between callbacks and needs no step; a second behind, the
        clock was reset: the filter restarts there, from rest."""
        if now.ns >= self._target_ns:
            # the FMU stops at or before the last target: no need to ask it (hot path)
            return True
        if not self.filter.is_after(now):
            return True
        if not self.filter.is_after(Instant(now.ns + CLOCK_RESET_NS)):
            return False
        self._restart(dict(self.values), now.ns,
                      f"ROS time jumped back to {now.ns / NS:.3f} s")
        self.last_command_ns = None
        self.last_measured_ns = None
        self.last_v = self.last_w = 0.0
        self.stale = False
        self.last_stamp_ns = 0  # stamps start anew with the clock
        return True

    def _step_to(self, now: Instant) -> None:
        self.filter.do_steps_until(now)
        self._target_ns = now.ns

    # -------------------------------------------------------------- outputs
    def _filter_time_ns(self) -> int:
        """The time the FMU reached, as ROS time in ns."""
        return self._offset_ns + round(self.filter.get_fmu_time() * 1e9)

    def _stamped(self, v: float, w: float, stamp_ns: int) -> Output:
        if stamp_ns < self.last_stamp_ns:
            stamp_ns = self.last_stamp_ns
        self.last_stamp_ns = stamp_ns
        return v, w, stamp_ns

    def _current(self, now_ns: int) -> Output:
        if self.stale or (self.enabled and self.blind):
            return self._stamped(0.0, 0.0, now_ns)
        if not self.enabled:
            return self._stamped(self.last_v, self.last_w, now_ns)
        return self._filtered(now_ns)

    def _filtered(self, now_ns: int) -> Output:
        """The filter's output to publish. A non-finite one is never published:
        zero goes out instead (not the last good output: the state that gave
        it cannot be trusted, and zero stops the vehicle), said at most once a
        second, and the filter restarts from rest."""
        v, w = self._read_output()
        if math.isfinite(v) and math.isfinite(w):
            return self._stamped(v, w, self._filter_time_ns())
        self._say_throttled("error", "non-finite output", now_ns,
                            f"the filter's output is not finite (v={v}, w={w}): publishing zero "
                            "and restarting the filter from rest")
        try:
            self._restart(dict(self.values), now_ns, "its output was not finite")
        except FMIAdapterError as error:
            self._say_throttled("error", "step", now_ns, str(error))
        return self._stamped(0.0, 0.0, now_ns)

    def _say_throttled(self, level: str, key: str, now_ns: int, message: str) -> None:
        last = self._throttled.get(key)
        if last is None or now_ns - last >= THROTTLE_NS or now_ns < last:
            self._throttled[key] = now_ns
            self.log(level, message)

    def _blind(self, now_ns: int) -> bool:
        """Whether the feedback filter has no recent measured motion (said
        once when it starts; measured_velocity says when it ends). Blind, the
        filter holds its FMU at rest and the node publishes zero."""
        if not self.measured:
            return False
        last = self.last_measured_ns
        if last is not None and now_ns - last <= self.measured_timeout_ns:
            return self.blind
        if not self.blind:
            self.blind = True
            since = "yet" if last is None else f"for {(now_ns - last) / NS:.2f} s"
            self.log("warn", f"no measured_velocity {since}: the feedback filter (estimator "
                             "measured) cannot see the vehicle, so it publishes zero until "
                             "measured_velocity comes (does the engine driver publish it?)")
        return True

    def _feed_time(self, now_ns: int, stamp_ns: int, what: str) -> int:
        """When a message arriving at `now_ns` is fed: its stamp with
        ~use_header_stamp, unless that is 0 (none) or another clock's
        (FUTURE_STAMP_NS), which is said; else its arrival."""
        if not (self.use_header_stamp and stamp_ns):
            return now_ns
        ahead = stamp_ns - now_ns
        if -self.timeout_ns <= ahead <= FUTURE_STAMP_NS:
            return stamp_ns
        self._say_throttled(
            "warn", "stamp " + what, now_ns,
            f"{what} stamped {abs(ahead) / NS:.3f} s {'after' if ahead > 0 else 'before'} ROS "
            f"time (use_header_stamp allows {self.settings.timeout:g} s before, "
            f"{FUTURE_STAMP_NS / NS:g} s after): fed at its arrival instead (is it stamped "
            "with another clock? with /use_sim_time its publisher must stamp in /clock's time)")
        return now_ns

    # ---------------------------------------------------------------- calls
    def measured_velocity(self, now_ns: int, v: float, w: float, stamp_ns: int = 0) -> None:
        """The measured body motion (twist.linear.x, twist.angular.z of
        ``measured_velocity``) arriving at ROS time `now_ns`; ignored unless
        the estimator is ``measured``.

        Args:
            now_ns: ROS time of arrival, ns.
            v, w: m/s and rad/s.
            stamp_ns: its header stamp (used with ~use_header_stamp; 0: none).
        """
        if self.closed or not self.measured:
            return
        refusal = _refusal("measured_velocity", v, w)
        if refusal is not None:
            self._say_throttled("warn", "refused measured", now_ns, refusal)
            return
        stamp = self._feed_time(now_ns, stamp_ns, "measured_velocity")
        try:
            self._set_measured(Instant(stamp), v, w)
        except FMIAdapterError as error:
            self._say_throttled("error", "measured", now_ns, str(error))
            return
        self.last_measured_ns = now_ns
        if self.blind:
            self.blind = False
            self.log("info", "measured_velocity again: filtering")

    def command(self, now_ns: int, v: float, w: float, stamp_ns: int = 0,
                frame_id: str = "") -> Output | None:
        """A command (v, w) arriving at ROS time `now_ns`.

        Args:
            now_ns: ROS time of arrival, ns.
            v, w: twist.linear.x and twist.angular.z.
            stamp_ns: its header stamp (used with ~use_header_stamp; 0: none).
            frame_id: its header's frame, kept in the output.

        Returns:
            (v, w, stamp_ns) to publish, or None (fixed-rate mode, or refused).
        """
        if self.closed:
            return None
        refusal = _refusal("command", v, w)
        if refusal is not None:
            self._say_throttled("warn", "refused command", now_ns, refusal)
            return None
        now = Instant(now_ns)
        stamp = self._feed_time(now_ns, stamp_ns, "command")
        try:
            steppable = self._catch_up(now)
            if self.stale:
                self.log("info", "commands again")
                self.stale = False
            self.last_command_ns = now_ns
            self.last_v, self.last_w = v, w
            self.frame_id = frame_id
            blind = self.enabled and self._blind(now_ns)
            fed = (0.0, 0.0) if blind else (v, w)
            if not (self._skip_repeats and fed == self._fed):
                self._set_command(now if stamp == now_ns else Instant(stamp), *fed)
                self._fed = fed
            if steppable:
                self._step_to(now)
        except FMIAdapterError as error:
            self._say_throttled("error", "step", now_ns, str(error))
            return None
        if self.rate_mode:
            return None
        if not self.enabled:
            return self._stamped(v, w, stamp)
        if blind:
            return self._stamped(0.0, 0.0, now_ns)
        return self._filtered(now_ns)

    def _stop(self, now_ns: int) -> Output | None:
        """The filter brought to standstill too; the zero to publish (None at a fixed rate)."""
        try:
            self._set_command(Instant(now_ns), 0.0, 0.0)
            self._fed = (0.0, 0.0)
        except FMIAdapterError as error:
            self.log("error", str(error))
        return None if self.rate_mode else self._stamped(0.0, 0.0, now_ns)

    def tick(self, now_ns: int) -> Output | None:
        """The timer at ROS time `now_ns`: watchdog, catching up, fixed-rate output.

        Returns:
            (v, w, stamp_ns) to publish (the watchdog's zero, or the
            fixed-rate output), or None.
        """
        if self.closed:
            return None
        out = None
        if self.last_command_ns is not None and not self.stale and self.enabled \
                and not self.blind and self._blind(now_ns):
            # measurements stopped while commands come: stop the vehicle now
            out = self._stop(now_ns)
        if (self.last_command_ns is not None and not self.stale
                and now_ns - self.last_command_ns > self.timeout_ns):
            self.stale = True
            self.log("warn", f"no command for {self.settings.timeout:.2f} s: publishing zero")
            out = self._stop(now_ns)
        try:
            # Keep the FMU near the present even without commands, so that a
            # command after a pause does not wait for a long catch-up.
            now = Instant(now_ns)
            if self._catch_up(now):
                self._step_to(now)
        except FMIAdapterError as error:
            self._say_throttled("error", "step", now_ns, str(error))
            return out
        if self.rate_mode:
            return self._current(now_ns)
        return out

    def reconfigure(self, enabled: bool, tuning: Mapping[str, Any],
                    now_ns: int) -> dict[str, float]:
        """A dynamic_reconfigure request: the switch, and a tuning to check and apply.

        An invalid tuning (a value out of its range, NaN or infinite, or
        |x_c| <= trail_c) is refused with an error naming it; the last good
        tuning stays, and is what this returns (the node puts it back into
        the returned configuration).

        Args:
            enabled: the filter on (False: pass-through).
            tuning: the values of TUNING by name (one left out keeps its value).
            now_ns: ROS time, ns: where a restarted filter starts.

        Returns:
            The tuning in force afterwards, by name.
        """
        enabled = bool(enabled)
        if enabled != self.enabled:
            self.enabled = enabled
            self.log("info", "filter on" if enabled else "filter off (pass-through)")
        if self.closed:
            return self.tuning
        old = self.tuning
        try:
            asked = {name: check_value(FILTER_SPEC[name], tuning.get(name, old[name]),
                                       self.settings.param_prefix + name) for name in TUNING}
            check({**self.values, **asked})
        except (ParameterError, PathFilterError) as error:
            self.log("error", f"tuning refused, keeping {_describe(old)}: {error}")
            return old
        if asked == old:
            return old
        changed = {name: value for name, value in asked.items() if value != old[name]}
        try:
            self._restart({**self.values, **asked}, now_ns, "new tuning " + _describe(changed),
                          keep_estimate=True)
        except FMIAdapterError as error:
            self.log("error", f"tuning refused, keeping {_describe(old)}: {error}")
            return old
        if self.last_command_ns is not None and not self.stale:
            # the new filter goes on with the command in force (at rest while blind)
            fed = (0.0, 0.0) if self.enabled and self.blind else (self.last_v, self.last_w)
            try:
                self._set_command(Instant(now_ns), *fed)
                self._fed = fed
            except FMIAdapterError as error:
                self.log("error", str(error))
        return self.tuning

    def close(self) -> None:
        """Free the FMU; later calls do nothing."""
        if not self.closed:
            self.closed = True
            self.filter.close()
