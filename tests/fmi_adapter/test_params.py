"""The one parameter reader of the nodes, and the clock pacing, without a master."""
from __future__ import annotations

import math
import os
import subprocess
import threading
from typing import Any

import pytest

from node_kit.pacing import Pacer
from node_kit.params import Param, ParameterError, check_params, check_value, unknown_names

RATE = Param("rate", 100.0, float, "Hz", low=0.0, low_open=True)
TIMEOUT = Param("timeout", 0.5, float, "s", low=0.0, low_open=True, high=3600.0)
SEED = Param("seed", 1, int, low=0)
MODE = Param("mode", "profile", str, choices=("profile", "joystick"))
FLAG = Param("enabled", True, bool)


@pytest.mark.parametrize("spec, value", [
    (RATE, 0.0), (RATE, -10.0), (RATE, "abc"), (RATE, math.nan), (RATE, math.inf), (RATE, True),
    (TIMEOUT, 3601.0), (SEED, -1), (SEED, 2.5), (SEED, "abc"), (MODE, "joy"), (MODE, 3),
    (FLAG, 2.5), (FLAG, "yes"), (FLAG, 1),
])
def test_invalid_values_name_parameter_value_and_range(spec, value):
    with pytest.raises(ParameterError) as caught:
        check_value(spec, value, "/node/" + spec.name)
    text = str(caught.value)
    assert f"/node/{spec.name}" in text and repr(value) in text
    assert caught.value.allowed in text


def test_messages_say_what_is_allowed_with_the_unit():
    assert RATE.allowed() == "a number > 0 Hz"
    assert TIMEOUT.allowed() == "a number in (0, 3600] s"
    assert SEED.allowed() == "an integer >= 0"
    assert MODE.allowed() == "one of 'profile', 'joystick'"


def test_valid_values_are_converted_to_the_kind():
    assert check_value(RATE, 50) == 50.0 and isinstance(check_value(RATE, 50), float)
    assert check_value(SEED, 3.0) == 3 and isinstance(check_value(SEED, 3.0), int)
    assert check_value(FLAG, "false") is False
    assert check_value(TIMEOUT, 3600) == 3600.0
    assert check_value(RATE, "1e-5") == 1e-5   # YAML 1.1 reads 1e-5 as a string
    with pytest.raises(ParameterError):
        check_value(RATE, "nan")


def test_defaults_fill_what_is_not_given():
    values = check_params([RATE, SEED, MODE], {"seed": 4})
    assert values == {"rate": 100.0, "seed": 4, "mode": "profile"}
    with pytest.raises(ParameterError, match="~rate"):
        check_params([RATE], {"rate": -1})


def test_unknown_names_come_with_close_known_names():
    unknown = unknown_names(["dd", "rate", "timeuot"], ["d", "rate", "timeout", "seed"])
    assert set(unknown) == {"dd", "timeuot"}
    assert "timeout" in unknown["timeuot"]
    assert "d" in unknown["dd"]


class FakeWall:
    def __init__(self):
        self.t = 0.0
        self.slept = []

    def clock(self):
        return self.t

    def sleep(self, dt):
        self.slept.append(dt)
        self.t += dt


def test_pacer_sleeps_to_keep_the_real_time_factor():
    wall = FakeWall()
    pacer = Pacer(2.0, clock=wall.clock, sleep=wall.sleep)
    pacer.pace(10.0)          # the start
    pacer.pace(12.0)          # 2 s simulated at 2x: 1 s wall
    assert wall.t == pytest.approx(1.0)
    pacer.pace(13.0)
    assert wall.t == pytest.approx(1.5)


def test_pacer_reports_falling_behind_with_the_figures():
    wall = FakeWall()
    said = []
    pacer = Pacer(10.0, clock=wall.clock, sleep=wall.sleep, report=said.append,
                  report_period=5.0)
    pacer.pace(0.0)
    for k in range(1, 200):   # each 0.01 s simulated step takes 0.05 s of wall time
        wall.t += 0.05
        pacer.pace(0.01 * k)
    assert said, "a loop at 0.2x instead of 10x must say so"
    assert "0.20x real time instead of 10x" in said[0]
    assert len(said) <= 3     # throttled: every 5 s of the 10 s run


def test_pacer_without_factor_never_sleeps_nor_reports():
    wall = FakeWall()
    said = []
    pacer = Pacer(0.0, clock=wall.clock, sleep=wall.sleep, report=said.append)
    for k in range(100):
        wall.t += 1.0
        pacer.pace(0.001 * k)
    assert wall.slept == [] and said == []
    with pytest.raises(ValueError):
        Pacer(-1.0)


def test_a_number_in_exponent_form_from_rosparam_text_is_a_number():
    # rosparam's YAML 1.1 reads `_step_size:=1e-3` as the text '1e-3'.
    assert check_value(TIMEOUT, "1e-3") == 0.001
    assert check_value(RATE, "2.5E2") == 250.0
    for text in ("abc", "nan", "inf", "-1e3", ""):
        with pytest.raises(ParameterError, match=f"/node/rate = {text!r} is invalid"):
            check_value(RATE, text, "/node/rate")
    # an integer the same way (one reading of numbers everywhere, issue 19): `1e2` is 100
    assert check_value(SEED, "3") == 3 and check_value(SEED, "1e2") == 100
    for text in ("2.5", "1e-1", "abc"):
        with pytest.raises(ParameterError, match=f"/node/seed = {text!r} is invalid"):
            check_value(SEED, text, "/node/seed")


@pytest.mark.parametrize("given, read", [
    ("1e6", 1e6), ("-2E-3", -0.002), (" 7 ", 7), ("12", 12), ("0.5", 0.5), ("abc", "abc"),
    ("", ""), ("0x10", "0x10"), (3, 3), (True, True), (None, None), ([1], [1]),
])
def test_numeric_text_is_its_number_and_anything_else_stays(given, read):
    from node_kit.params import from_text
    assert from_text(given) == read and type(from_text(given)) is type(read)


def test_the_private_parameters_of_a_command_line_are_its_underscore_names():
    from node_kit.params import command_line_params
    assert command_line_params(["_mu:=1e6", "__name:=pf2", "x:=/y", "_:=1", "_a:=", "b"]) == \
        ["~mu", "~a"]


def test_an_integer_no_ros_parameter_can_hold_is_named_before_init_node():
    from node_kit.params import oversized_int_params
    assert oversized_int_params(["_seed:=7", "_w_max:=1e2", "__name:=x", "x:=y"]) is None
    message = oversized_int_params(["_rate:=5", "_seed:=99999999999999999999"])
    assert message == ("parameter ~seed = 99999999999999999999 is invalid: a ROS parameter "
                       "holds integers in [-2147483648, 2147483647] (XML-RPC)")
    assert oversized_int_params(["_n:=-2147483649"]) is not None
    assert oversized_int_params(["_n:=2147483647", "_flag:=true"]) is None


@pytest.mark.parametrize("uri, why", [
    ("foo", ""), ("", ""), ("127.0.0.1:11311", ""), ("http://[::1", " (Invalid IPv6 URL)"),
    ("http://127.0.0.1:abc", " (Port could not be cast to integer value as 'abc')"),
    ("http://127.0.0.1:99999", " (Port out of range 0-65535)"), ("http://:11311", ""),
    ("http://127.0.0.1:0", " (port 0)")])
def test_a_master_uri_rospy_cannot_use_is_named(uri, why):
    from node_kit.params import master_uri_problem
    assert master_uri_problem(uri) == (f"ROS_MASTER_URI {uri!r} is no master's address{why}: "
                                       "it must be http://HOST:PORT (as http://localhost:11311)")


@pytest.mark.parametrize("uri", ["http://localhost:11311", "http://127.0.0.2:5/",
                                 "https://[::1]:11311", "http://127.0.0.1"])
def test_a_master_uri_rospy_can_use_passes(uri):
    from node_kit.params import master_uri_problem
    assert master_uri_problem(uri) is None


def run_engine_sim(uri: str, tmp_path) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_MASTER_URI=uri, ROS_HOME=str(tmp_path))
    return subprocess.run(["rosrun", "as_sim", "engine_sim_node", "_mass:=200"], env=env,
                          capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize("uri", ["foo", "http://[::1", "http://127.0.0.1:abc"])
def test_a_node_given_an_unparsable_master_uri_says_so_in_one_line(uri, tmp_path):
    # rospy died in a traceback (AttributeError, http.client.InvalidURL) or
    # hung (a bad IPv6 host)
    done = run_engine_sim(uri, tmp_path)
    assert done.returncode == 1, done.stderr[-800:]
    assert done.stderr.startswith(f"[FATAL] engine_sim: ROS_MASTER_URI {uri!r} is no master's "
                                  "address") and done.stderr.count("\n") == 1, done.stderr


class MasterThatGoes:
    """An XML-RPC server that answers a node's start as a master would and
    stops answering once the node has registered its /rosout publisher."""

    def __init__(self) -> None:
        from xmlrpc.server import SimpleXMLRPCServer
        self.server = SimpleXMLRPCServer(("127.0.0.1", 0), logRequests=False, allow_none=True)
        self.uri = f"http://127.0.0.1:{self.server.server_address[1]}"
        answers: dict[str, Any] = {"setParam": lambda caller, key, value: [1, "", 0],
                                   "getParam": lambda caller, key: [-1, "not set", 0],
                                   "hasParam": lambda caller, key: [1, "", False],
                                   "searchParam": lambda caller, key: [1, "", key],
                                   "getParamNames": lambda caller: [1, "", []],
                                   "registerPublisher": self.registered}
        for name, answer in answers.items():
            self.server.register_function(answer, name)
        threading.Thread(target=self.server.serve_forever, daemon=True).start()

    def registered(self, caller: str, topic: str, kind: str, uri: str) -> list:
        threading.Thread(target=self.close).start()   # after this answer
        return [1, "", []]

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


def test_a_node_whose_master_goes_while_it_starts_says_so_in_one_line(tmp_path):
    # init_node died in a ROSInitException traceback ("Failed to initialize time")
    master = MasterThatGoes()
    done = run_engine_sim(master.uri, tmp_path)
    assert done.returncode == 1, done.stderr[-800:]
    assert "Traceback" not in done.stderr, done.stderr
    assert done.stderr.strip().splitlines()[-1] == (
        f"[FATAL] engine_sim: the ROS master at {master.uri} stopped answering while the node "
        "started: start roscore again, or point ROS_MASTER_URI at the one that runs")


def test_a_refused_publisher_of_another_type_is_worded_from_rospys_log():
    from node_kit.params import type_mismatch_warning
    said = type_mismatch_warning(
        "unable to create subscriber transport: remote error reported: topic types do not "
        "match: [geometry_msgs/TwistStamped] vs. [geometry_msgs/Twist].  Will try again in 0.5s",
        "/velDes")
    assert said == ("a publisher of geometry_msgs/Twist on /velDes, which this node subscribes "
                    "as geometry_msgs/TwistStamped: its messages are not received (a publisher "
                    "of the wrong type)")
    assert type_mismatch_warning("topic[/x] adding connection to [http://h:1/]", "/x") is None
