"""SIGINT and kill -9 of each node of a running DevKit launch (issue 8, item 8).

One launch per case: S_TURN at 200 kg with the Path Filter (forward on
[0, 4] s of the profile, turn on the spot on [5, 11], end at 13), hurt at
start (as soon as the node has registered), mid-forward (2 s), mid-turn
(8 s) or near the end (12 s). What must hold:

* no segmentation fault (status 139 / -11, or "Segmentation fault" in a log)
  and no traceback on the launch's screen;
* the launch ends by itself within a bound, non-zero, with nothing left
  (Ctrl-C of the launch itself: 130);
* the bag stays readable (a killed recorder's ``.bag.active`` after
  ``rosbag reindex``);
* in lockstep (the launch's sim_speed:=fast) simulated time stops with a
  node of the chain: run_launch.py ends the run after its grace when the
  node died, the clock master after its patience when the node stalls
  (SIGSTOP), naming it; in real time (sim_speed:=realtime) the vehicle
  stands still within about ``~cmd_timeout`` (0.5 s) of the Path Filter's
  last command, as on the real DevKit;
* a run hurt mid-profile is marked incomplete by the analysis: exit status 1
  and a line naming the topic that is missing.
"""
from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import time

import numpy as np
import pytest
from faultrun import (
    DevKitRun,
    case,
    case_table_fixture,  # noqa: F401 (pytest fixtures)
    no_segfault,
    no_traceback,
)

from devkit_analysis.bagio import read_bag
from rosharness import wait_for

CMD_TIMEOUT = 0.5       # s, engine_sim_node's default ~cmd_timeout
# braking from S_TURN's 0.3 m/s at the torque limit: 2 x 8 N m / 0.1 m = 160 N
# on 200 kg is 0.8 m/s^2, 0.38 s (the turn's 0.5 rad/s likewise); 0.5 s allowed
BRAKE = 0.5             # s
SETTLE = 1.0            # s more for the speed controller's overshoot to die out
BRAKED_V, BRAKED_W = 0.05, 0.1   # m/s, rad/s: a sixth of the commanded speeds
STOPPED_V = 0.01        # m/s: standing still
STOPPED_W = 0.02        # rad/s
MOVING = 0.05           # m/s or rad/s: clearly moving before the fault
AFTER_FAULT = 30.0      # s of wall time the launch may take to end after it

# (node, signal, profile time of the fault or None: at start)
FAULTS = [
    ("PathFilter", signal.SIGKILL, None),
    ("PathFilter", signal.SIGKILL, 2.0),
    ("PathFilter", signal.SIGINT, 8.0),
    ("PathFilter", signal.SIGINT, 12.0),
    ("engine_sim", signal.SIGINT, None),
    ("engine_sim", signal.SIGKILL, 8.0),
    ("engine_sim", signal.SIGINT, 12.0),
    ("manual_input", signal.SIGKILL, None),
    ("manual_input", signal.SIGKILL, 2.0),
    ("manual_input", signal.SIGINT, 8.0),
    ("record", signal.SIGKILL, 8.0),
    ("record", signal.SIGINT, 12.0),
    ("launch", signal.SIGINT, 8.0),      # Ctrl-C of the launch itself
]
# the topic a mid-profile fault of the node leaves missing
MISSING_TOPIC = {"PathFilter": "/velDesFil", "engine_sim": "/engine_data",
                 "manual_input": "/velDes", "record": "/", "launch": "/"}


def fault_id(fault) -> str:
    node, sig, tau = fault
    return f"{node}-{signal.Signals(sig).name}-{'start' if tau is None else f'{tau:g}s'}"


def assert_vehicle_stops(bag, moving: bool) -> None:
    """Braked by ~cmd_timeout + BRAKE after the engine driver's last command,
    standing still SETTLE later; and, if `moving`, moving before it."""
    last = bag.topics["/velDesFil"].t[-1]
    truth = bag.topics["/sim_truth"]
    t, v, w = truth.t, np.asarray(truth["v"]), np.asarray(truth["w"])
    if moving:
        before = (t > last - 0.3) & (t <= last)
        assert max(np.abs(v[before]).max(), np.abs(w[before]).max()) > MOVING, \
            f"the vehicle stood still already before the fault at {last:.2f} s"
    braked = t >= last + CMD_TIMEOUT + BRAKE
    still = t >= last + CMD_TIMEOUT + BRAKE + SETTLE
    assert still.any(), f"the bag ends {t[-1] - last:.2f} s after the last command"
    i = np.argmax(braked)
    assert abs(v[i]) < BRAKED_V and abs(w[i]) < BRAKED_W, (
        f"not braked {CMD_TIMEOUT + BRAKE} s after the last command at {last:.2f} s: "
        f"v = {v[i]:.3f} m/s, w = {w[i]:.3f} rad/s")
    assert np.abs(v[still]).max() < STOPPED_V and np.abs(w[still]).max() < STOPPED_W, (
        f"still moving {CMD_TIMEOUT + BRAKE + SETTLE} s after the last command at "
        f"{last:.2f} s: |v| up to {np.abs(v[still]).max():.3f} m/s, "
        f"|w| up to {np.abs(w[still]).max():.3f} rad/s")


def assert_marked_incomplete(bag_path: str, topic: str, out) -> None:
    done = subprocess.run(["rosrun", "devkit_analysis", "analyze_bags", bag_path,
                           "--out", str(out)], capture_output=True, text=True, timeout=120)
    text = done.stdout + done.stderr
    no_traceback(text, "analyze_bags")
    # 1: some segments incomplete; 2: none whole, nothing analysable (the
    # fault came before the first segment ended). Never 0: numbers for it.
    assert done.returncode in (1, 2), (f"analyze_bags exited {done.returncode} on a run hurt "
                                       f"mid-profile (1 or 2 expected)\n{done.stderr[-800:]}")
    lines = [line for line in text.splitlines()
             if re.search("incomplete", line, re.I) and topic in line]
    assert lines, f"no line marks the run incomplete naming {topic}:\n{done.stderr[-800:]}"


@pytest.mark.parametrize("fault", FAULTS, ids=fault_id)
def test_a_hurt_launch_ends_cleanly(fault, tmp_path):
    node, sig, tau = fault
    # 5x real time: the faults do not depend on the currents' fidelity
    run = DevKitRun(tmp_path, "profile:=S_TURN", "real_time_factor:=5")
    moment = "at start" if tau is None else f"at {tau:g} s of S_TURN"
    name = f"{signal.Signals(sig).name} {node} {moment}"
    try:
        with case(name, f"{run.shown}; kill -{signal.Signals(sig).name[3:]} {node}"):
            if tau is not None:
                run.start_probe()
                run.at_profile_time(tau)
            if node == "launch":
                run.process.send_signal(sig)
            else:
                run.hurt("/" + node, sig)
            status = run.finish(AFTER_FAULT)
            wait_for(lambda: not run.leftovers(), 15.0, 0.1, "every process of the launch")
            no_segfault(status, run.all_logs(), run.shown)
            no_traceback(run.output(), run.shown)
            if not (node == "manual_input" and sig == signal.SIGINT):
                # (a SIGINT of the profile player is a user ending the run)
                assert status != 0, f"{run.shown}: exit status 0 after the fault"
            if node == "launch":
                assert status == 128 + sig, f"{run.shown}: exit status {status} after Ctrl-C"
            if tau is None:
                return
            bag_path = run.bag()
            bag = read_bag(bag_path)
            assert "/engine_data" in bag.topics, sorted(bag.topics)
            if tau < 12.0:
                assert_marked_incomplete(bag_path, MISSING_TOPIC[node], tmp_path / "analysis")
    finally:
        run.close()


def test_in_real_time_the_vehicle_stops_when_the_path_filter_dies(tmp_path):
    # the engine driver's ~cmd_timeout, as on the real DevKit (in lockstep
    # time stops with the filter instead: the case above)
    run = DevKitRun(tmp_path, "profile:=S_TURN", "sim_speed:=realtime")
    try:
        with case("SIGKILL PathFilter at 8 s of S_TURN in real time",
                  f"{run.shown}; kill -KILL PathFilter"):
            start = run.profile_start()  # wall time: no /clock to probe
            wait_for(lambda: time.time() >= start + 8.0, 60.0, 0.01, "8 s of the profile")
            run.hurt("/PathFilter", signal.SIGKILL)
            status = run.finish(AFTER_FAULT)
            assert status != 0, f"{run.shown}: exit status 0 after the fault"
            assert_vehicle_stops(read_bag(run.bag()), moving=True)
    finally:
        run.close()


def test_in_lockstep_a_stalled_node_is_named_after_the_patience(tmp_path):
    # SIGSTOP: the filter neither dies nor answers; roslaunch sees nothing,
    # the clock master waits `patience` wall seconds, names it and ends
    run = DevKitRun(tmp_path, "profile:=S_TURN", "patience:=3", "real_time_factor:=5")
    try:
        with case("SIGSTOP PathFilter at 8 s of S_TURN (lockstep, patience 3 s)",
                  f"{run.shown}; kill -STOP PathFilter"):
            run.start_probe()
            run.at_profile_time(8.0)
            pid = run.hurt("/PathFilter", signal.SIGSTOP)
            try:
                status = run.finish(AFTER_FAULT)
            finally:
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGCONT)
            assert status == 1, f"{run.shown}: exit status {status}"
            out = run.output()
            no_traceback(out, run.shown)
            assert re.search(r"\[FATAL\].*/engine_sim: t = \d+\.\d+ s: waited 3 s of wall time "
                             r"for /PathFilter", out), out[-3000:]
            assert_marked_incomplete(run.bag(), "/velDesFil", tmp_path / "analysis")
    finally:
        run.close()


def test_in_lockstep_another_publisher_on_the_chain_is_named_and_refused(tmp_path):
    # a node outside the launch publishing on /velDesFil (as a path_filter_node
    # left from an earlier rosrun would): the vehicle would get both commands
    run = DevKitRun(tmp_path, "profile:=S_FIELD")  # long enough for rostopic to start
    stray = None
    try:
        with case("another publisher on /velDesFil while the launch starts",
                  f"rostopic pub /velDesFil ...; {run.shown}"):
            run.wait_master()
            env = dict(os.environ, ROS_MASTER_URI=run.uri)
            stray = subprocess.Popen(["rostopic", "pub", "-r", "10", "/velDesFil",
                                      "geometry_msgs/TwistStamped", "{}", "__name:=stray"],
                                     env=env, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL)
            status = run.finish(AFTER_FAULT + 60.0)
            out = run.output()
            assert status == 1, f"{run.shown}: exit status {status}"
            no_traceback(out, run.shown)
            assert "another node publishes on a topic of the run's chain: /stray" in out, \
                out[-3000:]
    finally:
        if stray is not None:
            stray.kill()
            stray.wait()
        run.close()


def test_a_launcher_killed_with_sigkill_takes_its_nodes_and_master_along(tmp_path):
    # run_launch.py ties each node it starts to itself (the parent-death
    # signal): killed without its clean stop, its nodes still end as on
    # Ctrl-C, the recorder closing its bag
    run = DevKitRun(tmp_path, "profile:=S_TURN", "real_time_factor:=5")
    try:
        with case("SIGKILL scripts/run_launch.py itself at 8 s of S_TURN",
                  f"{run.shown}; kill -KILL <run_launch.py>"):
            run.start_probe()
            run.at_profile_time(8.0)
            nodes = {name: run.node_pid(name) for name in ("/engine_sim", "/PathFilter",
                                                           "/manual_input", "/record")}
            run.process.send_signal(signal.SIGKILL)
            run.process.wait(10)
            wait_for(lambda: not run.leftovers(), AFTER_FAULT, 0.2,
                     f"the nodes {sorted(nodes)} and the master to end")
            assert not list(run.bag_dir.glob("*.bag.active")), "the recorder left its bag active"
            bag = read_bag(run.bag())
            assert bag.topics["/engine_data"].t[-1] - bag.topics["/engine_data"].t[0] >= 7.0
            no_segfault(None, run.all_logs(), run.shown)
    finally:
        run.close()
