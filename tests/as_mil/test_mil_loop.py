"""as_mil.mil's C loop (csrc/mil_loop.c, the FMU handed over by FMIAdapter)
against its Python loop, bit for bit; the feedback filter fed the measured
motion one sample late; an FMU that fails inside the C loop."""
from __future__ import annotations

import numpy as np
import pytest

from as_core.profiles import Profile, Segment, scenario
from as_mil.errors import MilError
from as_mil.filters import ReferenceFilter, filter_values
from as_mil.mil import run_mil
from as_sim import PlantParams
from as_sim.plant import STATE_DTYPE
from conftest import built_fmu
from fmi_adapter import AdapterStateError, FMIAdapter
from fmi_adapter.master import hand_over_stepping

FMU = built_fmu("path_filter", "PathFilter.fmu")


def same_states(a: np.ndarray, b: np.ndarray) -> bool:
    """Field by field (the struct's padding bytes are nobody's)."""
    return all(np.ascontiguousarray(a[n]).tobytes() == np.ascontiguousarray(b[n]).tobytes()
               for n in STATE_DTYPE.names or ())


@pytest.mark.parametrize("kind, mass", [("off", 250.0), ("fmu", 200.0), ("feedback", 250.0),
                                        ("feedback", 150.0)])
def test_the_c_loop_is_the_python_loop_bit_for_bit(kind, mass):
    runs = [run_mil(scenario("S_FIELD"), PlantParams(m=mass), kind, seed=2, loop=loop)
            for loop in ("c", "python")]
    assert same_states(runs[0].state, runs[1].state)
    assert runs[0].cmd.tobytes() == runs[1].cmd.tobytes()
    assert runs[0].t.tobytes() == runs[1].t.tobytes()


def test_the_c_loop_feeds_the_motor_encoders_with_compliance_as_the_python_loop():
    # with elastic drive trains the measured motion is the motors', not the wheels'
    params = PlantParams(m=200.0).with_overrides(compliance=1, k_drive=40.0, c_drive=0.1)
    runs = [run_mil(scenario("S_TURN"), params, "feedback", seed=3, loop=loop)
            for loop in ("c", "python")]
    assert same_states(runs[0].state, runs[1].state)
    assert runs[0].cmd.tobytes() == runs[1].cmd.tobytes()


def test_the_feedback_fmu_in_the_loop_equals_the_reference_in_the_loop():
    fmu = run_mil(scenario("S_FIELD"), PlantParams(m=200.0), "feedback")
    ref = run_mil(scenario("S_FIELD"), PlantParams(m=200.0), "feedback-reference")
    assert np.max(np.abs(fmu.cmd - ref.cmd)) <= 1e-12
    assert np.max(np.abs(fmu.state["phi"] - ref.state["phi"])) <= 1e-9


def test_the_feedback_filter_gets_the_measured_motion_one_sample_late(monkeypatch):
    got = []
    original = ReferenceFilter.measure

    def measure(self, t, v, w):
        got.append((t, v, w))
        original(self, t, v, w)
    monkeypatch.setattr(ReferenceFilter, "measure", measure)
    run = run_mil(scenario("S_TURN"), PlantParams(m=200.0), "feedback-reference",
                  duration=2.0)
    s = run.state
    assert [t for t, _, _ in got] == pytest.approx([k * 0.01 for k in range(200)])
    assert got[:2] == [(0.0, 0.0, 0.0), (0.01, 0.0, 0.0)]   # at rest, then the t = 0 sample
    for j in range(2, 200):
        # the sample the filter gets at 10 j ms was taken at 10 (j - 1) ms: the
        # state after step 10 (j - 1) - 1, from its driven wheels' speeds
        k = 10 * (j - 1) - 1
        omega_l, omega_r = s["Omega"][k]
        assert got[j][1] == 0.1 * (omega_r + omega_l) / 2.0
        assert got[j][2] == 0.1 * (omega_r - omega_l) / 0.4


def test_a_handed_over_adapter_steps_and_feeds_no_more():
    with FMIAdapter(FMU, 0.001) as a:
        a.exit_initialization_mode(0.0)
        raw = hand_over_stepping(a)
        assert raw.component and raw.set_real and raw.do_step and raw.start_time == 0.0
        assert raw.value_references["v_meas"] == 22 and raw.value_references["v_des"] == 0
        for call in (lambda: a.do_step(), lambda: a.do_steps_until(0.1),
                     lambda: a.set_input_value("v_des", 0.0, 0.1), lambda: hand_over_stepping(a)):
            with pytest.raises(AdapterStateError, match="handed over"):
                call()
        assert a.get_value("v_fil") == 0.0            # reading still works
    with FMIAdapter(FMU, 0.001) as b, pytest.raises(AdapterStateError, match="initialization"):
        hand_over_stepping(b)


def test_an_fmu_refusing_a_value_in_the_c_loop_is_a_mil_error_naming_the_call():
    # a NaN in the command reaches the FMU before the plant: the FMU refuses it
    bad = Profile("NAN", (Segment(0.5, 3.0, float("nan"), 0.0, 1.0, "forward"),), 4.0)
    with pytest.raises(MilError, match=r"the Path Filter FMU failed at t = 0\.501 s: fmi2SetReal "
                                       r"of the command returned fmi2Status 3 after 501 steps "
                                       r"\(.*non-finite value nan"):
        run_mil(bad, PlantParams(m=200.0), "fmu")


def test_filter_parameters_on_top_of_the_settings_are_checked_with_their_names():
    assert filter_values("feedback")["estimator"] == 1
    assert filter_values("feedback", {"torque_share": 0.3})["torque_share"] == 0.3
    assert filter_values("fmu")["estimator"] == 0
    with pytest.raises(MilError, match="unknown Path Filter parameter 'torque_shar'; did you "
                                       "mean torque_share"):
        filter_values("feedback", {"torque_shar": 0.3})
    with pytest.raises(MilError, match="torque_share = 2 is invalid: it must be in"):
        filter_values("feedback", {"torque_share": 2.0})
    with pytest.raises(MilError, match="w_max = 'fast' is not a number"):
        filter_values("feedback", {"w_max": "fast"})
    with pytest.raises(MilError, match="estimator 1 needs trail_c > 0"):
        filter_values("fmu", {"estimator": "measured"})
