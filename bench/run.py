"""`make bench`: run every benchmark of the workspace, write one JSON per
benchmark into --out and print a summary. Ratios compare two things measured
in the same run on the same machine, never against a stored number."""
from __future__ import annotations

import argparse
import importlib
import json
import pathlib
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))  # rosharness: our own roscore

BENCHMARKS = ["bench_fmi_adapter", "bench_path_filter", "bench_as_sim", "bench_study",
              "bench_analysis", "bench_fmi_system", "bench_lockstep", "bench_calibration"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", default=str(HERE / "results"))
    parser.add_argument("--only", nargs="*", help="benchmark modules to run")
    parser.add_argument("--quick", action="store_true", help="shorter runs, for a smoke check")
    args = parser.parse_args()
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = args.only or BENCHMARKS
    if len(names) > 1:
        # one process per benchmark: rospy initialises a node once per process
        for name in names:
            cmd = [sys.executable, __file__, "--out", str(out), "--only", name]
            if args.quick:
                cmd.append("--quick")
            subprocess.run(cmd, check=True)
        return 0
    for name in names:
        module = importlib.import_module(name)
        started = time.time()
        result = module.run(quick=args.quick)
        result["wall_time_s"] = round(time.time() - started, 2)
        path = out / f"{name.removeprefix('bench_')}.json"
        path.write_text(json.dumps(result, indent=2) + "\n")
        print(f"== {name} -> {path}")
        for key, value in result.items():
            print(f"   {key}: {value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
