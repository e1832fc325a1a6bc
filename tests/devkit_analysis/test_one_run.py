"""A bag that holds more than one run is never analysed as one (issue 19):
a second publisher on a topic (the bag's connection headers' callerid), a
publisher whose header seq starts counting again (a second start of the
profile), two streams interleaved (two bags played at once), a clock set back
(in either time base). The first run is analysed, what follows is named and
left out; the exit status says what was left.

Bags written here as rosbag record writes them: one connection per topic and
publisher, each with its callerid; rospy's header seq counting 1, 2, 3 ...
per publisher. The run is synthetic.py's: forward on [1, 3), CW turn on
[4, 6), 100 Hz, 7 s."""
from __future__ import annotations

import math
from typing import Any

import pytest
from synthetic import TS, command, currents, rpm

from devkit_analysis.analysis import Vehicle, analyse_run
from devkit_analysis.bagio import read_bag
from devkit_analysis.cli import main

# The CLI's plots are drawn, not rendered (tests/conftest.py's _plots): the
# tests here check which plots it writes, not their pixels; those of
# test_analysis.py render them.
pytestmark = pytest.mark.plots("unrendered")

T = TS.types
TWIST, ENGINE = "geometry_msgs/msg/TwistStamped", "as_sim/msg/EngineData"


def header(t: float, seq: int):
    sec = math.floor(t)
    return T["std_msgs/msg/Header"](seq=seq, stamp=T["builtin_interfaces/msg/Time"](
        sec=sec, nanosec=round((t - sec) * 1e9)), frame_id="base_link")


def twist(t: float, seq: int, v: float, w: float):
    V3 = T["geometry_msgs/msg/Vector3"]
    return T[TWIST](header=header(t, seq), twist=T["geometry_msgs/msg/Twist"](
        linear=V3(x=v, y=0.0, z=0.0), angular=V3(x=0.0, y=0.0, z=w)))


def engine(t: float, seq: int):
    (il, ir), (tl, tr) = currents(t)
    left, right = rpm(*command(t - 0.2))
    return T[ENGINE](header=header(t, seq), speed_left=left, speed_right=right,
                     current_left=il, current_right=ir, torque_left=tl, torque_right=tr)


def run_messages(record_at: float, stamp_at: float, seq_from: int = 1, duration: float = 7.0):
    """(record s, topic, message) of one run whose record time starts at
    `record_at` and header stamps at `stamp_at`, each topic's seq from `seq_from`."""
    out = []
    for k in range(round(duration * 100)):
        t = k / 100.0
        v, w = command(t)
        seq = seq_from + k
        out.append((record_at + t, "/velDes", twist(stamp_at + t, seq, v, w)))
        out.append((record_at + t, "/velDesFil", twist(stamp_at + t, seq, v, w)))
        out.append((record_at + t, "/engine_data", engine(stamp_at + t, seq)))
    return out


def write(path, *runs: tuple[dict[str, str], list]) -> str:
    """A bag of the messages of `runs`, each (its publishers by topic, its messages)."""
    from rosbags.rosbag1 import Writer
    rows = []
    with Writer(path) as writer:
        conns: dict[tuple[str, str], Any] = {}
        for callers, messages in runs:
            for record_at, topic, msg in messages:
                key = (topic, callers[topic])
                if key not in conns:
                    conns[key] = writer.add_connection(topic, TWIST if topic != "/engine_data"
                                                       else ENGINE, typestore=TS,
                                                       callerid=callers[topic])
                rows.append((round(record_at * 1e9), key, msg))
        rows.sort(key=lambda r: r[0])
        for ns, key, msg in rows:
            writer.write(conns[key], ns, TS.serialize_ros1(msg, msg.__msgtype__))
    return str(path)


LAUNCH = {"/velDes": "/manual_input", "/velDesFil": "/PathFilter", "/engine_data": "/engine_sim"}


def analysed(path: str, time_source: str = "header"):
    return analyse_run(read_bag(path, time_source), Vehicle())


@pytest.mark.parametrize("time_source", ["header", "record"])
def test_one_run_as_the_launch_records_it_is_analysed_whole(tmp_path, time_source):
    path = write(tmp_path / "devkit_200kg_filter-on_one.bag",
                 (LAUNCH, run_messages(1000.0, 1.0)))
    run = analysed(path, time_source)
    assert [m.complete for m in run.metrics] == [True, True] and run.problems() == []


@pytest.mark.parametrize("time_source", ["header", "record"])
def test_a_second_path_filter_publishing_beside_the_launchs_is_named_and_the_bag_left_out(
        tmp_path, time_source):
    # a path_filter_node left running (__name:=pf2) answers every command too;
    # before: --time record took it whole, the default misread it as a clock reset
    ours = run_messages(1000.0, 1.0)
    theirs = [(t, topic, msg) for t, topic, msg in run_messages(1000.002, 1.0)
              if topic == "/velDesFil"]
    path = write(tmp_path / "devkit_200kg_filter-on_pf2.bag", (LAUNCH, ours),
                 ({"/velDesFil": "/pf2"}, theirs))
    run = analysed(path, time_source)
    assert run.complete == []
    first = run.bag.problems[0]
    assert first.startswith(f"{path}: /velDesFil: 2 publishers in the bag's connection headers, "
                            "/PathFilter, /pf2: /pf2 from t = 1000.002 s (record time) beside "
                            "/PathFilter, at once: two sources of one topic, not one run; the ")
    assert first.endswith("messages from there on are left out (a bag of more than one run is "
                          "not analysed as one)")
    assert not any("clock was set back" in p for p in run.bag.problems)


def test_a_second_start_of_the_profile_by_a_restarted_node_is_left_out(tmp_path):
    # the DevKit's nodes started again while one rosbag record ran on (a wall
    # clock, the same node names): only the header seq, counting from 1
    # again, tells the second run; before, one run of four segments
    path = write(tmp_path / "devkit_200kg_filter-on_twice.bag",
                 (LAUNCH, run_messages(1000.0, 1000.0)),
                 (LAUNCH, run_messages(1008.0, 1008.0)))
    for time_source in ("header", "record"):
        run = analysed(path, time_source)
        assert [(m.kind, m.complete) for m in run.metrics] == [("forward", True),
                                                               ("turn_cw", True)]
        assert run.bag.problems[0] == (
            f"{path}: /velDes: its header seq does not count up: 1 follows 700 at t = 1008.000 s "
            "(record time): its publisher started again, or a second stream of it interleaves "
            "(1 such steps); the 700 messages from there on are left out (a bag of more than one "
            "run is not analysed as one)")


def test_two_runs_played_at_once_are_left_out_whole(tmp_path):
    # rosbag play --clock a.bag b.bag into one recording: both runs at once,
    # one player; before: every segment whole, exit 0, a hybrid of the two
    player = dict.fromkeys(LAUNCH, "/play_1")
    path = write(tmp_path / "devkit_200kg_filter-on_both.bag",
                 (player, run_messages(1000.0, 1.0)), (player, run_messages(1000.0, 1.0)))
    run = analysed(path)
    assert run.complete == [] and run.segments == []
    assert "its header seq does not count up: 1 follows 1 at t = 1000.000 s" \
        in run.bag.problems[0]
    assert not any("no /velDes" in p or "holds no message" in p for p in run.bag.problems)


def test_a_clock_set_back_is_a_second_run_in_record_time_too(tmp_path):
    # the simulator started again (stamps back to 1 s) with a wall-clock
    # recorder: before, --time record analysed both runs as one
    runs = [(LAUNCH, run_messages(1000.0, 1.0)), (LAUNCH, run_messages(1008.0, 1.0, 800))]
    path = write(tmp_path / "devkit_200kg_filter-on_reset.bag", *runs)
    run = analysed(path, "record")
    assert [m.complete for m in run.metrics] == [True, True]
    assert run.bag.problems[0] == (
        f"{path}: /velDes: the clock was set back from t = 7.990 s to 1.000 s; the 700 messages "
        "from there on are left out (a run cannot be analysed across a clock reset)")


def test_the_exit_status_says_a_bag_was_left_out(tmp_path, capsys):
    clean = write(tmp_path / "devkit_200kg_filter-on_clean.bag",
                  (LAUNCH, run_messages(1000.0, 1.0)))
    player = dict.fromkeys(LAUNCH, "/play_1")
    both = write(tmp_path / "devkit_200kg_filter-off_both.bag",
                 (player, run_messages(1000.0, 1.0)), (player, run_messages(1000.0, 1.0)))
    assert main([both, "--out", str(tmp_path / "a"), "--jobs", "1"]) == 2
    assert "its header seq does not count up" in capsys.readouterr().err
    assert main([clean, both, "--out", str(tmp_path / "b"), "--jobs", "1"]) == 1
