#!/usr/bin/env bash
# Set up this workspace on a fresh Debian 12 or 13 machine: Debian's ROS 1
# packages (installing them needs root), then a venv on Debian's Python with
# exactly the PyPI packages of the lock requirements.txt.
#
# Idempotent and quick when nothing changed: the Debian part is one dpkg
# query, the venv part compares a stamp (the lock's hash and the Python
# version) and does nothing when it matches. A changed lock rebuilds the venv
# from scratch, so that it holds the lock and nothing else.
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian's ROS 1: the runtime, catkin, message generation and the message
# packages our nodes use (definitions, CMake configs and Python modules).
# python3-setuptools: catkin_python_setup needs it, and from Python 3.12 on
# (Debian 13) a new venv no longer brings its own.
DEBIAN_PACKAGES=(
  ros-core catkin rosbash
  python3-rospy python3-rosbag python3-roslaunch python3-rostest python3-rosgraph
  ros-message-generation ros-message-runtime python3-genpy python3-genmsg
  ros-std-msgs libstd-msgs-dev python3-std-msgs
  ros-geometry-msgs libgeometry-msgs-dev python3-geometry-msgs
  ros-nav-msgs libnav-msgs-dev python3-nav-msgs
  python3-dynamic-reconfigure libdynamic-reconfigure-config-init-mutex-dev
  python3-yaml python3-venv python3-dev python3-setuptools cmake make gcc g++ zip
)

die() { echo "setup: $*" >&2; exit 1; }

command -v dpkg-query >/dev/null || die "dpkg-query not found: this set-up is for Debian 12 or 13"
# One query for all packages; a package dpkg has never heard of is missing too.
installed=$(dpkg-query -W -f='${Package} ${Status}\n' "${DEBIAN_PACKAGES[@]}" 2>/dev/null \
            | awk '$NF == "installed" {print $1}' || true)
missing=()
for pkg in "${DEBIAN_PACKAGES[@]}"; do
  grep -qx "$pkg" <<<"$installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  apt_line="apt-get update && apt-get install -y --no-install-recommends ${missing[*]}"
  if [ "$(id -u)" -ne 0 ]; then
    die "${#missing[@]} Debian package(s) missing: ${missing[*]}
setup: installing them needs root, and this runs as $(id -un). Run as root:
  $apt_line
then run this again (make setup)."
  fi
  echo "setup: installing Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq || die "apt-get update failed (see above); the command was: $apt_line"
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null \
    || die "apt-get install failed (see above); the command was: $apt_line"
fi

# The venv belongs to Debian's interpreter, not to whatever python3 is first
# on PATH: only /usr/bin/python3 sees Debian's rospy.
PYTHON=/usr/bin/python3
VENV=.venv
[ -f requirements.txt ] || die "requirements.txt (the lock of the PyPI packages) is missing:
setup: restore it (git checkout requirements.txt) or regenerate it (scripts/lock.sh)"
[ -x "$PYTHON" ] || die "$PYTHON is missing: the venv must be made on Debian's Python (apt-get install python3)"
stamp="$VENV/.requirements.sha256"
want="$(sha256sum requirements.txt | cut -d' ' -f1) $("$PYTHON" -c 'import sys; print(sys.version.split()[0])')"
if [ -x "$VENV/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
  exit 0
fi

if [ -L "$VENV" ]; then
  # A link to a venv elsewhere (another checkout's): leave that one alone.
  die "$VENV is a symbolic link (to $(readlink "$VENV")) whose packages differ from this
setup: checkout's requirements.txt; remove the link (rm $VENV) and run this again to get a venv of its own"
fi
echo "setup: creating $VENV on $PYTHON with the packages of requirements.txt"
rm -rf "$VENV"
"$PYTHON" -m venv --system-site-packages "$VENV"
"$VENV/bin/python" -c 'import rospy' 2>/dev/null \
  || die "$PYTHON cannot import rospy although python3-rospy is installed"

# --ignore-installed: the venv sees Debian's packages (for rospy), and pip
# would take a Debian python3-six or python3-dateutil as "already satisfied";
# with it every package of the lock lands in the venv, at its pinned version.
# --no-deps and --require-hashes: the lock is complete, and each file checked.
# (grep: this machine's pip config names local mirrors that may be absent)
# (pipefail: the pipeline fails when pip does)
if ! "$VENV/bin/python" -m pip install -q --disable-pip-version-check --ignore-installed \
     --no-deps --require-hashes -r requirements.txt 2>&1 | { grep -v "^WARNING: Location" || true; }
then
  # Leave no half-filled venv behind.
  rm -rf "$VENV"
  die "pip install of requirements.txt failed (see above); $VENV removed, nothing installed"
fi
echo "$want" > "$stamp"
