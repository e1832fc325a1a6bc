"""Tables (CSV, Markdown, JSON) and the Fig. 12 / Fig. 13 plots of an analysis."""
from __future__ import annotations

import csv
import json
import pathlib
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

import numpy as np

from .analysis import METRIC_KEYS, RunAnalysis, Vehicle, as_dict, measured_state
from .bagio import COMMAND, ENGINE, FILTERED, BagData

TABLE_KEYS = ("run", "index", "kind", "after", "start_s", "complete") + METRIC_KEYS + \
    ("oscillation_decay",)


def _fmt(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def markdown(rows: list[dict], keys: Iterable[str]) -> str:
    """A Markdown table of `rows`, one column per key ("–" for None).

    Args:
        rows: the table's rows, as dicts.
        keys: the columns, in order.
    """
    keys = list(keys)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(_fmt(r.get(k)) for k in keys) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def write_table(rows: list[dict], keys: Iterable[str], stem: pathlib.Path,
                notes: tuple[str, Sequence[str]] = ("", ())) -> None:
    """`stem`.csv and `stem`.md of `rows`.

    Args:
        rows: the table's rows, as dicts.
        keys: the columns, in order.
        stem: the path without suffix.
        notes: a heading and its lines, listed under the Markdown table when
            there are lines (what the table leaves out, and why).

    Raises:
        OSError: the files cannot be written.
    """
    keys = list(keys)
    with open(f"{stem}.csv", "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        for r in rows:
            writer.writerow({k: r.get(k) for k in keys})
    heading, lines = notes
    text = markdown(rows, keys)
    if lines:
        text += f"\n{heading}:\n\n" + "".join(f"- {line}\n" for line in lines)
    pathlib.Path(f"{stem}.md").write_text(text, encoding="utf-8")


def topic_csv_name(stem: str, topic: str) -> str:
    """The file name of a topic's CSV (write_topics): the stem, then the topic.

    Args:
        stem: the bag's name, or the name given in its place.
        topic: the topic, /velDes.
    """
    return f"{stem}{topic.replace('/', '_')}.csv"


def write_topics(bag: BagData, out: pathlib.Path, stem: str | None = None) -> None:
    """Every topic of the bag as its own CSV: t and the fields.

    Args:
        bag: the bag read.
        out: the folder (created if missing).
        stem: the files' name before the topic; the bag's name by default.

    Raises:
        OSError: the files cannot be written.
    """
    out.mkdir(parents=True, exist_ok=True)
    for name, topic in bag.topics.items():
        path = out / topic_csv_name(stem or bag.name, name)
        cols = [topic.t] + list(topic.fields.values())
        np.savetxt(path, np.column_stack(cols), delimiter=",", comments="",
                   header=",".join(["t"] + list(topic.fields)), fmt="%.9g")


def _plt() -> Any:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _segment_start(run: RunAnalysis, kind: str, after: str | None = None) -> float | None:
    """The start of the run's first whole segment of that kind (after that kind)."""
    for seg, m in zip(run.segments, run.metrics, strict=True):
        if m.complete and seg.kind == kind and (after is None or seg.after == after):
            return seg.start
    return None


# How each side of a comparison is drawn: its words and line style.
SIDE_STYLES = {"off": ("no filter", "--"), "on": ("paper's filter", "-"),
               "feedback": ("feedback filter", "-.")}


def _aligned(pair: dict[str, RunAnalysis], kind: str,
             after: str | None) -> Iterator[tuple[str, str, RunAnalysis, float]]:
    """(words, line style, run, segment start) of each run of the pair that has
    the segment whole: without a filter dashed, with the paper's solid, with
    the feedback filter dash-dotted."""
    for side, (words, style) in SIDE_STYLES.items():
        run = pair.get(side)
        t0 = _segment_start(run, kind, after) if run is not None else None
        if run is not None and t0 is not None:
            yield words, style, run, t0


def plot_currents(pair: dict[str, RunAnalysis], kind: str, path: pathlib.Path,
                  vehicle: Vehicle, after: str | None = None) -> bool:
    """Fig. 12: left and right motor currents around a segment's start,
    dashed without the filter, solid with it; grey the current at the torque
    limit (where the drives saturate).

    Args:
        pair: {"off": run, "on": run, "feedback": run}, any may be missing.
        kind, after: the segment (its kind, and the kind before it).
        path: the PNG to write.
        vehicle: for the current limit.

    Returns:
        False (and no file) when neither run has the segment whole.
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    drawn = False
    for label, style, run, t0 in _aligned(pair, kind, after):
        e = run.bag.topics[ENGINE]
        sel = (e.t >= t0 - 0.5) & (e.t <= t0 + 3.0)
        ax.plot(e.t[sel] - t0, e["current_left"][sel], "C0" + style, label=f"left, {label}")
        ax.plot(e.t[sel] - t0, e["current_right"][sel], "C3" + style, label=f"right, {label}")
        drawn = True
    if not drawn:
        plt.close(fig)
        return False
    for sign in (1.0, -1.0):
        ax.axhline(sign * vehicle.current_limit, color="0.6", lw=0.8,
                   label="torque limit" if sign > 0 else None)
    ax.set_xlabel(f"time from the start of the {kind.replace('_', ' ')}" +
                  (f" after {after}" if after else "") + ", s")
    ax.set_ylabel("motor current, A")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("Motor currents: no filter (dashed), the paper's Path Filter (solid), "
                 "the feedback filter (dash-dot)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def plot_state(pair: dict[str, RunAnalysis], kind: str, path: pathlib.Path,
               vehicle: Vehicle, after: str | None = None) -> bool:
    """Fig. 13: desired, filtered and measured v and w around a segment's start.

    Args:
        pair: {"off": run, "on": run, "feedback": run}, any may be missing.
        kind, after: the segment (its kind, and the kind before it).
        path: the PNG to write.
        vehicle: for the measured state from the motor speeds.

    Returns:
        False (and no file) when neither run has the segment whole.
    """
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    drawn = False
    for label, style, run, t0 in _aligned(pair, kind, after):
        bag = run.bag
        t_m, v_m, w_m = measured_state(bag, vehicle)
        for ax, key, meas in ((axes[0], "v", v_m), (axes[1], "w", w_m)):
            c = bag.topics[COMMAND]
            sel = (c.t >= t0 - 0.5) & (c.t <= t0 + 3.0)
            if not drawn:
                ax.plot(c.t[sel] - t0, c[key][sel], "k:", label="desired")
            if run.facts["filter"] and FILTERED in bag.topics:
                f = bag.topics[FILTERED]
                fs = (f.t >= t0 - 0.5) & (f.t <= t0 + 3.0)
                ax.plot(f.t[fs] - t0, f[key][fs], "C2" + style, label=f"filtered, {label}")
            ms = (t_m >= t0 - 0.5) & (t_m <= t0 + 3.0)
            ax.plot(t_m[ms] - t0, meas[ms], "C0" + style, label=f"measured, {label}")
        drawn = True
    if not drawn:
        plt.close(fig)
        return False
    axes[0].set_ylabel("v, m/s")
    axes[1].set_ylabel("ω, rad/s")
    axes[1].set_xlabel(f"time from the start of the {kind.replace('_', ' ')}" +
                       (f" after {after}" if after else "") + ", s")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title("Desired, filtered and measured motion")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def write_json(path: pathlib.Path, runs: list[RunAnalysis], failed: list[str],
               ratio_rows: list[dict], plots: list[str], exit_status: int) -> None:
    """summary.json: per run its facts, problems, notes, message counts and
    segments; the bags that could not be read; the ratios; the plots.

    Args:
        path: the JSON file.
        runs: the analysed runs.
        failed: the lines of the bags that could not be read.
        ratio_rows: the filter / no-filter ratios.
        plots: the plot files written.
        exit_status: the status analyze_bags ends with.

    Raises:
        OSError: the file cannot be written.
    """
    doc = {
        "exit_status": exit_status,
        "runs": [{"bag": r.bag.path, **r.facts, "problems": r.problems(),
                  "notes": r.bag.notes,
                  "messages": {k: len(v) for k, v in r.bag.topics.items()},
                  "segments": [as_dict(m) for m in r.metrics]} for r in runs],
        "unreadable": failed,
        "ratios_filter_over_no_filter": ratio_rows,
        "plots": plots,
    }
    path.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
