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
"""
from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import sys
import tempfile
import time
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from as_core.motion import flip_times
from as_core.profiles import Profile
from as_sim.params import CASTERS, PlantParams
from as_sim.plant import STATE_DTYPE, MilFilter, MilFilterFailure, Plant

from .errors import MilError

# The filters of a run: none, the paper's (PathFilter.fmu with its defaults,
# or the Python reference), the feedback filter (the same FMU or reference
# with path_filter's config/feedback.yaml).
FILTERS = ("off", "fmu", "feedback", "reference", "feedback-reference")
FMU_FILTERS = ("fmu", "feedback")
FEEDBACK_FILTERS = ("feedback", "feedback-reference")
MEASURED_RATE = 100.0  # Hz: the DevKit's engine data, whose motor speeds give the measured motion
SCHEDULES = ("mil", "launch")
MAX_STEPS = 2_000_000  # a run records every step (~0.45 kB each): about 0.9 GB at most
CHUNK = 5000           # steps per call of the C loop: the progress bar and Ctrl-C get a look in


def filter_values(kind: str, overrides: Mapping[str, Any] | None = None) -> dict[str, float]:
    """The Path Filter parameters of a run's filter: the FMU's defaults (the
    paper's filter), the feedback settings for the feedback filter, and
    `overrides` (a tuning) on top.

    Raises:
        MilError: an unknown parameter or a value its rules refuse (naming it).
    """
    from path_filter.parameters import (
        BY_NAME,
        PathFilterError,
        check,
        defaults,
        estimator_code,
        feedback_settings,
    )
    values: dict[str, float] = dict(defaults())
    try:
        if kind in FEEDBACK_FILTERS:
            values.update(feedback_settings())
        for name, value in (overrides or {}).items():
            if name not in BY_NAME:
                import difflib
                close = difflib.get_close_matches(name, list(BY_NAME), n=3)
                hint = f"; did you mean {', '.join(close)}?" if close else ""
                raise PathFilterError(f"unknown Path Filter parameter {name!r}{hint}")
            if name == "estimator":
                values[name] = estimator_code(value)
                continue
            try:
                values[name] = float(value)
            except (TypeError, ValueError):
                raise PathFilterError(f"parameter {name} = {value!r} is not a number") from None
        check(values)
    except PathFilterError as error:
        raise MilError(f"filter {kind}: {error}") from None
    return values


class _NoFilter:
    measured = False

    def outputs(self, t: float, v: float, w: float) -> tuple[float, float]:
        return v, w

    def measure(self, t: float, v: float, w: float) -> None:
        pass

    def step(self, h: float) -> None:
        pass

    def close(self) -> None:
        pass


class _ReferenceFilter(_NoFilter):
    def __init__(self, values: dict[str, float]):
        from path_filter import PathFilter
        from path_filter.parameters import MEASURED
        self.filter = PathFilter(None, **values)
        self.measured = values["estimator"] == MEASURED

    def outputs(self, t: float, v: float, w: float) -> tuple[float, float]:
        self.filter.set_inputs(v, w)
        return self.filter.outputs()

    def measure(self, t: float, v: float, w: float) -> None:
        self.filter.set_measured(v, w)

    def step(self, h: float) -> None:
        self.filter.do_step(h)


class _FmuFilter(_NoFilter):
    def __init__(self, values: dict[str, float], h: float, fmu_path: str | None):
        from fmi_adapter import FMIAdapter
        from path_filter.parameters import MEASURED
        if fmu_path is None:
            from path_filter.paths import default_fmu_path
            fmu_path = default_fmu_path()
        self.adapter = FMIAdapter(fmu_path, h, interpolate_input=False, coalesce_steps=True)
        try:
            for name, value in values.items():
                self.adapter.set_initial_value(name, int(value) if name == "estimator" else value)
            self.adapter.exit_initialization_mode(0.0)
        except BaseException:
            self.adapter.close()
            raise
        self.measured = values["estimator"] == MEASURED

    def outputs(self, t: float, v: float, w: float) -> tuple[float, float]:
        # held inputs from t on; stepping to t applies them: outputs are g(x(t), u(t))
        self.adapter.set_input_values(t, {"v_des": v, "w_des": w})
        self.adapter.do_steps_until(t)
        return self.adapter.get_output_value("v_fil"), self.adapter.get_output_value("w_fil")

    def measure(self, t: float, v: float, w: float) -> None:
        self.adapter.set_input_values(t, {"v_meas": v, "w_meas": w})

    def hand_over(self, measured_every: int) -> MilFilter:
        """The FMU for the C loop (the adapter steps it no more)."""
        from fmi_adapter.master import hand_over_stepping
        raw = hand_over_stepping(self.adapter)
        vr = raw.value_references
        mf = MilFilter()
        mf.component, mf.set_real, mf.get_real, mf.do_step = \
            raw.component, raw.set_real, raw.get_real, raw.do_step
        mf.vr_command[:] = vr["v_des"], vr["w_des"]
        mf.vr_output[:] = vr["v_fil"], vr["w_fil"]
        mf.vr_measured[:] = vr["v_meas"], vr["w_meas"]
        mf.measured_every = measured_every if self.measured else 0
        mf.start_time = raw.start_time
        return mf

    def close(self) -> None:
        self.adapter.close()


def make_filter(kind: str, profile: Profile | RecordedCommand, h: float, fmu_path: str | None = None,
                filter_params: Mapping[str, Any] | None = None) -> _NoFilter:
    """The filter of a run (one of FILTERS), with `filter_params` on top of its settings.

    Raises:
        MilError: an unknown kind or parameter, or an FMU that is missing or
            will not load or start.
    """
    if kind not in FILTERS:
        raise MilError(f"unknown filter {kind!r}; use one of {', '.join(FILTERS)}")
    if kind == "off":
        return _NoFilter()
    values = filter_values(kind, {"phi_hat_init": profile.filter_phi_init,
                                  **(filter_params or {})})
    if kind in ("reference", "feedback-reference"):
        return _ReferenceFilter(values)
    from fmi_adapter import FMIAdapterError
    try:
        return _FmuFilter(values, h, fmu_path)
    except FMIAdapterError as error:
        raise MilError(f"--filter {kind}: the Path Filter FMU cannot be used: {error}") \
            from None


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
        if loop == "c" and (filter == "off" or isinstance(filt, _FmuFilter)):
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


def _run_in_c(plant: Plant, filt: _NoFilter, command: np.ndarray, state: np.ndarray,
              cmd: np.ndarray, reported: np.ndarray, every: int, bar: _Progress | None,
              hold: int = 0, measured_now: bool = False) -> None:
    mf = filt.hand_over(every) if isinstance(filt, _FmuFilter) else None
    if mf is not None:
        mf.hold_every, mf.measured_now = hold, int(measured_now)
    n = len(command)
    for first in range(0, n, CHUNK):
        last = min(n, first + CHUNK)
        try:
            plant.run_steps(command[first:last], state[first:last], cmd[first:last], mf,
                            reported[first:last])
        except MilFilterFailure as failure:
            assert isinstance(filt, _FmuFilter)
            log = "; ".join(filt.adapter.fmu_log()) or "the FMU logged nothing"
            t = (first + failure.done) * plant.params.h
            raise MilError(f"the Path Filter FMU failed at t = {t:.3f} s: {failure} ({log})") \
                from None
        if bar is not None:
            bar.update(last)


def _run_in_python(plant: Plant, filt: _NoFilter, command: np.ndarray, state: np.ndarray,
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


# ----------------------------------------------------------------- summary

def summary(run: MilRun) -> dict:
    """The one-line facts of a run: did it turn, yaw reached, peak current, flips."""
    s = run.state
    h = run.params.h
    yaw_des = float(np.sum(run.des[:, 1]) * h)
    theta = float(s["theta"][-1])
    omega = s["omega"]
    moving = np.flatnonzero(np.abs(omega) > 0.05)
    # the turns the run commanded: a run cut short before its profile's turn
    # (--duration) has none, and did not "turn" by reaching 90 % of no yaw
    turn_segments = [seg for seg in run.profile.segments
                     if seg.w != 0.0 and seg.start < float(run.t[-1])]
    breakaway = None
    if turn_segments:
        seg = turn_segments[0]
        window = np.flatnonzero((run.t >= seg.start + run.extra.get("profile_start_s", 0.0))
                                & (np.abs(omega) > 0.05))
        breakaway = float(run.t[window[0]]) if window.size else None
    current = np.abs(s["I"])
    return {
        "scenario": run.profile.name, "mass_kg": run.params.m, "filter": run.filter,
        "seed": run.seed, "duration_s": round(float(run.t[-1]), 6),
        # turned: 90 % of the commanded yaw (None where none was commanded)
        "turned": bool(abs(theta) >= 0.9 * abs(yaw_des)) if turn_segments else None,
        "yaw_desired_rad": round(yaw_des, 4), "yaw_reached_rad": round(theta, 4),
        "yaw_ratio": round(theta / yaw_des, 4) if yaw_des else None,
        "breakaway_s": breakaway,
        "first_motion_s": float(run.t[moving[0]]) if moving.size else None,
        "peak_current_A": [round(float(current[:, 0].max()), 3),
                           round(float(current[:, 1].max()), 3)],
        "peak_torque_Nm": round(float(np.abs(s["T"]).max()), 3),
        "time_at_torque_limit_s": round(float(
            np.any(np.abs(s["T"]) >= run.params.T_max - 1e-6, axis=1).sum() * h), 6),
        "flip_times_s": dict(zip(CASTERS, flip_times(run.t, run.state["phi"]), strict=True)),
        "final_caster_angles_rad": [round(float(a), 4) for a in s["phi"][-1]],
        "real_time_factor": round(run.real_time_factor, 1),
        "schedule": run.extra.get("schedule", "mil"),
        "profile_start_s": run.extra.get("profile_start_s", 0.0),
        "filter_params": run.extra.get("filter_params", {}),
    }


CSV_COLUMNS = ["t", "v_des", "w_des", "v_cmd", "w_cmd", "v", "w", "theta", "T_L", "T_R", "I_L",
               "I_R", "phi_LF", "phi_RF", "phi_LB", "phi_RB", "mode_LF", "mode_RF", "mode_LB",
               "mode_RB", "T_bore_sum"]


def csv_rows(run: MilRun, every: float = 0.01) -> np.ndarray:
    """The run in CSV_COLUMNS order, one row per `every` seconds."""
    stride = max(1, round(every / run.params.h))
    idx = np.arange(stride - 1, len(run.t), stride)
    s = run.state[idx]
    return np.column_stack([
        run.t[idx], run.des[idx], run.cmd[idx], s["u"], s["omega"], s["theta"], s["T"], s["I"],
        s["phi"], s["mode"], s["T_bore"].sum(axis=1)])


@contextlib.contextmanager
def written_atomically(path: str) -> Iterator[str]:
    """A temporary path in `path`'s folder, renamed to `path` when the block
    ends without an error and removed otherwise: an interrupted write never
    leaves a partial file that looks complete. A symbolic link is written
    through (its target replaced, the link kept).

    Raises:
        OSError: `path` names something other than a regular file (a device
            such as /dev/full, a pipe): renaming onto it would replace it.
    """
    path = os.path.realpath(path)
    if os.path.exists(path) and not os.path.isfile(path):
        raise OSError(errno.EINVAL, "it is not a regular file; give a file name", path)
    folder, name = os.path.split(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".part", dir=folder)
    os.close(fd)
    try:
        yield tmp
        # mkstemp makes it private (0600); the file gets what open() would give it
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_csv(run: MilRun, path: str) -> None:
    """The run as CSV (CSV_COLUMNS, one row per 10 ms), written atomically."""
    rows = csv_rows(run)
    fmt = ["%.3f"] + ["%.9g"] * 15 + ["%d"] * 4 + ["%.9g"]
    with written_atomically(path) as tmp:
        np.savetxt(tmp, rows, delimiter=",", header=",".join(CSV_COLUMNS), comments="",
                   fmt=fmt)


INPUT_COLUMNS = ["time", "v_des", "w_des", "v_cmd", "w_cmd"]


def write_profile_csv(profile: Profile, path: str) -> None:
    """The command profile as an FMI importer's input file (``fmpy simulate
    --input-file``), written atomically: one row per knot (the importer
    interpolates linearly between them, as the profile is), the command under
    the names of the Path Filter's inputs and of the plant's, so that one file
    drives DevKitMiL.fmu and DevKitPlant.fmu alike."""
    with written_atomically(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(",".join(INPUT_COLUMNS) + "\n")
        for t in profile.knots():
            v, w = profile.command(t)
            f.write(f"{t!r},{v!r},{w!r},{v!r},{w!r}\n")


def write_json(data: Any, path: str) -> None:
    """`data` as indented JSON, written atomically."""
    with written_atomically(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2)


def plot(run: MilRun, path: str) -> None:
    """The Fig. 6/7/10-style plot of the run, written atomically (format from the
    extension): desired vs simulated motion on top, casters and torques below."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    s = run.state
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    ax = axes[0]
    ax.plot(run.t, run.des[:, 0], "C0--", label="v desired")
    ax.plot(run.t, s["u"], "C0", label="v simulated")
    ax.plot(run.t, run.des[:, 1], "C1--", label="ω desired")
    ax.plot(run.t, s["omega"], "C1", label="ω simulated")
    if run.filter != "off":
        ax.plot(run.t, run.cmd[:, 0], "C0:", label="v filtered")
        ax.plot(run.t, run.cmd[:, 1], "C1:", label="ω filtered")
    ax.set_ylabel("m/s, rad/s")
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    ax.set_title(f"{run.profile.name}, {run.params.m:g} kg, filter {run.filter}, "
                 f"seed {run.seed}")
    for i, name in enumerate(CASTERS):
        axes[1].plot(run.t, s["phi"][:, i], label=name)
    axes[1].set_ylabel("caster angle, rad")
    axes[1].legend(loc="upper right", fontsize=8, ncol=4)
    axes[2].plot(run.t, s["T"][:, 0], label="T left")
    axes[2].plot(run.t, s["T"][:, 1], label="T right")
    axes[2].set_ylabel("wheel torque, N m")
    axes[2].set_xlabel("t, s")
    axes[2].legend(loc="upper right", fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    try:
        with written_atomically(path) as tmp:
            fig.savefig(tmp, dpi=110, format=os.path.splitext(path)[1][1:] or "png")
    finally:
        plt.close(fig)
