"""PathFilter.fmu, built from C by the build, against the Python reference,
run through our own FMIAdapter."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from field_run import run_fmu, run_reference

from as_core.profiles import scenario
from conftest import built_fmu
from fmi_adapter import FMIAdapter, FMUCallError, VariableUsageError
from path_filter import PathFilter

FMU = built_fmu("path_filter", "PathFilter.fmu")


def test_interface_as_specified():
    with FMIAdapter(FMU) as a:
        assert a.fmi_version == "2.0" and a.interface == "CoSimulation"
        assert a.get_default_experiment_step().to_sec() == 0.001
        assert a.can_handle_variable_communication_step_size()
        assert a.get_input_variable_names() == ["v_des", "w_des", "v_meas", "w_meas"]
        assert a.get_output_variable_names() == ["v_fil", "w_fil", "phi_hat", "w_hat"]
        assert a.get_parameter_names() == ["x_c", "y_c", "r_c", "trail_c", "w_max", "T_phi",
                                           "T_w", "phi_hat_init", "w_hat_init", "h_int", "v_eps",
                                           "estimator", "mass", "T_max", "torque_share", "r_w",
                                           "gauge", "k_z", "lead_angle", "flip_curvature",
                                           "T_yaw"]
        md = {v.name: v for v in a.model_description.modelVariables}
        assert md["w_max"].unit == "rad/s" and md["T_phi"].unit == "s"
        assert md["estimator"].type == "Integer" and a.get_value("estimator") == 0
        assert md["T_max"].unit == "N m" and md["flip_curvature"].unit == "rad/m"
        assert all(md[n].description for n in a.get_all_variable_names())


@pytest.mark.parametrize("name", ["S_FIELD", "S_BF"])
def test_fmu_equals_the_reference_over_the_whole_run(name):
    profile = scenario(name)
    ref = run_reference(PathFilter(phi_hat_init=profile.filter_phi_init), profile)
    with FMIAdapter(FMU, 0.001) as a:
        a.set_initial_value("phi_hat_init", profile.filter_phi_init)
        fmu = run_fmu(a, profile)
    assert fmu.shape == ref.shape
    assert np.max(np.abs(fmu[:, 3:] - ref[:, 3:])) <= 1e-12


@pytest.mark.parametrize("trail", [0.0, 0.04])
def test_fmu_golden_cw_rows_and_trail_variant(trail):
    ref = PathFilter(trail_c=trail)
    with FMIAdapter(FMU, 0.001) as a:
        a.set_initial_value("trail_c", trail)
        a.exit_initialization_mode(0.0)
        a.set_input_value("v_des", 0.0, 0.1)
        a.set_input_value("w_des", 0.0, -0.5)
        ref.set_inputs(0.1, -0.5)
        for _ in range(50):
            a.do_step()
            ref.do_step(0.001)
            assert a.get_output_value("w_fil") == pytest.approx(ref.outputs()[1], abs=1e-12)
            assert a.get_output_value("v_fil") == pytest.approx(ref.outputs()[0], abs=1e-12)


def test_one_step_of_10_ms_equals_ten_of_1_ms_bit_for_bit():
    values = []
    for steps in ([0.01], [0.001] * 10):
        with FMIAdapter(FMU, 0.001) as a:
            a.exit_initialization_mode(0.0)
            a.set_input_value("v_des", 0.0, 0.2)
            a.set_input_value("w_des", 0.0, -0.3)
            for h in steps:
                a.do_step(h)
            values.append(tuple(a.get_value(n) for n in ("v_fil", "w_fil", "phi_hat", "w_hat")))
    assert values[0] == values[1]


@pytest.mark.parametrize("name, value, message", [
    ("x_c", 0.0, r"parameter x_c = 0 is invalid: \|x_c\| must exceed trail_c"),
    ("r_c", -0.05, "parameter r_c = -0.05 is invalid: it must be > 0 m"),
    ("T_w", 0.0, "parameter T_w = 0 is invalid: it must be > 0 s"),
    ("v_eps", -1.0, "parameter v_eps = -1 is invalid: it must be >= 0 m/s"),
])
def test_invalid_parameter_fails_at_exit_of_initialisation(name, value, message):
    with FMIAdapter(FMU) as a:
        a.set_initial_value(name, value)
        with pytest.raises(FMUCallError, match="fmi2ExitInitializationMode.*" + message):
            a.exit_initialization_mode(0.0)


def raw_fmu():
    """The FMU through fmpy's own API, for the calls the adapter does not make."""
    import fmpy
    from fmpy.fmi2 import FMU2Slave
    md = fmpy.read_model_description(FMU)
    unzip = fmpy.extract(FMU)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip, modelIdentifier="PathFilter",
                    instanceName="raw")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    return fmu, vr


def test_nan_input_is_refused_with_an_error():
    with FMIAdapter(FMU) as a:
        a.exit_initialization_mode(0.0)
        raw_set = a._instance.make_writer(a.get_variable("v_des").vtype, [0], "setting v_des")
        with pytest.raises(FMUCallError, match="refused the non-finite value nan for Real "
                                               "variable 0"):
            raw_set((float("nan"),))
        with pytest.raises(VariableUsageError, match="non-finite"):
            a.set_input_value("v_des", 0.0, float("inf"))


def test_state_get_set_serialize_and_reset():
    fmu, vr = raw_fmu()
    try:
        fmu.setReal([vr["w_des"]], [-0.5])
        for k in range(5):
            fmu.doStep(k * 0.001, 0.001)
        saved = fmu.getFMUState()
        blob = fmu.serializeFMUState(saved)
        after5 = fmu.getReal([vr["phi_hat"], vr["w_hat"]])
        fmu.doStep(0.005, 0.001)
        assert fmu.getReal([vr["phi_hat"]]) != after5[:1]
        fmu.setFMUState(fmu.deserializeFMUState(blob))
        assert fmu.getReal([vr["phi_hat"], vr["w_hat"]]) == after5
        fmu.freeFMUState(saved)
        fmu.reset()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        assert fmu.getReal([vr["phi_hat"], vr["w_hat"], vr["v_fil"]]) == [0.0, 0.0, 0.0]
    finally:
        fmu.terminate()
        fmu.freeInstance()


def test_two_instances_do_not_share_state():
    with FMIAdapter(FMU) as a, FMIAdapter(FMU) as b:
        for f in (a, b):
            f.exit_initialization_mode(0.0)
        a.set_input_value("w_des", 0.0, -0.5)
        a.do_steps_until(0.1)
        b.do_steps_until(0.1)
        assert a.get_value("w_hat") > 1.0 and b.get_value("w_hat") == 0.0


def test_fmpy_validates_and_simulates_it():
    out = subprocess.run([sys.executable, "-m", "fmpy", "validate", FMU], capture_output=True,
                         text=True, check=True)
    assert "No problems found" in out.stdout
    import fmpy
    result = fmpy.simulate_fmu(FMU, stop_time=0.5, start_values={"v_des": 0.3},
                               output=["v_fil", "w_fil"])
    assert result["v_fil"][-1] == pytest.approx(0.3, abs=1e-12)


def test_coalesced_steps_are_bit_identical_to_single_steps():
    import random
    rng = random.Random(3)
    samples = sorted((round(rng.uniform(0.0, 2.0), 4), rng.uniform(-0.3, 0.3),
                      rng.uniform(-0.6, 0.6)) for _ in range(60))
    targets = sorted(rng.uniform(0.0, 2.2) for _ in range(40))
    results = []
    for coalesce in (False, True):
        with FMIAdapter(FMU, 0.001, interpolate_input=False, coalesce_steps=coalesce) as a:
            a.exit_initialization_mode(0.0)
            for t, v, w in samples:
                a.set_input_value("v_des", t, v)
                a.set_input_value("w_des", t, w)
            run = []
            for t in targets:
                a.do_steps_until(t)
                run.append((a.get_fmu_time(), a.get_value("phi_hat"), a.get_value("w_hat"),
                            a.get_output_value("v_fil"), a.get_output_value("w_fil")))
            results.append(run)
    assert results[0] == results[1]


def test_coalescing_ends_where_a_division_rounds_below_one_step():
    # 0.3 - 0.299 = 0.0010000000000000009 but (0.3 + 1e-9 - 0.299) / 0.001 may round
    # either way: every target a whole step ahead must take exactly that step.
    with FMIAdapter(FMU, 0.001, interpolate_input=False, coalesce_steps=True) as a:
        a.exit_initialization_mode(0.0)
        for k in range(1, 2000):
            a.set_input_value("v_des", k * 0.001, 0.1)
            a.do_steps_until(k * 0.001)
            assert a.get_fmu_time() == pytest.approx(k * 0.001, abs=1e-12)


def test_fmpy_rebuilds_the_binary_from_the_fmus_own_sources(tmp_path):
    import zipfile

    from fmpy.build import build_platform_binary
    unzipped = tmp_path / "unzipped"
    with zipfile.ZipFile(FMU) as z:
        for name in z.namelist():
            if not name.startswith("binaries/"):
                z.extract(name, unzipped)
    build_platform_binary(str(unzipped))               # cmake + cc, from sources/ only
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for path in unzipped.rglob("*"):
            if path.is_file():
                z.write(path, path.relative_to(unzipped).as_posix())
    values = []
    for fmu in (FMU, str(rebuilt)):
        with FMIAdapter(fmu, 0.001) as a:
            a.exit_initialization_mode(0.0)
            a.set_input_value("w_des", 0.0, -0.5)
            a.do_steps_until(0.2)
            values.append((a.get_output_value("v_fil"), a.get_output_value("w_fil")))
    assert values[0] == pytest.approx(values[1], abs=1e-12)
