"""The packages' __init__ files are light (node_kit.lazy): the analysis runs
without ROS, so importing its CLI loads neither rospy nor fmpy nor the plant,
and its --help costs well under a second of CPU."""
from __future__ import annotations

import json
import resource
import subprocess
import sys

import pytest

import node_kit.lazy
from conftest import ROOT

HEAVY = ("rospy", "genpy", "rosbag", "fmpy", "as_sim.plant", "fmi_adapter.adapter", "matplotlib")


def loaded_by(statement: str) -> set[str]:
    """The modules a fresh interpreter has after `statement`."""
    out = subprocess.run([sys.executable, "-c", f"{statement}\nimport json, sys\n"
                          "print(json.dumps(sorted(sys.modules)))"],
                         capture_output=True, text=True, check=True)
    return set(json.loads(out.stdout.splitlines()[-1]))


def heavy_among(modules: set[str]) -> list[str]:
    return sorted(m for m in modules if any(m == h or m.startswith(h + ".") for h in HEAVY))


def test_importing_the_analysis_cli_loads_no_ros_fmpy_or_plant():
    assert heavy_among(loaded_by("import devkit_analysis.cli")) == []


@pytest.mark.parametrize("package", ["fmi_adapter", "as_sim", "path_filter", "as_mil",
                                     "as_mil.study"])
def test_a_package_import_loads_none_of_its_modules(package):
    modules = loaded_by(f"import {package}")
    assert heavy_among(modules) == []
    assert sorted(m for m in modules if m.startswith(package + ".")) == []


@pytest.mark.parametrize("package, name, home", [
    ("fmi_adapter", "FMIAdapter", "fmi_adapter.adapter"),
    ("as_sim", "Plant", "as_sim.plant"),
    ("path_filter", "PathFilter", "path_filter.reference"),
    ("as_mil.study", "run_study", "as_mil.study.runner"),
])
def test_an_exported_name_is_its_modules_own_on_first_use(package, name, home):
    modules_and_same = subprocess.run(
        [sys.executable, "-c", f"import importlib, sys\nimport {package}\n"
         f"value = {package}.{name}\nhome = importlib.import_module({home!r})\n"
         f"print(value is getattr(home, {name!r}), {name!r} in dir({package}))"],
        capture_output=True, text=True, check=True).stdout.split()
    assert modules_and_same == ["True", "True"]


def test_a_name_the_package_does_not_export_is_an_attribute_error_naming_it():
    getattr_, _ = node_kit.lazy.lazy_exports("node_kit", {"lazy_exports": "lazy"})
    with pytest.raises(AttributeError, match="module 'node_kit' has no attribute 'nope'"):
        getattr_("nope")


def test_analyze_bags_help_costs_under_a_second_of_cpu():
    # CPU time, not wall time: what the command itself costs, whatever else the machine runs
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run([sys.executable, str(ROOT / "src/devkit_analysis/nodes/analyze_bags"),
                           "--help"], capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert done.returncode == 0 and "usage:" in done.stdout, done.stderr
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    assert cpu < 1.0, f"analyze_bags --help took {cpu:.2f} s of CPU"
