"""`mil`: one model-in-the-loop run of the DevKit model, without a ROS master."""
from __future__ import annotations

import argparse
import json
import sys

from as_core.profiles import SCENARIOS, ProfileError, scenario

from .mil import FILTERS, MilError, plot, run_mil, summary, write_csv
from .params import ParameterError, PlantParams
from .plant import PlantError


def parser() -> argparse.ArgumentParser:
    names = ", ".join(PlantParams.names())
    p = argparse.ArgumentParser(
        prog="mil", description=__doc__,
        epilog=f"plant parameters for --set (SI units; the plant step is h): {names}")
    p.add_argument("--scenario", default="S_TURN", help=f"one of {', '.join(SCENARIOS)}")
    p.add_argument("--direction", type=int, choices=(-1, 1), help="S_TURN: -1 CW, +1 CCW")
    p.add_argument("--mass", type=float, default=250.0, help="total mass, kg")
    p.add_argument("--filter", choices=FILTERS, default="off")
    p.add_argument("--seed", type=int, default=1, help="seed of the micro-slip noise")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a plant parameter (repeatable)")
    p.add_argument("--duration", type=float, help="s (default: the scenario's)")
    p.add_argument("--csv", help="write one row per 10 ms here")
    p.add_argument("--plot", help="write the Fig. 6/7/10-style plot here (.png)")
    p.add_argument("--json", help="write the summary here")
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        overrides = {"m": args.mass}
        for item in args.set:
            name, sep, value = item.partition("=")
            if not sep:
                raise ParameterError(f"--set {item!r}: expected NAME=VALUE")
            overrides[name.strip()] = value.strip()
        params = PlantParams().with_overrides(**overrides)
        kwargs = {"direction": args.direction} if args.direction is not None else {}
        profile = scenario(args.scenario, **kwargs)
        run = run_mil(profile, params, args.filter, args.seed, args.duration, progress=True)
    except (ParameterError, ProfileError, MilError, PlantError) as error:
        print(f"mil: {error}", file=sys.stderr)
        return 2
    result = summary(run)
    if args.csv:
        write_csv(run, args.csv)
    if args.plot:
        plot(run, args.plot)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(result, f, indent=2)
    flips = ", ".join(f"{k} {v:.2f} s" for k, v in result["flip_times_s"].items() if v) or "none"
    print(f"{result['scenario']} {result['mass_kg']:g} kg filter={result['filter']} "
          f"seed={result['seed']}: "
          f"{ {True: 'turned', False: 'did not turn', None: 'no turn commanded'}[result['turned']]}, "
          f"yaw {result['yaw_reached_rad']:+.3f} of {result['yaw_desired_rad']:+.3f} rad, "
          f"peak current {max(result['peak_current_A']):.1f} A, flips: {flips}, "
          f"{result['real_time_factor']:.0f}x real time")
    return 0
