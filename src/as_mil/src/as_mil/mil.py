"""Offline model-in-the-loop runs, like the paper's Modelica MiL simulations:
a command profile, optionally through the Path Filter (the FMU, or its Python
reference; the paper's filter or the feedback filter), into the vehicle
model. No ROS master.

Per tick (design note §7.5): filter inputs <- command(t_n); (v, w) <- filter
outputs; plant step; filter step. The feedback filter (estimator 1) also gets
the measured motion from the driven wheels' speeds at the engine-data rate,
one sample late, as the DevKit's engine driver reports it: every
1/measured_rate s it gets the sample taken 1/measured_rate s before.

``schedule="launch"`` runs what the DevKit launch does in lockstep
(sim_speed:=fast, :class:`LaunchSchedule`): a second of standstill before
the profile, the commander's samples at 100 Hz each held for ten steps, the
filter's answer to each held until the next, the feedback filter's measured
motion that of the tick it answers; a MiL run then predicts a launch's bag.

Without a filter or with the FMU the steps run in C (csrc/mil_loop.c, the
FMU's own functions handed over by FMIAdapter), at a few hundred times real
time; with the Python reference in Python. ``loop="python"`` runs the FMU in
the Python loop too: the tests hold the two equal bit for bit.

The filters are as_mil.filters'; what a run writes (its summary, CSV, JSON,
plot) is as_mil.outputs'.
"""
from __future__ import annotations

import math
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from as_core.profiles import Profile
from as_sim.params import PlantParams
from as_sim.plant import STATE_DTYPE, MilFilterFailure, Plant

from .errors import MilError
from .filters import FMU_FILTERS, FmuFilter, NoFilter, make_filter

MEASURED_RATE = 100.0  # Hz: the DevKit's engine data, whose motor speeds give the measured motion
SCHEDULES = ("mil", "launch")
MAX_STEPS = 2_000_000  # a run records every step (~0.45 kB each): about 0.9 GB at most
CHUNK = 5000           # steps per call of the C loop: the progress bar and Ctrl-C get a look in


@dataclass(frozen=True)
class RecordedCommand:
    """A recorded command series as a profile of a MiL run (`run_mil` takes it
    where it takes a Profile): what the engine driver received, sample by
    sample, each held from its time until the next, as the engine driver
    holds the last command it got. Before the first sample the command is
    rest, and, with `timeout`, a sample older than that is replaced by rest,
    as the engine driver's cmd_timeout stops the vehicle.

    Args:
        name: what it was recorded as (a bag's name), for the run's summary.
        t: the times the samples take effect, s on the plant's clock, non-decreasing.
        v, w: the samples, m/s and rad/s.
        duration: how long a run of it lasts, s (default: up to the last sample).
        caster_angle: the casters' angle at the start, rad.
        filter_phi_init: the Path Filter's phi_hat_init consistent with it.
        timeout: s a sample is held at most (None: until the next).

    Raises:
        MilError: arrays of different lengths or not finite, times out of
            order, a duration or timeout that is no number > 0.
    """

    name: str
    t: np.ndarray
    v: np.ndarray
    w: np.ndarray
    duration: float = 0.0
    caster_angle: float = 0.0
    filter_phi_init: float = 0.0
    timeout: float | None = None
    segments: tuple = ()  # no trapezoids: summary() finds no turn segment in it
    params: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        arrays = [np.asarray(x, dtype=float) for x in (self.t, self.v, self.w)]
        if not all(a.ndim == 1 and len(a) == len(arrays[0]) for a in arrays):
            raise MilError(f"recorded command {self.name}: t, v and w must be 1-D arrays of "
                           f"one length, got {[a.shape for a in arrays]}")
        if not all(np.all(np.isfinite(a)) for a in arrays):
            raise MilError(f"recorded command {self.name}: a time or sample is not finite")
        if len(arrays[0]) > 1 and np.any(np.diff(arrays[0]) < 0):
            raise MilError(f"recorded command {self.name}: the times are not in order")
        for name, a in zip(("t", "v", "w"), arrays, strict=True):
            object.__setattr__(self, name, a)
        duration = self.duration or (float(arrays[0][-1]) if len(arrays[0]) else 0.0)
        if not (math.isfinite(duration) and duration > 0.0):
            raise MilError(f"recorded command {self.name}: duration {duration!r} s must be > 0")
        object.__setattr__(self, "duration", float(duration))
        if self.timeout is not None and not (math.isfinite(self.timeout) and self.timeout > 0):
            raise MilError(f"recorded command {self.name}: timeout {self.timeout!r} s must be "
                           "a number > 0")

    def commands(self, t: np.ndarray) -> np.ndarray:
        """The command in force at each of the times `t`, as an (n, 2) array of (v, w)."""
        t = np.asarray(t, dtype=float)
        k = np.searchsorted(self.t, t, side="right") - 1
        held = k >= 0
        if self.timeout is not None:
            held &= (t - self.t[np.maximum(k, 0)]) <= self.timeout
        out = np.zeros((len(t), 2))
        out[held, 0] = self.v[k[held]]
        out[held, 1] = self.w[k[held]]
        return out

    def command(self, t: float) -> tuple[float, float]:
        """`commands` at one time."""
        v, w = self.commands(np.array([t]))[0]
        return float(v), float(w)


@dataclass
class MilRun:
    """A recorded run: commands and the plant state after every step."""

    profile: Profile | RecordedCommand
    params: PlantParams
    filter: str
    seed: int
    t: np.ndarray          # time at the end of each step
    des: np.ndarray        # (n, 2) command of the profile at the step's start
    cmd: np.ndarray        # (n, 2) what reached the engine driver
    state: np.ndarray      # plant state after each step (STATE_DTYPE)
    wall_time: float = 0.0
    reported: np.ndarray | None = None  # (n, 2) the currents the engine driver reports, A
    extra: dict = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall second of the run."""
        return (self.t[-1] if len(self.t) else 0.0) / max(self.wall_time, 1e-9)


@dataclass(frozen=True)
class LaunchSchedule:
    """The DevKit launch's schedule in lockstep (launch/devkit.launch,
    sim_speed:=fast; node_kit.lockstep_ros), step by step.

    The vehicle and the filter start at rest `start_delay` s before the
    profile (manual_input_node's ~start_delay, from the first tick). The
    commander publishes sample k of the profile at k / `rate` s of it (as
    as_core.profiles.ProfilePlayer takes them), the filter answers it in the
    same tick, and the engine driver holds the answer until the next tick;
    the feedback filter has the engine data of that tick first (the master
    hands them over before the tick's commands). After the profile come
    max(5, ceil(`end_delay` * rate)) zeros, and time ends at the tick of the
    last one: it reaches no step.

    Args:
        rate: the commands' rate (manual_input ~rate), Hz.
        start_delay, end_delay: manual_input ~start_delay, ~end_delay, s.
    """

    rate: float = 100.0
    start_delay: float = 1.0
    end_delay: float = 1.0

    def every(self, h: float) -> int:
        """Plant steps per command.

        Raises:
            MilError: a rate whose period is no whole number of steps.
        """
        return measured_every(self.rate, h)

    def samples(self, profile: Profile) -> list[tuple[float, float]]:
        """The commander's (v, w), one per tick from the profile's start: the
        profile's samples, then the zeros (time ends at the last)."""
        from as_core.profiles import ProfilePlayer
        player = ProfilePlayer(profile, self.rate, 0)
        samples = []
        while (sample := player.take(player.due_ns())) is not None:
            samples.append((sample[1], sample[2]))
        return samples + [(0.0, 0.0)] * max(5, math.ceil(self.end_delay * self.rate))

    def commands(self, profile: Profile, h: float) -> np.ndarray:
        """The command the engine driver holds at each step, (n, 2): the
        lead-in's zeros, then each sample for `every` steps but the last."""
        lead = round(self.start_delay / h)
        held = np.repeat(np.array(self.samples(profile)[:-1], dtype=float), self.every(h),
                         axis=0)
        return np.ascontiguousarray(np.vstack([np.zeros((lead, 2)), held]))


def reported_currents(run: MilRun) -> np.ndarray:
    """The motor currents (L, R) the engine driver reports after each step of
    `run`, A, (n, 2): its low-pass (time constant tau_I) of the controller's
    current, as the run's steps recorded it (Plant.reported_currents)."""
    assert run.reported is not None  # every run_mil records it
    return run.reported.copy()


def motor_speeds(run: MilRun) -> np.ndarray:
    """The motor speeds (L, R) referred to the wheel after each step, rad/s,
    (n, 2): what the engine driver's encoders measure (Plant.motor_speeds)."""
    return (run.state["Omega_m"] if run.params.compliance else run.state["Omega"]).copy()


def measured_every(rate: float, h: float) -> int:
    """Plant steps between two measured samples at `rate` Hz.

    Raises:
        MilError: a rate that is not a number in (0, 1/h] Hz or not a whole
            number of steps.
    """
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and 0.0 < rate):
        raise MilError(f"measured rate {rate!r} Hz is invalid: it must be a number > 0")
    every = round(1.0 / (rate * h))
    if every < 1 or abs(every * rate * h - 1.0) > 1e-9:
        raise MilError(f"measured rate {rate:g} Hz is invalid at the plant step h = {h:g} s: "
                       f"1/rate must be a whole number of steps")
    return every


def run_mil(profile: Profile | RecordedCommand, params: PlantParams | None = None, filter: str = "off",
            seed: int = 1, duration: float | None = None, fmu_path: str | None = None,
            progress: bool = False, filter_params: Mapping[str, Any] | None = None,
            measured_rate: float = MEASURED_RATE, loop: str = "c",
            schedule: str | LaunchSchedule = "mil") -> MilRun:
    """Run `profile` on the vehicle model.

    Args:
        profile: the command profile (as_core.profiles), or a RecordedCommand.
        params: plant parameters (default: §5 at 250 kg).
        filter: one of FILTERS: "off"; "fmu" / "reference" the paper's Path
            Filter (PathFilter.fmu / the Python reference); "feedback" /
            "feedback-reference" the feedback filter.
        seed: seed of the micro-slip noise.
        duration: how long, s (default: the profile's).
        fmu_path: the Path Filter FMU (default: the one the build made).
        progress: draw a progress bar on stderr.
        filter_params: Path Filter parameters on top of the filter's settings
            (a tuning: path_filter.parameters names them).
        measured_rate: Hz of the measured motion the feedback filter gets.
        loop: "c" (the steps in C where the filter allows) or "python".
        schedule: "mil" (design note §7.5: the command and the filter's
            output at every step), or "launch" (or a LaunchSchedule): what
            the DevKit launch does in lockstep; its duration is the launch's
            (`duration` must be None), and it runs in C (no filter, or the
            FMU).

    Raises:
        MilError: an unknown filter or parameter, a missing FMU, a bad
            duration or rate, an FMU call that failed.
        PlantError: the model refused a step.
    """
    params = params or PlantParams()
    h = params.h
    every = measured_every(measured_rate, h)
    if loop not in ("c", "python"):
        raise MilError(f"loop {loop!r} is invalid: use 'c' or 'python'")
    launch = LaunchSchedule() if schedule == "launch" else schedule
    if isinstance(launch, LaunchSchedule):
        if duration is not None:
            raise MilError("the launch schedule runs as long as the launch does: give no "
                           "--duration")
        if loop != "c" or filter not in ("off", *FMU_FILTERS):
            raise MilError(f"the launch schedule runs in C: --filter off, fmu or feedback, "
                           f"not {filter}")
        if not isinstance(profile, Profile):
            raise MilError("the launch schedule plays a profile as the launch's commander "
                           "does, not a recorded command series")
        command = launch.commands(profile, h)
        n = check_duration(len(command) * h, h)
        hold = launch.every(h)
    elif schedule == "mil":
        duration = profile.duration if duration is None else duration
        n = check_duration(duration, h)
        command = profile.commands(np.arange(n) * h)
        hold = 0
    else:
        raise MilError(f"schedule {schedule!r} is invalid: use one of {', '.join(SCHEDULES)}")
    plant = Plant(params, seed, caster_angle=profile.caster_angle)
    filt = make_filter(filter, profile, h, fmu_path, filter_params)
    cmd = np.empty((n, 2))
    state = np.empty(n, dtype=STATE_DTYPE)
    reported = np.empty((n, 2))
    bar = _Progress(n) if progress else None
    started = time.perf_counter()
    try:
        if loop == "c" and (filter == "off" or isinstance(filt, FmuFilter)):
            _run_in_c(plant, filt, command, state, cmd, reported, every, bar, hold,
                      measured_now=bool(hold))
        else:
            _run_in_python(plant, filt, command, state, cmd, reported, every, h, bar)
        if bar is not None:
            bar.done()
    finally:
        filt.close()
        if bar is not None:
            bar.end_line()
    wall = time.perf_counter() - started
    return MilRun(profile, params, filter, seed, state["t"].copy(), command, cmd, state, wall,
                  reported=reported, extra={
                      "filter_params": dict(filter_params or {}),
                      "schedule": "launch" if isinstance(launch, LaunchSchedule) else "mil",
                      # the run's time at the profile's start (the launch's lead-in)
                      "profile_start_s": launch.start_delay
                      if isinstance(launch, LaunchSchedule) else 0.0})


def _run_in_c(plant: Plant, filt: NoFilter, command: np.ndarray, state: np.ndarray,
              cmd: np.ndarray, reported: np.ndarray, every: int, bar: _Progress | None,
              hold: int = 0, measured_now: bool = False) -> None:
    mf = filt.hand_over(every) if isinstance(filt, FmuFilter) else None
    if mf is not None:
        mf.hold_every, mf.measured_now = hold, int(measured_now)
    n = len(command)
    for first in range(0, n, CHUNK):
        last = min(n, first + CHUNK)
        try:
            plant.run_steps(command[first:last], state[first:last], cmd[first:last], mf,
                            reported[first:last])
        except MilFilterFailure as failure:
            assert isinstance(filt, FmuFilter)
            log = "; ".join(filt.adapter.fmu_log()) or "the FMU logged nothing"
            t = (first + failure.done) * plant.params.h
            raise MilError(f"the Path Filter FMU failed at t = {t:.3f} s: {failure} ({log})") \
                from None
        if bar is not None:
            bar.update(last)


def _run_in_python(plant: Plant, filt: NoFilter, command: np.ndarray, state: np.ndarray,
                   cmd: np.ndarray, reported: np.ndarray, every: int, h: float,
                   bar: _Progress | None) -> None:
    view = plant.view
    measured = filt.measured
    pending = (0.0, 0.0)
    for k, (v_des, w_des) in enumerate(command.tolist()):
        tk = k * h
        if measured and k % every == 0:
            # one sample late: the filter gets the last sample, this one comes next
            filt.measure(tk, *pending)
            pending = plant.measured_motion()
        v, w = filt.outputs(tk, v_des, w_des)
        plant.step(v, w)
        filt.step(h)
        cmd[k] = v, w
        state[k] = view[0]
        reported[k] = plant.reported_currents()
        if bar is not None and k % 500 == 0:
            bar.update(k)


def check_duration(duration: float, h: float) -> int:
    """The number of steps of a run of `duration` s at step `h`.

    Raises:
        MilError: a duration that is not a number > 0 or too long to record.
    """
    try:
        duration = float(duration)
    except (TypeError, ValueError):
        raise MilError(f"--duration {duration!r} is not a number of seconds") from None
    if not (math.isfinite(duration) and duration > 0.0):
        raise MilError(f"--duration {duration:g} s is invalid: it must be a number > 0 s")
    steps = duration / h  # inf for a duration near the largest float
    if not (math.isfinite(steps) and 1 <= round(steps) <= MAX_STEPS):
        shown = round(steps) if math.isfinite(steps) else "more than 1e308"
        raise MilError(f"--duration {duration:g} s at the step h = {h:g} s is {shown} steps: a run "
                       f"records every step and must have 1 to {MAX_STEPS} "
                       f"(at most {MAX_STEPS * h:g} s at this h)")
    return round(steps)


class _Progress:
    def __init__(self, total: int):
        self.total = total
        self.enabled = sys.stderr.isatty()
        self.open_line = False

    def update(self, k: int) -> None:
        if self.enabled:
            frac = k / self.total
            self.open_line = True  # first: an interrupt may come while the bar is written
            sys.stderr.write(f"\r[{'#' * int(40 * frac):<40}] {100 * frac:5.1f}%")
            sys.stderr.flush()

    def done(self) -> None:
        if self.enabled:
            sys.stderr.write(f"\r[{'#' * 40}] 100.0%\n")
            self.open_line = False

    def end_line(self) -> None:
        """After an interrupted run: end the bar's line without claiming 100 %."""
        if self.enabled and self.open_line:
            sys.stderr.write("\n")
            self.open_line = False
