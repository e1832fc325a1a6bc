"""`calibrate`: the vehicle model's parameters from recorded bags.

    calibrate BAG... --out DIR [--mass KG] [--fit NAME]... [--set NAME=VALUE]...
              [--plant-params YAML] [--validate BAG]... [--workers N | --dask tcp://HOST:PORT]
              [--speed-unit rpm|rad/s] [--speed-at motor|wheel] [--current-scale A]

Reads each bag with the analysis' reader (its mass from its name, 200kg, as
analyze_bags reads it, or --mass), replays the commands the engine driver
received (/velDesFil, or /velDes without the filter) through the vehicle
model in MiL, and fits the parameters a ruler and a scale do not give
(default: mu_bore, k_stic, lambda_lim, b_w, K_p, K_i, k_t, I_0, J_w, k_z,
less those given) so that the model's motor speeds and currents match the
engine data. Writes DIR/plant.yaml (for devkit.launch plant_params:=),
DIR/report.md (each parameter: start, fitted value, 95 % interval, and
whether the bags determine it at all) and DIR/plots/. The same command again
resumes: the replays in DIR/replays/ are not run again.

Exit status (as analyze_bags): 0 every bag and segment fitted; 1 a bag or a
segment left out (each named on stderr: unreadable, no engine data, cut
short, a gap), a bag the calibrated model does not fit, the Dask scheduler
unreachable, an output that cannot be written; 2 nothing to fit, or a bad
command line (an unknown parameter, a mass a bag's name contradicts), in one
line; 130 interrupted (the replays made are kept in DIR/replays/).
"""
from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from node_kit.argtypes import positive, seed

from .errors import CalibrationError, UsageError
from .fit import FITTABLE
from .measured import SPEED_SIDES, SPEED_UNITS, Units
from .mil_cli import Parser, add_pool_options, mass, name_values

PROG = "calibrate"
EXIT_USAGE, EXIT_FAILED, EXIT_INTERRUPTED = 2, 1, 130


def parser() -> argparse.ArgumentParser:
    """The command line of `calibrate`."""
    p = Parser(prog=PROG, description=__doc__,
               formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("bags", nargs="+", metavar="BAG", help="ROS 1 bags of the vehicle")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="the folder of plant.yaml, report.md, plots/ and replays/ (made if "
                        "missing; a calibration there is resumed)")
    p.add_argument("--mass", type=mass, help="kg of every bag (default: each bag's name)")
    p.add_argument("--fit", action="append", default=[], metavar="NAME",
                   help=f"a parameter to fit (repeatable; default: {', '.join(FITTABLE)}, less "
                        "those given)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a plant parameter that is known (repeatable; SI units)")
    p.add_argument("--plant-params", metavar="YAML",
                   help="known plant parameters as rosparam YAML (--set on top)")
    p.add_argument("--validate", action="append", default=[], metavar="BAG",
                   help="a bag not fitted on: the report gives the start and the calibrated "
                        "model's errors on it (repeatable)")
    add_pool_options(p, "replay")
    p.add_argument("--seed", type=seed, default=1,
                   help="the replays' micro-slip noise seed (default 1)")
    p.add_argument("--max-gap", type=positive,
                   help="s: a needed topic silent for longer inside a segment leaves it out "
                        "(default: analyze_bags')")
    p.add_argument("--speed-unit", choices=tuple(SPEED_UNITS), default="rpm",
                   help="the unit of the engine data's speeds (default rpm)")
    p.add_argument("--speed-at", choices=SPEED_SIDES, default="motor",
                   help="whose speed the engine data reports: the motor's (before the gear, "
                        "default) or the wheel's")
    p.add_argument("--current-scale", type=positive, default=1.0,
                   help="A per unit of the engine data's currents (default 1: A)")
    p.add_argument("--topic", action="append", default=[], metavar="OURS=THEIRS",
                   help="a bag that is not ours: the bag's topic of /velDes, /velDesFil or "
                        "/engine_data (repeatable), e.g. /velDesFil=/cmd_vel_limited")
    p.add_argument("--field", action="append", default=[], metavar="TOPIC:OURS=PATH",
                   help="a message type of the bag's own: the field (a dotted path) of one of "
                        "ours, e.g. /engine_data:current_left=motors.left.current "
                        "(repeatable; ours: v, w; speed_left, speed_right, current_left, "
                        "current_right, torque_left, torque_right)")
    p.add_argument("--progress", action="store_true",
                   help="draw the progress bar on stderr even when it is no terminal")
    return p


def main(argv: list[str] | None = None) -> int:
    """The command; returns the exit status (see the module's docstring)."""
    from as_sim.errors import AsSimError
    p = parser()
    try:
        args = p.parse_args(argv)
    except SystemExit as done:
        return done.code if isinstance(done.code, int) else EXIT_USAGE
    try:
        return _main(p, args, argv)
    except UsageError as error:
        print(f"{PROG}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except (CalibrationError, AsSimError) as error:
        print(f"{PROG}: {error}", file=sys.stderr)
        return EXIT_FAILED
    except OSError as error:
        print(f"{PROG}: cannot write {error.filename or 'an output'}: {error.strerror or error}",
              file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted; the replays made are in {args.out}/replays: the same "
              "command resumes", file=sys.stderr)
        return EXIT_INTERRUPTED


def _main(p: argparse.ArgumentParser, args: argparse.Namespace, argv: list[str] | None) -> int:
    from as_sim.errors import PlantParameterError
    from as_sim.params import PlantParams

    from .calibrate import CalibrationSpec, calibrate
    from .errors import StudyError
    from .study.spec import check_dask_address
    known: dict[str, object] = {}
    if args.plant_params:
        try:
            known.update(PlantParams.given_in_yaml(args.plant_params))
        except PlantParameterError as error:
            raise UsageError(f"--plant-params {error}") from None
    known.update(name_values(p, "--set", args.set))
    if args.dask is not None:
        try:
            check_dask_address(args.dask)
        except StudyError as error:
            raise UsageError(str(error)) from None
        if "--workers" in (argv if argv is not None else sys.argv[1:]):
            raise UsageError("--workers and --dask: choose one (the cluster has its own "
                             "workers)")
    mapping = bag_mapping(p, args.topic, args.field)
    for path in [*args.bags, *args.validate]:
        if not os.path.lexists(path):
            raise UsageError(f"{path}: no such file")
    spec = CalibrationSpec(
        bags=args.bags, out=args.out, mass=args.mass, fit=args.fit, known=known,
        units=Units(args.speed_unit, args.speed_at, args.current_scale), max_gap=args.max_gap,
        workers=args.workers, dask=args.dask,
        progress=args.progress or sys.stderr.isatty(), seed=args.seed, validate=args.validate,
        mapping=mapping)
    outcome = calibrate(spec, echo=lambda line: print(line, file=sys.stderr)
                        if line.startswith(f"{PROG}:") else print(line))
    return outcome.status


def bag_mapping(p: argparse.ArgumentParser, topics: list[str], fields: list[str]) -> Any:
    """The --topic and --field items as a devkit_analysis.bagio.BagMapping.

    Raises:
        UsageError: an item that is not OURS=THEIRS or TOPIC:OURS=PATH, or a
            topic or field that is not one of ours (naming it).
    """
    from devkit_analysis.bagio import BagMapping
    from devkit_analysis.errors import BagError
    paths: dict[str, dict[str, str]] = {}
    for item in fields:
        head, sep, path = item.partition("=")
        topic, colon, name = head.partition(":")
        if not (sep and colon and topic and name and path):
            raise UsageError(f"--field {item!r}: expected TOPIC:OURS=PATH "
                             "(/engine_data:current_left=motors.left.current)")
        paths.setdefault(topic.strip(), {})[name.strip()] = path.strip()
    try:
        return BagMapping(name_values(p, "--topic", topics), paths)
    except BagError as error:
        raise UsageError(str(error)) from None


if __name__ == "__main__":  # python -m as_mil.calibrate_cli; its worker processes import it again
    sys.exit(main())
