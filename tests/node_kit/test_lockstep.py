"""The lockstep barrier (node_kit.lockstep), without ROS: when a tick is
over, what the start waits for, and what does not belong to the run."""
from __future__ import annotations

import subprocess

import pytest

from node_kit.lockstep import Barrier, LockstepError, Report

MS = 1_000_000
T = 2_000 * MS  # a tick at 2 s


def chain(**changes) -> dict[str, Report]:
    """The DevKit's chain at tick T, everything handled: the commander
    published 5 commands, the filter answered each, the engine driver (the
    master) applied them and reported 4 times; the recorder has it all."""
    reports = {
        "/engine_sim": Report("/engine_sim", sent={"/engine_data": 4},
                              subscribers={"/engine_data": 1},
                              received={"/velDesFil": 5}, publishers={"/velDesFil": 1}),
        "/manual_input": Report("/manual_input", ticks=True, done_ns=T, sent={"/velDes": 5},
                                subscribers={"/velDes": 2}),
        "/PathFilter": Report("/PathFilter", ticks=True, done_ns=T, sent={"/velDesFil": 5},
                              subscribers={"/velDesFil": 2}, received={"/velDes": 5},
                              publishers={"/velDes": 1}),
        "/record": Report("/record", received={"/velDes": 5, "/velDesFil": 5,
                                               "/engine_data": 4},
                          publishers={"/velDes": 1, "/velDesFil": 1, "/engine_data": 1}),
    }
    for name, fields in changes.items():
        node = "/" + name
        reports[node] = Report(**{**reports[node].__dict__, **fields})
    return reports


def barrier(reports: dict[str, Report]) -> Barrier:
    b = Barrier(["/engine_sim", "/manual_input", "/PathFilter", "/record"])
    for r in reports.values():
        b.update(r)
    return b


def test_a_tick_is_over_when_every_part_is_done_and_every_message_handled():
    assert barrier(chain()).waiting_for(T) is None
    assert barrier(chain()).connected() is None


def test_a_participant_that_has_not_done_its_part_is_waited_for():
    waits = barrier(chain(PathFilter={"done_ns": T - 10 * MS})).waiting_for(T)
    assert waits == "/PathFilter to do its part of t = 2.000 s (done up to 1.990 s)"
    # without work of its own on the clock, its time does not count
    assert barrier(chain(record={"done_ns": 0})).waiting_for(T) is None


def test_a_message_in_flight_is_waited_for_at_each_subscriber():
    # the commander's sixth command: the filter has not answered it, the recorder has not got it
    b = barrier(chain(manual_input={"sent": {"/velDes": 6}}))
    waits = b.waiting_for(T)
    assert "/PathFilter to handle /velDes (5 of 6 messages so far)" in waits
    assert "/record to handle /velDes (5 of 6 messages so far)" in waits
    # the filter's answer, counted with the command that made it, is then in flight too
    b.update(Report(**{**chain()["/PathFilter"].__dict__, "received": {"/velDes": 6},
                       "sent": {"/velDesFil": 6}}))
    waits = b.waiting_for(T)
    assert "/engine_sim to handle /velDesFil (5 of 6" in waits and "/PathFilter" not in waits


def test_a_subscriber_ahead_of_its_publishers_report_is_a_wait_not_a_verdict():
    # the filter's report may come after the recorder's: more handled than reported sent
    waits = barrier(chain(record={"received": {"/velDes": 5, "/velDesFil": 6,
                                               "/engine_data": 4}})).waiting_for(T)
    assert waits is not None and ("/PathFilter to report what it sent on /velDesFil "
                                  "(6 handled by /record, 5 reported sent") in waits


def test_a_node_outside_the_run_publishing_on_its_chain_is_named():
    b = barrier(chain(engine_sim={"publishers": {"/velDesFil": 2}}))
    with pytest.raises(LockstepError, match="/velDesFil: /engine_sim is connected to 2 "
                                            "publishers of it, and the run has 1 "
                                            r"\(/PathFilter\): another node publishes"):
        b.waiting_for(T)
    with pytest.raises(LockstepError, match="another node publishes"):
        b.connected()


def test_the_start_waits_for_every_participant_and_its_connections():
    reports = chain()
    b = Barrier(["/engine_sim", "/manual_input", "/PathFilter", "/record"])
    for name in ("/engine_sim", "/manual_input", "/PathFilter"):
        b.update(reports[name])
    assert b.connected() == "/record to start"
    b.update(Report(**{**reports["/record"].__dict__, "ready": False}))
    assert b.connected() == "/record to start"
    b.update(reports["/record"])
    assert b.connected() is None
    # the commander's publisher sees the filter but not yet the recorder
    b.update(Report(**{**reports["/manual_input"].__dict__, "subscribers": {"/velDes": 1}}))
    assert b.connected() == ("/manual_input's publisher of /velDes to connect to 1 more "
                             "subscriber(s)")


def test_only_a_participant_that_publishes_into_the_chain_makes_the_master_settle():
    b = barrier(chain())
    assert not b.must_settle(["/engine_data"])        # the recorder alone: order is no matter
    feedback = chain(PathFilter={"received": {"/velDes": 5, "/measured_velocity": 4}})
    assert barrier(feedback).must_settle(["/engine_data", "/measured_velocity"])


def test_a_participant_that_leaves_is_no_longer_waited_for_its_ticks():
    b = barrier(chain(manual_input={"leaving": True, "done_ns": T - 10 * MS}))
    assert b.waiting_for(T) is None and b.leaving() == ["/manual_input"]


def test_a_node_outside_the_run_is_ignored_and_names_must_be_unique():
    b = barrier(chain())
    b.update(Report("/rostopic_echo", received={"/velDes": 0}))
    assert b.waiting_for(T) is None
    with pytest.raises(ValueError, match="named twice"):
        Barrier(["/a", "/a"])
    with pytest.raises(ValueError, match="at least one"):
        Barrier([])


@pytest.mark.parametrize("args, participants", [
    ([], ["manual_input", "PathFilter", "record"]),
    (["path_filter:=false"], ["manual_input", "record"]),
    (["plant:=fmu"], ["manual_input", "record"]),
    (["record:=false", "path_filter:=feedback"], ["manual_input", "PathFilter"]),
])
def test_the_launch_names_the_chain_of_each_pipeline(tmp_path, args, participants):
    import yaml

    from conftest import ROOT
    out = subprocess.run(["roslaunch", "--dump-params", str(ROOT / "launch/devkit.launch"),
                          f"bag_dir:={tmp_path}", *args],
                         capture_output=True, text=True, timeout=60, check=True).stdout
    params = yaml.safe_load(out)
    assert params["/lockstep/participants"] == participants
    realtime = subprocess.run(["roslaunch", "--dump-params", str(ROOT / "launch/devkit.launch"),
                               f"bag_dir:={tmp_path}", "sim_speed:=realtime", *args],
                              capture_output=True, text=True, timeout=60, check=True).stdout
    assert "/lockstep/participants" not in yaml.safe_load(realtime)


def test_a_recorder_may_lag_one_tick_but_must_have_everything_at_the_end():
    # the tick's 6th command and its answer are not recorded yet
    b = barrier(chain(manual_input={"sent": {"/velDes": 6}},
                      PathFilter={"received": {"/velDes": 6}, "sent": {"/velDesFil": 6}},
                      engine_sim={"received": {"/velDesFil": 6}}))
    floor = {"/velDes": 5, "/velDesFil": 5, "/engine_data": 4}  # the totals a tick before
    assert b.waiting_for(T, floor) is None
    assert b.waiting_for(T) == ("/record to handle /velDes (5 of 6 messages so far); "
                                "/record to handle /velDesFil (5 of 6 messages so far)")
    # behind the floor it is waited for, as any participant
    assert "/record to handle /engine_data (4 of 5" in b.waiting_for(T, {"/engine_data": 5})
    # a participant that publishes into the chain never lags
    behind = barrier(chain(manual_input={"sent": {"/velDes": 6}}))
    assert "/PathFilter to handle /velDes" in behind.waiting_for(T, {"/velDes": 5})
    assert b.totals() == {"/engine_data": 4, "/velDes": 6, "/velDesFil": 6}
