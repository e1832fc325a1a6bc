"""The Path Filter in plain Python: the reference the C FMU is tested against.

Same parameters, same order of operations (``eval`` then ``advance``) and the
same caster maps (as_core.kinematics) as the FMU's model.c (design note §7).
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

from as_core.kinematics import body_motion_from_caster, caster_steady_state, wrap_angle

from .parameters import PathFilterError, check, defaults

TIE_TOLERANCE = 1e-9  # |dphi| this close to pi resolves to -pi (design note §7.4)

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


class PathFilter:
    """The filter's states, inputs and diagnostics; ``do_step`` advances it.

    Per tick: ``set_inputs(v, w)`` -> ``outputs()`` -> ``do_step(h)``.
    """

    def __init__(self, params: PathFilterParams | None = None, **overrides: float):
        base = params or PathFilterParams()
        self.params = PathFilterParams(**{**base.as_dict(), **overrides}).validate()
        self.reset()

    def reset(self) -> None:
        """States back to their initial values (fmi2Reset, then initialisation)."""
        p = self.params
        self.phi_hat = wrap_angle(p.phi_hat_init)
        self.w_hat = p.w_hat_init
        self.v_des = self.w_des = 0.0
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
        self.k = min(1.0, abs(self.w_hat / p.w_max))
        self.phi_fil = phi_hat + self.k * dphi
        self.v_fil, self.w_fil = body_motion_from_caster(self.phi_fil, self.wC_des, p.x_c, p.y_c,
                                                         p.r_c, p.trail_c)

    def advance(self, dt: float) -> None:
        """The estimator lags over dt with the inputs held (§7.3)."""
        self.eval()
        p = self.params
        a_phi = -math.expm1(-dt / p.T_phi)
        a_w = -math.expm1(-dt / p.T_w)
        self.phi_hat = wrap_angle(self.phi_hat + a_phi * (self.k * self.dphi))
        self.w_hat = self.w_hat + a_w * (self.wC_des - self.w_hat)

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
