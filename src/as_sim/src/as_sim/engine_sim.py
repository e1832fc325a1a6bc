"""The engine driver simulator's core, without ROS: a Plant stepped at its
own step h to any requested time, under the last command held, with a
command timeout that stops the vehicle as a real engine driver does, and the
schedule of its engine-data reports.

Times are seconds on the caller's clock (ROS time in the node); the plant's
own time starts at zero when the simulator starts. The node's parameters are
declared here too (:data:`NODE_PARAMS`), so that their checks run without a
master.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from node_kit.params import Param, ParameterError
from node_kit.ros_time import CLOCK_RESET_NS

from .errors import CommandError, SettingError
from .params import PlantParams, plant_spec
from .plant import Plant

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)
TUPLE_PARAMS = ("caster_x", "caster_y")  # plant parameters that are lists, not ROS scalars

_mass = plant_spec("m")
NODE_PARAMS: tuple[Param, ...] = (
    Param("mass", None, float, "kg", _mass.low, _mass.high, _mass.low_open, _mass.high_open,
          doc="vehicle mass (the plant parameter m by its usual name)"),
    Param("rate", 100.0, float, "Hz", 0.0, 1000.0, low_open=True, doc="engine data rate"),
    Param("cmd_timeout", 0.5, float, "s", 0.0, 3600.0, low_open=True,
          doc="an older command stops the vehicle"),
    Param("seed", 1, int, "", 0, 2**31 - 1, doc="micro-slip noise seed"),
    Param("caster_angle", 0.0, float, "rad", -math.pi, math.pi, doc="initial caster angle"),
    Param("publish_clock", False, bool, doc="be the clock master"),
    Param("clock_period", 0.01, float, "s", 0.0, 1.0, low_open=True,
          doc="/clock period in simulated time"),
    Param("real_time_factor", 10.0, float, "", 0.0, 1000.0,
          doc="as clock master: simulated s per wall s (0: as fast as possible)"),
    Param("wait_for_command_publisher", 30.0, float, "s", 0.0, 3600.0,
          doc="as clock master: hold time until a command publisher connects"),
    Param("frame_id", "base_link", str, doc="frame of the published messages"),
)


def clock_awaits(command_topic: str, command_publishers: int) -> str | None:
    """What a clock master outside lockstep still waits for before it lets
    time run, in words, or None when nothing (in lockstep the start waits
    for the run's nodes instead).

    Args:
        command_topic: the command topic (resolved name).
        command_publishers: publishers connected to it.
    """
    return f"publisher on {command_topic}" if command_publishers <= 0 else None


def known_param_names() -> list[str]:
    """Every private parameter engine_sim_node knows: its own and the plant's."""
    return [p.name for p in NODE_PARAMS] + PlantParams.names()


@dataclass(frozen=True)
class EngineSimConfig:
    """engine_sim_node's settings, checked as a whole.

    Args:
        params: the plant.
        rate: engine data rate, Hz.
        cmd_timeout, seed, caster_angle: see :class:`EngineSimulator`.
        publish_clock, clock_period, real_time_factor, wait_for_command_publisher:
            the clock master's settings (s, s/s, s).
        frame_id: frame of the published messages.
    """

    params: PlantParams
    rate: float = 100.0
    cmd_timeout: float = 0.5
    seed: int = 1
    caster_angle: float = 0.0
    publish_clock: bool = False
    clock_period: float = 0.01
    real_time_factor: float = 10.0
    wait_for_command_publisher: float = 30.0
    frame_id: str = "base_link"

    @classmethod
    def from_values(cls, values: Mapping[str, Any], prefix: str = "~") -> EngineSimConfig:
        """The config from checked parameter values (`node_kit.params.check_params`
        or `read_params` over :data:`NODE_PARAMS` and `PlantParams.specs()`), plus
        the list-valued plant parameters as given.

        Raises:
            ParameterError: settings that do not fit together (by `prefix` + name).
            PlantParameterError: plant parameters out of range or that do not fit.
        """
        plant = {name: values[name] for name in PlantParams.names() if name in values}
        mass = values.get("mass")
        if mass is not None:
            if "m" in plant and plant["m"] != PlantParams().m and plant["m"] != mass:
                raise ParameterError(prefix + "mass", mass,
                                     f"unset or equal to {prefix}m = {plant['m']!r} "
                                     "(the same parameter)")
            plant["m"] = mass
        params = PlantParams().with_overrides(**plant)
        own = {p.name: values.get(p.name, p.default) for p in NODE_PARAMS if p.name != "mass"}
        step_rate = 1.0 / params.h
        if own["rate"] > step_rate * (1.0 + 1e-9):
            raise ParameterError(prefix + "rate", own["rate"],
                                 f"at most the plant's step rate 1/h = {step_rate:g} Hz")
        if own["clock_period"] < params.h * (1.0 - 1e-9):
            raise ParameterError(prefix + "clock_period", own["clock_period"],
                                 f"at least the plant step h = {params.h:g} s")
        return cls(params, **own)


@dataclass
class EngineReport:
    """What the DevKit's engine driver reports: motor speeds (rpm), currents (A), torques."""

    t: float
    speed_left: float
    speed_right: float
    current_left: float
    current_right: float
    torque_left: float
    torque_right: float


@dataclass
class TruthReport:
    """The simulator's ground truth, for analysis only (SI units, REP 103)."""

    t: float
    x: float
    y: float
    theta: float
    v: float              # body-frame velocity of the reference point, m/s
    v_y: float
    w: float              # yaw rate, rad/s
    caster_angle: list    # LF, RF, LB, RB, rad
    caster_mode: list     # -1, 0 (stuck), +1
    bore_torque: list     # N m
    normal_force: list    # L, R, LF, RF, LB, RB, N


class EngineSimulator:
    """The engine driver and vehicle: held commands, timeout, reports.

    Args:
        params: plant parameters.
        start: the caller's time at which the plant's time is zero.
        cmd_timeout: a command older than this (s, > 0) is replaced by a stop.
        seed: micro-slip noise seed (>= 0).
        caster_angle: initial caster angle, rad.
        rate: engine-data reports per second of simulated time (> 0, at most 1/h).

    Raises:
        SettingError: a timeout, rate or seed out of range.
    """

    def __init__(self, params: PlantParams, start: float, cmd_timeout: float = 0.5,
                 seed: int = 1, caster_angle: float = 0.0, rate: float = 100.0):
        if not (math.isfinite(cmd_timeout) and cmd_timeout > 0.0):
            raise SettingError(f"cmd_timeout = {cmd_timeout} s must be > 0")
        if not (math.isfinite(rate) and 0.0 < rate <= 1.0 / params.h * (1.0 + 1e-9)):
            raise SettingError(f"rate = {rate} Hz must lie in (0, 1/h = "
                                      f"{1.0 / params.h:g}]")
        if not (isinstance(seed, int) and seed >= 0):
            raise SettingError(f"seed = {seed!r} must be an integer >= 0")
        self.plant = Plant(params, seed, caster_angle)
        self.start = start
        self.cmd_timeout = cmd_timeout
        self.rate = rate
        self.command = (0.0, 0.0)
        self.command_time: float | None = None
        self.timed_out = False
        self._stale = 0            # timeouts since the last notice
        self._told_at: float | None = None
        self._reports = 0  # reports made so far; the next is due at (n + 1) / rate
        self.clock_reset: tuple[float, float] | None = None  # the last (from, to), untold

    @property
    def time(self) -> float:
        """The plant's time on the caller's clock."""
        return self.start + self.plant.t

    def set_command(self, v: float, w: float, now: float) -> None:
        """Hold (v, w) from `now` on; the plant is first brought up to `now`
        under the old command, so a command acts at the step it arrives in.

        Raises:
            CommandError: for NaN or infinite values (the old command stays).
        """
        if not (math.isfinite(v) and math.isfinite(w)):
            raise CommandError(f"refused a non-finite command (v={v}, w={w})")
        self.advance_to(now)
        self.command = (v, w)
        self.command_time = now
        self.timed_out = False

    def advance_to(self, now: float, on_report: Callable[[], None] | None = None,
                   max_steps: int | None = None) -> int:
        """Step the plant until its time reaches `now`; returns the steps made.

        Args:
            now: the caller's time to reach.
            on_report: called after each step at which an engine-data report
                is due (every 1/rate of plant time), with the plant at that time.
            max_steps: do at most this many steps (a caller that must stay
                responsive falls behind instead; see `behind`).
        """
        if now < self.time - CLOCK_RESET_NS * 1e-9:
            self._on_clock_reset(now)
        h = self.plant.params.h
        # the steps due counted from the start, not from the plant's time:
        # (now - time) / h of two nearby floats can come out 9.9999999999998
        # for ten steps, and a step made a tick late shifts every command
        n = max(0, math.floor((now - self.start) / h + 1e-6) - self.plant.steps)
        if max_steps is not None:
            n = min(n, max_steps)
        for _ in range(n):
            self._step()
            if on_report is not None and self.report_due():
                self._reports = math.floor(self.plant.t * self.rate + 1e-6)
                on_report()
        return n

    def _on_clock_reset(self, now: float) -> None:
        """The caller's clock was set back (a simulator started again, a bag
        looped). The vehicle cannot go back in time: it keeps its state and
        its time continues from `now`. The command held came from the time
        before, and its age on the new clock would be negative, so that it
        never timed out: the vehicle stops until a new one arrives."""
        self.clock_reset = (self.time, now)
        self.start = now - self.plant.t
        self.command = (0.0, 0.0)
        self.command_time = None

    def behind(self, now: float) -> float:
        """How far the plant's time lags `now`, s (less than h when caught up)."""
        return max(0.0, now - self.time)

    def report_due(self) -> bool:
        """Whether the plant's time has reached the next report time (n + 1) / rate."""
        return self.plant.t * self.rate + 1e-6 >= self._reports + 1

    def _step(self) -> None:
        v, w = self.command
        if self.command_time is not None and \
                self.time - self.command_time > self.cmd_timeout:
            v = w = 0.0
            if not self.timed_out:
                self.timed_out = True
                self._stale += 1
        self.plant.step(v, w)

    def timeout_notice(self, now: float, every: float = 5.0) -> str | None:
        """The message that the vehicle was stopped for a stale command, or None.

        The first timeout is told at once; later ones at most every `every`
        seconds of `now` (any clock: the node passes wall time), counted, so
        that a publisher slower than the timeout does not flood the log.
        """
        if self._stale == 0 or (self._told_at is not None and now - self._told_at < every):
            return None
        count, self._stale, first = self._stale, 0, self._told_at is None
        self._told_at = now
        message = f"no command for {self.cmd_timeout:.2f} s: stopping"
        if not first:
            message += f" (again: {count} time{'s' if count > 1 else ''} since the last message)"
        return message

    def report(self) -> EngineReport:
        """The engine driver's report at the plant's current time: the
        currents it reports (its low-pass, `tau_I`), the torques it commands."""
        s, p = self.plant.state, self.plant.params
        left, right = self.plant.motor_speeds()
        current_left, current_right = self.plant.reported_currents()
        return EngineReport(self.time, left * p.N_g * RPM_PER_RAD_S,
                            right * p.N_g * RPM_PER_RAD_S, current_left, current_right,
                            s.T[0], s.T[1])

    def measured(self) -> tuple[float, float]:
        """(v, w) from the motor encoders, as the engine driver reports it (m/s, rad/s)."""
        return self.plant.measured_motion()

    def truth(self) -> TruthReport:
        """The ground truth at the plant's current time."""
        s = self.plant.state
        return TruthReport(self.time, s.X, s.Y, s.theta, s.u, s.v_y, s.omega, list(s.phi),
                           list(s.mode), list(s.T_bore), list(s.F_N))
