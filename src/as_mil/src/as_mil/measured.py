"""Bags into measured series: what the engine driver received and what it
reported, on the plant's clock, with the stretches the fit may use.

A bag is read with the analysis' own reader (devkit_analysis.bagio) and
segmented and checked by the analysis (devkit_analysis.analysis): the fit
uses exactly the segments that analyze_bags holds whole, and each segment it
leaves out (cut short, a gap in a needed topic, values that are not finite)
is left out here too, with the analysis' line saying why.

The command the engine driver received is /velDesFil in a run with the Path
Filter and /velDes without it (the analysis tells which, from the bag's name
or its topics). The engine data's speeds are motor speeds in rpm and its
currents in A, as the DevKit's engine driver reports them (as_sim's
EngineData); `Units` says otherwise for a driver that reports rad/s or the
wheel's speed.

The plant's clock starts one engine-data period before the first engine-data
message: engine_sim_node reports the first time one period after it starts,
at rest, and a real engine driver's vehicle is at rest when its recording
starts.
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from as_sim.params import PlantParams

if TYPE_CHECKING:
    from devkit_analysis.bagio import BagData, BagMapping

from .errors import BagUnusable, UsageError

SPEED_UNITS = {"rpm": 2.0 * math.pi / 60.0, "rad/s": 1.0}  # -> rad/s
SPEED_SIDES = ("motor", "wheel")
MASS_TOLERANCE = 1e-6  # kg: a name's mass and --mass that differ by more contradict


@dataclass(frozen=True)
class Units:
    """How the engine data's fields are to be read.

    Args:
        speed: "rpm" or "rad/s".
        speed_at: "motor" (before the gear, as the DevKit reports) or "wheel".
        current_scale: A per unit of the current fields (1 for A, 0.001 for mA).

    Raises:
        UsageError: an unknown unit or side, a scale that is no number > 0.
    """

    speed: str = "rpm"
    speed_at: str = "motor"
    current_scale: float = 1.0

    def __post_init__(self) -> None:
        if self.speed not in SPEED_UNITS:
            raise UsageError(f"--speed-unit {self.speed!r}: use one of {', '.join(SPEED_UNITS)}")
        if self.speed_at not in SPEED_SIDES:
            raise UsageError(f"--speed-at {self.speed_at!r}: use one of {', '.join(SPEED_SIDES)}")
        if not (math.isfinite(self.current_scale) and self.current_scale > 0):
            raise UsageError(f"--current-scale {self.current_scale!r}: it must be a number > 0")

    def wheel_speed(self, values: np.ndarray, gear: float) -> np.ndarray:
        """The speeds as read, in rad/s at the wheel."""
        scale = SPEED_UNITS[self.speed] / (gear if self.speed_at == "motor" else 1.0)
        return np.asarray(values, dtype=float) * scale


@dataclass
class MeasuredRun:
    """One bag as the fit sees it. Times are s on the plant's clock.

    Attributes:
        path: the bag.
        name: its name (without .bag).
        mass: kg, from its name or --mass.
        filter: whether the engine driver listened to /velDesFil.
        t0: the bag time at which the plant's clock is 0, s.
        command: (t, v, w) of the command the engine driver received.
        t: engine-data times.
        speed: (n, 2) wheel speeds (L, R) from the motor speeds, rad/s.
        current: (n, 2) motor currents (L, R), A.
        windows: (kind label, from, until) of each whole segment.
        left_out: the analysis' lines for each segment left out.
        notes: facts worth a line (the bag's own, the caster angle assumed).
        caster_angle: the casters' angle at the start, rad.
    """

    path: str
    name: str
    mass: float
    filter: bool
    t0: float
    command: tuple[np.ndarray, np.ndarray, np.ndarray]
    t: np.ndarray
    speed: np.ndarray
    current: np.ndarray
    windows: list[tuple[str, float, float]]
    left_out: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    caster_angle: float = 0.0

    @property
    def used(self) -> np.ndarray:
        """Which engine-data samples lie in a whole segment's window (bool, n)."""
        mask = np.zeros(len(self.t), dtype=bool)
        for _, a, b in self.windows:
            mask |= (self.t >= a) & (self.t < b)
        return mask

    @property
    def duration(self) -> float:
        """s from the plant's start to the last engine-data sample used."""
        return float(self.t[self.used][-1])

    def digest(self) -> str:
        """A short fingerprint of what a replay of this run depends on and is
        compared with (the cache of replays is keyed by it)."""
        h = hashlib.sha256()
        for a in (*self.command, self.t, self.speed, self.current):
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        h.update(repr((self.mass, self.caster_angle, self.windows)).encode())
        return h.hexdigest()[:16]


def bag_mass(name_mass: float | None, given: float | None, path: str) -> float:
    """The mass of a bag: its name's (``200kg``, as the analysis reads it), or
    --mass; both given must agree.

    Raises:
        UsageError: neither is given, or they differ (naming the bag and both masses).
    """
    if given is not None and name_mass is not None and abs(given - name_mass) > MASS_TOLERANCE:
        raise UsageError(f"{path}: its name says {name_mass:g} kg, --mass says {given:g} kg: "
                         "the bag contradicts the mass (rename the bag or drop --mass)")
    mass = given if given is not None else name_mass
    if mass is None:
        raise UsageError(f"{path}: no mass: its name has no '<mass>kg' (as the DevKit launch "
                         "names its bags) and no --mass was given")
    return mass


def _torques_from_currents(bag: BagData, start: PlantParams, units: Units) -> list[str]:
    """An engine driver that reports no torques (its fields mapped to none:
    NaN throughout): the torques taken as K_I times the current, which only
    the analysis' torque-limit figures use; the note saying so."""
    from devkit_analysis.bagio import ENGINE
    e = bag.topics.get(ENGINE)
    if e is None or not all(np.isnan(e.fields[k]).all() for k in ("torque_left",
                                                                   "torque_right")):
        return []
    for side in ("left", "right"):
        e.fields[f"torque_{side}"] = e.fields[f"current_{side}"] * units.current_scale * start.K_I
    return [f"{bag.path}: {ENGINE} reports no torques: taken as K_I = {start.K_I:g} N m/A "
            "times the current (for the torque limit's figures only)"]


def read_run(path: str, start: PlantParams, mass: float | None = None,
             units: Units | None = None, max_gap: float | None = None,
             mapping: BagMapping | None = None) -> MeasuredRun:
    """One bag file as a MeasuredRun (see `measured_run`); `mapping` says
    where a bag that is not ours keeps our topics and fields
    (devkit_analysis.bagio.BagMapping).

    Raises:
        BagUnusable: the bag cannot be read (the analysis' reader's words), or
            see `measured_run`.
        UsageError: see `measured_run`.
    """
    from devkit_analysis.bagio import read_bag
    from devkit_analysis.errors import AnalysisError
    try:
        bag = read_bag(path, mapping=mapping)
    except AnalysisError as error:
        raise BagUnusable(str(error)) from None
    return measured_run(bag, start, mass, units, max_gap)


def measured_run(bag: BagData, start: PlantParams, mass: float | None = None,
                 units: Units | None = None, max_gap: float | None = None) -> MeasuredRun:
    """A bag as read (devkit_analysis.bagio.read_bag) as a MeasuredRun.

    Args:
        bag: the bag's topics.
        start: the plant the vehicle constants (gear, wheel radius, gauge,
            torque limit) come from.
        mass: --mass, or None for the bag's name.
        units: how to read the engine data (default: the DevKit's).
        max_gap: the analysis' --max-gap, s (default its MAX_GAP).

    Raises:
        BagUnusable: the bag lacks the commands or the engine data, or holds
            no whole segment (naming the bag and why).
        UsageError: a mass the bag's name contradicts, or none at all.
    """
    from devkit_analysis.analysis import MAX_GAP, Vehicle, analyse_run
    from devkit_analysis.bagio import COMMAND, ENGINE, FILTERED, TRUTH
    from devkit_analysis.errors import AnalysisError
    units = units or Units()
    path = bag.path
    torque_notes = _torques_from_currents(bag, start, units)
    try:
        vehicle = Vehicle(gear=start.N_g, wheel_radius=start.r_w, gauge=start.gauge,
                          torque_limit=start.T_max, torque_per_ampere=start.K_I)
        analysis = analyse_run(bag, vehicle, MAX_GAP if max_gap is None else max_gap)
    except AnalysisError as error:
        raise BagUnusable(str(error)) from None
    facts = analysis.facts
    if COMMAND not in bag.topics or ENGINE not in bag.topics:
        raise BagUnusable("; ".join(bag.problems) or f"{path}: no {COMMAND} or {ENGINE}")
    received = FILTERED if facts["filter"] else COMMAND
    if received not in bag.topics:
        raise BagUnusable(f"{path}: a run with the Path Filter without {FILTERED}: the "
                          "commands the engine driver received are not in the bag")
    run_mass = bag_mass(facts["mass_kg"], mass, path)
    whole = [(seg, m) for seg, m in zip(analysis.segments, analysis.metrics, strict=True)
             if m.complete]
    left_out = analysis.problems()
    if not whole:
        why = "; ".join(left_out) or "its commands never ask for motion"
        raise BagUnusable(f"{path}: no whole segment to fit: {why}")
    engine = bag.topics[ENGINE]
    period = float(np.median(np.diff(engine.t))) if len(engine.t) > 1 else 0.01
    t0 = float(engine.t[0]) - period
    cmd = bag.topics[received]
    notes = list(bag.notes) + torque_notes
    caster = 0.0
    if TRUTH in bag.topics and len(bag.topics[TRUTH]):
        truth = bag.topics[TRUTH]
        first = np.array([truth[f"phi_{c}"][0] for c in ("LF", "RF", "LB", "RB")])
        caster = float(np.arctan2(np.sin(first).mean(), np.cos(first).mean()))
    else:
        notes.append(f"{path}: no {TRUTH}: the casters are taken as trailing forward at the "
                     "start (angle 0)")
    speed = np.column_stack([units.wheel_speed(engine["speed_left"], start.N_g),
                             units.wheel_speed(engine["speed_right"], start.N_g)])
    current = np.column_stack([engine["current_left"], engine["current_right"]]) \
        * units.current_scale
    windows = [(seg.label(), seg.start - t0, seg.until - t0) for seg, _ in whole]
    return MeasuredRun(path=path, name=bag.name, mass=run_mass, filter=bool(facts["filter"]),
                       t0=t0, command=(cmd.t - t0, cmd["v"].copy(), cmd["w"].copy()),
                       t=engine.t - t0, speed=speed, current=current, windows=windows,
                       left_out=left_out, notes=notes, caster_angle=caster)
