"""The Path Filter in plain Python: the reference the C FMU is tested against.

Same parameters, same order of operations (``eval`` then ``advance``) and the
same caster maps (as_core.kinematics) as the FMU's model.c (design note §7);
``estimator=1`` is the feedback variant (see model.c's header and docs/feedback_filter.md).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from as_core.kinematics import (
    body_motion_from_caster,
    caster_steady_state,
    swivel_velocity,
    wrap_angle,
)

from .parameters import MEASURED, PathFilterError, check, defaults

TIE_TOLERANCE = 1e-9  # |dphi| this close to pi resolves to -pi (design note §7.4)
FLIP_TIE = 0.1        # within this of a half turn the drive-through flips the tie rule's way
SUBSTEP_TRAVEL = 0.1  # the estimator's Euler sub-steps move the swivel point this share of the trail
MAX_SUBSTEPS = 1000   # ... and are at most this many per internal step

_DEFAULT = defaults()  # the FMU's start values (modelDescription.xml)


@dataclass(frozen=True)
class PathFilterParams:
    """The FMU's parameters, with the FMU's defaults (the DevKit's values).

    The defaults, units and allowed ranges have their one home in
    path_filter.parameters (from the FMU's modelDescription.xml); the tests
    hold these fields equal to its names and order.
    """

    x_c: float = _DEFAULT["x_c"]                    # representative caster (RF) swivel axis, m
    y_c: float = _DEFAULT["y_c"]
    r_c: float = _DEFAULT["r_c"]                    # caster wheel radius, m
    trail_c: float = _DEFAULT["trail_c"]            # 0: the paper's trail-free map
    w_max: float = _DEFAULT["w_max"]                # eq. (12), rad/s
    T_phi: float = _DEFAULT["T_phi"]                # estimator time constants, s
    T_w: float = _DEFAULT["T_w"]
    phi_hat_init: float = _DEFAULT["phi_hat_init"]  # eq. (13): casters trailing forward
    w_hat_init: float = _DEFAULT["w_hat_init"]
    h_int: float = _DEFAULT["h_int"]                # internal step, s
    v_eps: float = _DEFAULT["v_eps"]                # standstill threshold, m/s
    estimator: int = int(_DEFAULT["estimator"])     # 0: the paper's lags; 1: measured motion
    mass: float = _DEFAULT["mass"]                  # estimator 1: the budget's mass, kg
    T_max: float = _DEFAULT["T_max"]                # drive torque limit per wheel, N m
    torque_share: float = _DEFAULT["torque_share"]  # share of T_max for the accelerations
    r_w: float = _DEFAULT["r_w"]                    # driven-wheel radius, m
    gauge: float = _DEFAULT["gauge"]                # driven-wheel gauge, m
    k_z: float = _DEFAULT["k_z"]                    # yaw radius of gyration, m
    lead_angle: float = _DEFAULT["lead_angle"]      # drive-through band, rad
    flip_curvature: float = _DEFAULT["flip_curvature"]  # seed of the flip's way, rad/m
    T_yaw: float = _DEFAULT["T_yaw"]                # yaw catch-up time constant, s

    @classmethod
    def names(cls) -> list[str]:
        """The parameter names, in the FMU's order."""
        return [f.name for f in fields(cls)]

    def as_dict(self) -> dict[str, float]:
        """The values by name."""
        return asdict(self)

    def validate(self) -> PathFilterParams:
        """Check every rule (those of the FMU's model.c).

        Raises:
            PathFilterError: for the first rule broken, naming the parameter.
        """
        check(self.as_dict())
        return self


def next_reversal(current: int, dphi: float, moving: bool, lead: float) -> int:
    """The drive-through state after `current` (estimator 1): entered when the
    command points within `lead` of a half turn from the caster (+1/-1: the way
    phi_hat is to turn), left when the caster is within `lead` of the command or
    the command stops."""
    if not moving:
        return 0
    if current == 0:
        if abs(dphi) >= math.pi - lead:
            return 1 if (dphi > 0.0 and abs(dphi) < math.pi - FLIP_TIE) else -1
        return 0
    if abs(dphi) <= lead:
        return 0
    return current


class PathFilter:
    """The filter's states, inputs and diagnostics; ``do_step`` advances it.

    Per tick: ``set_inputs(v, w)`` (and, with estimator 1, ``set_measured``)
    -> ``outputs()`` -> ``do_step(h)``.
    """

    def __init__(self, params: PathFilterParams | None = None, **overrides: float):
        base = params or PathFilterParams()
        values: dict[str, Any] = {**base.as_dict(), **overrides}
        self.params = PathFilterParams(**values).validate()
        self.measured = self.params.estimator == MEASURED
        p = self.params
        # estimator 1: the wheel torque per unit acceleration, translation and yaw
        self._a = p.r_w * p.mass / 2.0
        self._b = p.r_w * p.mass * p.k_z * p.k_z / p.gauge
        self.reset()

    def reset(self) -> None:
        """States back to their initial values (fmi2Reset, then initialisation)."""
        p = self.params
        self.phi_hat = wrap_angle(p.phi_hat_init)
        self.w_hat = p.w_hat_init
        self.v_des = self.w_des = 0.0
        self.v_meas = self.w_meas = 0.0
        self.v_fil = self.w_fil = 0.0
        self.v_target = self.w_target = 0.0
        self.yaw_debt = 0.0
        self.reversal = self._reversal_state = 0  # in force (eval), committed (advance)
        self.eval()

    def set_inputs(self, v_des: float, w_des: float) -> None:
        """The command for the next steps, in m/s and rad/s.

        Raises:
            PathFilterError: either value is NaN or infinite.
        """
        if not (math.isfinite(v_des) and math.isfinite(w_des)):
            raise PathFilterError(f"refused a non-finite command (v_des={v_des}, w_des={w_des})")
        self.v_des, self.w_des = v_des, w_des
        self.eval()

    def set_measured(self, v_meas: float, w_meas: float) -> None:
        """The measured body motion (from the driven wheels' speeds), m/s and rad/s.

        Raises:
            PathFilterError: either value is NaN or infinite.
        """
        if not (math.isfinite(v_meas) and math.isfinite(w_meas)):
            raise PathFilterError(f"refused a non-finite measured motion (v_meas={v_meas}, "
                                  f"w_meas={w_meas})")
        self.v_meas, self.w_meas = v_meas, w_meas
        self.eval()

    def outputs(self) -> tuple[float, float]:
        """(v_fil, w_fil) for the current states and inputs."""
        return self.v_fil, self.w_fil

    def eval(self) -> None:
        """Outputs and diagnostics from the states and inputs; no state change (§7.2)."""
        p = self.params
        phi_hat = self.phi_hat
        self.phi_des, self.wC_des = caster_steady_state(
            self.v_des, self.w_des, p.x_c, p.y_c, p.r_c, p.trail_c, p.v_eps, phi_hold=phi_hat)
        delta = self.phi_des - phi_hat + math.pi
        dphi = delta - 2.0 * math.pi * math.floor(delta / (2.0 * math.pi)) - math.pi
        if dphi >= math.pi - TIE_TOLERANCE:
            dphi = -math.pi
        self.dphi = dphi
        if self.measured:
            self._eval_measured(phi_hat, dphi)
            return
        self.k = min(1.0, abs(self.w_hat / p.w_max))
        self.phi_fil = phi_hat + self.k * dphi
        self.v_fil, self.w_fil = body_motion_from_caster(self.phi_fil, self.wC_des, p.x_c, p.y_c,
                                                         p.r_c, p.trail_c)

    def _eval_measured(self, phi_hat: float, dphi: float) -> None:
        """Estimator 1's target and diagnostics; the outputs are its shaped state."""
        p = self.params
        vsx, vsy = swivel_velocity(self.v_meas, self.w_meas, p.x_c, p.y_c)
        cos_phi, sin_phi = math.cos(phi_hat), math.sin(phi_hat)
        self.w_hat = (vsx * cos_phi + vsy * sin_phi) / p.r_c
        self.k = min(1.0, abs(self.w_hat / p.w_max))
        self.phi_fil = phi_hat + self.k * dphi
        moving = self.wC_des > 0.0
        reversal = next_reversal(self._reversal_state, dphi, moving, p.lead_angle)
        if reversal != 0:
            # d(phi')/dw of a rolling caster at phi_hat: the seed's sign
            lever = (p.x_c * cos_phi + p.y_c * sin_phi) / p.trail_c - 1.0
            v_t = self.v_des
            w_t = self.w_des + reversal * math.copysign(1.0, lever) * p.flip_curvature \
                * abs(self.v_des)
        else:
            v_t, w_t = body_motion_from_caster(self.phi_fil, self.wC_des, p.x_c, p.y_c, p.r_c,
                                               p.trail_c)
        if moving and p.T_yaw > 0.0:
            # paid back as fast as the caster rolls: a vehicle that does not move owes on
            w_t = w_t + self.k * self.yaw_debt / p.T_yaw
        self.v_target, self.w_target = v_t, w_t
        self.reversal = reversal

    def advance(self, dt: float) -> None:
        """The estimator over dt with the inputs held (§7.3; estimator 1: model.c)."""
        self.eval()
        if self.measured:
            self._advance_measured(dt)
            return
        p = self.params
        a_phi = -math.expm1(-dt / p.T_phi)
        a_w = -math.expm1(-dt / p.T_w)
        self.phi_hat = wrap_angle(self.phi_hat + a_phi * (self.k * self.dphi))
        self.w_hat = self.w_hat + a_w * (self.wC_des - self.w_hat)

    def _advance_measured(self, dt: float) -> None:
        p = self.params
        self._reversal_state = self.reversal
        # the acceleration budget: the wheel torques of the change within torque_share of T_max
        dv = self.v_target - self.v_fil
        dw = self.w_target - self.w_fil
        need = self._a * abs(dv) + self._b * abs(dw)
        allowed = p.torque_share * p.T_max * dt
        if need > allowed:
            scale = allowed / need
            self.v_fil = self.v_fil + scale * dv
            self.w_fil = self.w_fil + scale * dw
        else:
            self.v_fil, self.w_fil = self.v_target, self.w_target
        self.yaw_debt = self.yaw_debt + dt * (self.w_des - self.w_fil) if self.wC_des > 0.0 \
            else 0.0
        # phi' = w_lat / trail - w of the measured motion (§2.3), in short sub-steps
        trail, w_meas = p.trail_c, self.w_meas
        vsx, vsy = swivel_velocity(self.v_meas, w_meas, p.x_c, p.y_c)
        travel = (abs(vsx) + abs(vsy)) * dt / (SUBSTEP_TRAVEL * trail)
        n = MAX_SUBSTEPS if travel >= MAX_SUBSTEPS - 1 else 1 + math.floor(travel)
        h = dt / n
        phi = self.phi_hat
        for _ in range(n):
            lateral = -vsx * math.sin(phi) + vsy * math.cos(phi)
            phi = phi + h * (lateral / trail - w_meas)
        self.phi_hat = wrap_angle(phi)

    def do_step(self, h: float) -> None:
        """A communication step of any length, in internal steps of h_int (§7.5)."""
        if h < 0.0:
            raise PathFilterError(f"step {h} s is negative")
        h_int = self.params.h_int
        n = math.floor(h / h_int + 1e-9)
        for _ in range(n):
            self.advance(h_int)
        rest = h - n * h_int
        if rest > 1e-12:
            self.advance(rest)
        self.eval()
