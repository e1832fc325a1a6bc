"""The elastic drive train's oscillation (docs/compliance.md): the linearised
model that predicts it from the parameters, and the measurement of it in a
run's motor currents.

The prediction (§2.3 of the doc) linearises one drive at a steady turn on
the spot: the engine driver's PI on the motor (J_motor), the twist spring-
damper (k_drive, c_drive), and the wheel with its share of the body's yaw
inertia (the tyre's slip law is stiff enough to count as rigid; the rolling
casters add a small viscous yaw damping). Its least-damped complex pair is
the drive mode the paper's Fig. 12 shows after break-away.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from as_sim.params import PlantParams

__all__ = ["DriveMode", "Extremum", "Oscillation", "caster_yaw_damping", "current_oscillation",
           "decay", "yaw_load_inertia", "yaw_mode"]


@dataclass(frozen=True)
class DriveMode:
    """A complex pair of eigenvalues of the linearised drive.

    Attributes:
        frequency: damped frequency, Hz.
        damping: damping ratio (-Re / |lambda|).
        eigenvalues: all eigenvalues of the linear model, 1/s.
    """

    frequency: float
    damping: float
    eigenvalues: tuple[complex, ...]

    @property
    def period(self) -> float:
        """The damped period, s."""
        return 1.0 / self.frequency


def yaw_load_inertia(params: PlantParams) -> float:
    """The inertia one driven wheel sees in the yaw mode (both wheels opposite), kg m^2.

    With omega = 2 r_w Omega / g and the body's I_z shared by two wheels:
    J_L = J_wheel + 2 I_z r_w^2 / g^2 (2.26 kg m^2 at 200 kg).
    """
    wheel = params.J_w - params.J_motor if params.compliance else params.J_w
    return wheel + 2.0 * params.I_z * params.r_w ** 2 / params.gauge ** 2


def caster_yaw_damping(params: PlantParams, w: float = 0.5) -> float:
    """The rolling casters' viscous yaw damping at a steady turn on the spot
    at yaw rate w, N m s/rad (on the body).

    At the exact steady state every caster's lever (S x n)_z equals the trail
    d (design note §2.4: w_i = d omega), the caster is far from stiction
    (k_stic |omega_C| > T_max) and its lateral slip well below w_lim, so
    each adds k_v d^2 = T_max s_rep / (lambda_lim r_c |omega_C|) (§3.3),
    with the caster loads of the steady state.
    """
    from as_core.kinematics import caster_steady_state
    from as_sim.plant import normal_forces
    phi, rates = [], []
    for x, y in zip(params.caster_x, params.caster_y, strict=True):
        angle, rate = caster_steady_state(0.0, w, x, y, params.r_c, params.trail)
        phi.append(angle)
        rates.append(rate)
    loads = normal_forces(params, phi)[2:]
    total = 0.0
    for load, rate in zip(loads, rates, strict=True):
        t_max = load * params.mu_bore * params.s_rep
        if params.k_stic * abs(rate) <= t_max:   # still in stiction's range: not the linear law
            return math.nan
        total += t_max * params.s_rep / (params.lambda_lim * params.r_c * abs(rate))
    return total


def yaw_mode(params: PlantParams, w: float = 0.5) -> DriveMode:
    """The drive's least-damped mode at a steady turn on the spot (doc §2.3).

    States per drive (the yaw mode moves both drives opposite, so one drive
    carries half the body): PI integral iota, motor rate u, twist delta,
    wheel rate v; the controller is linear (not saturated):
        iota' = -u,  J_m u' = -K_p u + K_i iota - b_w u - k delta - c (u - v),
        delta' = u - v,  J_L v' = k delta + c (u - v) - c_L v,
    with c_L the casters' yaw damping referred to a wheel. With rigid drive
    trains (compliance = 0) the motor and wheel are one inertia J_w + J_L.

    Raises:
        ValueError: the linear model has no complex pair (every mode is
            overdamped), so there is no oscillation to predict.
    """
    J_L = yaw_load_inertia(params)
    c_L = caster_yaw_damping(params, w) * 2.0 * params.r_w ** 2 / params.gauge ** 2
    c_L = 0.0 if math.isnan(c_L) else c_L
    K_p, K_i, b_w = params.K_p, params.K_i, params.b_w
    if params.compliance:
        J_m, k, c = params.J_motor, params.k_drive, params.c_drive
        A = np.array([[0.0, -1.0, 0.0, 0.0],
                      [K_i / J_m, -(K_p + b_w + c) / J_m, -k / J_m, c / J_m],
                      [0.0, 1.0, 0.0, -1.0],
                      [0.0, c / J_L, k / J_L, -(c + c_L) / J_L]])
    else:
        J = J_L
        A = np.array([[0.0, -1.0], [K_i / J, -(K_p + b_w + c_L) / J]])
    eig = np.linalg.eigvals(A)
    pairs = [e for e in eig if e.imag > 1e-9]
    if not pairs:
        raise ValueError("the linearised drive has no oscillating mode: every eigenvalue is "
                         f"real ({', '.join(f'{e.real:.3g}' for e in eig)} 1/s)")
    pair = max(pairs, key=lambda e: e.real)          # the least damped
    return DriveMode(pair.imag / (2.0 * math.pi), -pair.real / abs(pair),
                     tuple(complex(e) for e in eig))


# ----------------------------------------------------------------- measurement

@dataclass(frozen=True)
class Extremum:
    """A turning point of a current's deviation from its settling value."""

    t: float          # s, since the reference time
    deviation: float  # A


@dataclass(frozen=True)
class Oscillation:
    """One motor current after an event (the break-away peak, a step).

    Attributes:
        settle: the settling value, A.
        t_ref: the event's time in the run, s.
        peak: the current at the event (the break-away peak), A.
        extrema: the alternating extrema after it, times since t_ref.
        last_above: the last time since t_ref at which |I - settle| was at
            least the amplitude threshold (0 if never).
    """

    settle: float
    t_ref: float
    peak: float
    extrema: tuple[Extremum, ...]
    last_above: float

    def within(self, seconds: float, amplitude: float) -> list[Extremum]:
        """The extrema within `seconds` after the event of at least `amplitude` A."""
        return [e for e in self.extrema if e.t <= seconds and abs(e.deviation) >= amplitude]


def _turning_points(t: np.ndarray, x: np.ndarray, swing: float) -> list[tuple[float, float]]:
    """Alternating extrema of x, each at least `swing` away from the one before
    (a hysteresis: ripple smaller than that is no turning point)."""
    out: list[tuple[float, float]] = []
    direction, best = 0, 0
    for k in range(1, len(x)):
        if direction == 0:
            if abs(x[k] - x[0]) > swing:
                direction, best = (1 if x[k] > x[0] else -1), k
            continue
        if direction * (x[k] - x[best]) >= 0.0:
            best = k
        elif direction * (x[best] - x[k]) > swing:
            out.append((float(t[best]), float(x[best])))
            direction, best = -direction, k
    return out


def current_oscillation(t: np.ndarray, current: np.ndarray, window: tuple[float, float],
                        settle_window: tuple[float, float], after: float | None = None,
                        swing: float = 0.5, amplitude: float = 1.0) -> Oscillation:
    """The oscillation of one motor current in `window` (s).

    Args:
        t, current: the run's times (s) and one motor's current (A).
        window: where to look; the settling value is the mean over `settle_window`.
        after: the event's time; default the end of the largest deviation
            in the window, the last time the current is within 10 % of it
            (a break-away peak held at the torque limit ends when the
            current leaves the limit).
        swing: the hysteresis of a turning point, A.
        amplitude: the threshold of `last_above`, A.

    Raises:
        ValueError: an empty window.
    """
    settle = float(np.mean(current[(t >= settle_window[0]) & (t <= settle_window[1])]))
    sel = (t >= window[0]) & (t <= window[1])
    if not sel.any():
        raise ValueError(f"no sample of the current in [{window[0]:g}, {window[1]:g}] s")
    tw, xw = t[sel], current[sel] - settle
    if after is None:
        big = np.abs(xw)
        after = float(tw[np.flatnonzero(big >= 0.9 * big.max())[-1]])
        peak = float(xw[np.argmax(big)] + settle)
    else:
        peak = float(np.interp(after, t, current))
    rest = tw >= after
    points = _turning_points(tw[rest], xw[rest], swing)
    deviation = np.abs(current - settle)
    above = np.flatnonzero((t > after) & (t <= window[1]) & (deviation >= amplitude))
    return Oscillation(settle, after, peak, tuple(Extremum(a - after, b) for a, b in points),
                       float(t[above[-1]] - after) if above.size else 0.0)


def decay(extrema: list[Extremum] | tuple[Extremum, ...]) -> tuple[float, float]:
    """(frequency in Hz, damping ratio) from successive alternating extrema:
    half a period between neighbours, the logarithmic decrement of the
    magnitudes per half period.

    Raises:
        ValueError: fewer than three extrema.
    """
    if len(extrema) < 3:
        raise ValueError(f"{len(extrema)} extrema: at least three are needed for a decay")
    times = np.array([e.t for e in extrema])
    mags = np.abs([e.deviation for e in extrema])
    half = float(np.mean(np.diff(times)))
    delta = float(np.mean(np.log(mags[:-1] / mags[1:])))    # per half period
    # |x| falls by exp(-zeta omega_n T/2) per half period T/2 = pi / omega_d
    zeta = delta / math.sqrt(math.pi ** 2 + delta ** 2)
    return 1.0 / (2.0 * half), zeta
