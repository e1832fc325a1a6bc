"""The filters of a MiL run (:func:`make_filter`): none, the paper's Path
Filter or the feedback filter, each as the Python reference
(path_filter.PathFilter) or as PathFilter.fmu through FMIAdapter, whose
functions the run can hand over to the C loop (:meth:`FmuFilter.hand_over`);
and :func:`filter_values`, the Path Filter parameters of a run's filter."""
from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from as_core.profiles import Profile
from as_sim.plant import MilFilter

from .errors import MilError

if TYPE_CHECKING:
    from .mil import RecordedCommand

# The filters of a run: none, the paper's (PathFilter.fmu with its defaults,
# or the Python reference), the feedback filter (the same FMU or reference
# with path_filter's config/feedback.yaml).
FILTERS = ("off", "fmu", "feedback", "reference", "feedback-reference")
FMU_FILTERS = ("fmu", "feedback")
FEEDBACK_FILTERS = ("feedback", "feedback-reference")


def filter_values(kind: str, overrides: Mapping[str, Any] | None = None) -> dict[str, float]:
    """The Path Filter parameters of a run's filter: the FMU's defaults (the
    paper's filter), the feedback settings for the feedback filter, and
    `overrides` (a tuning) on top.

    Raises:
        MilError: an unknown parameter or a value its rules refuse (naming it).
    """
    from path_filter.parameters import (
        BY_NAME,
        PathFilterError,
        check,
        defaults,
        estimator_code,
        feedback_settings,
    )
    values: dict[str, float] = dict(defaults())
    try:
        if kind in FEEDBACK_FILTERS:
            values.update(feedback_settings())
        for name, value in (overrides or {}).items():
            if name not in BY_NAME:
                import difflib
                close = difflib.get_close_matches(name, list(BY_NAME), n=3)
                hint = f"; did you mean {', '.join(close)}?" if close else ""
                raise PathFilterError(f"unknown Path Filter parameter {name!r}{hint}")
            if name == "estimator":
                values[name] = estimator_code(value)
                continue
            try:
                values[name] = float(value)
            except (TypeError, ValueError):
                raise PathFilterError(f"parameter {name} = {value!r} is not a number") from None
        check(values)
    except PathFilterError as error:
        raise MilError(f"filter {kind}: {error}") from None
    return values


class NoFilter:
    """No filter: the command goes to the plant as it is (and the base of the others)."""

    measured = False  # whether the filter takes the measured motion (the feedback filter)

    def outputs(self, t: float, v: float, w: float) -> tuple[float, float]:
        """The command (v, w) at `t` through the filter: what the plant gets."""
        return v, w

    def measure(self, t: float, v: float, w: float) -> None:
        """The measured motion at `t` (the feedback filter steers by it)."""

    def step(self, h: float) -> None:
        """One step of `h` s."""

    def close(self) -> None:
        """Let go of what the filter holds (an FMU)."""


class ReferenceFilter(NoFilter):
    """The Path Filter's Python reference with the run's parameter `values`."""

    def __init__(self, values: dict[str, float]):
        from path_filter import PathFilter
        from path_filter.parameters import MEASURED
        self.filter = PathFilter(None, **values)
        self.measured = values["estimator"] == MEASURED

    def outputs(self, t: float, v: float, w: float) -> tuple[float, float]:
        """The filter's answer to the command (v, w)."""
        self.filter.set_inputs(v, w)
        return self.filter.outputs()

    def measure(self, t: float, v: float, w: float) -> None:
        """The measured motion into the filter."""
        self.filter.set_measured(v, w)

    def step(self, h: float) -> None:
        """One step of the reference."""
        self.filter.do_step(h)


class FmuFilter(NoFilter):
    """PathFilter.fmu (`fmu_path`, or the built one) through FMIAdapter at the
    plant's step `h`, initialised with the run's parameter `values`."""

    def __init__(self, values: dict[str, float], h: float, fmu_path: str | None):
        from fmi_adapter import FMIAdapter
        from path_filter.parameters import MEASURED
        if fmu_path is None:
            from path_filter.paths import default_fmu_path
            fmu_path = default_fmu_path()
        self.adapter = FMIAdapter(fmu_path, h, interpolate_input=False, coalesce_steps=True)
        try:
            for name, value in values.items():
                self.adapter.set_initial_value(name, int(value) if name == "estimator" else value)
            self.adapter.exit_initialization_mode(0.0)
        except BaseException:
            self.adapter.close()
            raise
        self.measured = values["estimator"] == MEASURED

    def outputs(self, t: float, v: float, w: float) -> tuple[float, float]:
        """The FMU's answer to the command (v, w) held from `t` on."""
        # held inputs from t on; stepping to t applies them: outputs are g(x(t), u(t))
        self.adapter.set_input_values(t, {"v_des": v, "w_des": w})
        self.adapter.do_steps_until(t)
        return self.adapter.get_output_value("v_fil"), self.adapter.get_output_value("w_fil")

    def measure(self, t: float, v: float, w: float) -> None:
        """The measured motion into the FMU, held from `t` on."""
        self.adapter.set_input_values(t, {"v_meas": v, "w_meas": w})

    def hand_over(self, measured_every: int) -> MilFilter:
        """The FMU for the C loop (the adapter steps it no more)."""
        from fmi_adapter.master import hand_over_stepping
        raw = hand_over_stepping(self.adapter)
        vr = raw.value_references
        mf = MilFilter()
        mf.component, mf.set_real, mf.get_real, mf.do_step = \
            raw.component, raw.set_real, raw.get_real, raw.do_step
        mf.vr_command[:] = vr["v_des"], vr["w_des"]
        mf.vr_output[:] = vr["v_fil"], vr["w_fil"]
        mf.vr_measured[:] = vr["v_meas"], vr["w_meas"]
        mf.measured_every = measured_every if self.measured else 0
        mf.start_time = raw.start_time
        return mf

    def close(self) -> None:
        """Free the FMU."""
        self.adapter.close()


def make_filter(kind: str, profile: Profile | RecordedCommand, h: float, fmu_path: str | None = None,
                filter_params: Mapping[str, Any] | None = None) -> NoFilter:
    """The filter of a run (one of FILTERS), with `filter_params` on top of its settings.

    Raises:
        MilError: an unknown kind or parameter, or an FMU that is missing or
            will not load or start.
    """
    if kind not in FILTERS:
        raise MilError(f"unknown filter {kind!r}; use one of {', '.join(FILTERS)}")
    if kind == "off":
        return NoFilter()
    values = filter_values(kind, {"phi_hat_init": profile.filter_phi_init,
                                  **(filter_params or {})})
    if kind in ("reference", "feedback-reference"):
        return ReferenceFilter(values)
    from fmi_adapter import FMIAdapterError
    try:
        return FmuFilter(values, h, fmu_path)
    except FMIAdapterError as error:
        raise MilError(f"--filter {kind}: the Path Filter FMU cannot be used: {error}") \
            from None
