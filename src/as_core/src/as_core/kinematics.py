"""Kinematics of the ActiveShuttle (design note §2), shared by the Path Filter
reference and the vehicle model. The Path Filter FMU has its own C copy of the
caster maps, held equal to these by the tests.

Frames: AS frame at the midpoint of the driven wheels, x forward, y left;
v = twist.linear.x, w = twist.angular.z (CCW positive). A caster's angle phi is
the direction of its wheel's rolling direction relative to x, wrapped to
[-pi, pi); its rolling rate wC is positive rolling along that direction.

The order of floating-point operations here is the C FMU's order too: the
reference and the FMU agree to the last bits only if both keep it.
"""
from __future__ import annotations

import math

TWO_PI = 2.0 * math.pi


def wrap_angle(a: float) -> float:
    """`a` wrapped to [-pi, pi), floor-based (never fmod, which truncates)."""
    return a - TWO_PI * math.floor((a + math.pi) / TWO_PI)


def wheel_speeds(v: float, w: float, gauge: float, r_w: float) -> tuple[float, float]:
    """Driven-wheel spin rates (Omega_L, Omega_R) for body motion (v, w) (§2.1)."""
    half = 0.5 * gauge
    return (v - w * half) / r_w, (v + w * half) / r_w


def body_motion_from_wheels(omega_l: float, omega_r: float, gauge: float,
                            r_w: float) -> tuple[float, float]:
    """Measured (v, w) from the wheel spin rates, as the paper's §5.1 does."""
    return r_w * (omega_r + omega_l) / 2.0, r_w * (omega_r - omega_l) / gauge


def swivel_velocity(v: float, w: float, x: float, y: float,
                    v_y: float = 0.0) -> tuple[float, float]:
    """Velocity of the swivel point (x, y) in AS coordinates (§2.2)."""
    return v - w * y, v_y + w * x


def caster_steady_state(v: float, w: float, x: float, y: float, r_c: float,
                        trail: float = 0.0, v_eps: float = 1e-6,
                        phi_hold: float = 0.0) -> tuple[float, float]:
    """The caster state (phi, wC) that motion (v, w) settles a caster into (§2.4).

    Args:
        v, w: body motion.
        x, y: the caster's swivel axis in the AS frame.
        r_c: caster wheel radius.
        trail: 0 for the paper's trail-free map; > 0 for the exact steady state.
        v_eps: at a swivel-point speed at or below it the caster stands still:
            phi_hold is returned with wC = 0.
        phi_hold: the angle to keep at standstill.

    Returns:
        (phi, wC) on the trailing branch (wC >= 0); phi is not wrapped.
    """
    vsx, vsy = swivel_velocity(v, w, x, y)
    speed = math.hypot(vsx, vsy)
    if speed <= v_eps:
        return phi_hold, 0.0
    if trail == 0.0:
        return math.atan2(vsy, vsx), speed / r_c
    q = trail * w / speed
    q = -1.0 if q < -1.0 else (1.0 if q > 1.0 else q)
    lateral = trail * w
    return (math.atan2(vsy, vsx) - math.asin(q),
            math.sqrt(max(0.0, speed * speed - lateral * lateral)) / r_c)


def body_motion_from_caster(phi: float, w_c: float, x: float, y: float, r_c: float,
                            trail: float = 0.0) -> tuple[float, float]:
    """The body motion (v, w) whose steady state is the caster state (phi, wC) (§2.5).

    Unique whenever |x| > trail. Trail-free, either branch, (phi, wC) or
    (phi + pi, -wC), gives the same motion.
    """
    v_s = r_c * w_c
    cos_phi = math.cos(phi)
    d = x - trail * cos_phi
    w = v_s * math.sin(phi) / d
    return v_s * (x * cos_phi - trail) / d + w * y, w
