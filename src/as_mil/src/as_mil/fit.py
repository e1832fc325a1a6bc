"""The fit: plant parameters whose replays match the measured motor speeds
and currents, by nonlinear least squares (scipy.optimize.least_squares,
trust-region reflective, with bounds), and what the bags tell of each.

Residuals: per run, at every engine-data sample inside a whole segment, the
model's minus the measured current (L, R) over the RMS measured current, and
the same for the wheel speeds over their RMS; every sample of every run
weighs alike. The parameters are fitted as x = ln(p / p_start) (they are
positive, and their effects are relative), I_0, whose default is 0, as an
offset in units of I0_SCALE. The Jacobian is forward differences of FD_STEP
in x: the replays of one Jacobian (parameters x runs) run at once, on local
worker processes or a Dask cluster (ReplayPool).

What the bags tell: from the Jacobian at the fit, the covariance of x is
s^2 (J^T J)^-1, s^2 the residual variance, inflated by the residuals' own
correlation from sample to sample (a 100 Hz trace of a smooth error holds
far fewer independent samples than it has rows; the inflation is
(1 + rho) / (1 - rho) with rho their lag-one autocorrelation). The floor's micro-slip noise
is a second part: a bag's seed is not known, and the replays of NOISE_SEEDS
other seeds at the fit, each difference taken through the fit's linear
step, give the covariance of x that the noise alone makes. The third is the
jackknife over the whole segments (the fit's linear step without each in
turn): segments that want other values, as where the replay's schedule or
the model explains some less well than others, widen it. A parameter
is *determined* when its effect on the replays is not nil and its 95 %
interval lies within +-MAX_HALF_WIDTH of its value; one that is not is put
back at its start value and the others are fitted again without it (it is
reported as not determined by these bags, never with a number as if
fitted).
"""
from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import difflib
import hashlib
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from as_sim.params import PlantParams, plant_spec

from .errors import CalibrationError, UsageError
from .measured import MeasuredRun
from .replay import ArrivalSchedule, ModelSeries, ReplayInput, Schedule, replay, rms

# What a user cannot measure with a ruler and a scale (issue 18), in the
# order of the report; the default --fit.
FITTABLE = ("mu_bore", "k_stic", "lambda_lim", "b_w", "K_p", "K_i", "k_t", "I_0", "J_w", "k_z")
I0_SCALE = 0.1          # A: one unit of the I_0 offset
I0_FRACTION = 0.1       # I_0 is determined within MAX_HALF_WIDTH of this part of the RMS current
FD_STEP = 0.02          # the finite-difference step in x (2 % of a parameter)
MAX_HALF_WIDTH = 0.05   # relative half width of a determined parameter's 95 % interval
NIL_EFFECT = 2e-3       # a Jacobian column this small against the largest: next to no effect
PRIOR_DOMINANCE = 100.0  # the data's curvature must be this many times the prior's
Z95 = 1.96
PRIOR = 1e-3            # weight of the pull to the start in x (keeps a flat direction put)
DRIVE = ("K_p", "K_i", "k_t", "I_0", "J_w", "b_w")  # fitted first, on the drives from rest
NOISE_SEEDS = 6         # other seeds whose replays show how far the noise moves the fit
NOISE_SEED_OFFSET = 7919  # ... counted from the replays' seed plus this (none a bag's likely seed)
MAX_NFEV = 40           # residual evaluations per round of the fit
MAX_ROUNDS = 4          # fits, each without the parameters the one before found undetermined
RANGE = math.log(20.0)  # a fitted parameter stays within 1/20 to 20 times its start


def check_names(names: Sequence[str]) -> tuple[str, ...]:
    """The --fit names, checked.

    Raises:
        UsageError: an unknown plant parameter (with the close names), one that
            is measured rather than fitted, or one given twice.
    """
    known = PlantParams.names()
    out: list[str] = []
    for name in names:
        if name not in known:
            close = difflib.get_close_matches(name, known, n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise UsageError(f"--fit {name}: no plant parameter of that name{hint} (fittable: "
                             f"{', '.join(FITTABLE)})")
        if name not in FITTABLE:
            raise UsageError(f"--fit {name}: not one the calibration fits (it is measured: give "
                             f"it with --set {name}=VALUE); fittable: {', '.join(FITTABLE)}")
        if name in out:
            raise UsageError(f"--fit {name}: given twice")
        out.append(name)
    return tuple(out)


@dataclass(frozen=True)
class Parametrisation:
    """x <-> plant parameters for the names fitted, around `start`."""

    names: tuple[str, ...]
    start: PlantParams

    def __post_init__(self) -> None:
        for name in self.names:
            if name != "I_0" and getattr(self.start, name) <= 0.0:
                raise UsageError(f"--set {name}={getattr(self.start, name):g}: a parameter "
                                 "that is fitted must start > 0 (it is fitted relative to its "
                                 "start)")

    def values(self, x: np.ndarray) -> dict[str, float]:
        """The fitted parameters' values at x."""
        out = {}
        for name, xi in zip(self.names, x, strict=True):
            p0 = getattr(self.start, name)
            out[name] = p0 + I0_SCALE * float(xi) if name == "I_0" else p0 * math.exp(float(xi))
        return out

    def params(self, x: np.ndarray, mass: float) -> PlantParams:
        """The plant at x for a run of `mass`."""
        values: dict[str, Any] = {"m": mass, **self.values(x)}
        return dataclasses.replace(self.start, **values).validate()

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Each x within its parameter's range, and within RANGE of its start."""
        low, high = [], []
        for name in self.names:
            spec = plant_spec(name)
            p0 = getattr(self.start, name)
            if name == "I_0":
                lo = (spec.low - p0) / I0_SCALE if spec.low is not None else -np.inf
                hi = (spec.high - p0) / I0_SCALE if spec.high is not None else np.inf
                low.append(lo)
                high.append(min(hi, (p0 + 5.0) / I0_SCALE))
                continue
            lo = math.log(spec.low / p0) if spec.low else -np.inf
            hi = math.log(spec.high / p0) if spec.high else np.inf
            low.append(max(lo, -RANGE))
            high.append(min(hi, RANGE) * (1 - 1e-9))
        return np.array(low), np.array(high)

    def x_of(self, values: Mapping[str, float]) -> np.ndarray:
        """x of the fitted parameters' values."""
        out = []
        for name in self.names:
            p0, p = getattr(self.start, name), values[name]
            out.append((p - p0) / I0_SCALE if name == "I_0" else math.log(p / p0))
        return np.array(out)

    def interval(self, name: str, x: float, half: float) -> tuple[float, float]:
        """The parameter interval of x +- half."""
        p0 = getattr(self.start, name)
        if name == "I_0":
            return p0 + I0_SCALE * (x - half), p0 + I0_SCALE * (x + half)
        return p0 * math.exp(x - half), p0 * math.exp(x + half)


# ------------------------------------------------------------------ replays


def replay_task(replay_input: ReplayInput, params: PlantParams, seed: int,
                schedule: Schedule) -> tuple[np.ndarray, np.ndarray] | str:
    """One replay where a worker runs it: (speed, current), or the model's
    refusal in words (a plant that tips, a step refused)."""
    from as_sim.errors import AsSimError
    try:
        m = replay(replay_input, params, seed, schedule)
    except AsSimError as error:
        return f"{type(error).__name__}: {error}"
    return m.speed, m.current


class SerialPool:
    """Replays in this process (--workers 1: no process to start)."""

    slots = 1

    def call(self, function: Callable[..., Any], *args: Any) -> cf.Future:
        """`function(*args)` now, as a finished future."""
        future: cf.Future = cf.Future()
        try:
            future.set_result(function(*args))
        except BaseException as error:  # handed to the caller through the future
            future.set_exception(error)
        return future

    def describe(self) -> str:
        """Where the replays run, in words."""
        return "this process"

    def check(self) -> None:
        """Nothing to look after."""

    def close(self, cancel: bool = False) -> None:
        """Nothing to stop."""


def make_pool(workers: int, dask: str | None) -> Any:
    """Where the replays run: the study's local processes or Dask cluster
    (as_mil.study's LocalPool and DaskPool), or this process for one worker.

    Raises:
        CalibrationError: the Dask scheduler cannot be reached.
    """
    from .errors import StudyError
    from .study.executors import DaskPool, LocalPool
    if dask is not None:
        try:
            return DaskPool(dask)
        except StudyError as error:
            raise CalibrationError(str(error)) from None
    return SerialPool() if workers <= 1 else LocalPool(workers)


class Replayer:
    """The replays of the runs at parameter points, cached in a folder (a
    calibration run again with the same --out takes them from there).

    Args:
        runs: the measured runs.
        par: the parametrisation.
        pool: where replays run (make_pool).
        cache: the folder of replays, or None.
        seed: the micro-slip noise's seed of the replays.
        schedule: the MiL schedule.
        progress: called with the replays done since its last call (from the
            cache or run) and how many of them ran.
    """

    def __init__(self, runs: Sequence[MeasuredRun], par: Parametrisation, pool: Any,
                 cache: str | None = None, seed: int = 1, schedule: Schedule | None = None,
                 progress: Callable[[int, int], None] | None = None):
        self.runs, self.par, self.pool, self.cache, self.seed = runs, par, pool, cache, seed
        self.schedule = schedule or ArrivalSchedule()
        self.inputs = [ReplayInput.of(r) for r in runs]
        self.digests = [r.digest() for r in runs]
        self.progress = progress
        self.memory: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.ran = 0
        self.done = 0
        if cache is not None:
            os.makedirs(cache, exist_ok=True)

    def _key(self, i: int, params: PlantParams) -> str:
        h = hashlib.sha256(repr((self.digests[i], dataclasses.astuple(params), self.seed,
                                 self.schedule)).encode())
        return h.hexdigest()[:24]

    def _cached(self, key: str) -> tuple[np.ndarray, np.ndarray] | None:
        if key in self.memory:
            return self.memory[key]
        if self.cache is None:
            return None
        path = os.path.join(self.cache, key + ".npz")
        try:
            with np.load(path) as data:
                value = (data["speed"], data["current"])
        except (OSError, KeyError, ValueError):  # none yet, or cut short by a kill
            return None
        self.memory[key] = value
        return value

    def _store(self, key: str, value: tuple[np.ndarray, np.ndarray]) -> None:
        self.memory[key] = value
        if self.cache is None:
            return
        from .outputs import written_atomically
        with written_atomically(os.path.join(self.cache, key + ".npz")) as tmp, \
                open(tmp, "wb") as f:
            np.savez(f, speed=value[0], current=value[1])

    def models(self, points: Sequence[np.ndarray]) -> list[list[ModelSeries]]:
        """The replays of every run at each of `points` (x vectors).

        Raises:
            CalibrationError: the model refused a replay (naming the run and
                the parameters).
        """
        jobs: dict[str, tuple[int, PlantParams]] = {}
        keys: list[list[str]] = []
        for x in points:
            row = []
            for i, run in enumerate(self.runs):
                params = self.par.params(np.asarray(x), run.mass)
                key = self._key(i, params)
                row.append(key)
                if key not in jobs and self._cached(key) is None:
                    jobs[key] = (i, params)
            keys.append(row)
        cached = sum(len(r) for r in keys) - len(jobs)
        self.done += cached
        if self.progress is not None and cached:
            self.progress(cached, 0)
        futures = {self.pool.call(replay_task, self.inputs[i], params, self.seed,
                                  self.schedule): key for key, (i, params) in jobs.items()}
        try:
            pending = set(futures)
            while pending:
                finished, pending = cf.wait(pending, timeout=0.25,
                                            return_when=cf.FIRST_COMPLETED)
                self.pool.check()
                for future in finished:
                    key = futures[future]
                    value = future.result()
                    if isinstance(value, str):
                        i, params = jobs[key]
                        raise CalibrationError(
                            f"{self.runs[i].path}: the model refused the replay at "
                            f"{_shown({n: getattr(params, n) for n in self.par.names})}: "
                            f"{value}")
                    self._store(key, value)
                    self.ran += 1
                    self.done += 1
                    if self.progress is not None:
                        self.progress(1, 1)
        except BaseException:
            for future in futures:
                future.cancel()
            raise
        return [[ModelSeries(*self.memory[k]) for k in row] for row in keys]


# ------------------------------------------------------------------ residuals


@dataclass(frozen=True)
class Scales:
    """The residuals' units: RMS measured current (A) and wheel speed (rad/s)."""

    current: float
    speed: float

    @classmethod
    def of(cls, runs: Sequence[MeasuredRun]) -> Scales:
        """Over the samples the fit uses.

        Raises:
            CalibrationError: the bags hold no current or no motion at all.
        """
        current = rms(np.concatenate([r.current[r.used].ravel() for r in runs]))
        speed = rms(np.concatenate([r.speed[r.used].ravel() for r in runs]))
        if not (current > 0.0 and speed > 0.0):
            raise CalibrationError("the engine data of the whole segments has no current or "
                                   "no wheel speed other than 0: nothing to fit")
        return cls(current, speed)


def residuals(model: ModelSeries, run: MeasuredRun, scales: Scales) -> np.ndarray:
    """Model minus measurement at the samples the fit uses: currents, then speeds."""
    used = run.used
    return np.concatenate([((model.current - run.current[used]) / scales.current).ravel(),
                           ((model.speed - run.speed[used]) / scales.speed).ravel()])


def error_figures(model: ModelSeries, run: MeasuredRun) -> dict[str, float]:
    """How far a replay is from its run: the current's RMS error over the RMS
    measured current, and the speed's likewise (fractions)."""
    used = run.used
    return {"current_rms_error": rms(model.current - run.current[used])
            / max(rms(run.current[used]), 1e-12),
            "speed_rms_error": rms(model.speed - run.speed[used])
            / max(rms(run.speed[used]), 1e-12)}


def draw_spread(model: ModelSeries, other_draw: ModelSeries, run: MeasuredRun) -> float:
    """The floor under a replay's current error: how far two replays of one
    model apart, which differ only in the draw of the floor's micro-slip,
    are from each other, over the RMS measured current (a fraction).

    A bag's own draw is never known, so a perfect model scores about this
    against it. Where casters flip (a reversal), the micro-slip sets when
    (physics §3.5) and the currents' spikes land at other instants in the
    two replays: the floor is large, and no model predicts those currents
    sample by sample better than it.
    """
    used = run.used
    return rms(model.current - other_draw.current) / max(rms(run.current[used]), 1e-12)


# ------------------------------------------------------------------ the fit


@dataclass
class ParameterResult:
    """One parameter after the fit.

    Attributes:
        name: the plant parameter.
        start: its start value.
        value: the fitted value (None when not determined).
        low, high: its 95 % interval (None when not determined or no effect).
        determined: whether the bags determine it.
        why: in words, when not determined.
        effect: its Jacobian column's norm over the largest one's.
        correlated: the parameter it is most correlated with, and how much.
    """

    name: str
    start: float
    value: float | None
    low: float | None
    high: float | None
    determined: bool
    why: str = ""
    effect: float = 0.0
    correlated: tuple[str, float] | None = None


@dataclass
class FitResult:
    """What the fit found.

    Attributes:
        parameters: one per name fitted, in order.
        calibrated: the fitted values of the determined parameters.
        start_errors, fitted_errors: error_figures per run (by name).
        cost_start, cost: half the sum of squared residuals, before and after.
        rounds: fits made; replays: replays asked for; ran: those run (not cached).
        wall_s: s the fit took.
        inflation: the autocorrelation factor of the covariance.
    """

    parameters: list[ParameterResult]
    calibrated: dict[str, float]
    start_errors: dict[str, dict[str, float]]
    fitted_errors: dict[str, dict[str, float]]
    cost_start: float
    cost: float
    rounds: int
    replays: int
    ran: int
    wall_s: float
    inflation: float = 1.0
    notes: list[str] = field(default_factory=list)


def _lag1(r: np.ndarray) -> float:
    r = r - r.mean()
    d = float(np.dot(r, r))
    return float(np.dot(r[1:], r[:-1]) / d) if d > 0 and len(r) > 2 else 0.0


def autocorrelation_inflation(streams: Sequence[np.ndarray]) -> float:
    """(1 + rho) / (1 - rho) of the residual streams' lag-one autocorrelation
    rho (their mean, weighed by length), at least 1."""
    total = sum(len(s) for s in streams)
    rho = sum(_lag1(s) * len(s) for s in streams) / max(total, 1)
    rho = min(max(rho, 0.0), 0.999)
    return (1.0 + rho) / (1.0 - rho)


class Fit:
    """The least-squares fit of `names` to `runs` (see the module's doc).

    Args:
        runs: the measured runs.
        names: the parameters to fit (check_names).
        start: the plant to start from (the mass is each run's).
        replayer_of: makes the Replayer of some runs, a parametrisation and a seed.
        seed: the replays' micro-slip noise seed.
    """

    def __init__(self, runs: Sequence[MeasuredRun], names: Sequence[str], start: PlantParams,
                 replayer_of: Callable[[Sequence[MeasuredRun], Parametrisation, int], Replayer],
                 seed: int = 1):
        if not names:
            raise UsageError("--fit: nothing to fit")
        self.runs, self.start, self.seed = list(runs), start, seed
        self.names = tuple(names)
        self.scales = Scales.of(self.runs)
        self.replayer_of = replayer_of
        self.replays = self.ran = 0
        self.notes: list[str] = []

    def _count(self, rep: Replayer) -> None:
        self.replays += rep.done
        self.ran += rep.ran
        rep.done = rep.ran = 0

    def _vectors(self, rep: Replayer, runs: Sequence[MeasuredRun], scales: Scales,
                 points: Sequence[np.ndarray]) -> list[np.ndarray]:
        return [np.concatenate([residuals(m, run, scales)
                                for m, run in zip(models, runs, strict=True)])
                for models in rep.models(points)]

    def _round(self, names: tuple[str, ...], x0: np.ndarray, runs: Sequence[MeasuredRun],
               scales: Scales) -> tuple[np.ndarray, np.ndarray, np.ndarray, Replayer]:
        """One least-squares fit of `names` from x0: (x, data residuals, data
        Jacobian, the replayer)."""
        from scipy.optimize import least_squares
        par = Parametrisation(names, self.start)
        rep = self.replayer_of(runs, par, self.seed)
        low, high = par.bounds()
        # strictly inside: the trust-region reflective method scales each
        # variable by its distance to its bound, and moves none from on one
        # (I_0 starts at its bound 0)
        margin = 1e-3
        x0 = np.clip(x0, low + margin, high - margin)
        prior = math.sqrt(PRIOR)
        eye = np.eye(len(x0))

        def fun(x: np.ndarray) -> np.ndarray:
            return np.concatenate([self._vectors(rep, runs, scales, [x])[0], prior * x])

        def jacobian(x: np.ndarray) -> np.ndarray:
            return np.vstack([self._jacobian(rep, runs, scales, x, high)[1], prior * eye])

        result = least_squares(fun, x0, jac=jacobian, bounds=(low, high), method="trf",
                               x_scale=1.0, xtol=1e-4, ftol=1e-8, gtol=1e-8,
                               max_nfev=MAX_NFEV)
        r, J = self._jacobian(rep, runs, scales, result.x, high)
        self._count(rep)
        return result.x, r, J, rep

    def _jacobian(self, rep: Replayer, runs: Sequence[MeasuredRun], scales: Scales,
                  x: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The data residuals at x and their forward-difference Jacobian (the
        step backward where forward would leave the bounds), all replays at once."""
        steps = np.where(x + FD_STEP <= high, FD_STEP, -FD_STEP)
        eye = np.eye(len(x))
        vectors = self._vectors(rep, runs, scales, [x] + [x + steps[i] * eye[i]
                                                          for i in range(len(x))])
        J = np.column_stack([(vectors[i + 1] - vectors[0]) / steps[i] for i in range(len(x))])
        return vectors[0], J

    def _from_rest(self) -> list[MeasuredRun]:
        """The runs cut to their first segment where it is a straight drive from
        rest: the drive alone, the casters trailing as they start."""
        return [dataclasses.replace(r, windows=r.windows[:1]) for r in self.runs
                if r.windows and r.windows[0][0] in ("forward", "backward")]

    def run(self) -> FitResult:
        """Fit the drive first (DRIVE on the drives from rest), then every
        name on every whole segment; judge, and fit again without what the
        bags do not determine.

        Raises:
            CalibrationError: a replay the model refused.
        """
        started = time.perf_counter()
        names = self.names
        zero = np.zeros(len(names))
        rep0 = self.replayer_of(self.runs, Parametrisation(names, self.start), self.seed)
        start_models = rep0.models([zero])[0]
        self._count(rep0)
        x = zero
        drive = [i for i, n in enumerate(names) if n in DRIVE]
        first = self._from_rest()
        if drive and first and len(drive) < len(names):
            sub = tuple(names[i] for i in drive)
            x_drive, _, _, _ = self._round(sub, zero[drive], first, Scales.of(first))
            x = zero.copy()
            x[drive] = x_drive
        undetermined: dict[str, ParameterResult] = {}
        rounds = 0
        judged: list[ParameterResult] = []
        inflation = 1.0
        while True:
            rounds += 1
            x, r, J, rep = self._round(names, x, self.runs, self.scales)
            judged, inflation = self.judge(names, x, r, J, rep)
            newly = [p for p in judged if not p.determined]
            for p in newly:
                p.value = p.low = p.high = None
                undetermined[p.name] = p
            if not newly or rounds >= MAX_ROUNDS or len(newly) == len(names):
                break
            keep = [i for i, n in enumerate(names) if n not in undetermined]
            names = tuple(names[i] for i in keep)
            x = x[keep]
        by_name: dict[str, ParameterResult] = {p.name: p for p in judged if p.determined}
        by_name.update(undetermined)
        parameters = [by_name[n] for n in self.names]
        calibrated = {p.name: p.value for p in parameters if p.determined and p.value is not None}
        final = Parametrisation(tuple(calibrated), self.start)
        rep_f = self.replayer_of(self.runs, final, self.seed)
        fitted_models = rep_f.models([final.x_of(calibrated)])[0]
        self._count(rep_f)
        return FitResult(
            parameters=parameters, calibrated=calibrated,
            start_errors={run.name: error_figures(m, run)
                          for m, run in zip(start_models, self.runs, strict=True)},
            fitted_errors={run.name: error_figures(m, run)
                           for m, run in zip(fitted_models, self.runs, strict=True)},
            cost_start=self._cost(start_models), cost=self._cost(fitted_models),
            rounds=rounds, replays=self.replays, ran=self.ran,
            wall_s=time.perf_counter() - started, inflation=inflation, notes=self.notes)

    def _cost(self, models: Sequence[ModelSeries]) -> float:
        return 0.5 * float(sum(np.sum(residuals(m, run, self.scales) ** 2)
                               for m, run in zip(models, self.runs, strict=True)))

    def _streams(self, r: np.ndarray) -> list[np.ndarray]:
        """The data residuals as per-run, per-signal time series (for their autocorrelation)."""
        out, k = [], 0
        for run in self.runs:
            n = int(run.used.sum())
            for _ in range(2):  # currents, then speeds: (n, 2) each, raveled by row
                block = r[k:k + 2 * n].reshape(n, 2)
                out += [block[:, 0], block[:, 1]]
                k += 2 * n
        return out

    def noise_spread(self, names: tuple[str, ...], x: np.ndarray, J: np.ndarray,
                     rep: Replayer) -> np.ndarray:
        """The covariance of x from the floor's micro-slip noise, which a bag's
        seed does not tell: the replays at x with NOISE_SEEDS other seeds
        against this one, each difference taken through the fit's linear
        step (the mean of dx dx^T)."""
        base = self._vectors(rep, self.runs, self.scales, [x])[0]
        step = np.linalg.pinv(J)
        moves = []
        for k in range(1, NOISE_SEEDS + 1):
            other = self.replayer_of(self.runs, Parametrisation(names, self.start),
                                     self.seed + NOISE_SEED_OFFSET + k)
            r = self._vectors(other, self.runs, self.scales, [x])[0]
            self._count(other)
            moves.append(-step @ (base - r))
        d = np.array(moves)
        return d.T @ d / len(moves)

    def _segment_rows(self) -> list[np.ndarray]:
        """The rows of the data residuals of each whole segment of each run."""
        groups = []
        k = 0
        for run in self.runs:
            t = run.t[run.used]
            n = len(t)
            for _, a, b in run.windows:
                samples = np.flatnonzero((t >= a) & (t < b))
                pairs = np.concatenate([2 * samples, 2 * samples + 1])
                groups.append(np.concatenate([k + pairs, k + 2 * n + pairs]))
            k += 4 * n
        return [g for g in groups if len(g)]

    def segment_spread(self, r: np.ndarray, J: np.ndarray) -> np.ndarray:
        """The jackknife covariance of x over the whole segments: the fit's
        linear step without each segment in turn. Segments that want other
        values (a model or schedule that explains some of them less well than
        others) widen it; the seeds' spread does not see that."""
        groups = self._segment_rows()
        if len(groups) < 3:
            return np.zeros((J.shape[1], J.shape[1]))
        keep = np.ones(len(r), dtype=bool)
        moves = []
        for rows in groups:
            keep[rows] = False
            moves.append(-np.linalg.lstsq(J[keep], r[keep], rcond=None)[0])
            keep[rows] = True
        d = np.array(moves)
        d -= d.mean(axis=0)
        return (len(groups) - 1) / len(groups) * (d.T @ d)

    def judge(self, names: tuple[str, ...], x: np.ndarray, r: np.ndarray, J: np.ndarray,
              rep: Replayer) -> tuple[list[ParameterResult], float]:
        """Each parameter's value, interval and whether the bags determine it
        (see the module's doc), and the covariance's inflation."""
        par = Parametrisation(names, self.start)
        m, n = J.shape
        s2 = float(np.dot(r, r)) / max(m - n, 1)
        inflation = autocorrelation_inflation(self._streams(r))
        norms = np.linalg.norm(J, axis=0)
        largest = float(norms.max()) if len(norms) else 0.0
        cov = (s2 * inflation * np.linalg.pinv(J.T @ J) + self.noise_spread(names, x, J, rep)
               + self.segment_spread(r, J))
        sigma = np.sqrt(np.clip(np.diag(cov), 0.0, None))
        with np.errstate(invalid="ignore", divide="ignore"):
            corr = cov / np.outer(sigma, sigma)
        values = par.values(x)
        out = []
        for i, name in enumerate(names):
            effect = float(norms[i] / largest) if largest > 0 else 0.0
            half = Z95 * float(sigma[i])
            low, high = par.interval(name, float(x[i]), half)
            value = values[name]
            others = [(names[j], float(corr[i, j])) for j in range(n)
                      if j != i and math.isfinite(corr[i, j])]
            correlated = max(others, key=lambda o: abs(o[1])) if others else None
            p = ParameterResult(name, float(getattr(self.start, name)), value, low, high, True,
                                effect=effect, correlated=correlated)
            # I_0 may well be 0: its interval against the RMS measured current instead
            relative = (high - low) / 2.0 / max(abs(value), 1e-12) if name != "I_0" \
                else I0_SCALE * half / max(abs(value), I0_FRACTION * self.scales.current)
            if effect < NIL_EFFECT:
                p.determined = False
                p.why = ("the replays do not change with it" if effect == 0.0 else
                         f"the replays hardly change with it ({effect:.1e} of the strongest "
                         "parameter's effect)")
            elif norms[i] ** 2 < PRIOR_DOMINANCE * PRIOR:
                p.determined = False
                p.why = ("the bags move it less than the fit's pull to its start value: it "
                         "stays where it started")
            elif relative > MAX_HALF_WIDTH:
                p.determined = False
                p.why = f"its 95 % interval would be {_pm(relative)} of the value"
                if correlated is not None and abs(correlated[1]) > 0.9:
                    p.why += f", correlated with {correlated[0]} ({correlated[1]:+.3f})"
            out.append(p)
        return out, inflation


def _pm(relative: float) -> str:
    # one decimal: a width just over the limit must not read as the limit itself
    return f"+-{100 * relative:.1f} %" if relative < 100 else "more than +-10000 %"


def _shown(values: Mapping[str, float]) -> str:
    return ", ".join(f"{k}={v:.6g}" for k, v in values.items())
