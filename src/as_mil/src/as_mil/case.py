"""One MiL case and its measures, in plain Python: what a tuning study maps
over its runs, and what the acceptance tests of the feedback filter (issue 10)
judge by.

A case is a scenario at a mass and seed with a filter ("off", "paper" or
"feedback") and, for a tuning, Path Filter parameters on top of the filter's
settings (path_filter.parameters.STUDY_TUNING names what a study varies).
:func:`run_case` runs it and returns flat, JSON-ready measures: per segment
of the command the motor-current figures, the time at the torque limit, the
time to reach the command, the caster flips (time after the segment's start
and way) and, for a turn on the spot, the yaw reached and the centre's
travel. The figures are as_core.motion's, the same functions the bag
analysis uses, so that a study and a recorded run are judged alike.

:func:`target_measures` sets a case beside the unfiltered run of the same
mass and seed (the issue's ratios), and :func:`target_failures` says which
of the targets it misses.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from as_core.motion import command_segments, current_metrics, flip_directions, flip_times
from as_core.motion import turn_metrics as _turn_metrics
from as_core.profiles import ProfileError, scenario
from as_sim.params import CASTERS, PlantParams

from .errors import MilError
from .mil import MilRun, run_mil

# The filters of a case, by the names of a study, and the MiL runner's for them.
CASE_FILTERS = {"off": "off", "paper": "fmu", "feedback": "feedback"}
TAIL = 1.0  # s after the last segment's return to rest that its window runs on (as the analysis)
REVERSALS = (("backward", "forward"), ("forward", "backward"))  # (kind, after): direction changes

# The targets of issue 10 (model-in-the-loop, S_FIELD, 150-250 kg, seeds 1-3).
TARGETS: dict[str, tuple[str, float, str]] = {
    "time_at_torque_limit_s": ("<=", 0.0, "never at the torque limit"),
    "turn_peak_ratio": ("<=", 0.80, "turn-initiation peak current <= 0.80x the unfiltered run"),
    "turn_rms_ratio": ("<=", 0.75, "turn-initiation RMS current <= 0.75x the unfiltered run"),
    "reversal_peak_ratio": ("<=", 1.5, "reversal peak current <= 1.5x the unfiltered run"),
    "reversal_over_turn_peak": ("<=", 1.0, "reversal peak never above the unfiltered turn's peak"),
    "turn_yaw_fraction": (">=", 0.95, "the turn on the spot reaches >= 95 % of the commanded yaw"),
    "turn_centre_travel_m": ("<=", 0.15, "the centre travels <= 0.15 m during the turn"),
    "reversal_flip_s": ("<=", 1.5, "every caster flips within 1.5 s of a reversal's start"),
}
# Those that hold at 250 kg only in the issue (a 250 kg turn without a filter
# locks; lighter, it turns anyway) are checked at every mass all the same.


@dataclass(frozen=True)
class Case:
    """One MiL run to make and measure.

    Args:
        scenario: S_FIELD, S_TURN, S_REV or S_BF.
        mass: kg.
        seed: the micro-slip noise's seed.
        filter: "off", "paper" or "feedback".
        filter_params: Path Filter parameters on top of the filter's settings.
        plant: plant parameters other than the mass, by name.
    """

    scenario: str = "S_FIELD"
    mass: float = 200.0
    seed: int = 1
    filter: str = "feedback"
    filter_params: Mapping[str, float] = field(default_factory=dict)
    plant: Mapping[str, Any] = field(default_factory=dict)


def run_case(case: Case, fmu_path: str | None = None) -> dict[str, Any]:
    """Run `case` and measure it.

    Args:
        case: what to run.
        fmu_path: the Path Filter FMU (default: the one the build made).

    Returns:
        measures(run) of the run (see there).

    Raises:
        MilError: an unknown scenario or filter, a seed that is no integer
            >= 0, a parameter its rules refuse, a missing FMU.
        PlantParameterError: a plant parameter out of its range.
        PlantError: the model refused a step.
    """
    if case.filter not in CASE_FILTERS:
        raise MilError(f"unknown filter {case.filter!r}; use one of {', '.join(CASE_FILTERS)}")
    if isinstance(case.seed, bool) or not isinstance(case.seed, int) or case.seed < 0:
        raise MilError(f"seed {case.seed!r} is invalid: it must be an integer >= 0")
    try:
        profile = scenario(case.scenario)
    except ProfileError as error:
        raise MilError(str(error)) from None
    params = PlantParams().with_overrides(m=case.mass, **dict(case.plant))
    if case.filter == "off" and case.filter_params:
        raise MilError("filter off takes no filter parameters")
    run = run_mil(profile, params, CASE_FILTERS[case.filter], case.seed, fmu_path=fmu_path,
                  filter_params=dict(case.filter_params))
    result = measures(run)
    result["filter"] = case.filter
    result["filter_params"] = dict(case.filter_params)
    return result


def segment_windows(run: MilRun) -> list[dict[str, Any]]:
    """The motion segments of a run's command and their windows (step indices).

    Returns:
        Per segment: kind, after (the kind before, "" for the first), first
        (its first moving step), stop (its first step back at rest) and until
        (the end of its window: the next segment's first step, or stop + TAIL).
    """
    spans = command_segments(run.des[:, 0], run.des[:, 1])
    tail = round(TAIL / run.params.h)
    out = []
    for i, (kind, first, stop, _v, _w) in enumerate(spans):
        until = spans[i + 1][1] if i + 1 < len(spans) else min(len(run.t), stop + tail)
        out.append({"kind": kind, "after": spans[i - 1][0] if i else "", "first": first,
                    "stop": stop, "until": until})
    return out


def _time_to_command(run: MilRun, seg: dict, v_target: float, w_target: float) -> float | None:
    """When the measured motion first comes within 10 % of the plateau (as the analysis)."""
    turning = seg["kind"].startswith("turn")
    target = w_target if turning else v_target
    if not target:
        return None
    s = run.state[seg["first"]:seg["until"]]
    signal = s["omega"] if turning else s["u"]
    reach = np.flatnonzero(np.abs(signal - target) <= 0.1 * abs(target))
    return float(run.t[seg["first"] + reach[0]] - run.t[seg["first"]]) if reach.size else None


def measures(run: MilRun) -> dict[str, Any]:
    """The measures of a run, flat and JSON-ready.

    Returns:
        scenario, mass_kg, seed; over the whole run time_at_torque_limit_s,
        peak_torque_Nm, transfer_time_s (the sum of the segments' times to
        reach their command; None if one never does); `segments`, one dict
        per segment (kind, after, start_s, peak_current_left_A,
        peak_current_right_A, peak_current_A, rms_current_A,
        time_at_torque_limit_s, time_to_command_s, flip_times_s and
        flip_directions by caster, and for a turn yaw_fraction and
        centre_travel_m); and the same per-segment figures flat, prefixed
        with the segment's label ("turn_cw_after_forward_peak_current_A").
    """
    s, p, h = run.state, run.params, run.params.h
    out: dict[str, Any] = {"scenario": run.profile.name, "mass_kg": p.m, "seed": run.seed}
    whole = current_metrics(s["I"][:, 0], s["I"][:, 1], s["T"][:, 0], s["T"][:, 1], p.T_max, h)
    out["time_at_torque_limit_s"] = whole["time_at_torque_limit_s"]
    out["peak_torque_Nm"] = float(np.abs(s["T"]).max())
    segments = []
    spans = command_segments(run.des[:, 0], run.des[:, 1])
    for seg, (_k, _f, _s, v_p, w_p) in zip(segment_windows(run), spans, strict=True):
        a, b = seg["first"], seg["until"]
        w = s[a:b]
        m: dict[str, Any] = {"kind": seg["kind"], "after": seg["after"],
                             "start_s": round(float(run.t[a] - h), 6)}
        m.update(current_metrics(w["I"][:, 0], w["I"][:, 1], w["T"][:, 0], w["T"][:, 1],
                                 p.T_max, h))
        m["peak_current_A"] = max(m["peak_current_left_A"], m["peak_current_right_A"])
        m["time_to_command_s"] = _time_to_command(run, seg, v_p, w_p)
        times = flip_times(run.t[a:b], w["phi"])
        m["flip_times_s"] = {c: (None if x is None else round(x - float(run.t[a] - h), 6))
                             for c, x in zip(CASTERS, times, strict=True)}
        m["flip_directions"] = dict(zip(CASTERS, flip_directions(run.t[a:b], w["phi"]),
                                        strict=True))
        if seg["kind"].startswith("turn"):
            m.update(_turn_metrics(run.t[a:b] - h, run.des[a:b, 1], w["X"], w["Y"], w["theta"]))
        segments.append(m)
    out["segments"] = segments
    times = [m["time_to_command_s"] for m in segments]
    reached = [x for x in times if x is not None]
    out["transfer_time_s"] = float(sum(reached)) if len(reached) == len(times) else None
    for m in segments:
        label = m["kind"] + (f"_after_{m['after']}" if m["after"] else "")
        for key, value in m.items():
            if key not in ("kind", "after"):
                out[f"{label}_{key}"] = value
    return out


def _first(segments: list[dict], test) -> dict | None:
    return next((m for m in segments if test(m)), None)


def target_measures(case: Mapping[str, Any], unfiltered: Mapping[str, Any]) -> dict[str, Any]:
    """The figures of issue 10's targets for a case beside the unfiltered run
    of the same scenario, mass and seed (both as `measures` gives them).

    Returns:
        time_at_torque_limit_s; turn_peak_ratio, turn_rms_ratio (the first turn
        on the spot); reversal_peak_ratio (the largest over the changes of
        driving direction, each against the same segment unfiltered);
        reversal_over_turn_peak (the largest reversal peak over the unfiltered
        turn's peak); turn_yaw_fraction, turn_centre_travel_m; reversal_flip_s
        (the latest first flip of any caster in a reversal, inf when one does
        not flip); reversal_flip_directions (per reversal, the casters' ways);
        worst_peak_ratio (the largest peak-current ratio over all segments: a
        tuning study's effort). A figure whose segments the scenario lacks is
        None.

    Raises:
        MilError: the two runs are not of the same scenario.
    """
    if case["scenario"] != unfiltered["scenario"]:
        raise MilError(f"target_measures: a {case['scenario']} case against an unfiltered "
                       f"{unfiltered['scenario']} run")
    segs, base = case["segments"], unfiltered["segments"]
    out: dict[str, Any] = {"time_at_torque_limit_s": case["time_at_torque_limit_s"]}

    def is_turn(m: dict) -> bool:
        return m["kind"].startswith("turn")
    turn, turn0 = _first(segs, is_turn), _first(base, is_turn)
    if turn is not None and turn0 is not None:
        out["turn_peak_ratio"] = turn["peak_current_A"] / turn0["peak_current_A"]
        out["turn_rms_ratio"] = turn["rms_current_A"] / turn0["rms_current_A"]
        out["turn_yaw_fraction"] = turn["yaw_fraction"]
        out["turn_centre_travel_m"] = turn["centre_travel_m"]
    else:
        out.update(turn_peak_ratio=None, turn_rms_ratio=None, turn_yaw_fraction=None,
                   turn_centre_travel_m=None)
    ratios, peaks, flips, ways, every = [], [], [], {}, []
    for m, m0 in zip(segs, base, strict=False):
        if (m0["kind"], m0["after"]) != (m["kind"], m["after"]):
            continue
        every.append(m["peak_current_A"] / m0["peak_current_A"])
        if (m["kind"], m["after"]) not in REVERSALS:
            continue
        ratios.append(every[-1])
        peaks.append(m["peak_current_A"])
        flips += [math.inf if x is None else x for x in m["flip_times_s"].values()]
        ways[f"{m['kind']}_after_{m['after']}"] = [m["flip_directions"][c] for c in CASTERS]
    out["reversal_peak_ratio"] = max(ratios) if ratios else None
    out["reversal_over_turn_peak"] = (max(peaks) / turn0["peak_current_A"]
                                      if peaks and turn0 is not None else None)
    out["reversal_flip_s"] = max(flips) if flips else None
    out["reversal_flip_directions"] = ways
    out["worst_peak_ratio"] = max(every) if every else None
    return out


def target_failures(figures: Mapping[str, Any]) -> list[str]:
    """The targets (TARGETS) that `figures` (target_measures) miss, in words
    with the figure; a figure that is None (the scenario lacks its segment)
    is not judged."""
    failed = []
    for key, (op, bound, words) in TARGETS.items():
        value = figures.get(key)
        if value is None:
            continue
        ok = value <= bound if op == "<=" else value >= bound
        if not ok:
            failed.append(f"{words}: {key} = {value:.4g}")
    return failed


# The worst of the seeds is what a target must survive: the largest of the
# figures bounded from above, the smallest of those bounded from below.
def _worst(key: str, values: list[Any]) -> Any:
    values = [v for v in values if v is not None]
    if not values:
        return None
    return min(values) if TARGETS[key][0] == ">=" else max(values)


def target_table(masses: list[float], seeds: list[int],
                 filters: tuple[str, ...] = ("paper", "feedback", "off")) -> list[dict[str, Any]]:
    """Issue 10's target figures on S_FIELD, per filter and mass, the worst
    over `seeds` (the unfiltered run against itself gives its own figures:
    ratios of 1).

    Returns:
        One row per (filter, mass): filter, mass_kg, seeds, every key of
        TARGETS, and flips_agree (every seed's casters flipped the same ways).
    """
    rows = []
    for kind in filters:
        for mass in masses:
            figs = []
            for seed in seeds:
                base = run_case(Case("S_FIELD", mass, seed, "off"))
                case = base if kind == "off" else run_case(Case("S_FIELD", mass, seed, kind))
                figs.append(target_measures(case, base))
            rows.append({"filter": kind, "mass_kg": mass, **worst_of(figs),
                         "seeds": ",".join(str(s) for s in seeds)})
    return rows


def worst_of(figures: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """What a set of runs (target_measures of each) gives for the targets:
    every key of TARGETS, the worst over the runs; flips_agree (every run's
    casters flipped the same ways); misses (how many targets the worst
    figures miss, the flips disagreeing one more)."""
    row: dict[str, Any] = {key: _worst(key, [f[key] for f in figures]) for key in TARGETS}
    ways = [f["reversal_flip_directions"] for f in figures]
    row["flips_agree"] = all(w == ways[0] for w in ways)
    row["misses"] = len(target_failures(row)) + (not row["flips_agree"])
    return row


def markdown_table(rows: Sequence[Mapping[str, Any]], keys: list[str]) -> str:
    """`rows` as a Markdown table of the columns `keys` (numbers to 3 digits, None as –)."""
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for row in rows:
        cells = [("–" if row.get(k) is None else f"{row[k]:.3g}" if isinstance(row[k], float)
                  else str(row[k])) for k in keys]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """`python -m as_mil.case`: issue 10's target table as Markdown.

    Returns:
        0; 2 for a bad command line; 130 interrupted.
    """
    import argparse
    import sys
    p = argparse.ArgumentParser(prog="python -m as_mil.case", description=target_table.__doc__)
    p.add_argument("--mass", default="150,200,250", help="kg, comma-separated")
    p.add_argument("--seed", default="1,2,3", help="comma-separated")
    args = p.parse_args(argv)
    try:
        masses = [float(x) for x in args.mass.split(",")]
        seeds = [int(x) for x in args.seed.split(",")]
    except ValueError:
        p.error("--mass takes numbers, --seed integers, comma-separated")
    try:
        rows = target_table(masses, seeds)
    except (MilError, ValueError) as error:
        p.error(str(error))
    except KeyboardInterrupt:
        print("python -m as_mil.case: interrupted", file=sys.stderr)
        return 130
    print(markdown_table(rows, ["filter", "mass_kg", *TARGETS, "flips_agree", "misses"]), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
