"""What a study found: per parameter set its worst figures over the masses and
seeds (:func:`parameter_sets`), the best set (the fewest targets missed, then
the shortest transfer time, then the lowest effort; ties: the filter's own
settings), and its files beside study.csv: ``pareto.png`` (effort against
transfer time, the Pareto front, the paper's w_max trade-off of §3.1),
``best.yaml`` (the chosen set as rosparam YAML for path_filter_node) and
``targets.md`` (issue 10's target table for no filter, the filter's own
settings and the chosen set, the worst over the seeds per mass)."""
from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..case import CASE_FILTERS, TARGETS, markdown_table, worst_of
from ..filters import filter_values
from ..outputs import written_atomically
from .spec import Key, StudySpec, Task, point_key
from .table import STUDY_CSV

PARETO_PNG, BEST_YAML, TARGETS_MD = "pareto.png", "best.yaml", "targets.md"
Figures = Callable[[Mapping[str, str]], dict[str, Any] | None]  # a finished row -> its figures


@dataclass
class Outcome:
    """What a study did: the runs, the failed ones, the files written."""

    runs: int = 0
    ran: int = 0
    failed: list[str] = field(default_factory=list)
    best: dict[str, Any] | None = None
    files: list[str] = field(default_factory=list)
    table: str = ""


def parameter_sets(spec: StudySpec, rows: Mapping[Key, Mapping[str, str]],
                   figures: Figures) -> list[dict[str, Any]]:
    """Every parameter set of the study's filter in `rows` (the table's), with
    its figures over the study's masses and seeds (worst over them; `figures`:
    a finished row's, beside its unfiltered run)."""
    want = {(float(m), int(s)) for m in spec.masses for s in spec.seeds}
    groups: dict[Key, list[Mapping[str, str]]] = {}
    for (scenario, filt, mass, seed, params), row in rows.items():
        if filt == spec.filter and scenario == spec.scenario and (mass, seed) in want:
            groups.setdefault(point_key(dict(params)), []).append(row)
    settings = point_key(spec.values({}))
    out = []
    for key, group in groups.items():
        pairs = [(r, f) for r, f in ((r, figures(r)) for r in group) if f is not None]
        figs = [f for _, f in pairs]
        point: dict[str, Any] = {"params": dict(key[4]), "runs": len(group),
                                 "complete": len(figs) == len(want),
                                 "settings": key == settings}
        if figs:
            times = [f["transfer_time_s"] for f in figs]
            point.update(worst_of(figs))
            point["effort"] = max(f["effort"] for f in figs)
            point["transfer_time_s"] = math.inf if None in times else max(times)
            point["turn_ok"] = all(f["turn_ok"] is not False for f in figs)
            point["by_mass"] = {m: worst_of([f for r, f in pairs if float(r["mass_kg"]) == m])
                                for m in sorted({float(r["mass_kg"]) for r, _ in pairs})}
        out.append(point)
    return out


def write_summaries(spec: StudySpec, rows: Mapping[Key, Mapping[str, str]], figures: Figures,
                    baselines: list[Task], outcome: Outcome,
                    echo: Callable[[str], None]) -> None:
    """The best of the sets with every run finished into `outcome`, and the
    files pareto.png, best.yaml and targets.md of it (none without such a set)."""
    points = [p for p in parameter_sets(spec, rows, figures) if p["complete"]]
    out = spec.out
    unfiltered = [figures(rows[t.key]) for t in baselines]
    base_figs = [f for f in unfiltered if f]
    if not points:
        echo("study: no parameter set has every run finished: no best.yaml")
        return
    # ties: the filter's own settings, which need no change
    best = min(points, key=lambda p: (p["misses"], p["transfer_time_s"], p["effort"],
                                      not p["settings"]))
    outcome.best = best
    title = (f"{spec.scenario}, {spec.filter} filter, {listed(spec.masses)} kg, seeds "
             f"{listed(spec.seeds)}: {len(points)} parameter sets")
    times = [f["transfer_time_s"] for f in base_figs if f["transfer_time_s"] is not None]
    pareto_plot(points, best, max(times, default=math.inf), title,
                os.path.join(out, PARETO_PNG), spec.varied)
    write_best_yaml(best, spec, os.path.join(out, BEST_YAML))
    lines: list[dict[str, Any]] = []
    for label, figs_by_mass in [("off", {m: worst_of([f for f, t in zip(unfiltered, baselines,
                                                                       strict=True)
                                                      if f and t.case.mass == m])
                                         for m in spec.masses}),
                                *[(f"{spec.filter} (its settings)", p["by_mass"])
                                  for p in points if p["settings"] and p is not best],
                                (f"{spec.filter} (best" + (": its settings)"
                                                           if best["settings"] else ")"),
                                 best["by_mass"])]:
        for mass, row in figs_by_mass.items():
            lines.append({"filter": label, "mass_kg": mass, **row})
    keys = ["filter", "mass_kg", *TARGETS, "flips_agree", "misses"]
    table = markdown_table(lines, keys)
    outcome.table = table
    text = (f"# Targets: {title}\n\nWorst over seeds {listed(spec.seeds)} per mass; "
            f"best: {shown(best['params'])}\n\n{table}")
    with written_atomically(os.path.join(out, TARGETS_MD)) as tmp, open(tmp, "w") as f:
        f.write(text)
    outcome.files = [os.path.join(out, n) for n in (STUDY_CSV, PARETO_PNG, BEST_YAML,
                                                     TARGETS_MD)]
    feasible = sum(1 for p in points if p["misses"] == 0)
    varied = {k: best["params"][k] for k in spec.varied} or best["params"]
    echo(f"study: {len(points)} parameter sets, {feasible} meeting every target; best "
         f"(misses {best['misses']}, effort {best['effort']:.3f}, transfer time "
         f"{best['transfer_time_s']:.3f} s): {shown(varied)}")
    echo(table.rstrip())
    echo("study: wrote " + ", ".join(outcome.files))


def listed(values: Iterable[Any]) -> str:
    """Numbers as a list of the command line's (150,200,250)."""
    return ",".join(f"{v:g}" for v in values)


def shown(params: Mapping[str, float]) -> str:
    """A parameter set in words (torque_share=0.3, lead_angle=0.6)."""
    return ", ".join(f"{k}={v:.6g}" for k, v in params.items())


def yaml_float(value: float) -> str:
    """A float as YAML 1.1 (rosparam's) reads it back as one: with a dot, and
    an exponent with its sign ("1.0e-05", not "1e-05", which is a string there)."""
    text = repr(float(value))
    if "e" in text and "." not in text.split("e")[0]:
        mantissa, exponent = text.split("e")
        text = f"{mantissa}.0e{exponent}"
    return text


def write_best_yaml(best: Mapping[str, Any], spec: StudySpec, path: str) -> None:
    """The best parameter set as rosparam YAML for path_filter_node, on top of
    config/devkit.yaml: the estimator, the filter's settings and every
    parameter of the study (written atomically)."""
    from path_filter.parameters import BY_NAME, feedback_settings
    keys = list(feedback_settings()) if spec.filter == "feedback" else []
    keys += [k for k in best["params"] if k not in keys]
    values = filter_values(CASE_FILTERS[spec.filter], best["params"])
    lines = [f"# path_filter_node settings from the tuning study in {spec.out} "
             f"({spec.filter} filter, {spec.scenario}, {listed(spec.masses)} kg, seeds "
             f"{listed(spec.seeds)}).",
             f"# Worst over them: effort {best['effort']:.4g} (peak-current ratio), transfer "
             f"time {best['transfer_time_s']:.4g} s, targets missed {best['misses']}.",
             "# Load it on top of devkit.yaml: rosparam load best.yaml /path_filter",
             f"estimator: {'measured' if spec.filter == 'feedback' else 'paper'}"]
    for key in keys:
        if key == "estimator":
            continue
        unit = BY_NAME[key].unit
        lines.append(f"{key}: {yaml_float(values[key])}" + (f"  # {unit}" if unit else ""))
    with written_atomically(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


def pareto_front(points: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The points no other beats in both effort and transfer time, by transfer time."""
    front = []
    for p in points:
        beaten = any(q["effort"] <= p["effort"] and q["transfer_time_s"] <= p["transfer_time_s"]
                     and (q["effort"] < p["effort"] or q["transfer_time_s"] < p["transfer_time_s"])
                     for q in points)
        if not beaten:
            front.append(p)
    return sorted(front, key=lambda p: (p["transfer_time_s"], p["effort"]))


def pareto_plot(points: Sequence[Mapping[str, Any]], best: Mapping[str, Any], unfiltered_time: float,
                title: str, path: str, varied: Sequence[str] = ()) -> None:
    """Effort (the worst peak-current ratio) against transfer time, one point per
    parameter set: those meeting every target, those whose turn fails, the rest;
    the Pareto front, the best (its `varied` parameters named), the filter's
    settings and the unfiltered run (written atomically)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    finite = [p for p in points if math.isfinite(p["transfer_time_s"])]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    groups = [("every target met", "C2", "o", lambda p: p["misses"] == 0),
              ("turn fails", "C3", "x", lambda p: not p["turn_ok"]),
              ("other targets missed", "C1", "o", lambda p: p["misses"] > 0 and p["turn_ok"])]
    for label, color, marker, test in groups:
        chosen = [p for p in finite if test(p)]
        if chosen:
            ax.scatter([p["transfer_time_s"] for p in chosen], [p["effort"] for p in chosen],
                       c=color, marker=marker, s=22, alpha=0.8, label=f"{label} ({len(chosen)})")
    front = pareto_front(finite)
    if front:
        ax.step([p["transfer_time_s"] for p in front], [p["effort"] for p in front], "k-",
                where="post", lw=0.8, alpha=0.6, label="Pareto front")
    for p in finite:
        if p["settings"]:
            ax.scatter([p["transfer_time_s"]], [p["effort"]], s=90, facecolors="none",
                       edgecolors="C0", linewidths=1.5, label="the filter's settings")
    if math.isfinite(best["transfer_time_s"]):
        ax.scatter([best["transfer_time_s"]], [best["effort"]], marker="*", s=220, c="gold",
                   edgecolors="k", zorder=5,
                   label="best: " + shown({k: best["params"][k] for k in varied}
                                          or best["params"]))
    if math.isfinite(unfiltered_time):
        ax.scatter([unfiltered_time], [1.0], marker="D", c="k", s=40,
                   label="no filter (the masses where it reaches every command)")
    ax.set_xlabel("transfer time, s (worst over masses and seeds: the sum of the segments' "
                  "times to reach the command)", fontsize=8)
    ax.set_ylabel("effort: worst peak-current ratio over the segments\n(against the "
                  "unfiltered run of the same mass and seed)", fontsize=8)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="best")
    fig.tight_layout()
    try:
        with written_atomically(path) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        plt.close(fig)
