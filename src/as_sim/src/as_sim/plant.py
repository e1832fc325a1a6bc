"""The vehicle model: a Python face on the C time step of csrc/plant.c.

The step (contact solver and all) is C because the design note's method,
eight contact rows and up to 30 Gauss-Seidel sweeps every millisecond, runs
at a few times real time in pure Python and must run at ten times or more.
The run around it (the seeded micro-slip noise, the start state) is C too,
csrc/plant_run.c, which DevKitPlant.fmu steps the same way: the two faces of
the model give the same numbers bit for bit. The state lives in one ctypes
structure; numpy views it without copies, so that a whole run records into
an array at one copy per step.
"""
from __future__ import annotations

import ctypes
import math
import os
from collections.abc import Sequence
from ctypes import (
    POINTER,
    Structure,
    byref,
    c_double,
    c_int,
    c_int64,
    c_long,
    c_uint,
    c_uint64,
    c_void_p,
)
from typing import Any, ClassVar

import numpy as np

from .errors import PlantError
from .params import PlantParams

__all__ = ["SEED_MAX", "STATE_DTYPE", "MilFilter", "Plant", "PlantError", "c_params", "library",
           "normal_forces"]

N_CASTERS, N_ROWS, N_SUPPORTS = 4, 8, 6
VELOCITY, TORQUE = 0, 1
# plant_step's return codes (plant.h), and mil_run's own (mil_loop.h)
PLANT_OK, PLANT_BAD_COMMAND, PLANT_NO_SUPPORT, PLANT_TIPS = 0, 1, 2, 3
MIL_FILTER_FAILED = 10
MIL_CALLS = {1: "fmi2SetReal of the measured motion", 2: "fmi2SetReal of the command",
             3: "fmi2GetReal of the outputs", 4: "fmi2DoStep"}
SEED_MAX = 2**64 - 1  # the noise generator takes a 64-bit seed


_Fields = list[tuple[str, Any]]


class CParams(Structure):
    """plant.h's PlantParams, field by field."""

    _fields_: ClassVar[_Fields] = [(name, c_double) for name in (
        "m", "k_z", "x_G", "y_G", "f_D", "g0", "gauge", "r_w", "J_w", "b_w",
        "mu_A", "mu_S", "s_adh", "v_adh_min", "s_slide", "v_slide_min",
        "T_max", "K_p", "K_i", "N_g", "k_t", "I_0")] + [
        ("caster_x", c_double * N_CASTERS), ("caster_y", c_double * N_CASTERS)] + [
        (name, c_double) for name in (
            "r_c", "trail", "l_cp", "w_cp", "mu_bore", "k_stic", "lambda_lim", "h")] + [
        ("pgs_sweeps", c_int), ("pgs_tolerance", c_double),
        ("compliance", c_int), ("J_motor", c_double), ("k_drive", c_double),
        ("c_drive", c_double), ("load_transfer", c_int), ("z_G", c_double)]


class CState(Structure):
    """plant.h's PlantState, field by field."""

    _fields_: ClassVar[_Fields] = [(name, c_double) for name in ("t", "X", "Y", "theta", "Vx", "Vy", "omega")] + [
        ("Omega", c_double * 2), ("iota", c_double * 2), ("phi", c_double * N_CASTERS),
        ("sliding", c_int * 2), ("p", c_double * N_ROWS), ("xi", c_double * N_CASTERS),
        ("u", c_double), ("v_y", c_double), ("T", c_double * 2), ("I", c_double * 2),
        ("w_c", c_double * N_CASTERS), ("T_bore", c_double * N_CASTERS),
        ("mode", c_int * N_CASTERS), ("F_N", c_double * N_SUPPORTS),
        ("slip", c_double * 2), ("sweeps", c_int),
        ("Omega_m", c_double * 2), ("twist", c_double * 2), ("T_drive", c_double * 2),
        ("a_G", c_double * 2)]


STATE_DTYPE = np.dtype(CState)


class CRun(Structure):
    """plant_run.h's PlantRun: the state, the noise generator, the step count
    and the engine driver's reported current."""

    _fields_: ClassVar[_Fields] = [
        ("state", CState), ("rng", c_uint64 * 4), ("sigma_rel", c_double),
        ("noise_every", c_int64), ("steps", c_int64),
        ("I_rep", c_double * 2), ("rep_keep", c_double), ("rep_gain", c_double)]


class MilFilter(Structure):
    """mil_loop.h's MilFilter: a Path Filter FMU handed over to the C MiL loop."""

    _fields_: ClassVar[_Fields] = [
        ("component", c_void_p), ("set_real", c_void_p), ("get_real", c_void_p),
        ("do_step", c_void_p), ("vr_command", c_uint * 2), ("vr_output", c_uint * 2),
        ("vr_measured", c_uint * 2), ("measured_every", c_long), ("start_time", c_double),
        ("pending", c_double * 2), ("status", c_int), ("call", c_int),
        ("hold_every", c_long), ("measured_now", c_int), ("held", c_double * 2)]


def _find_library() -> str:
    override = os.environ.get("AS_SIM_PLANT_LIB")
    if override:
        return override
    for prefix in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep):
        candidate = os.path.join(prefix, "lib", "libas_plant.so")
        if prefix and os.path.exists(candidate):
            return candidate
    here = os.path.dirname(os.path.abspath(__file__))
    candidate = os.path.join(here, "..", "..", "..", "..", "devel", "lib", "libas_plant.so")
    if os.path.exists(candidate):
        return os.path.normpath(candidate)
    raise PlantError("libas_plant.so (the compiled vehicle model) is not in any workspace of "
                     "CMAKE_PREFIX_PATH: build the workspace (make build) and source "
                     "devel/setup.bash, or set AS_SIM_PLANT_LIB")


_LIB = None


def typed(lib: ctypes.CDLL) -> ctypes.CDLL:
    """`lib`, a build of csrc/plant.c, plant_run.c and mil_loop.c, with its
    functions' argument and result types set (a test loads another build so)."""
    lib.plant_step.argtypes = [POINTER(CParams), POINTER(CState), c_int, c_double, c_double]
    lib.plant_step.restype = c_int
    lib.plant_normal_forces.argtypes = [POINTER(CParams), POINTER(c_double * N_CASTERS),
                                        POINTER(c_double * N_SUPPORTS)]
    lib.plant_normal_forces.restype = c_int
    lib.plant_run_init.argtypes = [POINTER(CRun), POINTER(CParams), c_double, c_double,
                                   c_double, c_uint64, c_double]
    lib.plant_run_init.restype = c_int
    lib.plant_run_step.argtypes = [POINTER(CParams), POINTER(CRun), c_int, c_double,
                                   c_double]
    lib.plant_run_step.restype = c_int
    lib.plant_run_normal_pair.argtypes = [POINTER(CRun), POINTER(c_double),
                                          POINTER(c_double)]
    lib.plant_run_normal_pair.restype = None
    lib.plant_motor_speeds.argtypes = [POINTER(CParams), POINTER(CState),
                                       POINTER(c_double), POINTER(c_double)]
    lib.plant_motor_speeds.restype = None
    lib.mil_run.argtypes = [POINTER(CParams), POINTER(CRun), c_long, c_void_p,
                            POINTER(MilFilter), c_void_p, c_void_p, c_void_p, POINTER(c_long)]
    lib.mil_run.restype = c_int
    return lib


def library() -> ctypes.CDLL:
    """The compiled model, loaded once (see _find_library for where it is looked for).

    Raises:
        PlantError: the library is not built or cannot be loaded.
    """
    global _LIB
    if _LIB is None:
        path = _find_library()
        try:
            lib = ctypes.CDLL(path)
        except OSError as error:
            raise PlantError(f"cannot load the vehicle model {path}: {error}") from None
        _LIB = typed(lib)
    return _LIB


def c_params(p: PlantParams) -> CParams:
    """`p` as the C structure."""
    cp = CParams()
    for field in CParams._fields_:
        name = field[0]
        value = getattr(p, name)
        if name in ("caster_x", "caster_y"):
            getattr(cp, name)[:] = value
        else:
            setattr(cp, name, value)
    return cp


def normal_forces(params: PlantParams, phi: Sequence[float]) -> np.ndarray:
    """Static normal forces (L, R, LF, RF, LB, RB) for caster angles phi (§4.4)."""
    out = (c_double * N_SUPPORTS)()
    angles = (c_double * N_CASTERS)(*phi)
    cp = c_params(params)
    if library().plant_normal_forces(byref(cp), byref(angles), byref(out)) == 0:
        raise _no_support(cp)
    return np.array(out)


class MilFilterFailure(PlantError):
    """A call of the Path Filter FMU in the C MiL loop returned fmi2Discard or worse.

    Args:
        call: which call.
        status: its fmi2Status.
        done: the steps recorded before it.
    """

    def __init__(self, call: str, status: int, done: int):
        super().__init__(f"{call} returned fmi2Status {status} after {done} steps")
        self.call, self.status, self.done = call, status, done


def _no_support(cp: CParams) -> PlantError:
    return PlantError(f"the normal forces have no solution: the centre of gravity x_G = "
                      f"{cp.x_G:g}, y_G = {cp.y_G:g} m is outside the polygon of the supports "
                      "(a support would have to pull)")


class Plant:
    """The DevKit: body, driven wheels with PI engine driver, casters with bore friction.

    Args:
        params: the model parameters (default: design note §5 at 250 kg).
        seed: seed of the micro-slip noise, 0 to SEED_MAX (csrc/plant_run.c's
            generator).
        caster_angle: the casters' initial angle (0: trailing forward), rad.

    Raises:
        PlantError: a seed that is not an integer in [0, SEED_MAX], a
            non-finite caster angle, or a centre of gravity the supports
            cannot carry.
    """

    def __init__(self, params: PlantParams | None = None, seed: int = 1,
                 caster_angle: float = 0.0):
        self.params = params or PlantParams()
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) \
                or not 0 <= seed <= SEED_MAX:
            raise PlantError(f"seed {seed!r} is invalid: it must be an integer in "
                             f"[0, {SEED_MAX}]")
        if not math.isfinite(caster_angle):
            raise PlantError(f"caster_angle {caster_angle!r} is invalid: it must be a finite "
                             "angle in rad")
        self._lib = library()
        self._cparams = c_params(self.params)
        self._pref = byref(self._cparams)
        self.run = CRun()
        self._rref = byref(self.run)
        status = self._lib.plant_run_init(self._rref, self._pref, self.params.sigma_rel,
                                          self.params.tau_xi, self.params.tau_I, int(seed),
                                          float(caster_angle))
        self.state = self.run.state  # a view into the run: one memory
        self.view = np.frombuffer(self.state, dtype=STATE_DTYPE, count=1)
        self._step = self._lib.plant_run_step
        if status != PLANT_OK:
            raise _no_support(self._cparams)

    def normal_forces_now(self) -> np.ndarray:
        """The normal forces (L, R, LF, RF, LB, RB) at the current caster angles, N.

        Raises:
            PlantError: the supports cannot carry the centre of gravity.
        """
        angles = (c_double * N_CASTERS)(*self.state.phi)
        if self._lib.plant_normal_forces(self._pref, byref(angles), byref(self.state.F_N)) == 0:
            raise _no_support(self._cparams)
        return np.array(self.state.F_N)

    def step(self, v_cmd: float, w_cmd: float) -> None:
        """One step h with the velocity command (v, w) held, through the engine driver.

        Raises:
            PlantError: a non-finite command, or a centre of gravity the
                supports cannot carry (the state is left as it was).
        """
        if not (math.isfinite(v_cmd) and math.isfinite(w_cmd)):
            raise PlantError(f"refused a non-finite command (v={v_cmd}, w={w_cmd})")
        # the noise (every tau_xi, §3.5) is drawn inside plant_run_step
        code = self._step(self._pref, self._rref, VELOCITY, v_cmd, w_cmd)
        if code != PLANT_OK:
            raise self._refusal(code, "command", v_cmd, w_cmd)

    def step_torque(self, T_L: float, T_R: float) -> None:
        """One step h with the wheel torques applied directly (no controller).

        Raises:
            PlantError: as `step`.
        """
        code = self._step(self._pref, self._rref, TORQUE, T_L, T_R)
        if code != PLANT_OK:
            raise self._refusal(code, "torques", T_L, T_R)

    def run_steps(self, command: np.ndarray, record: np.ndarray, sent: np.ndarray,
                  mil_filter: MilFilter | None = None,
                  reported: np.ndarray | None = None) -> int:
        """Steps with the commands `command` (n x 2: v, w per step), in C: the
        MiL loop of mil_loop.h, through the handed-over Path Filter FMU
        `mil_filter` if given. The same states, bit for bit, as `step` per
        command with the filter called in between (as_mil.mil's Python loop).

        Args:
            command: float64, C-contiguous, (n, 2).
            record: STATE_DTYPE, n: the state after each step.
            sent: float64, C-contiguous, (n, 2): what reached the engine driver.
            mil_filter: the filter (its `pending` measured sample is carried on).
            reported: float64, C-contiguous, (n, 2), or None: the currents the
                engine driver reports after each step (`reported_currents`).

        Returns:
            The number of steps made: n, unless a step failed (then raised).

        Raises:
            PlantError: a non-finite command or a centre of gravity the
                supports cannot carry (the steps before it are recorded).
            MilFilterFailure: a call of the filter FMU failed; its `done`
                says how many steps were recorded.
        """
        n = len(command)
        if not (command.dtype == np.float64 and command.shape == (n, 2)
                and command.flags.c_contiguous and sent.shape == (n, 2)
                and sent.dtype == np.float64 and sent.flags.c_contiguous
                and record.dtype == STATE_DTYPE and len(record) == n
                and record.flags.c_contiguous
                and (reported is None or (reported.shape == (n, 2)
                                          and reported.dtype == np.float64
                                          and reported.flags.c_contiguous))):
            raise PlantError("run_steps: command, sent (and reported) must be C-contiguous "
                             "float64 (n, 2) and record STATE_DTYPE of length n")
        # the noise is the run's own (plant_run_step), drawn as `step` draws it
        done = c_long(0)
        status = self._lib.mil_run(self._pref, self._rref, n, command.ctypes.data,
                                   byref(mil_filter) if mil_filter is not None else None,
                                   record.ctypes.data, sent.ctypes.data,
                                   reported.ctypes.data if reported is not None else None,
                                   byref(done))
        if status == MIL_FILTER_FAILED:
            assert mil_filter is not None
            raise MilFilterFailure(MIL_CALLS.get(mil_filter.call, "a call"), mil_filter.status,
                                   done.value)
        if status != PLANT_OK:
            raise self._refusal(status, "command", *command[done.value])
        return done.value

    def _refusal(self, code: int, what: str, a: float, b: float) -> PlantError:
        # the C step checks its command and the normal-force solve itself
        if code == PLANT_BAD_COMMAND:
            return PlantError(f"refused non-finite {what} ({a}, {b})")
        if code == PLANT_TIPS:
            a_x, a_y = self.state.a_G
            return PlantError(
                f"the vehicle tips over: the acceleration (a_x, a_y) = ({a_x:.3g}, {a_y:.3g}) "
                f"m/s^2 at the CoG height z_G = {self.params.z_G:g} m moves the effective centre "
                "of gravity outside the supports (load_transfer = 1; the normal-force model "
                "holds only while every wheel keeps contact)")
        return _no_support(self._cparams)

    # ------------------------------------------------------------ readings
    @property
    def steps(self) -> int:
        """The steps made since the start (the run's own count)."""
        return int(self.run.steps)

    @property
    def t(self) -> float:
        """The plant's time, s (zero at the start)."""
        return self.state.t

    @property
    def caster_angles(self) -> np.ndarray:
        """The caster angles LF, RF, LB, RB, rad."""
        return np.array(self.state.phi)

    def reported_currents(self) -> tuple[float, float]:
        """The motor currents (L, R) the engine driver reports, A: its low-pass
        (time constant `tau_I`, csrc/plant_run.h) of the controller's current
        ``state.I`` = T/K_I; equal to it bit for bit when tau_I = 0."""
        return self.run.I_rep[0], self.run.I_rep[1]

    def motor_speeds(self) -> tuple[float, float]:
        """The motor speeds (L, R) referred to the wheel, rad/s: what the engine
        driver's encoders measure. With rigid drive trains the wheel speeds."""
        left, right = c_double(), c_double()  # plant_run.c: one home with the C faces
        self._lib.plant_motor_speeds(self._pref, byref(self.state), byref(left), byref(right))
        return left.value, right.value

    def measured_motion(self) -> tuple[float, float]:
        """(v, w) from the motor encoders, as the engine driver reports it (§2.1)."""
        from as_core.kinematics import body_motion_from_wheels
        left, right = self.motor_speeds()
        return body_motion_from_wheels(left, right, self.params.gauge, self.params.r_w)

    def kinetic_energy(self) -> float:
        """Body, wheel and (with compliance) motor kinetic energy, J."""
        s, p = self.state, self.params
        body = p.m * (s.Vx ** 2 + s.Vy ** 2) + p.I_z * s.omega ** 2
        wheels = s.Omega[0] ** 2 + s.Omega[1] ** 2
        if not p.compliance:
            return 0.5 * (body + p.J_w * wheels)
        motors = s.Omega_m[0] ** 2 + s.Omega_m[1] ** 2
        return 0.5 * (body + (p.J_w - p.J_motor) * wheels + p.J_motor * motors)

    def mechanical_energy(self) -> float:
        """Kinetic energy plus the drive trains' twist energy (0 when rigid), J."""
        s, p = self.state, self.params
        spring = 0.5 * p.k_drive * (s.twist[0] ** 2 + s.twist[1] ** 2) if p.compliance else 0.0
        return self.kinetic_energy() + spring
