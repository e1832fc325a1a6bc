#!/usr/bin/env bash
# The main job: the FMI-Adapter node running the DampedPendulum FMU built by
# this workspace, under a roscore of its own (free loopback port), with its
# outputs shown. Run through `make demo` (which sets up and builds first).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
FMU="$ROOT/devel/share/fmi_adapter/fmus/fmi3/DampedPendulum.fmu"
PORT=$("$ROOT/.venv/bin/python" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
export ROS_MASTER_URI="http://127.0.0.1:$PORT" ROS_IP=127.0.0.1 ROS_HOSTNAME=127.0.0.1
export ROS_HOME="${ROS_HOME:-$(mktemp -d)}"

pids=()
cleanup() { for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

roscore -p "$PORT" >"$ROS_HOME/roscore.log" 2>&1 & pids+=($!)
until rosparam list >/dev/null 2>&1; do sleep 0.2; done

echo "demo: fmi_adapter_node running $FMU (theta_start = 1.0 rad, c = 0.2) on $ROS_MASTER_URI"
rosrun fmi_adapter fmi_adapter_node "_fmu_path:=$FMU" _theta_start:=1.0 _c:=0.2 \
  __name:=pendulum >"$ROS_HOME/pendulum.log" 2>&1 & pids+=($!)
echo "demo: /pendulum/theta, every 20th message (the node publishes at 100 Hz):"
{ timeout 8 rostopic echo -p /pendulum/theta 2>/dev/null || true; } \
  | awk -F, 'NR==2 {t0=$1} NR>1 && (NR-2)%20==0 {printf "  t = %5.2f s   theta = %+.4f rad\n", ($1-t0)/1e9, $2}' \
  | head -15
echo "demo: done (node log: $ROS_HOME/pendulum.log)"
