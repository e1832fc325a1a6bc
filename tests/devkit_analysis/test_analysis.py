"""The bag analysis on bags the tests write: known traces give known numbers;
bad bags give messages that name the bag and the topic."""
from __future__ import annotations

import csv
import json
import pathlib

import pytest
from synthetic import write_bag

from devkit_analysis.analysis import (
    Vehicle,
    filter_notes,
    find_segments,
    ratios,
    run_facts,
    segment_metrics,
)
from devkit_analysis.bagio import read_bag
from devkit_analysis.cli import main
from devkit_analysis.errors import BagError


@pytest.fixture
def bag(tmp_path):
    path = tmp_path / "devkit_200kg_filter-off_x.bag"
    write_bag(path)
    return str(path)


def test_segments_from_the_commands(bag):
    b = read_bag(bag)
    segs = find_segments(b)
    assert [(s.kind, s.after) for s in segs] == [("forward", ""), ("turn_cw", "forward")]
    assert segs[0].start == pytest.approx(1.0) and segs[0].end == pytest.approx(3.0)  # back at rest
    assert segs[1].start == pytest.approx(4.0) and (segs[1].v, segs[1].w) == (0.0, -0.5)


def test_known_current_trace_gives_known_metrics(bag):
    b = read_bag(bag)
    m = segment_metrics(b, find_segments(b), Vehicle())
    turn = m[1]
    assert (turn.peak_current_left_A, turn.peak_current_right_A) == (15.0, 15.0)
    assert m[0].peak_current_left_A == 2.0
    # RMS of both wheels over [4, 7): 198 samples with 5 A on each side, two with
    # 15 A on one side and 5 A on the other, 100 at rest
    assert turn.rms_current_A == pytest.approx(((198 * 25 + 2 * (225 + 25) / 2) / 300) ** 0.5,
                                               rel=1e-12)
    assert turn.time_at_torque_limit_s == pytest.approx(0.10, abs=0.011)
    # the wheels follow 0.2 s late: the commanded motion is reached 0.2 s in
    assert turn.time_to_command_s == pytest.approx(0.2, abs=0.011)
    assert m[0].time_to_command_s == pytest.approx(0.2, abs=0.011)


def test_ratios_of_a_run_with_half_the_current(tmp_path, bag):
    half = tmp_path / "devkit_200kg_filter-on_x.bag"
    write_bag(half, scale=0.5)
    on, off = read_bag(str(half)), read_bag(bag)
    assert run_facts(on) == {"mass_kg": 200.0, "filter": True, "side": "on",
                             "filter_kind": "paper"}
    m_on = segment_metrics(on, find_segments(on), Vehicle())
    m_off = segment_metrics(off, find_segments(off), Vehicle())
    r = ratios(m_on, m_off)
    assert [row["kind"] for row in r] == ["forward", "turn_cw"]
    assert r[1]["peak_current_left_A"] == 0.5 and r[1]["rms_current_A"] == 0.5


def test_the_papers_topic_name_is_accepted(tmp_path):
    path = tmp_path / "real.bag"
    write_bag(path, engine_topic="/engine-data")
    assert len(read_bag(str(path)).topics["/engine_data"]) == 700


def test_missing_topic_is_named(tmp_path):
    path = tmp_path / "nofil.bag"
    write_bag(path, filtered=False)
    b = read_bag(str(path))
    assert run_facts(b)["filter"] is False
    assert filter_notes(b, run_facts(b)) == [
        f"{path}: no /velDesFil: taken as a run without the Path Filter"]


def test_gaps_and_out_of_order_stamps_are_reported_and_sorted(tmp_path):
    path = tmp_path / "gappy.bag"
    write_bag(path, drop_engine=(2.0, 3.0), shuffle_commands=True)
    b = read_bag(str(path))
    assert b.problems == []       # gaps alone leave the numbers standing: notes
    text = "\n".join(b.notes)
    assert "gappy.bag: /engine_data: 1 gaps longer than 5 times the median period 10.0 ms, " \
           "the longest 1.010 s at t = 1.990 s" in text
    assert "gappy.bag: /velDes: 1 stamps out of order; sorted" in text
    assert (b.topics["/velDes"].t[1:] >= b.topics["/velDes"].t[:-1]).all()


def test_header_stamps_or_record_time(tmp_path):
    path = tmp_path / "offset.bag"
    write_bag(path, stamp_offset=100.0)
    assert read_bag(str(path)).topics["/velDes"].t[0] == pytest.approx(100.0)
    assert read_bag(str(path), "record").topics["/velDes"].t[0] == pytest.approx(0.0)


def test_truncated_and_missing_bags(tmp_path, bag):
    cut = tmp_path / "cut.bag"
    data = pathlib.Path(bag).read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(BagError, match=rf"cut.bag: is a bag cut short at {len(data) // 2} bytes: "
                                       r"its index, which began at byte \d+, is missing; "
                                       r"'rosbag reindex .*cut.bag' rebuilds"):
        read_bag(str(cut))
    with pytest.raises(BagError, match="nope.bag: no such file"):
        read_bag(str(tmp_path / "nope.bag"))


def test_cli_analyses_what_it_can_and_names_what_it_cannot(tmp_path, bag, capsys):
    on = tmp_path / "devkit_200kg_filter-on_y.bag"
    write_bag(on, scale=0.5)
    cut = tmp_path / "cut.bag"
    cut.write_bytes(pathlib.Path(bag).read_bytes()[:1000])
    out = tmp_path / "out"
    # one bag unreadable, the rest analysed: exit status 1
    assert main([bag, str(on), str(cut), "--out", str(out), "--jobs", "2"]) == 1
    captured = capsys.readouterr()
    assert "cut.bag: is a bag cut short within its header (1000 bytes): it holds no message" \
        in captured.err
    doc = json.loads((out / "summary.json").read_text())
    assert len(doc["runs"]) == 2 and doc["exit_status"] == 1
    assert doc["unreadable"] == [(f"{cut}: is a bag cut short within its header (1000 bytes): "
                                  f"it holds no message")]
    turn = next(r for r in doc["ratios_filter_over_no_filter"] if r["kind"] == "turn_cw")
    assert turn["peak_current_right_A"] == 0.5
    assert (out / "plots" / "fig12_currents_200kg_turn_cw_after_forward.png").stat().st_size > 5000
    assert (out / "summary.md").read_text().startswith("| run |")
    assert (out / "topics" / "devkit_200kg_filter-off_x_engine_data.csv").exists()
    assert "Ratios, filter / no filter" in captured.out


def test_direct_decoding_equals_rosbags_deserialisation(monkeypatch):
    import glob

    import numpy as np

    from conftest import ROOT
    from devkit_analysis import bagio
    path = min(glob.glob(str(ROOT / "bags/reference/*filter-on*.bag")))
    fast = read_bag(path)
    monkeypatch.setattr(bagio, "_fast_decoder", lambda msgtype, digest: None)
    slow = read_bag(path)
    assert set(fast.topics) == set(slow.topics) == {"/velDes", "/velDesFil", "/engine_data",
                                                    "/sim_truth"}
    for name, topic in slow.topics.items():
        assert np.array_equal(fast.topics[name].t, topic.t)
        for key, values in topic.fields.items():
            assert np.array_equal(fast.topics[name][key], values), (name, key)


def test_the_vehicle_constants_are_the_plants():
    from as_sim.params import PlantParams
    from devkit_analysis.errors import AnalysisError, UsageError, VehicleError
    assert issubclass(BagError, AnalysisError) and issubclass(UsageError, AnalysisError)
    p, v = PlantParams(), Vehicle()
    assert (v.gear, v.wheel_radius, v.gauge, v.torque_limit) == (p.N_g, p.r_w, p.gauge, p.T_max)
    # the design note's DevKit: N_g 20, k_t 0.022 N m/A, T_max 8 N m at the wheel
    assert v.torque_per_ampere == pytest.approx(20 * 0.022)
    assert v.current_limit == pytest.approx(8.0 / 0.44)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(VehicleError, match=r"vehicle constant gauge = .*: it must be a "
                                               r"finite number > 0") as caught:
            Vehicle(gauge=bad)
        assert isinstance(caught.value, AnalysisError) and caught.value.name == "gauge"


def test_one_table_compares_both_filters_with_the_unfiltered_run(tmp_path, bag, capsys):
    paper = tmp_path / "devkit_200kg_filter-on_z.bag"
    feedback = tmp_path / "devkit_200kg_filter-feedback_z.bag"
    write_bag(paper, scale=0.5)
    write_bag(feedback, scale=0.25)
    assert run_facts(read_bag(str(feedback)))["filter_kind"] == "feedback"
    out = tmp_path / "out"
    assert main([bag, str(paper), str(feedback), "--out", str(out), "--jobs", "1"]) == 0
    printed = capsys.readouterr().out
    assert "Without a filter, with the paper's and with the feedback filter" in printed
    with open(out / "comparison.csv") as f:
        rows = list(csv.DictReader(f))
    turn = next(r for r in rows if r["kind"] == "turn_cw")
    assert float(turn["peak paper/none"]) == 0.5 and float(turn["peak feedback/none"]) == 0.25
    assert float(turn["rms feedback/none"]) == 0.25
    assert float(turn["peak_A none"]) == 4 * float(turn["peak_A feedback"])
    doc = json.loads((out / "summary.json").read_text())
    assert {r["filter"] for r in doc["ratios_filter_over_no_filter"]} == {"paper", "feedback"}
    assert {r["filter_kind"] for r in doc["runs"]} == {"none", "paper", "feedback"}
    assert (out / "plots" / "fig13_state_200kg_turn_cw_after_forward.png").stat().st_size > 5000
