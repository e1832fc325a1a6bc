"""Every parameter of the vehicle model in one place (design note §5).

Values are SI. Each field carries its unit and its physically sane range
(a :class:`node_kit.params.Param` spec), so the MiL CLI, the YAML reader
and the simulator node refuse the same values with the same words. Every
``PlantParams`` is valid: construction checks each field and the
combinations (the centre of gravity inside the supports, the adhesion/
sliding hysteresis the right way round).

`PlantParams.from_yaml` reads a rosparam-style YAML (flat names as below);
`with_overrides` takes NAME=VALUE overrides by name, as the MiL runner's
--set and the simulator node's private params do.
"""
from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from node_kit.params import Param, check_value
from node_kit.params import ParameterError as _NodeParameterError

from .errors import PlantParameterError

# The older name of the plant's parameter error, kept for callers of as_sim.params.
ParameterError = PlantParameterError

CASTERS = ("LF", "RF", "LB", "RB")
SUPPORTS = ("L", "R", "LF", "RF", "LB", "RB")
CASTER_RANGE = 2.0  # m: a swivel axis further than this from the reference point is a typo
# The elastic drive train's defaults, chosen in docs/compliance.md §2.4.
DRIVE_STIFFNESS = 500.0 # N m/rad at the wheel
DRIVE_DAMPING = 0.5     # N m s/rad at the wheel
# The engine driver's reported-current filter: half the 10 ms period of the
# 100 Hz engine data, so that the first-order low-pass's equivalent noise
# bandwidth 1/(4 tau_I) is the reports' Nyquist frequency, 50 Hz (as_sim's
# README.md, "The plant's parameters").
REPORTED_CURRENT_TAU = 0.005  # s
Point = tuple[float, float]  # (x, y) in the AS frame, m


def _p(default: Any, unit: str, low: float | None = None, high: float | None = None,
       low_open: bool = False, high_open: bool = False, doc: str = "",
       kind: type = float) -> Any:
    """A dataclass field with its spec (unit, range, doc) as metadata."""
    spec = {"unit": unit, "low": low, "high": high, "low_open": low_open,
            "high_open": high_open, "doc": doc, "kind": kind}
    return dataclasses.field(default=default, metadata={"spec": spec})


def _positive(default: float, unit: str, high: float, doc: str) -> Any:
    return _p(default, unit, 0.0, high, low_open=True, doc=doc)


def _non_negative(default: float, unit: str, high: float, doc: str) -> Any:
    return _p(default, unit, 0.0, high, doc=doc)


@dataclass(frozen=True)
class PlantParams:
    """The vehicle model's parameters (design note §5), checked on construction.

    Raises:
        PlantParameterError: a field outside its range or an impossible
            combination, naming the field(s), the value(s) and what is allowed.
    """

    # body
    m: float = _positive(250.0, "kg", 2000.0, "total mass (150 / 200 / 250)")
    k_z: float = _positive(0.30, "m", 2.0, "yaw radius of gyration (I_z = m k_z^2)")
    x_G: float = _p(0.0, "m", -CASTER_RANGE, CASTER_RANGE, doc="centre of gravity, x")
    y_G: float = _p(0.0, "m", -CASTER_RANGE, CASTER_RANGE, doc="centre of gravity, y")
    f_D: float = _p(0.5, "", 0.0, 1.0, True, True, "load share of the driven wheels")
    g0: float = _positive(9.81, "m/s^2", 30.0, "gravity")
    # driven wheels
    gauge: float = _positive(0.40, "m", 2.0 * CASTER_RANGE, "driven-wheel gauge")
    r_w: float = _positive(0.10, "m", 0.5, "driven-wheel radius")
    J_w: float = _positive(0.02, "kg m^2", 10.0, "wheel + reflected rotor inertia")
    b_w: float = _non_negative(0.05, "N m s/rad", 10.0, "drive viscous friction")
    mu_A: float = _non_negative(0.8, "", 2.0, "grip in adhesion")
    mu_S: float = _non_negative(0.6, "", 2.0, "grip in sliding")
    s_adh: float = _non_negative(0.04, "", 1.0, "slip ratio back to adhesion")
    v_adh_min: float = _positive(0.01, "m/s", 1.0, "slip speed back to adhesion, at least")
    s_slide: float = _non_negative(0.12, "", 1.0, "slip ratio into sliding")
    v_slide_min: float = _positive(0.05, "m/s", 1.0, "slip speed into sliding, at least")
    # engine driver and motors
    T_max: float = _positive(8.0, "N m", 1000.0, "torque limit at the wheel")
    K_p: float = _non_negative(15.0, "N m s/rad", 1e4, "PI speed controller, proportional")
    K_i: float = _non_negative(30.0, "N m/rad", 1e4, "PI speed controller, integral")
    N_g: float = _positive(20.0, "", 1000.0, "gear ratio")
    k_t: float = _positive(0.022, "N m/A", 10.0, "motor torque constant")
    I_0: float = _non_negative(0.0, "A", 100.0, "no-load current")
    tau_I: float = _non_negative(
        REPORTED_CURRENT_TAU, "s", 1.0,
        "time constant of the engine driver's low-pass on the current it reports (its "
        "anti-aliasing filter: a 100 Hz report of the instantaneous current would alias a "
        "torque-limit plateau of a few ms); 0: the controller's current T/K_I as it is")
    # casters: swivel axes LF, RF, LB, RB
    caster_x: tuple = _p((0.40, 0.40, -0.40, -0.40), "m", -CASTER_RANGE, CASTER_RANGE,
                         doc="swivel axes, x (LF, RF, LB, RB)", kind=tuple)
    caster_y: tuple = _p((0.25, -0.25, 0.25, -0.25), "m", -CASTER_RANGE, CASTER_RANGE,
                         doc="swivel axes, y (LF, RF, LB, RB)", kind=tuple)
    r_c: float = _positive(0.05, "m", 0.5, "caster wheel radius")
    trail: float = _positive(0.04, "m", 0.5, "caster trail d")
    l_cp: float = _positive(0.012, "m", 0.1, "contact patch length")
    w_cp: float = _positive(0.012, "m", 0.1, "contact patch width")
    mu_bore: float = _non_negative(0.6, "", 2.0, "bore friction, eq. (7)")
    k_stic: float = _non_negative(1.0, "N m s/rad", 1e6, "stiction, eq. (9)")
    lambda_lim: float = _positive(1.0, "", 100.0, "eq. (8)")
    # numerics and noise
    h: float = _p(0.001, "s", 1e-5, 0.005, doc="plant step (outcomes checked for 0.5-2 ms)")
    pgs_sweeps: int = _p(30, "", 1, 1000, doc="Gauss-Seidel sweeps at most", kind=int)
    pgs_tolerance: float = _non_negative(1e-12, "N s", 1.0, "Gauss-Seidel tolerance")
    sigma_rel: float = _non_negative(1e-4, "", 0.1, "micro-slip noise (§3.5)")
    tau_xi: float = _positive(0.01, "s", 10.0, "micro-slip noise hold time")
    # compliance and load transfer (docs/compliance.md); 0, 0 is the rigid model
    compliance: int = _p(0, "", 0, 1, kind=int,
                         doc="0 rigid drive trains (bit for bit the design note's model), "
                             "1 elastic: motor and wheel tied by k_drive, c_drive")
    J_motor: float = _positive(0.01, "kg m^2", 10.0,
                               "reflected rotor inertia N_g^2 J_rotor, the motor's part of J_w")
    k_drive: float = _positive(DRIVE_STIFFNESS, "N m/rad", 1e7,
                               "drive-train twist stiffness motor-wheel, at the wheel")
    c_drive: float = _non_negative(DRIVE_DAMPING, "N m s/rad", 1e4,
                                   "drive-train twist damping, at the wheel")
    load_transfer: int = _p(0, "", 0, 1, kind=int,
                            doc="0 static normal forces, 1 shifted by the body's acceleration")
    z_G: float = _non_negative(0.35, "m", 2.0, "height of the centre of gravity (load_transfer)")

    def __post_init__(self) -> None:
        for f in fields(self):
            object.__setattr__(self, f.name, _checked(f, getattr(self, f.name)))
        self._check_combinations()

    # ------------------------------------------------------------ the table
    @classmethod
    def names(cls) -> list[str]:
        """The parameter names, in declaration order."""
        return [f.name for f in fields(cls)]

    @classmethod
    def specs(cls) -> list[Param]:
        """The scalar parameters as node-parameter specs (tuples are not ROS scalars)."""
        return [spec_of(f) for f in fields(cls) if f.metadata["spec"]["kind"] is not tuple]

    # ------------------------------------------------------------ derived
    @property
    def I_z(self) -> float:
        """Yaw inertia about the CoG, kg m^2."""
        return self.m * self.k_z ** 2

    @property
    def K_I(self) -> float:
        """Wheel torque per motor ampere, N m/A."""
        return self.N_g * self.k_t

    @property
    def s_rep(self) -> float:
        """Representative bore radius of the contact patch, eq. (6)."""
        return math.sqrt(self.l_cp ** 2 + self.w_cp ** 2) / math.sqrt(12.0)

    # ------------------------------------------------------------ building
    def with_overrides(self, **values: Any) -> PlantParams:
        """A copy with the named parameters changed (values may be strings).

        Raises:
            PlantParameterError: an unknown name (with the close ones), a
                value that is not a number or is out of range, or an
                impossible combination.
        """
        known = {f.name: f for f in fields(self)}
        changes = {}
        for name, value in values.items():
            if name not in known:
                same_but_case = [k for k in known if k.lower() == name.lower()]
                close = same_but_case or difflib.get_close_matches(name, known, n=3)
                hint = f"; did you mean {', '.join(close)}?" if close else ""
                raise PlantParameterError(f"unknown plant parameter {name!r}{hint}")
            changes[name] = _checked(known[name], _from_text(value))
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> PlantParams:
        """The defaults with `values` (by name) overridden; see `with_overrides`."""
        return cls().with_overrides(**values)

    @classmethod
    def from_yaml(cls, path: str) -> PlantParams:
        """The defaults overridden by a flat rosparam-style YAML mapping.

        Raises:
            PlantParameterError: an unreadable file, bad YAML, or a bad
                parameter (the message starts with the file's path).
        """
        import yaml
        try:
            with open(path, encoding="utf-8") as f:
                data = yaml.safe_load(f) or {}
        except OSError as error:
            raise PlantParameterError(f"cannot read plant parameters {path}: {error}") from None
        except yaml.YAMLError as error:
            raise PlantParameterError(f"{path} is not valid YAML: {error}") from None
        if not isinstance(data, dict):
            raise PlantParameterError(f"{path}: expected a mapping of parameter names to values")
        try:
            return cls.from_dict(data)
        except PlantParameterError as error:
            raise PlantParameterError(f"{path}: {error}") from None

    @classmethod
    def given_in_yaml(cls, path: str) -> dict[str, Any]:
        """The parameters a rosparam-style YAML gives, by name, checked as
        `from_yaml` checks them (a calibrated plant.yaml, for a tool's
        --plant-params).

        Raises:
            PlantParameterError: as `from_yaml`.
        """
        import yaml
        params = cls.from_yaml(path)
        with open(path, encoding="utf-8") as f:
            given = yaml.safe_load(f) or {}
        return {name: getattr(params, name) for name in given}

    def validate(self) -> PlantParams:
        """This set, checked again (construction already checks); returns self.

        Raises:
            PlantParameterError: as on construction.
        """
        for f in fields(self):
            _checked(f, getattr(self, f.name))
        self._check_combinations()
        return self

    # ------------------------------------------------------------ combinations
    def _check_combinations(self) -> None:
        if not self.s_adh <= self.s_slide:
            raise PlantParameterError(
                f"plant parameters s_adh = {self.s_adh:g}, s_slide = {self.s_slide:g}: s_adh "
                "must not exceed s_slide (a wheel re-adheres below the slip it slides above)")
        if not self.v_adh_min <= self.v_slide_min:
            raise PlantParameterError(
                f"plant parameters v_adh_min = {self.v_adh_min:g}, v_slide_min = "
                f"{self.v_slide_min:g} m/s: v_adh_min must not exceed v_slide_min")
        if self.compliance and not self.J_motor < self.J_w:
            raise PlantParameterError(
                f"plant parameters J_motor = {self.J_motor:g}, J_w = {self.J_w:g} kg m^2: with "
                "compliance = 1 the motor's inertia J_motor is the part of J_w on the motor "
                "side of the drive train and must be less than J_w (the wheel keeps the rest)")
        for axis, x in zip(CASTERS, self.caster_x, strict=True):
            if not abs(x) > self.trail:
                raise PlantParameterError(
                    f"plant parameter caster_x = {self.caster_x}: the {axis} swivel axis "
                    f"(x = {x:g} m) must lie further than the trail {self.trail:g} m from "
                    "the driven axle")
        self._check_centre_of_gravity()

    def support_polygon(self) -> list[Point]:
        """The convex hull (counter-clockwise) of the driven-wheel contacts and
        the caster swivel axes, m."""
        points = [(0.0, 0.5 * self.gauge), (0.0, -0.5 * self.gauge)]
        points += list(zip(self.caster_x, self.caster_y, strict=True))
        return _convex_hull(points)

    def _check_centre_of_gravity(self) -> None:
        # A caster's contact trails its swivel axis by `trail`, in any direction;
        # a CoG further than that inside the axes' polygon is inside the contacts'
        # polygon whatever the caster angles, so every normal force is >= 0.
        margin = self.trail
        hull = self.support_polygon()
        inside = min((_edge_distance(a, b, (self.x_G, self.y_G))
                      for a, b in zip(hull, hull[1:] + hull[:1], strict=True)), default=-math.inf)
        if inside > margin:
            return
        allowed = _x_interval(hull, self.y_G, margin)
        where = (f"x_G in ({allowed[0]:.3g}, {allowed[1]:.3g}) m at y_G = {self.y_G:g} m"
                 if allowed else f"no x_G at y_G = {self.y_G:g} m")
        raise PlantParameterError(
            f"plant parameters x_G = {self.x_G:g}, y_G = {self.y_G:g} m: the centre of gravity "
            f"must lie inside the support polygon of the driven wheels and caster axes, more "
            f"than the trail {margin:g} m from its edges ({where}); outside, a support would "
            "have to pull (a negative normal force)")


def spec_of(f: dataclasses.Field) -> Param:
    """The node-parameter spec of one PlantParams field."""
    s = f.metadata["spec"]
    kind = s["kind"] if s["kind"] is not tuple else float
    return Param(f.name, f.default, kind, s["unit"], s["low"], s["high"], s["low_open"],
                 s["high_open"], None, s["doc"])


def plant_spec(name: str) -> Param:
    """The spec of the plant parameter `name` (KeyError if there is none)."""
    for f in fields(PlantParams):
        if f.name == name:
            return spec_of(f)
    raise KeyError(name)


def _from_text(value: Any) -> Any:
    """A number (or a list of numbers) from CLI/YAML text; other values as given."""
    if not isinstance(value, str):
        return value
    text = value.strip()
    if "," in text or text.startswith(("(", "[")):
        return [_from_text(x) for x in text.strip("()[] ").split(",")]
    for convert in (int, float):
        try:
            return convert(text)
        except ValueError:
            pass
    return value


def _checked(f: dataclasses.Field, value: Any) -> Any:
    """`value` for field `f`, converted to its kind and range-checked."""
    spec = spec_of(f)
    if f.metadata["spec"]["kind"] is tuple:
        if not isinstance(value, (list, tuple)) or len(value) != len(CASTERS):
            raise PlantParameterError(
                f"plant parameter {f.name} = {value!r} is invalid: it must be "
                f"{len(CASTERS)} numbers ({', '.join(CASTERS)}), each {spec.allowed()}")
        try:
            return tuple(check_value(spec, x) for x in value)
        except _NodeParameterError as error:
            raise PlantParameterError(
                f"plant parameter {f.name} = {tuple(value)!r} is invalid: each value must be "
                f"{error.allowed}") from None
    try:
        return check_value(spec, value)
    except _NodeParameterError as error:
        raise PlantParameterError(f"plant parameter {f.name} = {value!r} is invalid: it must "
                                  f"be {error.allowed}") from None


def _convex_hull(points: list[Point]) -> list[Point]:
    """Andrew's monotone chain, counter-clockwise, without collinear points."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts

    def cross(o: Point, a: Point, b: Point) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower: list[Point] = []
    upper: list[Point] = []
    for chain, seq in ((lower, pts), (upper, reversed(pts))):
        for p in seq:
            while len(chain) >= 2 and cross(chain[-2], chain[-1], p) <= 0:
                chain.pop()
            chain.append(p)
    return lower[:-1] + upper[:-1]


def _edge_distance(a: Point, b: Point, p: Point) -> float:
    """Signed distance of p from the edge a->b of a counter-clockwise polygon (> 0 inside)."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    return (ex * (p[1] - a[1]) - ey * (p[0] - a[0])) / math.hypot(ex, ey)


def _x_interval(hull: list[Point], y: float, margin: float) -> tuple[float, float] | None:
    """The open x interval at height y that lies more than `margin` inside `hull`."""
    low, high = -math.inf, math.inf
    for a, b in zip(hull, hull[1:] + hull[:1], strict=True):
        ex, ey = b[0] - a[0], b[1] - a[1]
        length = math.hypot(ex, ey)
        # inside: (ex (y - ay) - ey (x - ax)) / length > margin, linear in x
        slope, const = -ey / length, (ex * (y - a[1]) + ey * a[0]) / length - margin
        if slope > 0:
            low = max(low, -const / slope)
        elif slope < 0:
            high = min(high, -const / slope)
        elif const <= 0:
            return None
    return (low, high) if low < high else None
