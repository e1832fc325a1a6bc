"""The engine driver simulator's core, without ROS: a Plant stepped at its
own step h to any requested time, under the last command held, with a
command timeout that stops the vehicle as a real engine driver does.

Times are seconds on the caller's clock (ROS time in the node); the plant's
own time starts at zero when the simulator starts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .params import PlantParams
from .plant import Plant

RPM_PER_RAD_S = 60.0 / (2.0 * math.pi)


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


class EngineSimulator:
    """Args:
        params: plant parameters.
        start: the caller's time at which the plant's time is zero.
        cmd_timeout: a command older than this (s) is replaced by a stop.
        seed: micro-slip noise seed; caster_angle: initial caster angle.
    """

    def __init__(self, params: PlantParams, start: float, cmd_timeout: float = 0.5,
                 seed: int = 1, caster_angle: float = 0.0):
        self.plant = Plant(params, seed, caster_angle)
        self.start = start
        self.cmd_timeout = cmd_timeout
        self.command = (0.0, 0.0)
        self.command_time: float | None = None
        self.timed_out = False

    @property
    def time(self) -> float:
        """The plant's time on the caller's clock."""
        return self.start + self.plant.t

    def set_command(self, v: float, w: float, now: float) -> None:
        """Hold (v, w) from `now` on; the plant is first brought up to `now`
        under the old command, so a command acts at the step it arrives in.

        Raises:
            ValueError: for NaN or infinite values (the old command stays).
        """
        if not (math.isfinite(v) and math.isfinite(w)):
            raise ValueError(f"refused a non-finite command (v={v}, w={w})")
        self.advance_to(now)
        self.command = (v, w)
        self.command_time = now
        self.timed_out = False

    def advance_to(self, now: float) -> int:
        """Step the plant until its time reaches `now`; returns the steps made."""
        h = self.plant.params.h
        n = int(math.floor((now - self.time) / h + 1e-9))
        for _ in range(max(0, n)):
            self._step()
        return max(0, n)

    def _step(self) -> None:
        v, w = self.command
        if self.command_time is not None and \
                self.time - self.command_time > self.cmd_timeout:
            v = w = 0.0
            self.timed_out = True
        self.plant.step(v, w)

    def report(self) -> EngineReport:
        s, p = self.plant.state, self.plant.params
        return EngineReport(self.time, s.Omega[0] * p.N_g * RPM_PER_RAD_S,
                            s.Omega[1] * p.N_g * RPM_PER_RAD_S, s.I[0], s.I[1], s.T[0], s.T[1])
