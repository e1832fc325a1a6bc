"""The replay of a measured run through the vehicle model: the commands the
engine driver received, through the plant in MiL, and the model's engine
data at the times the bag has them.

How the recorded commands become a MiL run is the *schedule*, one argument
of :func:`replay`: a :class:`Schedule` turns a run's recorded commands into
the command series the plant steps under (when each command takes effect,
the engine driver's command hold and timeout) and makes the MiL run.
:class:`ArrivalSchedule` is the DevKit launch's schedule as it is today: a
command acts from the plant step in which it arrives (engine_sim's
set_command) and is held until the next, for at most the engine driver's
cmd_timeout, and the run is as_mil.mil.run_mil's. The launch's deterministic
schedule (issue 16: commands at the commander's 100 Hz held between samples,
a lead-in of standstill before the profile, the filter's output held per
command) is another Schedule with the same two methods.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from as_sim.params import PlantParams

from .measured import MeasuredRun
from .mil import MilRun, RecordedCommand, motor_speeds, reported_currents, run_mil

CMD_TIMEOUT = 0.5  # s: engine_sim_node's default ~cmd_timeout, as the DevKit launch runs it


@dataclass(frozen=True)
class ReplayInput:
    """What a worker needs to replay one run (small and picklable).

    Args:
        name: the run's name.
        command: (t, v, w) as recorded, on the plant's clock.
        t: the engine-data times to sample the model at, s.
        caster_angle: rad at the start.
    """

    name: str
    command: tuple[np.ndarray, np.ndarray, np.ndarray]
    t: np.ndarray
    caster_angle: float

    @classmethod
    def of(cls, run: MeasuredRun) -> ReplayInput:
        """The replay input of the samples of `run` that the fit uses."""
        return cls(run.name, run.command, run.t[run.used], run.caster_angle)


class Schedule(Protocol):
    """How recorded commands become a MiL run (see the module's doc)."""

    @property
    def name(self) -> str:
        """What it is called (part of the replay cache's key, with its settings)."""
        ...

    def command(self, replay: ReplayInput, params: PlantParams) -> RecordedCommand:
        """The command series the plant steps under."""
        ...

    def run(self, command: RecordedCommand, params: PlantParams, seed: int) -> MilRun:
        """The MiL run of it."""
        ...


@dataclass(frozen=True)
class ArrivalSchedule:
    """Today's launch (see the module's doc).

    Args:
        cmd_timeout: s a command is held at most.
    """

    cmd_timeout: float = CMD_TIMEOUT
    name: str = "arrival"

    def command(self, replay: ReplayInput, params: PlantParams) -> RecordedCommand:
        """Each command from the start of the plant step it arrives in (the
        steps that engine_sim's advance_to makes before it sets a command
        end at or before its arrival), held until the next or the timeout."""
        t, v, w = replay.command
        h = params.h
        acts = np.floor(np.asarray(t) / h + 1e-9) * h
        keep = acts >= 0.0  # a command before the plant started acts at its start
        acts = np.where(keep, acts, 0.0)
        duration = float(replay.t[-1]) if len(replay.t) else float(acts[-1])
        return RecordedCommand(replay.name, acts, v, w, duration=duration + h,
                               caster_angle=replay.caster_angle, timeout=self.cmd_timeout)

    def run(self, command: RecordedCommand, params: PlantParams, seed: int) -> MilRun:
        """as_mil.mil.run_mil without a filter: the commands are the engine driver's."""
        return run_mil(command, params, "off", seed)


@dataclass(frozen=True)
class ModelSeries:
    """The model's engine data at the measured samples: (n, 2) wheel speeds
    (rad/s) and reported motor currents (A), L and R."""

    speed: np.ndarray
    current: np.ndarray


def sample_indices(t: np.ndarray, h: float, n: int) -> np.ndarray:
    """The step after which the plant's time is each of `t` (a report at
    plant time t is made after the step that ends at t), within [0, n)."""
    return np.clip(np.round(np.asarray(t) / h).astype(int) - 1, 0, n - 1)


def replay(replay_input: ReplayInput, params: PlantParams, seed: int = 1,
           schedule: Schedule | None = None) -> ModelSeries:
    """The model's engine data for one run under `params`.

    Raises:
        MilError, PlantError: the model cannot run it (as_sim's words).
    """
    chosen: Schedule = schedule or ArrivalSchedule()
    command = chosen.command(replay_input, params)
    run = chosen.run(command, params, seed)
    k = sample_indices(replay_input.t, params.h, len(run.t))
    return ModelSeries(motor_speeds(run)[k], reported_currents(run)[k])


def rms(x: np.ndarray) -> float:
    """The root mean square of all of `x` (0 for none)."""
    x = np.asarray(x, dtype=float)
    return float(math.sqrt(np.mean(x * x))) if x.size else 0.0
