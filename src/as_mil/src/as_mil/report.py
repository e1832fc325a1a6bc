"""What a calibration writes: the calibrated plant as rosparam YAML, the
report, and the plots of measured against model engine data per segment,
before and after. Every file is written atomically (as_mil.outputs)."""
from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from typing import Any

from as_sim.params import plant_spec

from .fit import MAX_HALF_WIDTH, FitResult
from .measured import MeasuredRun
from .outputs import written_atomically
from .replay import ModelSeries
from .study.results import yaml_float

PLANT_YAML, REPORT_MD, PLOTS = "plant.yaml", "report.md", "plots"


def write_plant_yaml(path: str, result: FitResult, known: Mapping[str, Any],
                     bags: Sequence[str]) -> None:
    """The plant for `devkit.launch plant_params:=` (and PlantParams.from_yaml):
    the values given as known (--set, --plant-params) and the
    fitted ones the bags determine; the others are named in comments, at
    their start values, which the readers' defaults are. The mass is each
    launch's own (its mass:=), not written."""
    lines = [f"# The plant calibrated from {len(bags)} bag{'s' if len(bags) != 1 else ''} "
             f"({', '.join(os.path.basename(b) for b in bags)}) by as_mil calibrate.",
             "# Load with: devkit.launch plant_params:=THIS (rosparam, engine_sim_node's "
             "parameters), or as_sim.PlantParams.from_yaml.",
             "# The mass is not here: give it to each launch or run (mass:=, --mass)."]
    given = {k: v for k, v in known.items() if k != "m" and k not in result.calibrated}
    if given:
        lines.append("# given (measured or known):")
        for name, value in given.items():
            lines.append(f"{name}: {_yaml(value)}  # {plant_spec(name).unit or '-'}".rstrip())
    lines.append("# fitted (determined by the bags; 95 % intervals in report.md):")
    for p in result.parameters:
        if p.determined and p.value is not None:
            lines.append(f"{p.name}: {yaml_float(p.value)}  # {plant_spec(p.name).unit or '-'}, "
                         f"95 % interval {p.low:.4g} to {p.high:.4g}")
    for p in result.parameters:
        if not p.determined:
            lines.append(f"# {p.name}: not determined by these bags ({p.why}); left at its "
                         f"start value {p.start:g}")
    with written_atomically(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")


def _yaml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return yaml_float(value)
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_yaml(v) for v in value) + "]"
    return str(value)


def parameter_rows(result: FitResult, truth: Mapping[str, float] | None = None) -> list[dict]:
    """The report's table of parameters (with the truth beside them, where known)."""
    rows = []
    for p in result.parameters:
        row: dict[str, Any] = {"parameter": p.name, "unit": plant_spec(p.name).unit or "-",
                               "start": f"{p.start:.4g}"}
        if p.determined and p.value is not None:
            row["fitted"] = f"{p.value:.4g}"
            row["95 % interval"] = f"{p.low:.4g} to {p.high:.4g}"
            row["determined"] = "yes"
        else:
            row["fitted"] = "–"
            row["95 % interval"] = "–"
            row["determined"] = f"no: {p.why}"
        row["effect"] = f"{p.effect:.2g}"
        if truth is not None and p.name in truth:
            row["truth"] = f"{truth[p.name]:.4g}"
            if p.value is not None and p.low is not None and p.high is not None:
                row["error"] = f"{100 * (p.value / truth[p.name] - 1):+.2f} %" \
                    if truth[p.name] else f"{p.value - truth[p.name]:+.3g}"
                row["truth inside"] = "yes" if p.low <= truth[p.name] <= p.high else "NO"
        rows.append(row)
    return rows


def markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """Rows as a Markdown table (columns: every key, in order of appearance)."""
    keys: list[str] = []
    for row in rows:
        keys += [k for k in row if k not in keys]
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for row in rows:
        lines.append("| " + " | ".join(str(row.get(k, "")) for k in keys) + " |")
    return "\n".join(lines) + "\n"


def error_rows(runs: Sequence[MeasuredRun], start: Mapping[str, Mapping[str, float]],
               fitted: Mapping[str, Mapping[str, float]]) -> list[dict]:
    """Per run: the current and speed RMS errors of the start and the calibrated model."""
    rows = []
    for run in runs:
        a, b = start[run.name], fitted[run.name]
        rows.append({"bag": run.name, "mass_kg": f"{run.mass:g}",
                     "current RMS error, start": f"{100 * a['current_rms_error']:.2f} %",
                     "current RMS error, calibrated": f"{100 * b['current_rms_error']:.2f} %",
                     "speed RMS error, start": f"{100 * a['speed_rms_error']:.2f} %",
                     "speed RMS error, calibrated": f"{100 * b['speed_rms_error']:.2f} %"})
    return rows


def write_report(path: str, result: FitResult, runs: Sequence[MeasuredRun],
                 left_out: Sequence[str], where: str, validation: Sequence[dict] = (),
                 plots: Sequence[str] = ()) -> str:
    """report.md; returns its text."""
    determined = [p for p in result.parameters if p.determined]
    undetermined = [p for p in result.parameters if not p.determined]
    text = [
        "# Calibration of the vehicle model",
        "",
        f"{len(runs)} bag{'s' if len(runs) != 1 else ''}, "
        f"{sum(int(r.used.sum()) for r in runs)} engine-data samples in "
        f"{sum(len(r.windows) for r in runs)} whole segments; {result.replays} replays "
        f"({result.ran} run, the rest from the cache) on {where}, {result.rounds} round"
        f"{'s' if result.rounds != 1 else ''} of least squares, {result.wall_s:.1f} s. "
        f"Cost (half the sum of squared normalised residuals) {result.cost_start:.4g} at the "
        f"start, {result.cost:.4g} calibrated.",
        "",
        f"A parameter is *determined* when its replays change with it and its 95 % interval "
        f"lies within +-{100 * MAX_HALF_WIDTH:g} % of its value (for I_0, which may well be "
        f"0: of a tenth of the RMS measured current) (the covariance of the fit "
        f"from its Jacobian, inflated {result.inflation:.3g}x for the residuals' correlation "
        "from sample to sample). One that is not is left at its start value and named here; "
        "it gets no number.",
        "",
        "## Parameters",
        "",
        markdown(parameter_rows(result)),
    ]
    if undetermined:
        text += ["Not determined by these bags: " + "; ".join(
            f"{p.name} ({p.why})" for p in undetermined) + ".", ""]
    if not determined:
        text += ["**No parameter is determined by these bags: plant.yaml holds only what was "
                 "given.**", ""]
    text += ["## Errors of the replays (RMS error over the RMS measured value)", "",
             markdown(error_rows(runs, result.start_errors, result.fitted_errors))]
    if validation:
        text += ["## Bags not fitted on (prediction)", "",
                 "The floor: how far two replays of the calibrated model that differ only in "
                 "the draw of the floor's micro-slip are apart. A bag's own draw is unknown, so "
                 "even the true model scores about the floor against it; where the casters flip "
                 "(reversals), when they flip is that draw's, and an error near the floor is all "
                 "any model can do sample by sample.", "", markdown(validation)]
    if left_out:
        text += ["## Left out of the fit", ""] + [f"- {line}" for line in left_out] + [""]
    if plots:
        text += ["## Plots", ""] + [f"- {os.path.relpath(p, os.path.dirname(path))}"
                                    for p in plots] + [""]
    body = "\n".join(text)
    with written_atomically(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(body)
    return body


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")


def plot_segments(folder: str, run: MeasuredRun, before: ModelSeries,
                  after: ModelSeries) -> list[str]:
    """Per whole segment of `run`: measured against model currents and wheel
    speeds, before (the start plant) and after the calibration."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(folder, exist_ok=True)
    t = run.t[run.used]
    current, speed = run.current[run.used], run.speed[run.used]
    written = []
    for i, (label, a, b) in enumerate(run.windows):
        sel = (t >= a) & (t < b)
        if not sel.any():
            continue
        fig, axes = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
        for col, (model, title) in enumerate(((before, "start plant"),
                                              (after, "calibrated plant"))):
            for side, name in enumerate(("left", "right")):
                axes[0, col].plot(t[sel], current[sel, side], f"C{side}", lw=1.2,
                                  label=f"measured {name}")
                axes[0, col].plot(t[sel], model.current[sel, side], f"C{side}--", lw=1.0,
                                  label=f"model {name}")
                axes[1, col].plot(t[sel], speed[sel, side], f"C{side}", lw=1.2)
                axes[1, col].plot(t[sel], model.speed[sel, side], f"C{side}--", lw=1.0)
            axes[0, col].set_title(title, fontsize=9)
            axes[0, col].set_ylabel("motor current, A")
            axes[1, col].set_ylabel("wheel speed, rad/s")
            axes[1, col].set_xlabel("t, s (plant clock)")
            axes[0, col].legend(fontsize=7, loc="best")
        for ax in axes.ravel():
            ax.grid(alpha=0.3)
        fig.suptitle(f"{run.name}, segment {i} ({label}): measured against model", fontsize=10)
        fig.tight_layout()
        path = os.path.join(folder, f"{_slug(run.name)}_segment{i}_{_slug(label)}.png")
        try:
            with written_atomically(path) as tmp:
                fig.savefig(tmp, dpi=90, format="png")
        finally:
            plt.close(fig)
        written.append(path)
    return written
