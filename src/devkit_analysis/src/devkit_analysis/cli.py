"""analyze_bags: motor currents with and without the Path Filter, from bags.

  analyze_bags bags/*.bag --out bags/analysis

Reads each bag with rosbags (no ROS needed), finds the profile's segments
from /velDes, computes per run and segment the peak and RMS currents, the
time at the torque limit, the time to reach the commanded motion, the
oscillation after break-away and (with ground truth) the caster flip times,
and the filter / no-filter ratios; writes tables (CSV, Markdown), per-topic
CSVs, summary.json and the Fig. 12 / Fig. 13 plots into --out.

A segment is analysed only when the bag holds it whole: its start and end,
and /velDes, the engine data and (in a run with the filter) /velDesFil
throughout its window with no silence longer than --max-gap. Any other
segment is marked incomplete, with a line naming the bag, the topic and the
time span, and is left out of the ratios and the plots.
"""
from __future__ import annotations

import argparse
import fcntl
import glob
import multiprocessing
import os
import pathlib
import signal
import sys
from dataclasses import fields
from typing import NoReturn

from node_kit.argtypes import number, positive

from .analysis import (
    FILTER_KINDS,
    MAX_GAP,
    RunAnalysis,
    Vehicle,
    analyse_run,
    as_dict,
    ratios,
)
from .bagio import TOPICS, BagData, read_bag
from .errors import AnalysisError, UsageError, VehicleError
from .report import (
    TABLE_KEYS,
    markdown,
    plot_currents,
    plot_state,
    topic_csv_name,
    write_json,
    write_table,
    write_topics,
)

EXIT_STATUS = """exit status:
  0  every bag read and every segment analysed whole
  1  some bag unreadable or without a needed topic, or some segment incomplete
     (each named on stderr); the rest is analysed
  2  nothing analysable (no whole segment in any bag), or a bad command line
  130 interrupted (Ctrl-C)"""

PROG = "analyze_bags"
RATIO_KEYS = ("mass_kg", "filter", "with", "without", "index", "kind", "after",
              "peak_current_left_A", "peak_current_right_A", "rms_current_A",
              "time_at_torque_limit_s", "time_to_command_s", "oscillation_amplitude")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        """One line and exit status 2 instead of argparse's usage block.

        Args:
            message: argparse's words for what is wrong.
        """
        self.exit(2, f"{PROG}: {message} (see {PROG} --help)\n")


def _folder(text: str) -> str:
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty name is no folder (for this folder, give .)")
    return text


def parser() -> argparse.ArgumentParser:
    """The command line of analyze_bags."""
    p = _Parser(prog=PROG, description=__doc__, epilog=EXIT_STATUS,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    d = Vehicle()
    p.add_argument("bags", nargs="+",
                   help="ROS 1 bags (simulated or from the real DevKit; a quoted glob works too)")
    p.add_argument("--out", type=_folder, default="analysis",
                   help="output folder (created if missing)")
    p.add_argument("--time", choices=("header", "record"), default="header",
                   help="time base: header stamps where set (default) or record time")
    p.add_argument("--jobs", type=number(lambda n: n >= 1, "a whole number >= 1", int),
                   default=os.cpu_count() or 1, help="bags analysed in parallel")
    p.add_argument("--max-gap", type=positive, default=MAX_GAP,
                   help=f"s: a needed topic silent for longer inside a segment makes it "
                        f"incomplete (default {MAX_GAP:g})")
    p.add_argument("--gear", type=positive, default=d.gear, help="motor to wheel gear ratio")
    p.add_argument("--wheel-radius", type=positive, default=d.wheel_radius, help="m")
    p.add_argument("--gauge", type=positive, default=d.gauge, help="m")
    p.add_argument("--torque-limit", type=positive, default=d.torque_limit,
                   help="N m at the wheel")
    p.add_argument("--torque-per-ampere", type=positive, default=d.torque_per_ampere,
                   help="N m at the wheel per motor ampere (the current limit of Fig. 12)")
    return p


def expand(paths: list[str]) -> list[str]:
    """The bags named: each path as given, or what a (quoted) glob matches;
    a bag named twice (by two globs, say) counts once.

    Args:
        paths: the command line's bag arguments.

    Raises:
        UsageError: a path that does not exist, a glob that matches nothing.
    """
    out: list[str] = []
    for path in paths:
        if os.path.lexists(path):
            out.append(path)
        elif any(c in path for c in "*?["):
            matched = sorted(glob.glob(path))
            if not matched:
                raise UsageError(f"{path}: matches no file")
            out.extend(matched)
        else:
            raise UsageError(f"{path}: no such file")
    # the same bag twice would be two runs of one recording (and two workers
    # writing the same topic CSVs)
    seen: set[str] = set()
    unique = []
    for path in out:
        real = os.path.realpath(path)
        if real not in seen:
            seen.add(real)
            unique.append(path)
    return unique


OUT_FOLDERS = ("plots", "topics")


def output_folder(path: str) -> pathlib.Path:
    """--out, created with its plots/ and topics/ folders.

    Args:
        path: the --out argument.

    Raises:
        UsageError: it is a file, or it cannot be created.
    """
    out = pathlib.Path(path)
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {path}: is a file; give a folder (it is created if missing)")
    for sub in OUT_FOLDERS:
        if (out / sub).exists() and not (out / sub).is_dir():
            raise UsageError(f"--out {path}: {out / sub} is a file; the {sub} are written "
                             "into a folder of that name: move it, or give another --out")
    try:
        for sub in OUT_FOLDERS:
            (out / sub).mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise UsageError(f"--out {path}: cannot be created: {error.strerror}") from None
    return out


WRITTEN = ".analyze_bags_topics"  # in --out: the topic CSVs of the last call, one per line
# file names are bytes to the system: the list keeps any name a bag may have
LIST_ENCODING = {"encoding": "utf-8", "errors": "surrogateescape"}


def lock_output(out: pathlib.Path) -> int:
    """Hold `out` for this call: a second analyze_bags into the same folder
    would remove the first one's topic CSVs and list only its own. Released
    when the process ends.

    Args:
        out: the --out folder.

    Returns:
        The descriptor that holds the lock.

    Raises:
        UsageError: another analyze_bags writes into `out`.
    """
    try:
        fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
    except OSError as error:
        raise UsageError(f"--out {out}: cannot be read: {error.strerror}") from None
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise UsageError(f"--out {out}: another analyze_bags is writing into it; wait for "
                         "its end, or give another --out") from None
    except OSError:  # a file system without locks (some network ones): go on unguarded
        pass
    return fd


def remove_earlier_topics(out: pathlib.Path) -> None:
    """Remove the topic CSVs that the last call into `out` wrote (and only
    those: they are listed in `out`/WRITTEN), so that topics/ holds this
    call's bags alone; files of others stay. (draw_plots does the same for
    the plots.)

    Args:
        out: the --out folder.

    Raises:
        AnalysisError: a listed CSV cannot be removed.
    """
    try:
        listed = (out / WRITTEN).read_text(**LIST_ENCODING).splitlines()
    except OSError:
        return
    for name in listed:
        parts = pathlib.PurePath(name).parts
        # a file of topics/ as we wrote it: a hand-edited list reaches no further
        if len(parts) == 2 and parts[0] == "topics" and (out / name).is_file():
            try:
                (out / name).unlink()
            except OSError as error:
                raise AnalysisError(f"cannot write into --out {out}: {out / name} of the "
                                    f"last analysis cannot be removed: {error.strerror}") from None


def record_topics(out: pathlib.Path, names: list[str]) -> None:
    """List in `out`/WRITTEN the topic CSVs `names` (file names in topics/).

    Args:
        out: the --out folder.
        names: the CSVs of this call: before the analysis all it may write
            (an interrupted call leaves no CSV unlisted), after it those it wrote.

    Raises:
        OSError: the list cannot be written.
    """
    (out / WRITTEN).write_text("".join(f"topics/{n}\n" for n in sorted(set(names))),
                               **LIST_ENCODING)


def vehicle_of(args: argparse.Namespace) -> Vehicle:
    """The Vehicle of the command line's constants.

    Args:
        args: the parsed command line (one attribute per Vehicle field).

    Raises:
        UsageError: a constant that is not a finite number > 0, named by its option.
    """
    try:
        return Vehicle(**{f.name: getattr(args, f.name) for f in fields(Vehicle)})
    except VehicleError as error:
        raise UsageError(f"--{error.name.replace('_', '-')} {error.value!r}: it must be a "
                         f"finite number > 0") from None


def topic_stems(bags: list[str]) -> tuple[list[str], list[str]]:
    """The stem of each bag's topic CSVs: its name, numbered from the second
    bag of the same name on (a/run.bag and b/run.bag), so that no bag's CSVs
    overwrite another's; and a note for each such bag.

    Args:
        bags: the bag paths.
    """
    stems: list[str] = []
    notes: list[str] = []
    count: dict[str, int] = {}
    for path in bags:
        name = BagData(path).name
        count[name] = count.get(name, 0) + 1
        if count[name] == 1:
            stems.append(name)
            continue
        stems.append(f"{name}_{count[name]}")
        notes.append(f"{path}: a bag of the same name came before: its rows in the tables share "
                     f"the name {name}; its topic CSVs are {stems[-1]}_*.csv")
    return stems, notes


def analyse_one(job: tuple) -> RunAnalysis | str:
    """One bag read and analysed, its topics written as CSV; or the line that
    says why it could not be read.

    Args:
        job: (bag path, time source, Vehicle, max gap in s, output folder, the
            stem of its topic CSVs).
    """
    path, time_source, vehicle, max_gap, out, stem = job
    show = sys.stderr.isatty()

    def progress(fraction: float) -> None:
        if show:
            sys.stderr.write(f"\r{pathlib.Path(path).name}: {100 * fraction:5.1f}%")
            sys.stderr.flush()
    try:
        run = analyse_run(read_bag(path, time_source, progress), vehicle, max_gap)
        write_topics(run.bag, out / "topics", stem)
    except AnalysisError as error:
        return str(error)
    except OSError as error:
        return f"{path}: cannot write its topics into {out / 'topics'}: {error.strerror}"
    # a bag no rule above foresaw must not take the other bags down with it
    except Exception as error:  # noqa: BLE001
        return f"{path}: the analysis failed ({type(error).__name__}: {error}); please report it"
    return run


def _quiet_worker() -> None:
    # Ctrl-C is the parent's to handle: workers that get it too would each
    # print a traceback
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def analyse_all(jobs: list[tuple], n_jobs: int) -> list[RunAnalysis | str]:
    """analyse_one over the jobs, in parallel processes where it pays.

    Args:
        jobs: one analyse_one job per bag.
        n_jobs: how many processes at the most.
    """
    if n_jobs > 1 and len(jobs) > 1:
        with multiprocessing.Pool(min(n_jobs, len(jobs)), initializer=_quiet_worker) as pool:
            return pool.map(analyse_one, jobs)
    return [analyse_one(job) for job in jobs]


def pair_ratios(runs: list[RunAnalysis]) -> tuple[dict, list[dict], list[str]]:
    """Runs grouped by mass (without a filter, with the paper's, with the
    feedback filter: SIDES), the ratio rows of each filtered run against the
    unfiltered one, and a line for every run left out because another of its
    side took its place.

    Args:
        runs: the analysed runs.
    """
    pairs: dict = {}
    notes = []
    for r in runs:
        side = r.facts["side"]
        pair = pairs.setdefault(r.facts["mass_kg"], {})
        if side in pair:
            notes.append(f"{r.bag.path}: a second run {SIDE_WORDS[side]} at this mass; the "
                         f"comparison uses {pair[side].bag.path}")
            continue
        pair[side] = r
    rows = []
    for mass, pair in pairs.items():
        for side in ("on", "feedback"):
            if side in pair and "off" in pair:
                for row in ratios(pair[side].metrics, pair["off"].metrics):
                    rows.append({"mass_kg": mass, "filter": FILTER_KINDS[side],
                                 "with": pair[side].bag.name, "without": pair["off"].bag.name,
                                 **row})
    return pairs, rows, notes


def unpaired_runs(pairs: dict) -> list[str]:
    """A line for each filtered run without an unfiltered one of its mass:
    it has no ratios (the mass comes from the bag's name, ``200kg``).

    Args:
        pairs: as pair_ratios gives them.
    """
    lines = []
    for mass, pair in pairs.items():
        if "off" in pair:
            continue
        at = (f"at {mass:g} kg" if mass is not None else
              "of an unknown mass (its name has no '<mass>kg')")
        masses = sorted(f"{m:g} kg" for m, p in pairs.items() if "off" in p and m is not None)
        there = f"; runs without it are at {', '.join(masses)}" if masses else ""
        lines += [f"{pair[side].bag.path}: no ratios: no run without the filter {at}{there}"
                  for side in ("on", "feedback") if side in pair]
    return lines


def comparison(pairs: dict) -> list[dict]:
    """One row per mass and segment: the unfiltered run, the paper's filter and
    the feedback filter side by side (whichever the bags hold), with the
    filters' ratios to the unfiltered run (issue 10's table).

    Args:
        pairs: as pair_ratios gives them.
    """
    rows = []
    for mass, pair in pairs.items():
        base = pair.get("off") or next(iter(pair.values()))
        for i, seg in enumerate(base.metrics):
            row: dict = {"mass_kg": mass, "index": seg.index, "kind": seg.kind,
                         "after": seg.after}
            for side, run in pair.items():
                m = run.metrics[i] if i < len(run.metrics) else None
                if m is None or (m.kind, m.after) != (seg.kind, seg.after) or not m.complete:
                    continue
                name = FILTER_KINDS[side]
                peak = max(m.peak_current_left_A or 0.0, m.peak_current_right_A or 0.0)
                row[f"peak_A {name}"] = peak
                row[f"rms_A {name}"] = m.rms_current_A
                row[f"at_limit_s {name}"] = m.time_at_torque_limit_s
                flips = [x for x in m.flip_times_s.values() if x is not None]
                row[f"last_flip_s {name}"] = max(flips) if flips else None
                if seg.kind.startswith("turn"):
                    row[f"yaw {name}"] = m.yaw_fraction
                    row[f"travel_m {name}"] = m.centre_travel_m
            for name in ("paper", "feedback"):
                for what in ("peak_A", "rms_A"):
                    a, b = row.get(f"{what} {name}"), row.get(f"{what} none")
                    if a is not None and b:
                        row[f"{what.split('_')[0]} {name}/none"] = round(a / b, 4)
            rows.append(row)
    return rows


COMPARISON_KEYS = ("mass_kg", "index", "kind", "after",
                   "peak_A none", "peak_A paper", "peak_A feedback",
                   "peak paper/none", "peak feedback/none",
                   "rms_A none", "rms_A paper", "rms_A feedback",
                   "rms paper/none", "rms feedback/none",
                   "at_limit_s none", "at_limit_s paper", "at_limit_s feedback",
                   "last_flip_s none", "last_flip_s paper", "last_flip_s feedback",
                   "yaw none", "yaw paper", "yaw feedback",
                   "travel_m none", "travel_m paper", "travel_m feedback")
SIDE_WORDS = {"off": "without the filter", "on": "with the paper's filter",
              "feedback": "with the feedback filter"}


def draw_plots(pairs: dict, vehicle: Vehicle, folder: pathlib.Path) -> list[str]:
    """Fig. 12 and Fig. 13 for each segment kind of each pair; the figures an
    earlier analysis left in the folder go first, so that none of a segment
    now left out stays behind looking current.

    Args:
        pairs: {mass: {"on": run, "off": run}} as pair_ratios gives them.
        vehicle: the vehicle constants (current limit, kinematics).
        folder: where the PNGs go.

    Returns:
        The paths written.
    """
    for old in [*folder.glob("fig12_currents_*.png"), *folder.glob("fig13_state_*.png")]:
        old.unlink()
    plots = []
    for mass, pair in pairs.items():
        tag = f"{mass:g}kg" if mass is not None else "run"
        kinds = {(s.kind, s.after) for r in pair.values() for s in r.segments}
        for kind, after in sorted(kinds):
            name = kind + (f"_after_{after}" if after else "")
            for fig, draw in (("fig12_currents", plot_currents), ("fig13_state", plot_state)):
                path = folder / f"{fig}_{tag}_{name}.png"
                if draw(pair, kind, path, vehicle, after=after):
                    plots.append(str(path))
    return plots


def exit_status(runs: list[RunAnalysis], failed: list[str]) -> int:
    """0 all whole, 1 some problem, 2 no whole segment anywhere (EXIT_STATUS).

    Args:
        runs: the analysed runs.
        failed: the lines of the bags that could not be read.
    """
    if not any(r.complete for r in runs):
        return 2
    return 1 if failed or any(r.problems() for r in runs) else 0


def run(args: argparse.Namespace) -> int:
    """The analysis the command line asks for; the exit status.

    Args:
        args: the parsed command line.

    Raises:
        AnalysisError: a bad command line or an output that cannot be written.
    """
    vehicle = vehicle_of(args)
    bags = expand(args.bags)
    out = output_folder(args.out)
    held = lock_output(out)
    try:
        return analyse_into(out, bags, vehicle, args)
    finally:
        os.close(held)


def analyse_into(out: pathlib.Path, bags: list[str], vehicle: Vehicle,
                 args: argparse.Namespace) -> int:
    """run's work, with `out` held (lock_output); the exit status.

    Args:
        out: the --out folder, made.
        bags: the bags, expanded.
        vehicle: the vehicle of the command line.
        args: the parsed command line (--time, --max-gap, --jobs).

    Raises:
        AnalysisError: an output that cannot be written.
    """
    remove_earlier_topics(out)
    stems, same_names = topic_stems(bags)
    try:
        record_topics(out, [topic_csv_name(s, t) for s in stems for t in TOPICS])
    except OSError as error:
        raise AnalysisError(f"cannot write into --out {out}: {out / WRITTEN}: "
                            f"{error.strerror}") from None
    results = analyse_all([(p, args.time, vehicle, args.max_gap, out, s)
                           for p, s in zip(bags, stems, strict=True)], args.jobs)
    if sys.stderr.isatty():
        sys.stderr.write("\r")
    failed = [r for r in results if isinstance(r, str)]
    runs = [r for r in results if not isinstance(r, str)]
    written = [topic_csv_name(s, t) for r, s in zip(results, stems, strict=True)
               if not isinstance(r, str) for t in r.bag.topics]
    pairs, ratio_rows, pair_notes = pair_ratios(runs)
    unpaired = unpaired_runs(pairs)
    pair_notes += unpaired
    left_out = failed + [p for r in runs for p in r.problems()]
    for line in left_out:
        print(f"{PROG}: {line}", file=sys.stderr)
    for line in [n for r in runs for n in r.bag.notes] + same_names + pair_notes:
        print(f"{PROG}: note: {line}", file=sys.stderr)
    rows = [as_dict(m) for r in runs for m in r.metrics]
    status = exit_status(runs, failed)
    try:
        write_table(rows, TABLE_KEYS, out / "summary",
                    ("Not analysed (no number given, left out of the ratios)", left_out))
        write_table(ratio_rows, RATIO_KEYS, out / "ratios",
                    ("No ratios", unpaired if not ratio_rows else []))
        compared = comparison(pairs)
        write_table(compared, COMPARISON_KEYS, out / "comparison")
        plots = draw_plots(pairs, vehicle, out / "plots")
        write_json(out / "summary.json", runs, failed, ratio_rows, plots, status)
        record_topics(out, written)
    except OSError as error:
        raise AnalysisError(f"cannot write into --out {out}: {error.strerror}") from None
    print(markdown(rows, TABLE_KEYS))
    if ratio_rows:
        print("Ratios, filter / no filter:\n")
        print(markdown(ratio_rows, RATIO_KEYS))
    if any(len(pair) > 1 for pair in pairs.values()):
        print("Without a filter, with the paper's and with the feedback filter:\n")
        print(markdown(compared, [k for k in COMPARISON_KEYS
                                  if any(k in row for row in compared)]))
    print(f"tables: {out}/summary.md, {out}/ratios.md, {out}/comparison.md, "
          f"{out}/summary.json; plots: {out}/plots/ ({len(plots)})")
    whole = sum(len(r.complete) for r in runs)
    total = sum(len(r.metrics) for r in runs)
    print(f"{PROG}: {len(bags)} bags, {len(failed)} unreadable; {total} segments, {whole} whole, "
          f"{total - whole} incomplete; exit status {status}"
          + (" (nothing analysable)" if status == 2 else ""), file=sys.stderr)
    return status


def main(argv: list[str] | None = None) -> int:
    """analyze_bags' entry point: the exit status (see EXIT_STATUS).

    Args:
        argv: the arguments; None for sys.argv.
    """
    args = parser().parse_args(argv)
    try:
        return run(args)
    except AnalysisError as error:
        print(f"{PROG}: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; the tables in --out {args.out} are not (all) written",
              file=sys.stderr)
        return 130
