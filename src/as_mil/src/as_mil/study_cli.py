"""`study`: the tuning study of the Path Filter, model-in-the-loop, without a
ROS master (as_mil.study: what it runs, what it writes, which set is best).

    study --out DIR [--scenario S_FIELD] [--mass 150,200,250] [--seed 1,2,3]
          [--filter feedback] [--grid NAME=V1,V2,...]... [--optimize N]
          [--workers N | --dask tcp://HOST:PORT] [--progress]

The same command again resumes a study: the runs in DIR/study.csv are not
run again.

Exit status: 0 every run finished; 1 a run failed (each is said, and in
study.csv with its error), the unfiltered runs failed, the Dask scheduler
cannot be reached or was lost, an output cannot be written, DIR holds
another study; 2 a usage error (a bad option or value), in one line naming
the option; 130 interrupted (Ctrl-C): the finished runs are in study.csv.
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from as_core.profiles import SCENARIOS
from as_sim.params import plant_spec
from node_kit.argtypes import seed

from .errors import StudyError
from .mil_cli import Parser, add_pool_options, mass, number, run_command
from .study.runner import run_study
from .study.spec import FILTERS, StudySpec, check_dask_address, grid_values, numbers

SHOWN_FAILURES = 10  # failed runs listed on stderr (study.csv has them all)


def parser() -> argparse.ArgumentParser:
    """The command line of `study`."""
    from path_filter.parameters import STUDY_TUNING
    tuning = "; ".join(f"{k}: {', '.join(v)}" for k, v in STUDY_TUNING.items())
    p = Parser(prog="study", description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter,
               epilog=f"what a study tunes, per filter: {tuning}")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="the folder of study.csv, pareto.png, best.yaml, targets.md (made if "
                        "missing; a study there is resumed)")
    p.add_argument("--scenario", default="S_FIELD", type=str.upper, choices=tuple(SCENARIOS),
                   help=f"one of {', '.join(SCENARIOS)} (default S_FIELD)")
    p.add_argument("--mass", default="150,200,250", metavar="LIST",
                   help=f"kg, comma-separated, each {plant_spec('m').allowed()} "
                        "(default 150,200,250)")
    p.add_argument("--seed", default="1,2,3", metavar="LIST",
                   help="seeds of the micro-slip noise, integers >= 0, comma-separated "
                        "(default 1,2,3)")
    p.add_argument("--filter", choices=FILTERS, default="feedback",
                   help="the filter to tune: paper (the paper's Path Filter) or feedback "
                        "(default)")
    p.add_argument("--grid", action="append", default=[], metavar="NAME=V1,V2,...",
                   help="values of a Path Filter parameter (repeatable; the parameter sets "
                        "are the product; with --optimize: held to these)")
    p.add_argument("--optimize", type=number(lambda n: n >= 1, "a number of trials >= 1", int),
                   metavar="N", default=0,
                   help="N trials of optuna instead of the grid: minimise the worst "
                        "peak-current ratio and the transfer time, the turn's success a "
                        "constraint")
    add_pool_options(p, "run")
    p.add_argument("--plant-params", metavar="YAML",
                   help="the plant's parameters as rosparam YAML (a calibrated vehicle's "
                        "plant.yaml from `calibrate`; default: the design note's plant)")
    p.add_argument("--progress", action="store_true",
                   help="draw the progress bar on stderr even when it is no terminal")
    return p


def plant_from_yaml(path: str) -> dict[str, Any]:
    """The plant parameters a rosparam YAML gives (by name, checked).

    Raises:
        StudyError: an unreadable file, bad YAML, a parameter that does not
            exist or a value out of range (naming the file).
    """
    from as_sim.errors import PlantParameterError
    from as_sim.params import PlantParams
    try:
        return PlantParams.given_in_yaml(path)
    except PlantParameterError as error:
        raise StudyError(f"--plant-params {error}") from None


def main(argv: list[str] | None = None) -> int:
    """The command; returns the exit status (see the module's docstring)."""
    return run_command("study", _main, argv,
                       interrupted="the finished runs are in study.csv; the same command "
                                   "resumes the study")


def _main(argv: list[str] | None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        p.error(f"argument --out: {args.out} is a file; give a folder")
    try:
        masses = numbers(args.mass, "argument --mass", mass)
        seeds = numbers(args.seed, "argument --seed", seed)
        if args.dask is not None:
            check_dask_address(args.dask)
            if "--workers" in (argv if argv is not None else sys.argv[1:]):
                raise StudyError("--workers and --dask: choose one (the cluster has its "
                                 "own workers)")
        plant = plant_from_yaml(args.plant_params) if args.plant_params else {}
        spec = StudySpec(out=args.out, scenario=args.scenario, masses=tuple(masses),
                         seeds=tuple(seeds), filter=args.filter,
                         grid=grid_values(args.filter, args.grid), optimize=args.optimize,
                         workers=args.workers, dask=args.dask,
                         progress=args.progress or sys.stderr.isatty(), plant=plant)
        spec.check()
    except StudyError as error:
        p.error(str(error))
    outcome = run_study(spec)
    if outcome.failed:
        print(f"study: {len(outcome.failed)} of {outcome.ran} runs failed (see {args.out}/"
              "study.csv; the same command runs them again):", file=sys.stderr)
        for line in outcome.failed[:SHOWN_FAILURES]:
            print(f"  {line}", file=sys.stderr)
        if len(outcome.failed) > SHOWN_FAILURES:
            print(f"  ... and {len(outcome.failed) - SHOWN_FAILURES} more", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":  # python -m as_mil.study_cli; its worker processes import it again
    sys.exit(main())
