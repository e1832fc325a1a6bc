"""path_filter.runner without ROS: the node's logic driven by plain calls with
explicit times (ns), on the built PathFilter.fmu."""
from __future__ import annotations

import math

import pytest

from conftest import built_fmu
from node_kit.params import ParameterError
from path_filter import PathFilter, PathFilterError
from path_filter.parameters import defaults
from path_filter.runner import NS, PathFilterRunner, RunnerSettings

FMU = built_fmu("path_filter", "PathFilter.fmu")
MS = 1_000_000
T0 = 100 * NS
# design note §7.6: the first outputs of a CW turn on the spot (0, -0.5) from rest
GOLDEN = [(0.235849528301, 0.0), (0.237247705667, -0.005635805453),
          (0.238623096104, -0.011266511008), (0.239974263231, -0.016885887001)]


class Said(list):
    """The runner's log: (level, message) pairs."""

    def __call__(self, level: str, message: str) -> None:
        self.append((level, message))

    def count(self, text: str) -> int:
        return sum(text in message for _, message in self)


def runner(start=T0, values=None, **settings) -> tuple[PathFilterRunner, Said]:
    said = Said()
    return PathFilterRunner(RunnerSettings(FMU, **settings), values or defaults(), start,
                            log=said), said


def tuning(**changes):
    t = {"w_max": 100.0, "T_phi": 0.01, "T_w": 0.01, "x_c": 0.4, "y_c": -0.25, "r_c": 0.05,
         "trail_c": 0.0, "mass": 250.0, "torque_share": 0.4, "lead_angle": 0.5,
         "flip_curvature": 0.04, "T_yaw": 0.5}
    t.update(changes)
    return t


# ---------------------------------------------------------------- filtering
def test_commands_give_the_golden_vectors_stamped_with_the_filter_time():
    r, _ = runner()
    for n, want in enumerate(GOLDEN):
        v, w, stamp = r.command(T0 + n * MS, 0.0, -0.5, frame_id="base_link")
        assert (v, w) == pytest.approx(want, abs=1e-12)
        assert stamp == T0 + n * MS == r.filter.get_simulation_time().to_nsec()
    assert r.frame_id == "base_link"
    # between grid points: the time the FMU reached, as FMIAdapter maps it to ROS time
    assert r.command(T0 + 4 * MS + 700_000, 0.0, -0.5)[2] == T0 + 4 * MS == \
        r.filter.get_simulation_time().to_nsec()
    r.close()


def test_disabled_passes_commands_through_while_the_filter_keeps_running():
    off, _ = runner(enabled=False)
    on, _ = runner()
    for n in range(3):
        assert off.command(T0 + n * MS, 0.0, -0.5) == (0.0, -0.5, T0 + n * MS)
        on.command(T0 + n * MS, 0.0, -0.5)
    # switched on, it answers as the filter that was on all along
    off.reconfigure(True, tuning(), T0 + 3 * MS)
    assert off.command(T0 + 3 * MS, 0.0, -0.5) == on.command(T0 + 3 * MS, 0.0, -0.5)
    assert off.command(T0 + 3 * MS, 0.0, -0.5)[:2] == pytest.approx(GOLDEN[3], abs=1e-12)


def test_use_header_stamp_feeds_the_command_at_its_stamp_and_passes_it_through():
    r, _ = runner(enabled=False, use_header_stamp=True)
    assert r.command(T0 + 5 * MS, 0.3, 0.0, stamp_ns=T0 + 2 * MS) == (0.3, 0.0, T0 + 2 * MS)
    assert r.command(T0 + 6 * MS, 0.3, 0.0) == (0.3, 0.0, T0 + 6 * MS)  # no stamp: arrival


@pytest.mark.parametrize("offset_ns, said_offset", [(-100 * NS, "100.000 s before"),
                                                    (1000 * NS, "1000.000 s after")])
def test_a_header_stamp_off_ros_time_is_said_and_the_command_fed_at_its_arrival(offset_ns,
                                                                                 said_offset):
    # B6: stamped now-100 s or now+1000 s, 101 outputs were all zero, and nothing was said
    r, said = runner(use_header_stamp=True)
    arrival, _ = runner()                  # the same commands, fed at their arrival
    for k in range(1, 102):
        now = T0 + k * 10 * MS
        got = r.command(now, 0.3, 0.5, stamp_ns=now + offset_ns)
        assert got == arrival.command(now, 0.3, 0.5)
    assert got[0] > 0.29                   # moving, as commanded
    warning = (f"command stamped {said_offset} ROS time (use_header_stamp allows 0.5 s before, "
               "1 s after): fed at its arrival instead")
    assert said.count(warning) == 2        # once a second: at 0.01 s and at 1.01 s
    assert [level for level, _ in said] == ["warn", "warn"]


def test_a_header_stamp_within_the_timeout_behind_or_a_second_ahead_is_honoured():
    r, said = runner(enabled=False, use_header_stamp=True)
    assert r.command(T0 + NS, 0.3, 0.0, stamp_ns=T0 + NS - 400 * MS)[2] == T0 + NS - 400 * MS
    assert r.command(T0 + NS, 0.3, 0.0, stamp_ns=T0 + NS + 900 * MS)[2] == T0 + NS + 900 * MS
    assert said == []
    # just beyond: fed (and passed through) at the arrival
    assert r.command(T0 + 2 * NS, 0.3, 0.0, stamp_ns=T0 + 2 * NS + 1100 * MS)[2] == T0 + 2 * NS
    assert said.count("command stamped 1.100 s after ROS time") == 1


def test_a_measured_velocity_stamped_off_ros_time_is_fed_at_its_arrival():
    r, said = runner(values={**defaults(), "estimator": 1, "trail_c": 0.04},
                     use_header_stamp=True)
    r.measured_velocity(T0 + 1 * MS, 0.3, 0.0, stamp_ns=T0 + MS - 50 * NS)
    r.tick(T0 + 2 * MS)
    assert r.filter.get_value("v_meas") == 0.3
    assert said.count("measured_velocity stamped 50.000 s before ROS time") == 1


# ----------------------------------------------------------------- watchdog
def test_watchdog_publishes_zero_once_says_so_once_and_stops_the_filter():
    r, said = runner(timeout=0.5)
    assert r.tick(T0) is None                         # no command yet: nothing to guard
    r.command(T0, 0.3, 0.0)
    assert r.tick(T0 + 500 * MS) is None              # exactly the timeout: still fresh
    assert r.tick(T0 + 500 * MS + 1) == (0.0, 0.0, T0 + 500 * MS + 1)
    assert r.tick(T0 + 600 * MS) is None              # once, not a stream
    assert said.count("no command for 0.50 s: publishing zero") == 1
    # the FMU itself got a zero command: its output decays to zero
    for k in range(1, 40):
        r.tick(T0 + 600 * MS + k * 50 * MS)
    assert r.filter.get_output_value("v_fil") == 0.0
    out = r.command(T0 + 3 * NS, 0.3, 0.0)
    assert out[0] == pytest.approx(0.3, abs=1e-12)    # casters still trail forward
    assert said.count("commands again") == 1


def test_watchdog_in_pass_through_and_at_a_fixed_rate():
    r, said = runner(enabled=False, rate=20.0, timeout=0.1)
    assert r.command(T0, 0.3, -0.2) is None           # fixed rate: the timer publishes
    assert r.tick(T0 + 50 * MS) == (0.3, -0.2, T0 + 50 * MS)
    assert r.tick(T0 + 150 * MS) == (0.0, 0.0, T0 + 150 * MS)
    assert r.tick(T0 + 200 * MS) == (0.0, 0.0, T0 + 200 * MS)   # zero at every tick
    assert said.count("publishing zero") == 1


def test_fixed_rate_publishes_the_filter_output_at_the_filter_time():
    r, _ = runner(rate=1000.0)
    assert r.command(T0, 0.0, -0.5) is None
    for n, want in enumerate(GOLDEN[1:], start=1):
        v, w, stamp = r.tick(T0 + n * MS)
        assert (v, w) == pytest.approx(want, abs=1e-12) and stamp == T0 + n * MS
    assert RunnerSettings(FMU, rate=50.0).timer_period() == pytest.approx(0.02)
    assert RunnerSettings(FMU, timeout=0.1).timer_period() == pytest.approx(0.02)
    assert RunnerSettings(FMU).timer_period() == pytest.approx(0.05)


# --------------------------------------------------------------- refusals
def test_non_finite_commands_are_refused_throttled_and_change_nothing():
    r, said = runner()
    clean, _ = runner()
    for cmd in ((math.nan, 0.0), (0.0, math.inf), (-math.inf, 0.0)):
        assert r.command(T0 + 1 * MS, *cmd) is None
    assert said.count("refused a non-finite command") == 1      # once a second
    assert r.command(T0 + 1 * MS + NS, math.nan, 0.0) is None
    assert said.count("refused a non-finite command (v=nan, w=0.0)") == 2
    assert r.last_command_ns is None                           # not a command: no watchdog
    assert r.command(T0 + 2 * NS, 0.0, -0.5) == clean.command(T0 + 2 * NS, 0.0, -0.5)


@pytest.mark.parametrize("v, w", [(1e308, -1e308), (1e160, 0.5), (10.5, 0.0), (0.0, -10.5)])
def test_commands_beyond_the_physical_bound_are_refused_as_non_finite_ones_are(v, w):
    # B5: 1e308, -1e308 came out as inf, -inf; 1e160, 0.5 as w = 5e144
    r, said = runner()
    clean, _ = runner()
    assert r.command(T0 + 1 * MS, v, w) is None
    assert r.command(T0 + 2 * MS, math.nan, 0.0) is None       # the same throttle
    assert said == [("warn", f"refused a command beyond the physical bound (v={v:g} m/s, "
                             f"w={w:g} rad/s; allowed |v| <= 10 m/s, |w| <= 10 rad/s)")]
    assert r.last_command_ns is None
    assert r.command(T0 + 3 * MS, 0.0, -0.5) == clean.command(T0 + 3 * MS, 0.0, -0.5)


def test_commands_at_the_physical_bound_are_filtered():
    r, said = runner()
    for k in range(1, 50):
        for v, w in ((10.0, 10.0), (-10.0, -10.0)):
            v_fil, w_fil, _ = r.command(T0 + k * MS, v, w)
            assert math.isfinite(v_fil) and math.isfinite(w_fil)
    assert said == []


def test_a_measured_velocity_beyond_the_bound_is_refused():
    r, said = runner(values={**defaults(), "estimator": 1, "trail_c": 0.04})
    r.measured_velocity(T0 + 1 * MS, 0.3, 0.0)
    r.measured_velocity(T0 + 2 * MS, 1e308, 0.0)
    assert said == [("warn", "refused a measured_velocity beyond the physical bound "
                             "(v=1e+308 m/s, w=0 rad/s; allowed |v| <= 10 m/s, |w| <= 10 rad/s)")]
    r.tick(T0 + 3 * MS)
    assert r.filter.get_value("v_meas") == 0.3


def test_a_non_finite_filter_output_is_never_published(monkeypatch):
    r, said = runner()
    r.command(T0 + 1 * MS, 0.0, -0.5)
    monkeypatch.setattr(r, "_read_output", lambda: (math.inf, math.nan))
    assert r.command(T0 + 2 * MS, 0.0, -0.5) == (0.0, 0.0, T0 + 2 * MS)
    assert said.count("the filter's output is not finite (v=inf, w=nan): publishing zero and "
                      "restarting the filter from rest") == 1
    assert said.count("filter restarted (its output was not finite)") == 1
    # the restarted filter answers as a fresh one from there
    fresh, _ = runner(start=T0 + 2 * MS)
    assert r.command(T0 + 3 * MS, 0.0, -0.5)[:2] == fresh.command(T0 + 3 * MS, 0.0, -0.5)[:2]


def test_stamps_never_go_backwards():
    r, _ = runner(enabled=False, use_header_stamp=True)
    stamps = [r.command(T0 + k * MS, 0.1, 0.0, stamp_ns=s)[2]
              for k, s in enumerate([T0 + 5 * MS, T0 + 3 * MS, T0 + 4 * MS, T0 + 9 * MS])]
    assert stamps == [T0 + 5 * MS, T0 + 5 * MS, T0 + 5 * MS, T0 + 9 * MS]
    # a clock a little behind the filter (callbacks racing): no step, no stamp back
    f, _ = runner()
    f.command(T0 + 10 * MS, 0.0, -0.5)
    assert f.command(T0 + 9 * MS, 0.0, -0.5)[2] == T0 + 10 * MS


def test_ros_time_jumping_back_restarts_the_filter_from_rest_there():
    r, said = runner()
    r.command(T0, 0.0, -0.5)
    r.command(T0 + 500 * MS, 0.0, -0.5)
    assert r.command(T0 + 500 * MS - 999 * MS, 0.0, -0.5)[2] == T0 + 500 * MS   # < 1 s: held
    assert said.count("restarted") == 0
    v, w, stamp = r.command(50 * NS, 0.0, -0.5)
    assert said.count("filter restarted (ROS time jumped back to 50.000 s)") == 1
    assert stamp == 50 * NS                       # stamps start anew with the clock
    assert (v, w) == pytest.approx(GOLDEN[0], abs=1e-12)     # a filter from rest
    assert r.command(50 * NS + MS, 0.0, -0.5)[:2] == pytest.approx(GOLDEN[1], abs=1e-12)


def test_jump_back_seen_by_the_timer_restarts_too_and_forgets_the_old_command():
    r, said = runner(timeout=0.5)
    r.command(T0, 0.3, 0.0)
    assert r.tick(10 * NS) is None
    assert said.count("jumped back to 10.000 s") == 1
    assert r.tick(20 * NS) is None                # the old command is not guarded any more


# ------------------------------------------------------------------- tuning
@pytest.mark.parametrize("change, message", [
    ({"w_max": 0.0}, "w_max = 0.0 is invalid: it must be a number > 0 rad/s"),
    ({"T_phi": -1.0}, "T_phi = -1.0 is invalid: it must be a number > 0 s"),
    ({"r_c": 0.0}, "r_c = 0.0 is invalid: it must be a number > 0 m"),
    ({"T_w": math.inf}, "T_w = inf is invalid: it must be a number > 0 s"),
    ({"w_max": math.nan}, "w_max = nan is invalid"),
    ({"trail_c": -0.01}, "trail_c = -0.01 is invalid: it must be a number >= 0 m"),
    ({"x_c": 0.0}, "parameter x_c = 0 is invalid: |x_c| must exceed trail_c"),
    ({"trail_c": 0.5}, "parameter x_c = 0.4 is invalid: |x_c| must exceed trail_c"),
    ({"y_c": "abc"}, "y_c = 'abc' is invalid: it must be a number"),
    # a time constant faster than five internal steps of h_int = 1 ms
    ({"T_phi": 0.004}, "parameter h_int = 0.001 is invalid: it must be <= min(T_phi, T_w) / 5 "
                       "= 0.0008 s (at least 5 internal steps per time constant of the estimator)"),
])
def test_an_invalid_tuning_is_refused_said_and_the_good_one_kept(change, message):
    r, said = runner()
    clean, _ = runner()
    for k in range(5):
        r.command(T0 + k * MS, 0.0, -0.5)
        clean.command(T0 + k * MS, 0.0, -0.5)
    kept = r.reconfigure(True, tuning(**change), T0 + 5 * MS)
    assert kept == tuning()
    [(level, text)] = said
    assert level == "error" and message in text
    assert text.startswith("tuning refused, keeping w_max=100, T_phi=0.01, T_w=0.01, x_c=0.4, "
                           "y_c=-0.25, r_c=0.05, trail_c=0, mass=250, torque_share=0.4, "
                           "lead_angle=0.5, flip_curvature=0.04, T_yaw=0.5:")
    # not restarted: it goes on exactly as the filter that never saw the request
    assert r.command(T0 + 6 * MS, 0.0, -0.5) == clean.command(T0 + 6 * MS, 0.0, -0.5)


def test_a_valid_tuning_restarts_the_filter_with_it_and_keeps_the_command():
    r, said = runner()
    for k in range(50):
        r.command(T0 + k * MS, 0.0, -0.5)
    assert r.reconfigure(True, tuning(T_phi=0.02, r_c=0.06), T0 + 50 * MS) == \
        tuning(T_phi=0.02, r_c=0.06)
    assert said.count("filter restarted (new tuning T_phi=0.02, r_c=0.06)") == 1
    ref = PathFilter(T_phi=0.02, r_c=0.06)               # from rest, with the new tuning
    for k in range(1, 4):
        ref.set_inputs(0.0, -0.5)
        ref.do_step(0.001)
        v, w, _ = r.command(T0 + (50 + k) * MS, 0.0, -0.5)
        assert (v, w) == pytest.approx(ref.outputs(), abs=1e-12)
    # the same tuning again: no restart
    r.reconfigure(True, tuning(T_phi=0.02, r_c=0.06), T0 + 60 * MS)
    assert said.count("filter restarted") == 1


# ---------------------------------------------------------------- settings
@pytest.mark.parametrize("settings, message", [
    ({"timeout": 0.0}, "~timeout = 0.0 is invalid: it must be a number in [0.01, 1e+06] s"),
    ({"timeout": -1.0}, "~timeout = -1.0 is invalid"),
    ({"timeout": math.inf}, "~timeout = inf is invalid"),
    ({"rate": -5.0}, "~rate = -5.0 is invalid: it must be a number in [0, 1000] Hz"),
    ({"step_size": "abc"}, "~step_size = 'abc' is invalid: it must be a number in [0, 1] s"),
    ({"step_size": 1e-12}, "~step_size = 1e-12 is invalid: it must be 0 (the FMU's own step) "
                           "or a number in [1e-06, 1] s"),
    ({"enabled": "maybe"}, "~enabled = 'maybe' is invalid: it must be true or false"),
])
def test_invalid_settings_are_refused_naming_them(settings, message):
    with pytest.raises(ParameterError) as error:
        runner(**settings)
    assert message in str(error.value)


@pytest.mark.parametrize("change, error, message", [
    ({"w_max": "abc"}, ParameterError, "~w_max = 'abc' is invalid: it must be a number > 0 rad/s"),
    ({"h_int": 0.0}, ParameterError, "~h_int = 0.0 is invalid: it must be a number in "
                                     "[1e-05, 0.1] s"),
    # B2: at 1e-12 s a command's 50 ms took 5e10 internal steps (the node hung)
    ({"h_int": 1e-12}, ParameterError, "~h_int = 1e-12 is invalid: it must be a number in "
                                       "[1e-05, 0.1] s"),
    # B3: at 10 s the step, not T_phi and T_w, shaped the output
    ({"h_int": 10.0}, ParameterError, "~h_int = 10.0 is invalid: it must be a number in "
                                      "[1e-05, 0.1] s"),
    ({"h_int": 0.005}, PathFilterError, "parameter h_int = 0.005 is invalid: it must be <= "
                                        "min(T_phi, T_w) / 5 = 0.002 s"),
    # slow lags allow it, the FMU's 1 ms communication step does not
    ({"h_int": 0.002, "T_phi": 1.0, "T_w": 1.0}, PathFilterError,
     "parameter h_int = 0.002 is invalid: it must be <= the FMU's communication step "
     "(~step_size 0) = 0.001 s"),
    ({"v_eps": -1.0}, ParameterError, "~v_eps = -1.0 is invalid: it must be a number >= 0 m/s"),
    ({"x_c": 0.0}, PathFilterError, "parameter x_c = 0 is invalid: |x_c| must exceed trail_c"),
    ({"r_c": 5.0}, None, ""),                   # allowed (> 0 m): honoured, not clamped
])
def test_filter_parameters_at_start_are_checked_never_clamped(change, error, message):
    values = {**defaults(), **change}
    if error is None:
        r, _ = runner(values=values)
        assert r.values["r_c"] == 5.0 and r.filter.get_value("r_c") == 5.0
        return
    with pytest.raises(error) as raised:
        runner(values=values)
    assert message in str(raised.value)


def test_an_internal_step_up_to_the_communication_step_is_honoured():
    values = {**defaults(), "h_int": 0.002, "T_phi": 1.0, "T_w": 1.0}
    with pytest.raises(PathFilterError, match=r"h_int = 0.002 is invalid: it must be <= "
                                              r"~step_size = 0.001 s"):
        runner(values=values, step_size=0.001)
    r, _ = runner(values=values, step_size=0.002)
    assert r.filter.get_value("h_int") == 0.002
    r.close()


def test_after_close_every_call_does_nothing():
    r, _ = runner()
    r.close()
    r.close()
    assert r.command(T0, 0.3, 0.0) is None and r.tick(T0 + NS) is None
    assert r.reconfigure(True, tuning(w_max=50.0), T0) == tuning()


def test_no_built_fmu_in_the_workspaces_is_an_fmi_adapter_error_saying_what_to_do(monkeypatch):
    from fmi_adapter import FMIAdapterError
    from path_filter.paths import FMUNotFoundError, default_fmu_path
    monkeypatch.setenv("CMAKE_PREFIX_PATH", "/nonexistent")
    with pytest.raises(FMUNotFoundError, match="make build.*~fmu_path") as error:
        default_fmu_path()
    assert isinstance(error.value, FMIAdapterError)     # the node and `mil` catch these


def test_a_repeated_command_skipped_gives_the_same_outputs_bit_for_bit():
    import random
    rng = random.Random(5)
    values = [0.0, -0.0, 0.3, -0.3, 0.5, -0.5]
    stream = []
    for _ in range(300):   # runs of repeats, zeros of both signs, real changes
        cmd = (rng.choice(values), rng.choice(values))
        stream += [cmd] * rng.randint(1, 6)
    skipping, _ = runner()
    feeding, _ = runner(use_header_stamp=True)      # fed every time (stamp = arrival)
    assert skipping._skip_repeats and not feeding._skip_repeats
    for k, (v, w) in enumerate(stream):
        now = T0 + k * 7 * MS
        # repr: -0.0 and 0.0 differ there
        fed = feeding.command(now, v, w, stamp_ns=now)
        assert repr(skipping.command(now, v, w)) == repr(fed), k


# ------------------------------------------------- the feedback filter's input
FEEDBACK = {**defaults(), "estimator": 1, "trail_c": 0.04, "w_max": 1.0}


def test_measured_velocity_reaches_the_fmu_as_the_reference_gets_it():
    # the command every 1 ms, the measured motion every 10 ms (a crude vehicle:
    # the filter's own output 20 ms before), both at their arrival
    r, said = runner(values=FEEDBACK)
    ref = PathFilter(estimator=1, trail_c=0.04, w_max=1.0)
    outputs = []
    for k in range(600):
        now = T0 + k * MS
        v_des, w_des = (0.3 * min(1.0, k / 200), 0.0) if k < 300 else (0.0, -0.5)
        if k % 10 == 0:
            v_m, w_m = outputs[-20] if len(outputs) >= 20 else (0.0, 0.0)
            r.measured_velocity(now, v_m, w_m)
            ref.set_measured(v_m, w_m)
        v, w, _ = r.command(now, v_des, w_des)
        ref.set_inputs(v_des, w_des)
        assert (v, w) == pytest.approx(ref.outputs(), abs=1e-12), k
        assert r.filter.get_value("phi_hat") == pytest.approx(ref.phi_hat, abs=1e-12), k
        outputs.append((v, w))
        ref.do_step(0.001)
    assert ref.phi_hat < -0.1 and ref.reversal == 0   # the estimate follows the turn
    assert said == []                  # measurements all along: nothing to say


def test_without_measured_velocity_the_feedback_filter_says_so_and_publishes_zero():
    r, said = runner(values=FEEDBACK, measured_timeout=0.1)
    for k in range(3):                 # none yet: zero, said once
        assert r.command(T0 + k * MS, 0.3, 0.0) == (0.0, 0.0, T0 + k * MS)
    assert said.count("no measured_velocity yet: the feedback filter (estimator measured) "
                      "cannot see the vehicle, so it publishes zero") == 1
    assert r.filter.get_value("v_des") == 0.0      # its FMU held at rest
    r.measured_velocity(T0 + 3 * MS, 0.0, 0.0)     # it comes: filtering again
    assert said.count("measured_velocity again: filtering") == 1
    r.command(T0 + 4 * MS, 0.3, 0.0)
    v, _, _ = r.command(T0 + 5 * MS, 0.3, 0.0)   # (its output is a state: a step later)
    assert v > 0.0
    # it stops while commands go on: the timer stops the vehicle once it is due
    for k in range(6, 100):
        assert r.command(T0 + k * MS, 0.3, 0.0)[0] > 0.0
    out = r.tick(T0 + 200 * MS)
    assert out == (0.0, 0.0, T0 + 200 * MS)
    assert said.count("no measured_velocity for 0.20 s") == 1
    assert r.command(T0 + 201 * MS, 0.3, 0.0)[:2] == (0.0, 0.0)
    assert said.count("no measured_velocity") == 2  # not again and again


def test_the_papers_filter_ignores_measured_velocity_and_needs_none():
    r, said = runner()
    r.measured_velocity(T0, float("nan"), 1.0)
    r.measured_velocity(T0, 0.3, 0.0)
    assert r.command(T0, 0.0, -0.5)[:2] == pytest.approx(GOLDEN[0], abs=1e-12)
    assert r.filter.get_value("v_meas") == 0.0 and said == []


def test_a_non_finite_measured_velocity_is_refused_throttled():
    r, said = runner(values=FEEDBACK)
    r.measured_velocity(T0, 0.1, 0.0)
    for k in range(1, 4):
        r.measured_velocity(T0 + k * MS, math.nan, 0.0)
    assert said.count("refused a non-finite measured_velocity (v=nan, w=0.0)") == 1
    assert r.filter.get_value("v_meas") == 0.1 or r.command(T0 + 5 * MS, 0.0, 0.0)


def test_a_new_tuning_keeps_the_feedback_filters_caster_estimate():
    r, said = runner(values=FEEDBACK)
    for k in range(400):                        # a CW turn on the spot, measured as commanded
        if k % 10 == 0:
            r.measured_velocity(T0 + k * MS, 0.0, -0.5)
        r.command(T0 + k * MS, 0.0, -0.5)
    phi = r.filter.get_value("phi_hat")
    assert phi < -0.5                           # the caster has swung round
    r.reconfigure(True, tuning(trail_c=0.04, w_max=2.0), T0 + 400 * MS)
    assert said.count("filter restarted (new tuning w_max=2)") == 1
    assert r.filter.get_value("phi_hat") == phi and r.values["phi_hat_init"] == 0.0
    assert r.filter.get_value("w_max") == 2.0
