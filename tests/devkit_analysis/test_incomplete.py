"""The analysis never gives a number it cannot stand behind: a segment the bag
does not hold whole (a node died, the recording was cut or stopped) is named,
with its topic and time span, and left out of the ratios; the exit status
says whether all, some or nothing was analysed.

The synthetic run (synthetic.py): commands at 100 Hz on [0, 7) s, forward
0.3 m/s on [1, 3), a CW turn -0.5 rad/s on [4, 6); so segment 0 (forward)
has the window [1, 4) and segment 1 (turn) [4, 7) (its end at rest, 6 s,
plus analysis.TAIL = 1 s)."""
from __future__ import annotations

import json

import pytest
from synthetic import write_bag

from devkit_analysis.analysis import MAX_GAP, TAIL, Vehicle, analyse_run, ratios
from devkit_analysis.bagio import read_bag
from devkit_analysis.cli import main

# The CLI's plots are drawn, not rendered (tests/conftest.py's _plots): the
# tests here check which plots it writes, not their pixels; those of
# test_analysis.py render them.
pytestmark = pytest.mark.plots("unrendered")


def analysed(path, **kw):
    write_bag(path, **kw)
    return analyse_run(read_bag(str(path)), Vehicle())


def test_the_windows_of_the_synthetic_run(tmp_path):
    run = analysed(tmp_path / "devkit_200kg_filter-on_a.bag")
    assert [(s.start, s.end, s.until) for s in run.segments] == [
        pytest.approx((1.0, 3.0, 4.0)), pytest.approx((4.0, 6.0, 6.0 + TAIL))]
    assert [m.complete for m in run.metrics] == [True, True] and run.problems() == []


def test_a_filter_killed_mid_turn_leaves_the_turn_out(tmp_path):
    """kill -9 of the Path Filter at 4.5 s: /velDesFil stops, the drives stop
    0.5 s later. Before, the turn got ratios near 0 and no word."""
    path = tmp_path / "devkit_200kg_filter-on_killed.bag"
    run = analysed(path, filter_dies=4.5)
    forward, turn = run.metrics
    assert forward.complete and forward.peak_current_left_A == 2.0   # the trace's 2 A
    assert not turn.complete and turn.peak_current_left_A is None and turn.rms_current_A is None
    assert turn.incomplete == [
        (f"{path}: segment 1 (turn_cw after forward, 4.000-7.000 s) incomplete, left out: "
         f"/velDesFil: no message from 4.490 to 7.000 s (its last message is at 4.490 s)")]
    off = analysed(tmp_path / "devkit_200kg_filter-off_b.bag", filtered=False)
    assert [r["kind"] for r in ratios(run.metrics, off.metrics)] == ["forward"]


def test_a_filter_killed_before_a_segment_and_one_started_late(tmp_path):
    early = analysed(tmp_path / "devkit_200kg_filter-on_early.bag", filter_dies=2.0)
    assert early.metrics[1].incomplete[0].endswith(
        "/velDesFil: no message from 4.000 to 7.000 s (its last message is at 1.990 s)")
    late = analysed(tmp_path / "devkit_200kg_filter-on_late.bag", drop={"/velDesFil": (0, 4.2)})
    assert late.metrics[0].incomplete[0].endswith(
        "/velDesFil: no message from 1.000 to 4.000 s (its first message is at 4.200 s)")


def test_a_filter_that_never_published_makes_every_segment_incomplete(tmp_path):
    path = tmp_path / "devkit_200kg_filter-on_dead.bag"
    run = analysed(path, filtered=False)        # named filter-on, no /velDesFil at all
    assert run.facts["filter"] is True
    assert [m.complete for m in run.metrics] == [False, False]
    assert run.metrics[0].incomplete[0].endswith("left out: /velDesFil: no message in the "
                                                 "whole bag")
    assert any("named filter-on but holds no /velDesFil" in n for n in run.bag.notes)


def test_without_a_name_a_run_is_filtered_when_it_holds_veldesfil(tmp_path):
    run = analysed(tmp_path / "plain.bag", filter_dies=4.5)
    assert run.facts["filter"] is True and not run.metrics[1].complete
    assert run.bag.notes[-1].endswith("holds /velDesFil: taken as a run with the Path Filter")


def test_a_recording_stopped_mid_turn(tmp_path):
    """Ctrl-C of rosbag record at 5 s: the last command still turns."""
    path = tmp_path / "devkit_200kg_filter-off_stopped.bag"
    run = analysed(path, duration=5.0, filtered=False)
    assert run.metrics[0].complete and not run.metrics[1].complete
    head = f"{path}: segment 1 (turn_cw after forward, 4.000-5.990 s) incomplete, left out: "
    assert run.metrics[1].incomplete == [
        head + "/velDes is still moving at its last message (4.990 s): the segment's end is "
               "not in the bag",
        head + "/velDes: no message from 4.990 to 5.990 s (its last message is at 4.990 s)",
        head + "/engine_data: no message from 4.990 to 5.990 s (its last message is at 4.990 s)"]


def test_a_recording_cut_after_the_turn_ended_but_before_its_window_did(tmp_path):
    run = analysed(tmp_path / "r.bag", duration=6.5, filtered=False)
    # the turn is back at rest at 6.0 s; its window runs to 7.0; the bag ends at 6.49
    assert not run.metrics[1].complete
    assert run.metrics[1].incomplete[0].endswith("/velDes: no message from 6.490 to 7.000 s (its "
                                                 "last message is at 6.490 s)")
    # a silence shorter than MAX_GAP at the window's end is within the tolerance
    near = analysed(tmp_path / "s.bag", duration=7.0 - MAX_GAP + 0.05, filtered=False)
    assert near.metrics[1].complete


def test_a_clock_set_back_cuts_the_run_there(tmp_path):
    """The simulator restarted at 4.5 s of the turn (its stamps 3 s back):
    before, the sorted stamps interleaved both runs into many short
    'whole' segments with numbers and exit 0."""
    path = tmp_path / "devkit_200kg_filter-on_reset.bag"
    run = analysed(path, clock_back=(4.5, 3.0))
    forward, turn = run.metrics
    assert forward.complete and forward.peak_current_left_A == 2.0
    assert not turn.complete and turn.peak_current_left_A is None
    for topic in ("/velDes", "/velDesFil", "/engine_data"):
        assert (f"{path}: {topic}: the clock was set back from t = 4.490 s to 1.500 s; the 250 "
                "messages from there on are left out (a run cannot be analysed across a clock "
                "reset)") in run.problems()
    # a step back shorter than a second is a race between publishers: sorted, noted
    small = analysed(tmp_path / "r.bag", clock_back=(4.5, 0.2))
    assert all(m.complete for m in small.metrics) and small.bag.problems == []


def test_a_recording_started_mid_segment(tmp_path):
    run = analysed(tmp_path / "late.bag", begin=2.0, filtered=False)
    assert not run.metrics[0].complete and run.metrics[1].complete
    assert run.metrics[0].incomplete[0].endswith(
        "/velDes is already moving at its first message (2.000 s): the segment's start is not "
        "in the bag")


@pytest.mark.parametrize("topic", ["/velDes", "/velDesFil", "/engine_data"])
def test_a_needed_topic_silent_inside_a_segment(tmp_path, topic):
    run = analysed(tmp_path / "devkit_200kg_filter-on_g.bag", drop={topic: (4.3, 4.8)})
    assert run.metrics[0].complete
    # the last message before the gap is at 4.29, the first after it at 4.80
    assert run.metrics[1].incomplete[0].endswith(f"{topic}: no message from 4.290 to 4.800 s")


@pytest.mark.parametrize("topic", ["/velDes", "/engine_data"])
def test_nan_values_make_a_segment_incomplete(tmp_path, topic):
    run = analysed(tmp_path / "devkit_200kg_filter-off_n.bag", filtered=False,
                   corrupt={topic: (4.5, 4.6)})
    assert [(m.kind, m.complete) for m in run.metrics] == [("forward", True), ("turn_cw", False)]
    assert run.metrics[-1].incomplete[-1].endswith(
        f"{topic}: 10 messages with values that are not finite (NaN or inf) from 4.500 to "
        f"4.590 s")


def test_nan_commands_at_rest_make_no_segment_but_the_window_incomplete(tmp_path):
    run = analysed(tmp_path / "devkit_200kg_filter-off_r.bag", filtered=False,
                   corrupt={"/velDes": (3.5, 3.6)})          # between the two segments
    assert [(m.kind, m.complete) for m in run.metrics] == [("forward", False), ("turn_cw", True)]
    assert run.metrics[0].incomplete[0].endswith("/velDes: 10 messages with values that are not "
                                                 "finite (NaN or inf) from 3.500 to 3.590 s")


def test_a_silence_shorter_than_max_gap_is_a_note_only(tmp_path):
    run = analysed(tmp_path / "devkit_200kg_filter-on_h.bag", drop={"/velDesFil": (4.3, 4.45)})
    assert [m.complete for m in run.metrics] == [True, True] and run.problems() == []
    assert any("/velDesFil: 1 gaps longer than 5 times" in n for n in run.bag.notes)
    strict = analyse_run(read_bag(str(tmp_path / "devkit_200kg_filter-on_h.bag")), Vehicle(),
                         max_gap=0.1)
    assert not strict.metrics[1].complete


# ------------------------------------------------------------------ exit status

@pytest.fixture
def pair(tmp_path):
    off, on = tmp_path / "devkit_200kg_filter-off_p.bag", tmp_path / "devkit_200kg_filter-on_p.bag"
    write_bag(off, filtered=False)
    write_bag(on, scale=0.5)
    return str(off), str(on)


def cli(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def test_exit_0_when_every_segment_is_whole(tmp_path, pair, capsys):
    status, _out, err = cli(capsys, *pair, "--out", tmp_path / "o", "--jobs", 1)
    assert status == 0
    assert "10 segments" not in err and "4 segments, 4 whole, 0 incomplete; exit status 0" in err


def test_exit_1_when_a_segment_is_incomplete_and_it_is_left_out(tmp_path, pair, capsys):
    killed = tmp_path / "devkit_200kg_filter-on_killed.bag"
    write_bag(killed, scale=0.5, filter_dies=4.5)
    status, _out, err = cli(capsys, pair[0], killed, "--out", tmp_path / "o", "--jobs", 1)
    assert status == 1
    assert f"analyze_bags: {killed}: segment 1 (turn_cw after forward, 4.000-7.000 s) " \
           f"incomplete, left out: /velDesFil: no message from 4.490 to 7.000 s (its last " \
           f"message is at 4.490 s)" in err
    doc = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert doc["exit_status"] == 1
    assert [(r["kind"], r["peak_current_left_A"]) for r in doc["ratios_filter_over_no_filter"]] \
        == [("forward", 0.5)]
    on = next(r for r in doc["runs"] if r["filter"])
    assert [s["complete"] for s in on["segments"]] == [True, False]
    assert on["segments"][1]["peak_current_left_A"] is None
    summary = (tmp_path / "o" / "summary.md").read_text()
    assert "| no | – | – |" in summary
    assert summary.endswith(f"\nNot analysed (no number given, left out of the ratios):\n\n- "
                            f"{killed}: segment 1 (turn_cw after forward, 4.000-7.000 s) "
                            f"incomplete, left out: /velDesFil: no message from 4.490 to 7.000 "
                            f"s (its last message is at 4.490 s)\n")
    # no Fig. 12 of the turn from the killed run: only the run without the filter draws it
    assert (tmp_path / "o" / "plots" / "fig12_currents_200kg_turn_cw_after_forward.png").exists()


def test_exit_2_when_a_bag_lacks_the_engine_data_and_nothing_is_analysed(tmp_path, capsys):
    path = tmp_path / "noengine.bag"
    write_bag(path, engine_topic="/other")
    status, _out, err = cli(capsys, path, "--out", tmp_path / "o")
    assert status == 2
    assert f"{path}: no /engine_data (nor /engine-data): without the engine data this bag " \
           f"cannot be analysed" in err
    assert "exit status 2 (nothing analysable)" in err


def test_exit_2_when_every_segment_is_incomplete(tmp_path, capsys):
    path = tmp_path / "devkit_200kg_filter-on_dead.bag"
    write_bag(path, filter_dies=0.5)
    assert cli(capsys, path, "--out", tmp_path / "o")[0] == 2


def test_exit_1_when_one_bag_is_unreadable(tmp_path, pair, capsys):
    empty = tmp_path / "empty.bag"
    empty.write_bytes(b"")
    status, _out, err = cli(capsys, *pair, empty, "--out", tmp_path / "o", "--jobs", 2)
    assert status == 1
    assert f"analyze_bags: {empty}: is empty (0 bytes): nothing was recorded into it" in err
