"""The Python reference Path Filter: golden vectors (§7.6) to 1e-12 and the
standalone scenarios of Fig. 9 (§7.7, profile S_FIELD)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from field_run import H, run_reference

from as_core.profiles import scenario
from path_filter import PathFilter, PathFilterError


def rows(v_des, w_des, n):
    f = PathFilter()
    out = []
    for _ in range(n):
        f.set_inputs(v_des, w_des)
        v_fil, w_fil = f.outputs()
        k, dphi = f.k, f.dphi
        f.do_step(0.001)
        out.append((v_fil, w_fil, k, dphi, f.phi_hat, f.w_hat))
    return out


def test_the_estimators_are_discretised_exactly():
    # a first-order lag held at its target for one time constant covers 1 - 1/e
    # of the way, however the step is cut: five internal steps of T/5, or fifty of T/50
    for h_int in (0.01, 0.001):
        f = PathFilter(T_phi=0.05, T_w=0.05, h_int=h_int)
        f.set_inputs(0.0, -0.5)
        w_c_des = math.hypot(0.5 * 0.25, 0.5 * 0.40) / 0.05   # RF swivel-point speed / r_c
        f.do_step(0.05)
        assert f.w_hat == pytest.approx((1.0 - math.exp(-1.0)) * w_c_des, rel=1e-14)


CW_GOLDEN = [
    (0.235849528301, 0.000000000000, 0, -2.129395642138, 0, 0.448881001363),
    (0.237247705667, -0.005635805453, 0.004488810014, -2.129395642138, -0.000909607018,
     0.855045327642),
    (0.238623096104, -0.011266511008, 0.008550453276, -2.128486035121, -0.002641520369,
     1.222558007931),
    (0.239974263231, -0.016885887001, 0.012225580079, -2.126754121770, -0.005115823899,
     1.555097232659),
]


def test_golden_vectors_cw_turn_step():
    for got, want in zip(rows(0.0, -0.5, 4), CW_GOLDEN, strict=True):
        assert got == pytest.approx(want, abs=1e-12)


def test_golden_vectors_backward_step():
    want = [(0.300000000000, 0.0, -math.pi), (0.303314879910, -0.013452571630, -math.pi),
            (0.306528888160, -0.026886899607, -3.139885653450)]
    for got, (v, w, dphi) in zip(rows(-0.3, 0.0, 3), want, strict=True):
        assert (got[0], got[1], got[3]) == pytest.approx((v, w, dphi), abs=1e-12)


def test_a_step_of_one_and_a_half_internal_steps():
    f = PathFilter()
    f.set_inputs(0.0, -0.5)
    f.do_step(0.0015)
    assert (f.phi_hat, f.w_hat) == pytest.approx((-0.000466171228, 0.657039161126), abs=1e-12)


def test_one_step_of_10_ms_is_ten_of_1_ms_bit_for_bit():
    a, b = PathFilter(), PathFilter()
    for f in (a, b):
        f.set_inputs(0.1, -0.4)
    a.do_step(0.01)
    for _ in range(10):
        b.do_step(0.001)
    assert (a.phi_hat, a.w_hat, a.outputs()) == (b.phi_hat, b.w_hat, b.outputs())


def test_invalid_parameters_and_inputs_name_the_problem():
    with pytest.raises(PathFilterError, match=r"parameter x_c = 0 is invalid: \|x_c\| must"):
        PathFilter(x_c=0.0)
    with pytest.raises(PathFilterError, match="parameter T_phi = -1 is invalid: it must be > 0"):
        PathFilter(T_phi=-1)
    with pytest.raises(PathFilterError, match="non-finite"):
        PathFilter().set_inputs(float("nan"), 0.0)


# ------------------------------------------------------------ S_FIELD (Fig. 9)

@pytest.fixture(scope="module")
def field():
    return run_reference(PathFilter(), scenario("S_FIELD"))


def window(data, t0, t1):
    t = data[:, 0]
    return data[(t >= t0 - 1e-9) & (t < t1 - 1e-9)]


def first_time(tau, mask):
    idx = np.flatnonzero(mask)
    return tau[idx[0]] if idx.size else math.inf


def settled_from(tau, dphi, limit=0.01):
    """The time from which |dphi| stays below `limit`."""
    above = np.flatnonzero(np.abs(dphi) >= limit)
    return tau[above[-1] + 1] if above.size else tau[0]


def segment(field, t0):
    seg = window(field, t0, t0 + 6.0)
    tau = seg[:, 0] - t0
    return seg, tau, seg[:, 3], seg[:, 4], seg[:, 5]


def test_a_forward_from_rest_output_equals_input(field):
    seg = window(field, 0.0, 5.0)
    assert np.max(np.abs(seg[:, 3] - seg[:, 1])) <= 1e-12
    assert np.max(np.abs(seg[:, 4] - seg[:, 2])) <= 1e-12


def test_standstill_gaps_are_exactly_zero_and_hold_the_angle(field):
    for t0 in (5.0, 11.0, 17.0, 23.0):
        gap = window(field, t0 + H, t0 + 1.0)
        assert np.all(gap[:, 3] == 0.0) and np.all(gap[:, 4] == 0.0)
        assert np.all(gap[:, 6] == gap[0, 6])       # phi_hat bit-constant
    assert np.all(window(field, 5.0, 6.0)[:, 6] == 0.0)
    assert window(field, 11.0, 12.0)[0, 6] == pytest.approx(-2.1293956, abs=1e-6)


def test_b_cw_turn_after_forward(field):
    seg, tau, v, w, dphi = segment(field, 6.0)
    assert np.all(v >= 0.0)
    assert v.max() == pytest.approx(0.136, abs=0.01)
    assert tau[v.argmax()] == pytest.approx(0.59, abs=0.05)
    assert first_time(tau, np.abs(w) > 0.01) == pytest.approx(0.155, abs=0.02)
    assert first_time(tau, np.abs(seg[:, 2]) > 0.01) == pytest.approx(0.020, abs=0.0015)
    assert w.min() == pytest.approx(-0.557, abs=0.01)
    assert settled_from(tau, dphi) == pytest.approx(1.70, abs=0.05)
    assert np.sum(v) * H == pytest.approx(0.103, abs=0.005)
    assert np.sum(w) * H == pytest.approx(-2.011, abs=0.01)
    late = tau >= 3.0
    assert np.max(np.abs(v[late] - seg[late, 1])) <= 1e-4
    assert np.max(np.abs(w[late] - seg[late, 2])) <= 1e-4


def test_c_forward_after_the_cw_turn_continues_turning(field):
    seg, tau, v, w, dphi = segment(field, 12.0)
    assert np.all(w <= 0.0)
    assert w.min() == pytest.approx(-0.325, abs=0.01)
    assert tau[w.argmin()] == pytest.approx(0.52, abs=0.05)
    assert first_time(tau, np.abs(w) > 0.01) == pytest.approx(0.016, abs=0.005)
    assert v[0] == 0.0 and v.max() > 0.29
    assert np.sum(w) * H == pytest.approx(-0.218, abs=0.01)
    assert settled_from(tau, dphi) == pytest.approx(1.45, abs=0.05)


def test_d_backward_after_forward_first_continues_forward(field):
    seg, tau, v, w, dphi = segment(field, 18.0)
    assert v.max() == pytest.approx(0.118, abs=0.01)
    assert tau[v.argmax()] == pytest.approx(0.38, abs=0.05)
    assert first_time(tau, v < -0.01) == pytest.approx(0.64, abs=0.03)
    assert w.min() == pytest.approx(-0.406, abs=0.01)
    assert tau[w.argmin()] == pytest.approx(0.59, abs=0.05)
    assert np.sum(w) * H == pytest.approx(-0.243, abs=0.01)
    assert np.sum(v) * H == pytest.approx(-1.053, abs=0.01)
    assert settled_from(tau, dphi) == pytest.approx(1.52, abs=0.05)


def test_e_forward_after_backward_mirrors_d(field):
    seg, tau, v, w, dphi = segment(field, 24.0)
    assert v.min() == pytest.approx(-0.118, abs=0.01)   # keeps driving backward a moment
    assert w.max() == pytest.approx(0.406, abs=0.01)    # CCW: the heading change cancels (d)
    assert np.sum(w) * H == pytest.approx(0.243, abs=0.01)
