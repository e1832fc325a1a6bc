"""analyze_bags: motor currents with and without the Path Filter, from bags.

  analyze_bags bags/*.bag --out bags/analysis

Reads each bag with rosbags (no ROS needed), finds the profile's segments
from /velDes, computes per run and segment the peak and RMS currents, the
time at the torque limit, the time to reach the commanded motion, the
oscillation after break-away and (with ground truth) the caster flip times,
and the filter / no-filter ratios; writes tables (CSV, Markdown), per-topic
CSVs, summary.json and the Fig. 12 / Fig. 13 plots into --out.
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import pathlib
import sys

from .analysis import Vehicle, as_dict, find_segments, ratios, run_facts, segment_metrics
from .bagio import BagError, read_bag
from .report import TABLE_KEYS, markdown, plot_currents, plot_state, write_json, write_table, \
    write_topics


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="analyze_bags", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("bags", nargs="+", help="ROS 1 bags (simulated or from the real DevKit)")
    p.add_argument("--out", default="analysis", help="output folder")
    p.add_argument("--time", choices=("header", "record"), default="header",
                   help="time base: header stamps where set (default) or record time")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                   help="bags analysed in parallel")
    p.add_argument("--gear", type=float, default=Vehicle.gear, help="motor to wheel gear ratio")
    p.add_argument("--wheel-radius", type=float, default=Vehicle.wheel_radius, help="m")
    p.add_argument("--gauge", type=float, default=Vehicle.gauge, help="m")
    p.add_argument("--torque-limit", type=float, default=Vehicle.torque_limit, help="N m")
    return p


def analyse_one(job) -> dict:
    path, time_source, vehicle, out = job
    show = sys.stderr.isatty()

    def progress(fraction):
        if show:
            sys.stderr.write(f"\r{pathlib.Path(path).name}: {100 * fraction:5.1f}%")
            sys.stderr.flush()
    try:
        bag = read_bag(path, time_source, progress)
    except BagError as error:
        return {"path": path, "error": str(error)}
    result = {"path": path, "bag": bag, "facts": run_facts(bag), "segments": [], "metrics": []}
    if "/velDes" in bag.topics and "/engine_data" in bag.topics:
        result["segments"] = find_segments(bag)
        result["metrics"] = segment_metrics(bag, result["segments"], vehicle)
    write_topics(bag, out / "topics")
    return result


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    out = pathlib.Path(args.out)
    (out / "plots").mkdir(parents=True, exist_ok=True)
    vehicle = Vehicle(args.gear, args.wheel_radius, args.gauge, args.torque_limit)
    jobs = [(path, args.time, vehicle, out) for path in args.bags]
    if args.jobs > 1 and len(jobs) > 1:
        with multiprocessing.Pool(min(args.jobs, len(jobs))) as pool:
            results = pool.map(analyse_one, jobs)
    else:
        results = [analyse_one(job) for job in jobs]
    failed = [r for r in results if "error" in r]
    runs = [r for r in results if "error" not in r]
    for r in failed:
        print(f"analyze_bags: {r['error']}", file=sys.stderr)
    for r in runs:
        for line in r["bag"].problems:
            print(f"analyze_bags: {line}", file=sys.stderr)
    rows = [as_dict(m) for r in runs for m in r["metrics"]]
    write_table(rows, TABLE_KEYS, out / "summary")

    # pair runs with and without the filter, by mass where the names tell it
    ratio_rows, plots, pairs = [], [], {}
    for r in runs:
        pairs.setdefault(r["facts"]["mass_kg"], {}).setdefault(
            "on" if r["facts"]["filter"] else "off", r)
    for mass, pair in pairs.items():
        tag = f"{mass:g}kg" if mass is not None else "run"
        if "on" in pair and "off" in pair:
            for row in ratios(pair["on"]["metrics"], pair["off"]["metrics"]):
                ratio_rows.append({"mass_kg": mass, "with": pair["on"]["bag"].name,
                                   "without": pair["off"]["bag"].name, **row})
        kinds = {(s.kind, s.after) for r in pair.values() for s in r["segments"]}
        for kind, after in sorted(kinds):
            name = kind + (f"_after_{after}" if after else "")
            for fig, draw in (("fig12_currents", plot_currents), ("fig13_state", plot_state)):
                path = out / "plots" / f"{fig}_{tag}_{name}.png"
                extra = (vehicle,) if draw is plot_state else ()
                if draw(pair, kind, path, *extra, after=after):
                    plots.append(str(path))
    ratio_keys = ("mass_kg", "with", "without", "index", "kind", "after",
                  "peak_current_left_A", "peak_current_right_A", "rms_current_A",
                  "time_at_torque_limit_s", "time_to_command_s", "oscillation_amplitude")
    write_table(ratio_rows, ratio_keys, out / "ratios")
    write_json(out / "summary.json", runs, ratio_rows, plots)
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    print(markdown(rows, TABLE_KEYS))
    if ratio_rows:
        print("Ratios, filter / no filter:\n")
        print(markdown(ratio_rows, ratio_keys))
    print(f"tables: {out}/summary.md, {out}/ratios.md, {out}/summary.json; "
          f"plots: {out}/plots/ ({len(plots)})")
    return 1 if failed and not runs else 0
