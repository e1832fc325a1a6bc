"""scripts/setup.sh on a copy of the workspace, with dpkg-query and id
stubbed: what it says and does without root, and that a second run with
nothing changed does nothing."""
from __future__ import annotations

import hashlib
import pathlib
import shutil
import subprocess

import pytest

from conftest import ROOT

LOCK = "numpy==2.4.6 \\\n    --hash=sha256:00\n"


def stub(bin_dir: pathlib.Path, name: str, script: str) -> None:
    path = bin_dir / name
    path.write_text("#!/bin/bash\n" + script)
    path.chmod(0o755)


@pytest.fixture
def workspace(tmp_path: pathlib.Path) -> pathlib.Path:
    """A workspace copy holding the set-up script and a lock, and stubs that
    report every Debian package installed and a user who is not root."""
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts/setup.sh", tmp_path / "scripts/setup.sh")
    (tmp_path / "requirements.txt").write_text(LOCK)
    bin_dir = tmp_path / "stubs"
    bin_dir.mkdir()
    # dpkg-query -W -f=FORMAT PKG...: one "name status" line per installed package.
    stub(bin_dir, "dpkg-query", 'shift 2\nfor p in "$@"; do\n'
         '  [ "$p" = "${MISSING:-}" ] || echo "$p install ok installed"\ndone\n')
    stub(bin_dir, "id", 'case "$1" in -u) echo 1000;; -un) echo alice;; esac\n')
    stub(bin_dir, "apt-get", 'echo "apt-get must not run" >&2; exit 99\n')
    return tmp_path


def setup(workspace: pathlib.Path, **env: str) -> subprocess.CompletedProcess[str]:
    path = f"{workspace / 'stubs'}:/usr/bin:/bin"
    return subprocess.run(["bash", str(workspace / "scripts/setup.sh")], check=False,
                          capture_output=True, text=True, timeout=60,
                          env={"PATH": path, "HOME": str(workspace), **env})


def test_without_root_it_names_the_missing_packages_and_the_apt_get_line(workspace):
    done = setup(workspace, MISSING="ros-core")
    assert done.returncode == 1
    assert "1 Debian package(s) missing: ros-core" in done.stderr
    assert "needs root, and this runs as alice" in done.stderr
    assert "apt-get update && apt-get install -y --no-install-recommends ros-core" in done.stderr
    assert "apt-get must not run" not in done.stderr
    assert not (workspace / ".venv").exists()


def test_a_second_run_with_nothing_changed_does_nothing(workspace):
    venv_bin = workspace / ".venv" / "bin"
    venv_bin.mkdir(parents=True)
    stub(venv_bin, "python", 'echo "the venv must not be used" >&2; exit 99\n')
    version = "import platform; print(platform.python_version())"
    python = subprocess.run(["/usr/bin/python3", "-c", version],
                            check=True, capture_output=True, text=True).stdout.strip()
    stamp = f"{hashlib.sha256(LOCK.encode()).hexdigest()} {python}\n"
    (workspace / ".venv/.requirements.sha256").write_text(stamp)
    done = setup(workspace)
    assert (done.returncode, done.stdout, done.stderr) == (0, "", "")
    assert (venv_bin / "python").exists()


def test_a_venv_linked_from_elsewhere_is_not_rebuilt_but_named(workspace, tmp_path_factory):
    other = tmp_path_factory.mktemp("other_checkout_venv")
    (other / "keep").write_text("theirs")
    (workspace / ".venv").symlink_to(other)
    done = setup(workspace)
    assert done.returncode == 1
    assert ".venv is a symbolic link" in done.stderr and "rm .venv" in done.stderr
    assert (other / "keep").read_text() == "theirs"
