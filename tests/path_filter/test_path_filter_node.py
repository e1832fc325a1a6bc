"""path_filter_node through a real roscore: the wiring of path_filter.runner
(whose logic tests/path_filter/test_path_filter_runner.py covers without ROS),
its start-up checks and its dynamic_reconfigure."""
from __future__ import annotations

import math

import pytest
import rospy
from geometry_msgs.msg import TwistStamped
from rosgraph_msgs.msg import Clock

from conftest import ROOT
from rosharness import Collector, Node, publish_until, wait_for

YAML = str(ROOT / "src/path_filter/config/devkit.yaml")


def rosrun(*args):
    return ["rosrun", "path_filter", "path_filter_node", *args]


def command(v, w, stamp=None, frame="base_link"):
    msg = TwistStamped()
    msg.header.stamp = stamp or rospy.Time.now()
    msg.header.frame_id = frame
    msg.twist.linear.x = v
    msg.twist.angular.z = w
    return msg


def connected(pub, out, timeout=20.0):
    """Both ways connected: commands reach the node, its outputs reach us."""
    wait_for(lambda: pub.get_num_connections() > 0, timeout, what=f"a subscriber of {pub.name}")
    out.wait_connected(timeout)


def load_devkit_params(ns):
    import rosparam
    for params, _ in rosparam.load_file(YAML, default_namespace=ns):
        rosparam.upload_params(ns, params)


def stamped(out, t):
    """The last output stamped `t`, or None."""
    found = [m for _, m in out.messages if m.header.stamp == t]
    return found[-1] if found else None


def test_step_command_gives_the_golden_vectors_in_simulated_time(ros_master):
    ns = "/pf_golden"
    load_devkit_params(ns)
    rospy.set_param("/use_sim_time", True)
    clock = rospy.Publisher("/clock", Clock, queue_size=10, latch=True)
    try:
        clock.publish(Clock(rospy.Time(99, 500_000_000)))
        node = Node(ros_master, rosrun("__name:=pf_golden", "_use_header_stamp:=true",
                                       "_timeout:=5.0",   # no watchdog in the clock jumps
                                       "velDes:=/g/velDes", "velDesFil:=/g/velDesFil"))
        with node, Collector("/g/velDesFil", TwistStamped) as out:
            pub = rospy.Publisher("/g/velDes", TwistStamped, queue_size=10)
            connected(pub, out)
            wait_for(lambda: "published per command" in node.output(), 20.0, what="node ready")
            # Standstill commands leave the filter's state exactly as it is: they
            # warm the connection up (a first message may be lost) and change nothing.
            publish_until(pub, lambda: command(0.0, 0.0, stamp=rospy.Time(99, 500_000_000)),
                          lambda: out.messages, 10.0, "an answer to a standstill command")
            golden = [(0.235849528301, 0.0), (0.237247705667, -0.005635805453),
                      (0.238623096104, -0.011266511008), (0.239974263231, -0.016885887001)]
            for n, (v_fil, w_fil) in enumerate(golden):
                t = rospy.Time(100, n * 1_000_000)
                clock.publish(Clock(t))
                # Until the clock has reached the node, its answer is stamped
                # with its older time; a repeat at the same stamp replaces the
                # sample, so repeating until an answer stamped t is harmless.
                publish_until(pub, lambda t=t: command(0.0, -0.5, stamp=t),
                              lambda t=t: stamped(out, t), 10.0, f"output {n}")
                msg = stamped(out, t)
                assert msg.header.frame_id == "base_link"
                assert (msg.twist.linear.x, msg.twist.angular.z) == \
                    pytest.approx((v_fil, w_fil), abs=1e-12)
    finally:
        clock.unregister()  # its latched clock must not reach later tests
        rospy.set_param("/use_sim_time", False)


def stream(pub, v, w, seconds, rate=100.0):
    import time
    for _ in range(int(seconds * rate)):
        pub.publish(command(v, w))
        time.sleep(1.0 / rate)   # the command rate, not an ordering


def test_disabled_filter_passes_commands_through_and_reconfigure_switches_it(ros_master):
    node = Node(ros_master, rosrun("__name:=pf_ab", "_enabled:=false", "_timeout:=60",
                                   "velDes:=/ab/velDes", "velDesFil:=/ab/velDesFil"))
    with node, Collector("/ab/velDesFil", TwistStamped) as out:
        pub = rospy.Publisher("/ab/velDes", TwistStamped, queue_size=10)
        connected(pub, out)
        publish_until(pub, lambda: command(0.0, -0.5),
                      lambda: any(m.twist.angular.z == -0.5 for _, m in out.messages), 10.0,
                      "a pass-through output")
        # unchanged, bit for bit
        assert all((m.twist.linear.x, m.twist.angular.z) == (0.0, -0.5) for _, m in out.messages)
        from dynamic_reconfigure.client import Client
        Client("/pf_ab", timeout=20).update_configuration({"enabled": True})
        wait_for(lambda: "filter on" in node.output(), 10.0, what="the switch")
        stream(pub, 0.3, 0.0, 1.0)                 # forward: casters trailing at 0
        n = len(out.messages)
        stream(pub, 0.0, -0.5, 0.3)                # then a CW turn on the spot
        wait_for(lambda: len(out.messages) > n + 20, 10.0, what="filtered outputs")
        turn = [m.twist for _, m in out.messages[n:n + 5]]
        # the filter's signature: commanded v = 0, yet it keeps driving
        # forward while it starts to turn clockwise
        assert all(t.linear.x > 0.1 for t in turn), turn
        assert all(t.angular.z <= 0.0 for t in turn), turn
        assert rospy.get_param("/pf_ab/enabled") is True


def test_watchdog_publishes_zero_and_says_so_then_commands_resume(ros_master):
    node = Node(ros_master, rosrun("__name:=pf_dog", "_timeout:=0.3",
                                   "velDes:=/dog/velDes", "velDesFil:=/dog/velDesFil"))
    with node, Collector("/dog/velDesFil", TwistStamped) as out:
        pub = rospy.Publisher("/dog/velDes", TwistStamped, queue_size=10)
        connected(pub, out)
        publish_until(pub, lambda: command(0.3, 0.0),
                      lambda: any(m.twist.linear.x > 0.0 for _, m in out.messages), 10.0,
                      "a moving output")
        # silence: the zero comes (when is the runner's test; here: that it comes)
        wait_for(lambda: out.messages[-1][1].twist.linear.x == 0.0, 10.0, what="a zero")
        wait_for(lambda: "no command for 0.30 s: publishing zero" in node.output(), 10.0,
                 what="the warning")
        n = len(out.messages)
        publish_until(pub, lambda: command(0.3, 0.0, frame="again"),
                      lambda: any(m.header.frame_id == "again" for _, m in out.messages[n:]),
                      10.0, "an output after the silence")
        wait_for(lambda: "commands again" in node.output(), 10.0, what="commands again")
        assert node.output().count("publishing zero") == 1


def test_nan_command_is_refused_with_a_warning_and_no_output(ros_master):
    node = Node(ros_master, rosrun("__name:=pf_nan", "_timeout:=60", "velDes:=/nan/velDes",
                                   "velDesFil:=/nan/velDesFil"))
    with node, Collector("/nan/velDesFil", TwistStamped) as out:
        pub = rospy.Publisher("/nan/velDes", TwistStamped, queue_size=10)
        connected(pub, out)
        publish_until(pub, lambda: command(0.3, 0.0), lambda: out.messages, 10.0, "an output")
        pub.publish(command(math.nan, 0.0, frame="bad"))
        pub.publish(command(0.0, math.inf, frame="bad"))
        # one connection keeps the order: an answer to this one comes after both
        publish_until(pub, lambda: command(0.3, 0.0, frame="after"),
                      lambda: any(m.header.frame_id == "after" for _, m in out.messages),
                      10.0, "an output after the refused ones")
        wait_for(lambda: "refused a non-finite command" in node.output(), 10.0, what="warning")
        assert not any(m.header.frame_id == "bad" for _, m in out.messages)
        assert all(math.isfinite(m.twist.linear.x) and math.isfinite(m.twist.angular.z)
                   for _, m in out.messages)


@pytest.mark.parametrize("arg, message", [
    ("_timeout:=0", "parameter /pf_bad/timeout = 0 is invalid: it must be a number in "
                    "[0.01, 1e+06] s"),
    ("_timeout:=-1", "parameter /pf_bad/timeout = -1 is invalid"),
    ("_rate:=-5", "parameter /pf_bad/rate = -5 is invalid: it must be a number in [0, 1000] Hz"),
    ("_step_size:=abc", "parameter /pf_bad/step_size = 'abc' is invalid: it must be a number"),
    # (rosparam reads 1e-12 as a string: YAML 1.1 floats need a dot)
    ("_step_size:=1.0e-12", "parameter /pf_bad/step_size = 1e-12 is invalid: it must be 0"),
    ("_w_max:=abc", "parameter /pf_bad/w_max = 'abc' is invalid: it must be a number > 0 rad/s"),
    ("_r_c:=0", "parameter /pf_bad/r_c = 0 is invalid: it must be a number > 0 m"),
    ("_T_phi:=-0.5", "parameter /pf_bad/T_phi = -0.5 is invalid: it must be a number > 0 s"),
    ("_x_c:=0", "parameter x_c = 0 is invalid: |x_c| must exceed trail_c"),
    ("_fmu_path:=/no/such.fmu", "/no/such.fmu"),
    ("_estimator:=kalman", "parameter /pf_bad/estimator = 'kalman' is invalid: it must be one "
                           "of 'paper', 'measured'"),
    ("_estimator:=1", "parameter /pf_bad/estimator = 1 is invalid: it must be one of 'paper'"),
    ("_estimator:=measured", "parameter trail_c = 0 is invalid: estimator 1 needs trail_c > 0 m"),
    ("_torque_share:=1.5", "parameter /pf_bad/torque_share = 1.5 is invalid: it must be a "
                           "number in (0, 1]"),
    ("_measured_timeout:=0", "parameter /pf_bad/measured_timeout = 0 is invalid"),
])
def test_invalid_parameter_ends_the_node_with_one_fatal_line(ros_master, arg, message):
    try:
        with Node(ros_master, rosrun("__name:=pf_bad", arg)) as node:
            assert node.wait(30.0) == 1
            output = node.output()
            assert message in output
            assert output.count("[FATAL]") == 1 and "Traceback" not in output
    finally:
        rospy.delete_param("/pf_bad")  # rosrun's private params stay on the master


def test_an_allowed_value_is_honoured_not_clamped_and_a_typo_is_named(ros_master):
    # r_c = 5 m is outside the old .cfg range [0.001, 1], which clamped it to 1
    with Node(ros_master, rosrun("__name:=pf_rc", "_r_c:=5", "_T_ph:=0.02")) as node:
        wait_for(lambda: "published per command" in node.output(), 20.0, what="node ready")
        assert "r_c=5," in node.output()
        assert "unknown parameter ~T_ph is ignored; did you mean T_phi" in node.output()
        from dynamic_reconfigure.client import Client
        client = Client("/pf_rc", timeout=20)
        assert client.get_configuration(timeout=20)["r_c"] == 5.0
        assert rospy.get_param("/pf_rc/r_c") == 5.0
    rospy.delete_param("/pf_rc")


def test_reconfigure_refuses_an_invalid_tuning_and_returns_the_good_one(ros_master):
    from dynamic_reconfigure.client import Client
    with Node(ros_master, rosrun("__name:=pf_rec")) as node:
        wait_for(lambda: "published per command" in node.output(), 20.0, what="node ready")
        client = Client("/pf_rec", timeout=20)
        for change, message in [({"w_max": 0.0}, "/pf_rec/w_max = 0.0 is invalid"),
                                ({"T_phi": -1.0}, "/pf_rec/T_phi = -1.0 is invalid"),
                                ({"r_c": 0.0}, "/pf_rec/r_c = 0.0 is invalid"),
                                ({"T_w": math.inf}, "/pf_rec/T_w = inf is invalid")]:
            name = next(iter(change))
            reply = client.update_configuration(change)
            assert reply[name] == {"w_max": 100.0, "T_phi": 0.01, "r_c": 0.05, "T_w": 0.01}[name]
            assert message in node.output()
            assert rospy.get_param("/pf_rec/" + name) == reply[name]
        assert node.output().count("tuning refused, keeping w_max=100") == 4
        assert "filter restarted" not in node.output()
        assert client.update_configuration({"T_phi": 20.0})["T_phi"] == 20.0   # old max was 10
        wait_for(lambda: "filter restarted (new tuning T_phi=20)" in node.output(), 10.0,
                 what="the restart")


FEEDBACK = ["_estimator:=measured", "_trail_c:=0.04", "_w_max:=1.0", "_timeout:=60"]


def test_the_feedback_filter_needs_measured_velocity_and_says_when_it_has_none(ros_master):
    node = Node(ros_master, rosrun("__name:=pf_fb", *FEEDBACK, "velDes:=/fb/velDes",
                                   "velDesFil:=/fb/velDesFil",
                                   "measured_velocity:=/fb/measured_velocity"))
    with node, Collector("/fb/velDesFil", TwistStamped) as out:
        pub = rospy.Publisher("/fb/velDes", TwistStamped, queue_size=10)
        meas = rospy.Publisher("/fb/measured_velocity", TwistStamped, queue_size=10)
        connected(pub, out)
        wait_for(lambda: "estimator measured (from /fb/measured_velocity)" in node.output(),
                 20.0, what="node ready")
        # commands, but nothing measured yet: it says so and keeps the vehicle at rest
        publish_until(pub, lambda: command(0.3, 0.0), lambda: len(out.messages) > 5, 10.0,
                      "outputs without measurements")
        assert all(m.twist.linear.x == 0.0 for _, m in out.messages)
        wait_for(lambda: "no measured_velocity yet: the feedback filter (estimator measured) "
                         "cannot see the vehicle" in node.output(), 10.0, what="the warning")
        # the vehicle's motion comes: it filters, accelerating within its budget
        wait_for(lambda: meas.get_num_connections() > 0, 20.0, what="measured subscribed")
        n = len(out.messages)

        def both():
            meas.publish(command(0.0, 0.0))    # the vehicle at rest, measured
            return command(0.3, 0.0)
        publish_until(pub, both, lambda: any(m.twist.linear.x > 0.0 for _, m in out.messages[n:]),
                      10.0, "a moving output")
        wait_for(lambda: "measured_velocity again: filtering" in node.output(), 10.0,
                 what="filtering again")
        moving = [m.twist.linear.x for _, m in out.messages[n:] if m.twist.linear.x > 0.0]
        assert all(0.0 < v < 0.3 for v in moving[:5])     # it ramps, it does not jump
        # the measurements stop: within measured_timeout (0.1 s) it is zero again
        stream(pub, 0.3, 0.0, 1.0)
        assert out.messages[-1][1].twist.linear.x == 0.0
        assert node.output().count("no measured_velocity") == 2


def test_the_papers_filter_subscribes_no_measured_velocity(ros_master):
    with Node(ros_master, rosrun("__name:=pf_paper", "measured_velocity:=/pp/measured")) as node:
        wait_for(lambda: "estimator paper" in node.output(), 20.0, what="node ready")
        import rosgraph
        state = rosgraph.Master("/probe").getSystemState()
        subscribed = {topic for topic, nodes in state[1] if "/pf_paper" in nodes}
        assert "/pp/measured" not in subscribed
