#!/usr/bin/env bash
# The main job (paper §5): drive the DevKit test profile three times in
# simulated time, without a filter, with the paper's Path Filter and with the
# feedback filter (issue 10), record the bags, analyse them and print the
# summary table, the filter / no-filter ratios and the one table comparing
# both filters with the unfiltered run.
#   make demo                          200 kg, simulated time faster than real time
#   make demo MASS=250 SIM_SPEED=realtime
# Each launch gets a roscore of its own on a free loopback port, and runs
# through scripts/run_launch.py, whose exit status is non-zero when a node
# died or a launch argument was refused (plain roslaunch would say 0); the
# three run at once.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
MASS="${MASS:-200}"
SIM_SPEED="${SIM_SPEED:-fast}"
PROFILE="${PROFILE:-S_FIELD}"
OUT="$ROOT/bags/runs/$(date +%Y-%m-%d-%H-%M-%S)_${MASS}kg"
mkdir -p "$OUT"
export ROS_IP=127.0.0.1 ROS_HOSTNAME=127.0.0.1
export ROS_HOME="${ROS_HOME:-$OUT/ros_home}"
free_port() { "$ROOT/.venv/bin/python" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

# The three launches run at once, each under a roscore of its own: in
# lockstep a run records the same bag however busy the machine is, so
# sharing the cores changes how long they take, never what they record.
pids=()
# background jobs of a script ignore Ctrl-C: pass it on, each launch stops cleanly
trap 'kill -INT "${pids[@]}" 2>/dev/null; wait; exit 130' INT
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait; exit 143' TERM
for filter in false true feedback; do
  port=$(free_port)
  echo "demo: $PROFILE at $MASS kg, path_filter:=$filter, sim_speed:=$SIM_SPEED (roscore on port $port)"
  ROS_MASTER_URI="http://127.0.0.1:$port" "$ROOT/.venv/bin/python" "$ROOT/scripts/run_launch.py" --done-by manual_input \
    -p "$port" "$ROOT/launch/devkit.launch" \
    path_filter:=$filter mass:="$MASS" profile:="$PROFILE" sim_speed:="$SIM_SPEED" \
    bag_dir:="$OUT" >"$OUT/launch_filter-$filter.log" 2>&1 &
  pids+=($!)
done
failed=0
for i in 0 1 2; do
  filter=$(echo false true feedback | cut -d' ' -f$((i + 1)))
  log="$OUT/launch_filter-$filter.log"
  status=0
  wait "${pids[$i]}" || status=$?
  if [ "$status" -ne 0 ]; then
    # the lines that say why: the launch's argument check, FATAL lines, run_launch's verdict
    echo "demo: the launch with path_filter:=$filter failed (exit status $status):" >&2
    grep -E '\[FATAL\]|run_launch:|REQUIRED process|Traceback' "$log" | sed 's/^/  /' >&2 || true
    echo "demo: the whole output is in $log" >&2
    failed=1
  fi
done
trap - INT TERM
[ "$failed" -eq 0 ] || exit 1
echo "demo: bags in $OUT"
rosrun devkit_analysis analyze_bags "$OUT"/*.bag --out "$OUT/analysis"
