"""Bad input to the build's own tools, each refused with a line that names it:
the lock script's options, the Makefile's JOBS, a catkin_make before the venv
exists; and the lock itself, which must pin everything the venv holds."""
from __future__ import annotations

import importlib.metadata
import pathlib
import re
import shutil
import subprocess

import pytest

from conftest import ROOT

REGENERATE = ("uv pip compile requirements.in --universal --python-version 3.11 "
              "--generate-hashes -o requirements.txt")


def locked() -> dict[str, tuple[str, str]]:
    """The lock's pins: normalised name -> (version, marker or "")."""
    pins: dict[str, tuple[str, str]] = {}
    for line in (ROOT / "requirements.txt").read_text().splitlines():
        match = re.match(r"^([A-Za-z0-9_.-]+)==([^ ;\\]+)\s*(?:;\s*([^\\]+?))?\s*\\?$", line)
        if match:
            name, version, marker = match.groups()
            pins.setdefault(normalise(name) + (f"; {marker}" if marker else ""),
                            (version, marker or ""))
    return pins


def normalise(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def test_every_direct_dependency_is_in_the_lock_at_its_version():
    pins = {key.split(";")[0]: value[0] for key, value in locked().items()}
    for line in (ROOT / "requirements.in").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, version = line.split("==")
            assert pins[normalise(name)] == version.strip(), line


def test_the_venv_holds_the_lock_and_nothing_else():
    from packaging.markers import Marker
    wanted = {}
    for key, (version, marker) in locked().items():
        if not marker or Marker(marker).evaluate():
            wanted[key.split(";")[0]] = version
    site = next((ROOT / ".venv/lib").glob("python3*/site-packages"))
    # pip (and, up to Python 3.11, setuptools) come with every venv.
    installed = {normalise(d.metadata["Name"]): d.version
                 for d in importlib.metadata.distributions(path=[str(site)])
                 if normalise(d.metadata["Name"]) not in ("pip", "setuptools")}
    assert installed == wanted


def test_the_lock_and_the_readme_name_the_command_that_regenerates_it():
    assert REGENERATE in (ROOT / "requirements.txt").read_text().splitlines()[1]
    assert REGENERATE in (ROOT / "README.md").read_text()


@pytest.mark.parametrize(("args", "message"), [
    (["--foo"], "lock: unknown option '--foo': use none, --upgrade or --check"),
    (["--check", "--upgrade"], "lock: one option at most, got: --check --upgrade"),
])
def test_the_lock_script_refuses_an_unknown_option(args, message):
    done = subprocess.run(["bash", str(ROOT / "scripts/lock.sh"), *args], check=False,
                          capture_output=True, text=True, timeout=30)
    assert (done.returncode, done.stderr.strip()) == (2, message)


@pytest.mark.parametrize("jobs", ["abc", "0", "-3", ""])
def test_make_refuses_a_number_of_jobs_that_is_none(jobs):
    done = subprocess.run(["make", "-C", str(ROOT), "build", f"JOBS={jobs}"], check=False,
                          capture_output=True, text=True, timeout=30)
    assert done.returncode == 2
    assert f"JOBS={jobs} is not a number of compile jobs" in done.stderr


def test_catkin_make_before_make_setup_says_to_run_it(tmp_path: pathlib.Path):
    # A checkout without .venv: the workspace's top-level CMake file alone.
    (tmp_path / "src").mkdir()
    shutil.copy(ROOT / "src/CMakeLists.txt", tmp_path / "src/CMakeLists.txt")
    done = subprocess.run(["cmake", "-S", str(tmp_path / "src"), "-B", str(tmp_path / "build")],
                          check=False, capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    text = " ".join(done.stderr.split())
    assert f"{tmp_path}/.venv/bin/python is missing: run 'make setup'" in text
