#!/usr/bin/env bash
# Set up this workspace on a fresh Debian 12 or 13 machine, as root:
# Debian's ROS 1 packages, a venv on Debian's Python with the pinned PyPI
# packages of requirements.txt. Idempotent: each part is skipped when it is
# already in place, so a second run takes a second or two and changes nothing.
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian's ROS 1: the runtime, catkin, message generation and the message
# packages our nodes use (definitions, CMake configs and Python modules).
DEBIAN_PACKAGES=(
  ros-core catkin rosbash
  python3-rospy python3-rosbag python3-roslaunch python3-rostest python3-rosgraph
  ros-message-generation ros-message-runtime python3-genpy python3-genmsg
  ros-std-msgs libstd-msgs-dev python3-std-msgs
  ros-geometry-msgs libgeometry-msgs-dev python3-geometry-msgs
  ros-nav-msgs libnav-msgs-dev python3-nav-msgs
  python3-dynamic-reconfigure libdynamic-reconfigure-config-init-mutex-dev
  python3-yaml python3-venv python3-dev cmake make gcc g++ zip
)

missing=()
for pkg in "${DEBIAN_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing Debian packages: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The venv belongs to Debian's interpreter, not to whatever python3 is first
# on PATH: only /usr/bin/python3 sees Debian's rospy.
VENV=.venv
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import rospy' 2>/dev/null; then
  echo "setup: creating $VENV on /usr/bin/python3"
  rm -rf "$VENV"
  /usr/bin/python3 -m venv --system-site-packages "$VENV"
  touch "$VENV/CATKIN_IGNORE"
fi
stamp="$VENV/.requirements.sha256"
want=$(sha256sum requirements.txt | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: installing PyPI packages of requirements.txt"
  # (grep: this machine's pip config names local mirrors that may be absent)
  "$VENV/bin/python" -m pip install -q --disable-pip-version-check -r requirements.txt 2>&1 \
    | { grep -v "^WARNING: Location" || true; }
  [ "${PIPESTATUS[0]}" -eq 0 ] || { echo "setup: pip install failed" >&2; exit 1; }
  echo "$want" > "$stamp"
fi
