"""Every parameter of the vehicle model in one place (design note §5).

Values are SI. `PlantParams.from_yaml` reads a rosparam-style YAML (flat
names as below); `with_overrides` takes NAME=VALUE overrides by name, as the
MiL runner's --set and the simulator node's private params do.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields


class ParameterError(ValueError):
    """An unknown parameter name or an invalid value; the message names it."""


@dataclass(frozen=True)
class PlantParams:
    # body
    m: float = 250.0              # total mass, kg (150 / 200 / 250)
    k_z: float = 0.30             # yaw radius of gyration, m (I_z = m k_z^2)
    x_G: float = 0.0              # centre of gravity in the AS frame, m
    y_G: float = 0.0
    f_D: float = 0.5              # load share of the driven wheels
    g0: float = 9.81              # gravity, m/s^2
    # driven wheels
    gauge: float = 0.40           # m
    r_w: float = 0.10             # wheel radius, m
    J_w: float = 0.02             # wheel + reflected rotor inertia, kg m^2
    b_w: float = 0.05             # drive viscous friction, N m s/rad
    mu_A: float = 0.8             # grip in adhesion / sliding
    mu_S: float = 0.6
    s_adh: float = 0.04
    v_adh_min: float = 0.01       # m/s
    s_slide: float = 0.12
    v_slide_min: float = 0.05     # m/s
    # engine driver and motors
    T_max: float = 8.0            # torque limit at the wheel, N m
    K_p: float = 15.0             # PI speed controller, N m s/rad
    K_i: float = 30.0             # N m/rad
    N_g: float = 20.0             # gear ratio
    k_t: float = 0.022            # motor torque constant, N m/A
    I_0: float = 0.0              # no-load current, A
    # casters: swivel axes LF, RF, LB, RB
    caster_x: tuple = (0.40, 0.40, -0.40, -0.40)
    caster_y: tuple = (0.25, -0.25, 0.25, -0.25)
    r_c: float = 0.05             # caster wheel radius, m
    trail: float = 0.04           # m
    l_cp: float = 0.012           # contact patch, m
    w_cp: float = 0.012
    mu_bore: float = 0.6          # eq. (7)
    k_stic: float = 1.0           # eq. (9), N m s/rad
    lambda_lim: float = 1.0       # eq. (8)
    # numerics and noise
    h: float = 0.001              # plant step, s
    pgs_sweeps: int = 30
    pgs_tolerance: float = 1e-12  # N s
    sigma_rel: float = 1e-4       # micro-slip noise (§3.5)
    tau_xi: float = 0.01          # s

    @classmethod
    def names(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    @property
    def I_z(self) -> float:
        return self.m * self.k_z ** 2

    @property
    def K_I(self) -> float:
        """Wheel torque per motor ampere, N m/A."""
        return self.N_g * self.k_t

    @property
    def s_rep(self) -> float:
        """Representative bore radius of the contact patch, eq. (6)."""
        return math.sqrt(self.l_cp ** 2 + self.w_cp ** 2) / math.sqrt(12.0)

    def with_overrides(self, **values) -> "PlantParams":
        """A copy with the named parameters changed (values may be strings)."""
        known = {f.name: f for f in fields(self)}
        changes = {}
        for name, value in values.items():
            if name not in known:
                import difflib
                close = difflib.get_close_matches(name, known, n=3)
                hint = f"; did you mean {', '.join(close)}?" if close else ""
                raise ParameterError(f"unknown plant parameter {name!r}{hint}")
            current = getattr(self, name)
            try:
                if isinstance(current, tuple):
                    seq = value if isinstance(value, (list, tuple)) else \
                        [float(x) for x in str(value).strip("()[] ").split(",")]
                    changes[name] = tuple(float(x) for x in seq)
                elif isinstance(current, int):
                    changes[name] = int(value)
                else:
                    changes[name] = float(value)
            except (TypeError, ValueError):
                raise ParameterError(f"plant parameter {name} = {value!r} is not a number") \
                    from None
        return dataclasses.replace(self, **changes).validate()

    @classmethod
    def from_dict(cls, values: dict) -> "PlantParams":
        return cls().with_overrides(**values)

    @classmethod
    def from_yaml(cls, path: str) -> "PlantParams":
        import yaml
        try:
            with open(path, encoding="utf-8") as f:
                data = yaml.safe_load(f) or {}
        except OSError as error:
            raise ParameterError(f"cannot read plant parameters {path}: {error}") from None
        except yaml.YAMLError as error:
            raise ParameterError(f"{path} is not valid YAML: {error}") from None
        if not isinstance(data, dict):
            raise ParameterError(f"{path}: expected a mapping of parameter names to values")
        try:
            return cls.from_dict(data)
        except ParameterError as error:
            raise ParameterError(f"{path}: {error}") from None

    def validate(self) -> "PlantParams":
        positive = ["m", "k_z", "g0", "gauge", "r_w", "J_w", "T_max", "N_g", "k_t", "r_c",
                    "trail", "l_cp", "w_cp", "lambda_lim", "h", "tau_xi", "v_adh_min",
                    "v_slide_min"]
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ParameterError(f"plant parameter {name} = {getattr(self, name)} "
                                     "must be > 0")
        for name in ["b_w", "mu_A", "mu_S", "s_adh", "s_slide", "K_p", "K_i", "mu_bore",
                     "k_stic", "sigma_rel", "I_0", "pgs_tolerance"]:
            if not getattr(self, name) >= 0.0:
                raise ParameterError(f"plant parameter {name} = {getattr(self, name)} "
                                     "must be >= 0")
        if not 0.0 < self.f_D < 1.0:
            raise ParameterError(f"plant parameter f_D = {self.f_D} must lie in (0, 1)")
        if self.pgs_sweeps < 1:
            raise ParameterError(f"plant parameter pgs_sweeps = {self.pgs_sweeps} must be >= 1")
        if len(self.caster_x) != 4 or len(self.caster_y) != 4:
            raise ParameterError("caster_x and caster_y need four values (LF, RF, LB, RB)")
        for x in self.caster_x:
            if not abs(x) > self.trail:
                raise ParameterError(f"caster swivel axis x = {x} must lie further than the "
                                     f"trail {self.trail} from the driven axle")
        return self


CASTERS = ("LF", "RF", "LB", "RB")
SUPPORTS = ("L", "R", "LF", "RF", "LB", "RB")
