"""The feedback Path Filter (estimator 1, issue 10): the Python reference
against hand-computed cases, and PathFilter.fmu against the reference to
1e-12; the paper's filter (estimator 0) stays what it was (its golden
vectors: test_path_filter_reference.py, test_path_filter_fmu.py)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from as_core.kinematics import caster_steady_state
from as_core.profiles import scenario
from conftest import built_fmu
from fmi_adapter import FMIAdapter
from path_filter import PathFilter, PathFilterError

FMU = built_fmu("path_filter", "PathFilter.fmu")
H = 0.001
FEEDBACK = {"estimator": 1, "trail_c": 0.04, "w_max": 1.0}
# the budget's coefficients at the defaults: N m per (m/s^2) and per (rad/s^2)
A = 0.1 * 250.0 / 2.0                 # r_w m / 2
B = 0.1 * 250.0 * 0.3 ** 2 / 0.4      # r_w m k_z^2 / gauge
T_BUDGET = 0.4 * 8.0                  # torque_share T_max


def steps(f: PathFilter, n: int, v: float, w: float, measured=(0.0, 0.0)) -> list:
    out = []
    for _ in range(n):
        f.set_inputs(v, w)
        f.set_measured(*measured)
        out.append(f.outputs())
        f.do_step(H)
    return out


def test_from_rest_forward_the_output_accelerates_within_the_budget():
    # casters trailing forward and the vehicle at rest: the command is the
    # caster's own direction, so only the budget shapes it: a = 3.2 / 12.5 m/s^2
    f = PathFilter(**FEEDBACK)
    out = steps(f, 2000, 0.3, 0.0)
    a = T_BUDGET / A
    for n in (1, 10, 100, 1000):
        assert out[n][0] == pytest.approx(n * a * H, rel=1e-12) and out[n][1] == 0.0
    assert out[-1] == (0.3, 0.0)          # and then exactly the command
    assert f.reversal == 0 and f.k == 0.0  # no measured motion: nothing rolls


def test_a_vehicle_that_does_not_move_is_led_along_its_casters_never_turned():
    # a CW turn on the spot commanded, the measured motion zero (locked):
    # the output drives along the caster (phi = 0), the yaw debt waits
    f = PathFilter(**FEEDBACK)
    out = steps(f, 3000, 0.0, -0.5)
    _, wc_des = caster_steady_state(0.0, -0.5, 0.4, -0.25, 0.05, 0.04)
    assert out[-1][0] == pytest.approx(0.05 * wc_des, rel=1e-12)  # r_c wC_des, straight on
    assert all(w == 0.0 for _, w in out)
    assert f.phi_hat == 0.0 and f.yaw_debt == pytest.approx(-0.5 * 3.0, rel=1e-9)


def test_the_estimator_follows_the_caster_kinematics_of_the_measured_motion():
    # measured CW turn on the spot: phi_hat settles where the RF caster does,
    # the exact steady state of design note §2.6 (-117.1 deg, trail 0.04 m)
    f = PathFilter(**FEEDBACK)
    steps(f, 5000, 0.0, -0.5, measured=(0.0, -0.5))
    assert f.phi_hat == pytest.approx(-2.0445, abs=1e-4)
    phi_ss, wc_ss = caster_steady_state(0.0, -0.5, 0.4, -0.25, 0.05, 0.04)
    assert f.phi_hat == pytest.approx(phi_ss, abs=1e-9)
    assert f.w_hat == pytest.approx(wc_ss, abs=1e-9)        # its rolling rate, measured
    # backward: the caster leads, so the estimate flips as a real one does
    g = PathFilter(**FEEDBACK, phi_hat_init=0.3)
    steps(g, 3000, 0.0, 0.0, measured=(-0.3, 0.0))
    assert abs(g.phi_hat) == pytest.approx(math.pi, abs=1e-6)


def test_a_reversal_is_driven_through_with_the_flip_seeded_the_tie_rules_way():
    # forward -> backward with the casters trailing forward: no forward-first,
    # the command itself plus a curvature flip_curvature |v| that turns the RF
    # caster's angle downwards (the paper's tie rule, design note §7.4); the
    # yaw catch-up (which would return the seed's yaw) off
    f = PathFilter(**FEEDBACK, T_yaw=0.0)
    out = steps(f, 500, -0.3, 0.0, measured=(-0.1, 0.0))
    assert f.reversal == -1
    for v, w in out[1:]:
        assert v < 0.0 and w == pytest.approx(0.04 * v, rel=1e-9)  # CW while backing
    # the RF caster at phi = 0, backing: d(phi')/dw = x_c / trail - 1 = 9 > 0,
    # so a CW (negative) w turns it downwards, as the tie rule's dphi = -pi says
    assert f.dphi == -math.pi
    # and the budget holds: each step's change needs at most its torque
    changes = np.diff(np.array(out), axis=0)
    assert np.all(A * np.abs(changes[:, 0]) + B * np.abs(changes[:, 1]) <= T_BUDGET * H * 1.0001)
    # backward -> forward from the trailing-backward caster: the mirror, CCW
    g = PathFilter(**FEEDBACK, phi_hat_init=math.pi)
    out = steps(g, 200, 0.3, 0.0, measured=(0.1, 0.0))
    assert g.reversal == -1 and all(w > 0.0 for _, w in out[1:])


def test_the_drive_through_ends_once_the_caster_is_within_lead_angle():
    f = PathFilter(**FEEDBACK)
    steps(f, 10, -0.3, 0.0, measured=(-0.2, 0.0))
    assert f.reversal == -1
    f.phi_hat = -(math.pi - 0.49)          # the caster has flipped round: within 0.5 rad
    steps(f, 1, -0.3, 0.0, measured=(-0.2, 0.0))
    assert f.reversal == 0
    f.set_inputs(0.0, 0.0)                 # and a stop always ends it
    assert f.reversal == 0


def test_feedback_parameters_are_checked():
    with pytest.raises(PathFilterError, match="parameter trail_c = 0 is invalid: estimator 1 "
                                              "needs trail_c > 0 m"):
        PathFilter(estimator=1)
    with pytest.raises(PathFilterError, match=r"torque_share = 1.5 is invalid: it must be in "
                                              r"\(0, 1\]"):
        PathFilter(**FEEDBACK, torque_share=1.5)
    with pytest.raises(PathFilterError, match="estimator = 2 is invalid: it must be 0"):
        PathFilter(estimator=2)
    with pytest.raises(PathFilterError, match="non-finite measured motion"):
        PathFilter(**FEEDBACK).set_measured(math.nan, 0.0)


def synthetic_run(profile, fmu=None, ref=None):
    """The command, and as the measured motion the filter's own output 30 ms
    before (a crude vehicle), at 100 Hz one sample late; every 1 ms step."""
    rows, history, pending = [], [], (0.0, 0.0)
    n = int(round(profile.duration / H))
    for k in range(n + 1):
        t = k * H
        v, w = profile.command(t)
        if k % 10 == 0:
            measured, pending = pending, history[-30] if len(history) >= 30 else (0.0, 0.0)
            if ref is not None:
                ref.set_measured(*measured)
            else:
                fmu.set_input_values(t, {"v_meas": measured[0], "w_meas": measured[1]})
        if ref is not None:
            ref.set_inputs(v, w)
            row = (*ref.outputs(), ref.phi_hat, ref.w_hat, ref.yaw_debt, ref.v_target,
                   ref.w_target, ref.reversal)
            ref.do_step(H)
        else:
            fmu.set_input_values(t, {"v_des": v, "w_des": w})
            fmu.do_steps_until(t)
            row = tuple(fmu.get_value(x) for x in ("v_fil", "w_fil", "phi_hat", "w_hat",
                                                    "yaw_debt", "v_target", "w_target",
                                                    "reversal"))
        history.append(row[:2])
        rows.append(row)
    return np.array(rows)


@pytest.mark.parametrize("name", ["S_FIELD", "S_BF", "S_REV"])
def test_the_fmu_equals_the_reference_to_1e_12(name):
    profile = scenario(name)
    ref = synthetic_run(profile, ref=PathFilter(**FEEDBACK, phi_hat_init=profile.filter_phi_init))
    with FMIAdapter(FMU, H, interpolate_input=False) as a:
        for key, value in {**FEEDBACK, "phi_hat_init": profile.filter_phi_init}.items():
            a.set_initial_value(key, value)
        a.exit_initialization_mode(0.0)
        fmu = synthetic_run(profile, fmu=a)
    assert fmu.shape == ref.shape
    assert np.max(np.abs(fmu - ref)) <= 1e-12
    assert set(ref[:, 7]) >= {0, -1}           # the drive-through was gone through


def test_one_step_of_10_ms_equals_ten_of_1_ms_bit_for_bit_with_estimator_1():
    values = []
    for chunks in ([0.01], [0.001] * 10):
        with FMIAdapter(FMU, 0.001) as a:
            for key, value in FEEDBACK.items():
                a.set_initial_value(key, value)
            a.exit_initialization_mode(0.0)
            a.set_input_values(0.0, {"v_des": -0.2, "w_des": 0.1, "v_meas": -0.05,
                                     "w_meas": 0.02})
            for h in chunks:
                a.do_step(h)
            values.append(tuple(a.get_value(n) for n in ("v_fil", "w_fil", "phi_hat",
                                                         "yaw_debt", "reversal")))
    assert values[0] == values[1]
