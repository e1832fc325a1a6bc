"""as_core/caster_kinematics.h, the C kinematics that PathFilter.fmu and the
plant include, against its Python twin as_core.kinematics: a tiny harness
compiled here (as the FMU is: C99, -O2, no contractions), called by ctypes."""
from __future__ import annotations

import ctypes
import math
import random
import subprocess

import pytest

from as_core import kinematics as py
from conftest import ROOT

HEADER_DIR = ROOT / "src/as_core/include/as_core"
HARNESS = r"""
#include "caster_kinematics.h"
double t_wrap(double a) { return wrap_angle(a); }
void t_wheels(double v, double w, double g, double r, double *o) {
    wheel_speeds(v, w, g, r, o, o + 1);
}
void t_from_wheels(double l, double r, double g, double rw, double *o) {
    body_motion_from_wheels(l, r, g, rw, o, o + 1);
}
void t_swivel(double v, double w, double x, double y, double vy, double *o) {
    swivel_velocity(v, w, x, y, vy, o, o + 1);
}
void t_steady(double v, double w, double x, double y, double r_c, double trail, double v_eps,
              double hold, double *o) {
    caster_steady_state(v, w, x, y, r_c, trail, v_eps, hold, o, o + 1);
}
void t_body(double phi, double w_c, double x, double y, double r_c, double trail, double *o) {
    body_motion_from_caster(phi, w_c, x, y, r_c, trail, o, o + 1);
}
"""


@pytest.fixture(scope="module")
def c(tmp_path_factory):
    folder = tmp_path_factory.mktemp("kinematics")
    (folder / "harness.c").write_text(HARNESS)
    lib = folder / "libharness.so"
    subprocess.run(["cc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off",
                    "-shared", "-fPIC", f"-I{HEADER_DIR}", str(folder / "harness.c"), "-o",
                    str(lib), "-lm"], check=True, capture_output=True)
    so = ctypes.CDLL(str(lib))
    d = ctypes.c_double
    so.t_wrap.restype = d
    so.t_wrap.argtypes = [d]
    pair = ctypes.POINTER(d)
    so.t_wheels.argtypes = [d] * 4 + [pair]
    so.t_swivel.argtypes = [d] * 5 + [pair]
    so.t_from_wheels.argtypes = [d] * 4 + [pair]
    so.t_steady.argtypes = [d] * 8 + [pair]
    so.t_body.argtypes = [d] * 6 + [pair]

    def call(name, *args):
        out = (d * 2)()
        getattr(so, name)(*args, out)
        return out[0], out[1]
    so.call = call
    return so


def same_bits(a: float, b: float) -> bool:
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b) or (a != a and b != b)


def close(a: float, b: float, ulps: int = 4) -> bool:
    """Within `ulps` units in the last place: CPython's math.hypot is its
    own, not libm's, and may round differently (and / r_c scales that)."""
    return abs(a - b) <= ulps * math.ulp(max(abs(a), abs(b)))


RNG = random.Random(7)
MOTIONS = [(0.0, -0.5), (-0.3, 0.0), (0.3, 0.0), (0.0, 0.0), (1e-9, 0.0), (0.0, -0.0),
           (-0.3, -0.0)] + [(RNG.uniform(-1, 1), RNG.uniform(-1.5, 1.5)) for _ in range(300)]


def test_wrap_angle_bit_for_bit_and_in_range(c):
    for a in [math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 0.0, -0.0, 1e-300, 7.5, -7.5, 1e6] + \
            [RNG.uniform(-50, 50) for _ in range(500)]:
        got = c.t_wrap(a)
        assert same_bits(got, py.wrap_angle(a)), a
        assert -math.pi <= got < math.pi
    assert c.t_wrap(math.pi) == -math.pi           # [-pi, pi): pi itself wraps to -pi


def test_driven_wheel_map_and_swivel_velocity_bit_for_bit(c):
    for v, w in MOTIONS:
        assert c.call("t_wheels", v, w, 0.5, 0.1) == py.wheel_speeds(v, w, 0.5, 0.1)
        got = c.call("t_swivel", v, w, 0.4, -0.25, 0.02)
        want = py.swivel_velocity(v, w, 0.4, -0.25, 0.02)
        assert all(same_bits(g, x) for g, x in zip(got, want, strict=True)), (v, w)
        omega = py.wheel_speeds(v, w, 0.4, 0.1)
        got = c.call("t_from_wheels", *omega, 0.4, 0.1)
        assert all(same_bits(g, x) for g, x in
                   zip(got, py.body_motion_from_wheels(*omega, 0.4, 0.1), strict=True)), (v, w)
    # design note §2.1: CW on the spot at 0.5 rad/s, gauge 0.4 m, r_w 0.1 m is
    # Omega_L = +1, Omega_R = -1 rad/s, and back
    assert c.call("t_from_wheels", 1.0, -1.0, 0.4, 0.1) == (0.0, -0.5)
    # hand-computed: the RF swivel point of a CW turn on the spot moves forward and right
    assert c.call("t_swivel", 0.0, -0.5, 0.4, -0.25, 0.0) == (-0.125, -0.2)
    assert c.call("t_wheels", 0.3, 0.0, 0.5, 0.1) == pytest.approx((3.0, 3.0), abs=1e-15)


@pytest.mark.parametrize("trail", [0.0, 0.04])
def test_caster_steady_state_and_its_inverse_agree_with_python(c, trail):
    for v, w in MOTIONS:
        got = c.call("t_steady", v, w, 0.4, -0.25, 0.05, trail, 1e-6, 0.7)
        want = py.caster_steady_state(v, w, 0.4, -0.25, 0.05, trail, 1e-6, 0.7)
        assert all(close(g, x) for g, x in zip(got, want, strict=True)), (v, w, got, want)
        back_c = c.call("t_body", *want, 0.4, -0.25, 0.05, trail)
        back_py = py.body_motion_from_caster(*want, 0.4, -0.25, 0.05, trail)
        assert all(same_bits(g, x) for g, x in zip(back_c, back_py, strict=True)), (v, w)
        if want[1] > 0.0:                         # not at standstill: the inverse gives (v, w)
            assert back_c == pytest.approx((v, w), abs=1e-12)
    # standstill holds the angle given, with no rolling
    assert c.call("t_steady", 0.0, 0.0, 0.4, -0.25, 0.05, trail, 1e-6, 0.7) == (0.7, 0.0)
    # the backward step of §7.6: the caster wants to point backwards (+pi), 6 rad/s
    phi, w_c = c.call("t_steady", -0.3, 0.0, 0.4, -0.25, 0.05, 0.0, 1e-6, 0.0)
    if trail == 0.0:
        assert (phi, w_c) == pytest.approx((math.pi, 6.0), abs=1e-15)
