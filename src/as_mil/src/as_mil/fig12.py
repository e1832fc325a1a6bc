"""`fig12`: the paper's Fig. 12 from the model: the motor currents of a CW
turn on the spot after driving forward (S_TURN), without and with the Path
Filter, for the rigid model beside the compliant one (docs/compliance.md).

It prints, per model, the break-away peak, the current's oscillation after
it (frequency and damping measured from its extrema, and as the linearised
model predicts them), the first amplitude with the filter against the one
without, and the real-time factor of each run; --plot draws the figure,
--json writes the numbers.

Exit status as `mil`: 0 done; 2 a usage error, in one line; 1 a run that
failed; 130 interrupted (no partial output file).
"""
from __future__ import annotations

import argparse
import math
import os
from dataclasses import dataclass
from typing import Any

from as_core.profiles import scenario
from as_sim.params import PlantParams
from node_kit.argtypes import seed

from .compliance import Oscillation, current_oscillation, decay, yaw_mode
from .filters import FILTERS
from .mil import MilRun, run_mil
from .mil_cli import Parser, distinct_outputs, mass, output, plant_params, run_command
from .outputs import write_json, written_atomically

MODELS = ("rigid", "compliant")
MOTORS = ("left", "right")
WINDOW = (5.0, 10.0)          # the turn command's start to its hold's end, s
SETTLE = (9.0, 10.0)          # the held turn, s: where the currents have settled
SWING, AMPLITUDE = 0.5, 1.0   # A: a turning point's hysteresis; an extremum that counts


@dataclass
class Figure:
    """The four runs of the figure: runs[model][filter]."""

    params: dict[str, PlantParams]
    filter: str
    runs: dict[str, dict[str, MilRun]]


def make_runs(rigid: PlantParams, filt: str = "reference", seed: int = 1,
              fmu_path: str | None = None, **compliant: Any) -> Figure:
    """S_TURN (CW) for the rigid model and the compliant one, off and with `filt`.

    Args:
        rigid: the rigid model's parameters (compliance is set to 0).
        filt: "reference" or "fmu", the filter of the filtered runs.
        seed: the micro-slip noise seed.
        fmu_path: the Path Filter FMU for filt = "fmu".
        compliant: overrides of the compliant model (compliance = 1 implied).

    Raises:
        AsSimError: a bad parameter, filter or FMU.
    """
    params = {"rigid": rigid.with_overrides(compliance=0),
              "compliant": rigid.with_overrides(**{**compliant, "compliance": 1})}
    profile = scenario("S_TURN", direction=-1)
    runs = {model: {f: run_mil(profile, p, f, seed, fmu_path=fmu_path) for f in ("off", filt)}
            for model, p in params.items()}
    return Figure(params, filt, runs)


def oscillations(run: MilRun) -> list[Oscillation]:
    """Both motor currents' oscillation after the break-away peak (L, R)."""
    return [current_oscillation(run.t, run.state["I"][:, side], WINDOW, SETTLE, swing=SWING,
                                amplitude=AMPLITUDE) for side in (0, 1)]


def first_amplitude(run: MilRun) -> float:
    """The larger of the two motors' first extremum after the break-away peak, A."""
    firsts = [abs(o.extrema[0].deviation) for o in oscillations(run) if o.extrema]
    return max(firsts, default=0.0)


def measurements(fig: Figure) -> dict:
    """The figure's numbers: per model and filter, per motor."""
    out: dict[str, Any] = {"filter": fig.filter, "models": {}}
    for model, runs in fig.runs.items():
        entry: dict[str, Any] = {}
        try:
            mode = yaw_mode(fig.params[model])
            entry["predicted"] = {"frequency_hz": round(mode.frequency, 4),
                                  "damping": round(mode.damping, 4)}
        except ValueError as error:
            entry["predicted"] = {"none": str(error)}
        for filt, run in runs.items():
            motors = {}
            for name, osc in zip(MOTORS, oscillations(run), strict=True):
                counted = osc.within(3.0, AMPLITUDE)
                measured: dict[str, float] = {}
                if len(osc.extrema) >= 3:
                    f, zeta = decay(osc.extrema[:3])
                    measured = {"frequency_hz": round(f, 4), "damping": round(zeta, 4)}
                motors[name] = {
                    "settle_A": round(osc.settle, 3), "peak_A": round(osc.peak, 3),
                    "extrema": [[round(e.t, 3), round(e.deviation, 3)] for e in osc.extrema[:6]],
                    "extrema_of_1A_within_3s": len(counted),
                    "last_above_1A_s": round(osc.last_above, 3), "measured": measured}
            entry[filt] = {"motors": motors, "first_amplitude_A": round(first_amplitude(run), 3),
                           "real_time_factor": round(run.real_time_factor, 1)}
        off, on = entry["off"]["first_amplitude_A"], entry[fig.filter]["first_amplitude_A"]
        entry["first_amplitude_ratio"] = round(on / off, 3) if off else None
        out["models"][model] = entry
    return out


def plot(fig: Figure, path: str) -> None:
    """The Fig. 12-style plot, written atomically: currents of the left (red)
    and right (blue) motor, dashed without and solid with the filter, the
    rigid model above the compliant one."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(2, 1, figsize=(9, 7.5), sharex=True, sharey=True)
    for ax, model in zip(axes, MODELS, strict=True):
        for filt, style in (("off", "--"), (fig.filter, "-")):
            run = fig.runs[model][filt]
            label = "w/o filter" if filt == "off" else f"filter ({filt})"
            ax.plot(run.t, run.state["I"][:, 0], "r" + style, lw=1.2, label=f"left, {label}")
            ax.plot(run.t, run.state["I"][:, 1], "b" + style, lw=1.2, label=f"right, {label}")
        p = fig.params[model]
        drive = (f", k_drive {p.k_drive:g} N m/rad, c_drive {p.c_drive:g} N m s/rad"
                 if p.compliance else "")
        ax.set_title(f"{model}: S_TURN CW, {p.m:g} kg{drive}", fontsize=10)
        ax.set_ylabel("motor current, A")
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8, ncol=2)
    axes[-1].set_xlabel("t, s")
    axes[-1].set_xlim(4.5, 10.5)
    figure.tight_layout()
    try:
        with written_atomically(path) as tmp:
            figure.savefig(tmp, dpi=110, format=os.path.splitext(path)[1][1:].lower() or "png")
    finally:
        plt.close(figure)


def parser() -> argparse.ArgumentParser:
    """The command line of `fig12`."""
    p = Parser(prog="fig12", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter,
               epilog="--set applies to the compliant model (compliance = 1 is implied); "
                      "--rigid-set to both")
    p.add_argument("--mass", type=mass, default=200.0, help="total mass, kg (the paper's 200)")
    p.add_argument("--filter", choices=[f for f in FILTERS if f != "off"], default="reference",
                   help="the Path Filter of the filtered runs")
    p.add_argument("--fmu", help="the Path Filter FMU for --filter fmu (default: the built one)")
    p.add_argument("--seed", type=seed, default=1)
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a plant parameter of the compliant model (repeatable)")
    p.add_argument("--rigid-set", action="append", default=[], metavar="NAME=VALUE",
                   help="a plant parameter of both models (repeatable)")
    p.add_argument("--plot", type=output("plot"), help="write the figure here (.png, .pdf, ...)")
    p.add_argument("--json", type=output("json"), help="write the numbers here")
    return p


def main(argv: list[str] | None = None) -> int:
    """The command; returns the exit status (see the module's docstring)."""
    return run_command("fig12", _main, argv)


def _main(argv: list[str] | None) -> int:
    p = parser()
    args = p.parse_args(argv)
    distinct_outputs(p, args, ("--plot", "--json"))
    for option, items in (("--set", args.set), ("--rigid-set", args.rigid_set)):
        for item in items:
            if item.partition("=")[0].strip() == "compliance":
                p.error(f"argument {option}: {item!r}: fig12 sets compliance itself (0 for the "
                        "rigid model, 1 for the compliant one)")
    rigid = plant_params(p, args.mass, args.rigid_set, "--rigid-set", compliance=0)
    compliant = plant_params(p, args.mass, args.rigid_set + args.set, compliance=1)
    changed = {f: getattr(compliant, f) for f in PlantParams.names()
               if getattr(compliant, f) != getattr(rigid, f)}
    fig = make_runs(rigid, args.filter, args.seed, args.fmu, **changed)
    numbers = measurements(fig)
    if args.plot:
        plot(fig, args.plot)
    if args.json:
        write_json(numbers, args.json)
    for line in summary_lines(numbers):
        print(line)
    return 0


def summary_lines(numbers: dict) -> list[str]:
    """The printed summary: one line per model and filter, one per model's mode."""
    lines = []
    filt = numbers["filter"]
    for model, entry in numbers["models"].items():
        pred = entry["predicted"]
        predicted = (f"{pred['frequency_hz']:.3f} Hz, damping {pred['damping']:.3f}"
                     if "frequency_hz" in pred else "none (overdamped)")
        lines.append(f"{model}: linearised drive mode {predicted}; first amplitude with/without "
                     f"filter {_ratio(entry['first_amplitude_ratio'])}")
        for key in ("off", filt):
            run = entry[key]
            parts = []
            for name, m in run["motors"].items():
                meas = m["measured"]
                osc = (f"{meas['frequency_hz']:.3f} Hz, damping {meas['damping']:.3f}"
                       if meas else "no oscillation")
                parts.append(f"{name} peak {m['peak_A']:+.1f} A, {m['extrema_of_1A_within_3s']} "
                             f"extrema >= 1 A in 3 s, last >= 1 A at {m['last_above_1A_s']:.2f} s,"
                             f" {osc}")
            lines.append(f"  {key:>9}: first amplitude {run['first_amplitude_A']:.2f} A; "
                         + "; ".join(parts) + f"; {run['real_time_factor']:.0f}x real time")
    return lines


def _ratio(value: float | None) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.2f}"
