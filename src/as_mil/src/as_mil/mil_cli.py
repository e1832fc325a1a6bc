"""`mil`: one model-in-the-loop run of the DevKit model, without a ROS master.

Exit status: 0 done; 2 a usage error (a bad option or value, argparse's
convention), named in one line; 1 a run that failed (a missing FMU, a
file that cannot be written); 130 interrupted (Ctrl-C), leaving no partial
output file.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable
from typing import Any, NoReturn

from as_core.profiles import SCENARIOS, ProfileError, scenario
from as_sim.errors import AsSimError
from as_sim.params import PlantParams, plant_spec
from node_kit.argtypes import number, seed

from .filters import FILTERS, FMU_FILTERS
from .mil import SCHEDULES, check_duration, run_mil
from .outputs import plot, summary, write_csv, write_json

EXIT_USAGE, EXIT_RUN, EXIT_INTERRUPTED = 2, 1, 130
MIL_OUTPUTS = ("--csv", "--plot", "--json")


class Parser(argparse.ArgumentParser):
    """argparse with its errors in one line (the usage is one --help away)."""

    def error(self, message: str) -> NoReturn:
        """Exit with status 2 and `message` in one line."""
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def mass(text: str) -> float:
    """`--mass`: a mass the plant accepts (argparse type, in node_kit.argtypes' words)."""
    from node_kit.params import ParameterError, check_value
    spec = plant_spec("m")

    def accepted(value: float) -> bool:
        try:
            check_value(spec, value)
        except ParameterError:
            return False
        return True
    return number(accepted, spec.allowed())(text)


def output(kind: str) -> Callable[[str], str]:
    """A file the run will write: its folder must exist and be writable."""
    def convert(path: str) -> str:
        folder = os.path.dirname(os.path.abspath(path))
        if os.path.isdir(path):
            raise argparse.ArgumentTypeError(f"{path} is a directory; give a file name")
        if os.path.exists(path) and not os.path.isfile(path):
            raise argparse.ArgumentTypeError(f"{path} is not a regular file (a device or a "
                                             "pipe); give a file name")
        if not os.path.isdir(folder):
            raise argparse.ArgumentTypeError(f"the folder {folder} does not exist")
        if not os.access(folder, os.W_OK):
            raise argparse.ArgumentTypeError(f"the folder {folder} is not writable")
        if kind == "plot":
            from matplotlib.backend_bases import FigureCanvasBase
            formats = FigureCanvasBase.get_supported_filetypes()
            ext = os.path.splitext(path)[1][1:].lower()
            if ext not in formats:
                raise argparse.ArgumentTypeError(
                    f"{path}: the extension {ext or '(none)'!r} is not an image format; use "
                    f"one of {', '.join(sorted(formats))}")
        return path
    return convert


def distinct_outputs(p: argparse.ArgumentParser, args: argparse.Namespace,
                     options: tuple[str, ...]) -> None:
    """A usage error (`p.error` exits) when two of the output `options` name
    one file (by its real path: ./a.csv and a.csv, a link): the second write
    would replace the first without a word."""
    seen: dict[str, str] = {}
    for option in options:
        path = getattr(args, option.lstrip("-").replace("-", "_"))
        if not path:
            continue
        real = os.path.realpath(path)
        if real in seen:
            p.error(f"argument {option}: {path} is the file of {seen[real]} too; give each "
                    "output a file of its own")
        seen[real] = option


def parser() -> argparse.ArgumentParser:
    """The command line of `mil`."""
    names = ", ".join(PlantParams.names())
    p = Parser(
        prog="mil", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=f"plant parameters for --set (SI units; the plant step is h): {names}")
    p.add_argument("--scenario", default="S_TURN", type=str.upper, choices=tuple(SCENARIOS),
                   help=f"one of {', '.join(SCENARIOS)}")
    p.add_argument("--direction", type=number(lambda d: d in (-1, 1), "-1 (CW) or 1 (CCW)", int),
                   help="S_TURN: -1 CW, +1 CCW")
    p.add_argument("--mass", type=mass, default=250.0,
                   help=f"total mass, kg ({plant_spec('m').allowed()})")
    p.add_argument("--filter", choices=FILTERS, default="off",
                   help="off; fmu or reference: the paper's Path Filter (PathFilter.fmu, or "
                        "its Python reference); feedback or feedback-reference: the feedback "
                        "filter (estimator measured, path_filter's config/feedback.yaml), fed "
                        "the measured motion at 100 Hz, one sample late")
    p.add_argument("--fmu", help="the Path Filter FMU for --filter fmu or feedback (default: the "
                                 "built one)")
    p.add_argument("--filter-set", action="append", default=[], metavar="NAME=VALUE",
                   help="a Path Filter parameter on top of the filter's settings (repeatable; "
                        "path_filter_node's parameters, e.g. torque_share=0.3)")
    p.add_argument("--seed", type=seed,
                   default=1, help="seed of the micro-slip noise")
    p.add_argument("--plant-params", metavar="YAML",
                   help="the plant's parameters as rosparam YAML (a calibrated vehicle's "
                        "plant.yaml from `calibrate`); --set items go on top")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a plant parameter (repeatable)")
    p.add_argument("--duration", type=number(lambda d: math.isfinite(d) and d > 0.0,
                                              "a number of seconds > 0"),
                   help="s (default: the scenario's)")
    p.add_argument("--schedule", choices=SCHEDULES, default="mil",
                   help="mil: the command and the filter's output at every plant step "
                        "(design note §7.5); launch: what launch/devkit.launch records in "
                        "lockstep (1 s of standstill first, 100 Hz commands and filter "
                        "answers held between them, the feedback filter fed each tick's "
                        "engine data; --filter off, fmu or feedback; its own duration), so "
                        "that the run predicts the launch's bag exactly")
    p.add_argument("--csv", type=output("csv"), help="write one row per 10 ms here")
    p.add_argument("--plot", type=output("plot"),
                   help="write the Fig. 6/7/10-style plot here (.png)")
    p.add_argument("--json", type=output("json"), help="write the summary here")
    return p


def add_pool_options(p: argparse.ArgumentParser, what: str) -> None:
    """--workers and --dask, as the study and the calibration take them:
    where their runs go (`what`: "run", "replay")."""
    cores = os.cpu_count() or 1
    p.add_argument("--workers", type=number(lambda n: 1 <= n <= 1024,
                                            "a whole number from 1 to 1024", int),
                   default=cores, help=f"local worker processes (default: the cores, {cores})")
    p.add_argument("--dask", metavar="tcp://HOST:PORT",
                   help=f"{what} on this existing Dask cluster's workers instead")


def plant_params(p: argparse.ArgumentParser, mass: float, items: list[str],
                 option: str = "--set", yaml_path: str | None = None,
                 **fixed: Any) -> PlantParams:
    """The plant parameters of `--mass`, the --plant-params YAML at
    `yaml_path` and the `option` NAME=VALUE items on top (then `fixed`), or a
    usage error naming the option (`p.error` exits)."""
    given: dict[str, Any] = {}
    if yaml_path is not None:
        try:
            given = PlantParams.given_in_yaml(yaml_path)
        except AsSimError as error:
            p.error(f"argument --plant-params: {error}")
        if "m" in given:
            p.error(f"argument --plant-params: {yaml_path}: m: the mass is --mass, not a plant "
                    "parameter of the file")
    values = name_values(p, option, items)
    if "m" in values:  # two ways to one number: one of them would be dropped unsaid
        p.error(f"argument {option}: m={values['m']}: the mass is --mass, not a {option} item")
    overrides: dict[str, Any] = {"m": mass, **given, **values, **fixed}
    try:
        return PlantParams().with_overrides(**overrides)
    except AsSimError as error:
        p.error(f"argument {option}: {error}")


def name_values(p: argparse.ArgumentParser, option: str, items: list[str]) -> dict[str, str]:
    """The `NAME=VALUE` items of a repeatable option, or a usage error naming it."""
    values: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            p.error(f"argument {option}: {item!r}: expected NAME=VALUE")
        values[name.strip()] = value.strip()
    return values


def _filter_params(p: argparse.ArgumentParser, args: argparse.Namespace) -> dict[str, str]:
    """The `--filter-set` items, checked against the chosen filter's parameters."""
    values = name_values(p, "--filter-set", args.filter_set)
    if values and args.filter == "off":
        p.error("argument --filter-set: --filter off has no parameters; choose a filter")
    if values:
        from .filters import filter_values
        try:
            filter_values(args.filter, values)
        except AsSimError as error:
            p.error(f"argument --filter-set: {error}")
    return values


def run_command(prog: str, body: Callable[[list[str] | None], int],
                argv: list[str] | None, interrupted: str = "no output written") -> int:
    """`body(argv)` with the exit statuses of the module's docstring: a usage
    error (argparse's SystemExit) 2, a refused run or an unwritable output 1
    in one line, Ctrl-C 130 (saying `interrupted`: what is left)."""
    try:
        return body(argv)
    except SystemExit as done:  # argparse's way out: --help (0) or a usage error (2)
        return done.code if isinstance(done.code, int) else EXIT_USAGE
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; {interrupted}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except AsSimError as error:
        print(f"{prog}: {error}", file=sys.stderr)
        return EXIT_RUN
    except OSError as error:
        print(f"{prog}: cannot write {error.filename or 'an output'}: {error.strerror or error}",
              file=sys.stderr)
        return EXIT_RUN


def main(argv: list[str] | None = None) -> int:
    """The command; returns the exit status (see the module's docstring)."""
    return run_command("mil", _main, argv)


def _main(argv: list[str] | None) -> int:
    p = parser()
    args = p.parse_args(argv)
    if args.fmu is not None and args.filter not in FMU_FILTERS:
        p.error(f"argument --fmu: --filter {args.filter} runs no FMU; --fmu goes with "
                f"--filter {' or '.join(FMU_FILTERS)}")
    distinct_outputs(p, args, MIL_OUTPUTS)
    params = plant_params(p, args.mass, args.set, yaml_path=args.plant_params)
    filter_params = _filter_params(p, args)
    kwargs = {"direction": args.direction} if args.direction is not None else {}
    try:
        profile = scenario(args.scenario, **kwargs)
    except ProfileError as error:
        p.error(f"argument --direction: {error}" if kwargs else str(error))
    try:
        check_duration(profile.duration if args.duration is None else args.duration, params.h)
    except AsSimError as error:
        p.error(str(error))
    if args.schedule == "launch":
        if args.duration is not None:
            p.error("--duration: the launch schedule runs as long as the launch does "
                    "(the profile, a second before and after it)")
        if args.filter not in ("off", *FMU_FILTERS):
            p.error(f"--schedule launch runs the FMU (or no filter), as the launch does: "
                    f"--filter off, {' or '.join(FMU_FILTERS)}, not {args.filter}")
    run = run_mil(profile, params, args.filter, args.seed, args.duration, args.fmu,
                  progress=True, filter_params=filter_params, schedule=args.schedule)
    result = summary(run)
    for path, write in ((args.csv, write_csv), (args.plot, plot)):
        if path:
            write(run, path)
    if args.json:
        write_json(result, args.json)
    flips = ", ".join(f"{k} {v:.2f} s" for k, v in result["flip_times_s"].items() if v) or "none"
    print(f"{result['scenario']} {result['mass_kg']:g} kg filter={result['filter']} "
          f"seed={result['seed']}: "
          f"{ {True: 'turned', False: 'did not turn', None: 'no turn commanded'}[result['turned']]}, "
          f"yaw {result['yaw_reached_rad']:+.3f} of {result['yaw_desired_rad']:+.3f} rad, "
          f"peak current {max(result['peak_current_A']):.1f} A, "
          f"{result['time_at_torque_limit_s']:.2f} s at the torque limit, flips: {flips}, "
          f"{result['real_time_factor']:.0f}x real time")
    return 0
