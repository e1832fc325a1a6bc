"""DevKitPlant.fmu (FMI 2.0 and 3.0), built by the build from as_sim.Plant's
own C step, against as_sim.Plant: the same numbers bit for bit, the same
parameters with the same defaults, units and ranges, refused in the same
words; and fmpy's own checks."""
from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
import zipfile

import pytest

from as_core.profiles import scenario
from as_sim import Plant, PlantParameterError, PlantParams
from as_sim.engine_sim import NODE_PARAMS, RPM_PER_RAD_S
from as_sim.params import CASTERS, SUPPORTS
from conftest import ROOT, built_fmu
from fmi_adapter import FMIAdapter, FMUCallError

FMU2 = built_fmu("as_sim", "DevKitPlant.fmu")
FMU3 = built_fmu("as_sim", "fmi3/DevKitPlant.fmu")
BOTH = pytest.mark.parametrize("fmu", [FMU2, FMU3], ids=["fmi2", "fmi3"])


def expected_outputs(plant: Plant) -> dict[str, float]:
    """What the FMU's outputs must be, read off as_sim.Plant by name."""
    s, p = plant.state, plant.params
    left, right = plant.motor_speeds()  # the engine driver's encoders
    out = {"n_L": left * p.N_g * RPM_PER_RAD_S, "n_R": right * p.N_g * RPM_PER_RAD_S,
           "I_L": s.I[0], "I_R": s.I[1], "T_L": s.T[0], "T_R": s.T[1],
           "X": s.X, "Y": s.Y, "theta": s.theta, "v": s.u, "v_y": s.v_y, "w": s.omega,
           "T_bore_sum": s.T_bore[0] + s.T_bore[1] + s.T_bore[2] + s.T_bore[3]}
    out["v_meas"], out["w_meas"] = plant.measured_motion()
    out["I_rep_L"], out["I_rep_R"] = plant.reported_currents()  # the engine driver's low-pass
    for i, c in enumerate(CASTERS):
        out[f"phi_{c}"] = s.phi[i]
        out[f"T_bore_{c}"] = s.T_bore[i]
        out[f"mode_{c}"] = s.mode[i]
    for j, name in enumerate(SUPPORTS):
        out[f"F_N_{name}"] = s.F_N[j]
    return out


def start(fmu: str, step: float, **values) -> FMIAdapter:
    a = FMIAdapter(fmu, step, interpolate_input=False)
    for name, value in values.items():
        a.set_initial_value(name, value)
    a.exit_initialization_mode(0.0)
    return a


@pytest.mark.parametrize("fmu, model", [(FMU2, {}), (FMU3, {}),
                                        (FMU2, {"compliance": 1, "load_transfer": 1})],
                         ids=["fmi2", "fmi3", "fmi2-compliant"])
def test_every_output_equals_as_sim_plant_bit_for_bit_every_step(fmu, model):
    # 150 kg: the turn on the spot breaks away, so casters swivel, stick and
    # slip, and the wheels pass the torque limit; seed and caster angle set.
    # The compliant model too: its parameters are the FMU's by the generator.
    params = PlantParams(m=150.0).with_overrides(**model)
    plant = Plant(params, seed=7, caster_angle=0.3)
    profile = scenario("S_TURN")
    with start(fmu, params.h, m=150.0, seed=7, caster_angle=0.3, **model) as a:
        names = a.get_output_variable_names()
        assert sorted(names) == sorted(expected_outputs(plant))
        read = a.output_reader(*names)
        assert dict(zip(names, read(), strict=True)) == expected_outputs(plant)
        n = round(profile.duration / params.h)
        for k in range(n):
            v, w = profile.command(k * params.h)
            a.set_input_values(k * params.h, {"v_cmd": v, "w_cmd": w})
            a.do_step()
            plant.step(v, w)
            got, want = dict(zip(names, read(), strict=True)), expected_outputs(plant)
            assert got == want, (k, {n: (got[n], want[n]) for n in names if got[n] != want[n]})
        assert abs(plant.state.theta) > 2.0  # it did turn: the comparison saw all of it


def test_a_communication_step_of_ten_plant_steps_is_ten_of_them():
    params = PlantParams()
    plant = Plant(params)
    with start(FMU2, 0.01) as a:
        names = a.get_output_variable_names()
        for k in range(300):
            v, w = (0.3, 0.0) if k < 150 else (0.0, -0.5)
            a.set_input_values(k * 0.01, {"v_cmd": v, "w_cmd": w})
            a.do_step()
            for _ in range(10):
                plant.step(v, w)
            assert dict(zip(names, a.output_reader(*names)(), strict=True)) == \
                expected_outputs(plant)


def test_a_step_that_is_not_whole_plant_steps_is_refused():
    with start(FMU2, 0.001) as a:
        with pytest.raises(FMUCallError, match=r"0\.0015.* is not a whole number of plant steps "
                                               r"h = 0\.001 s"):
            a.do_step(0.0015)


def test_the_parameters_are_plant_params_and_the_run_settings():
    defaults = PlantParams()
    want: dict[str, tuple] = {}
    for f in dataclasses.fields(PlantParams):
        unit = f.metadata["spec"]["unit"]
        value = getattr(defaults, f.name)
        if isinstance(value, tuple):
            for c, x in zip(CASTERS, value, strict=True):
                want[f"{f.name}_{c}"] = (x, unit)
        else:
            want[f.name] = (value, unit)
    for spec in NODE_PARAMS:
        if spec.name in ("seed", "caster_angle"):
            want[spec.name] = (spec.default, spec.unit)
    with FMIAdapter(FMU2) as a:
        md = {v.name: v for v in a.model_description.modelVariables}
        got = {}
        for name in a.get_parameter_names():
            v = md[name]
            start_value = int(v.start) if v.type == "Integer" else float(v.start)
            got[name] = (start_value, v.unit or "")
        assert got == want
        assert a.get_input_variable_names() == ["v_cmd", "w_cmd"]
        assert a.get_default_experiment_step().to_sec() == defaults.h
        assert md["pgs_sweeps"].type == "Integer" and md["seed"].type == "Integer"
        assert md["mode_LF"].type == "Integer"


def _outside(spec) -> float:
    """A value just outside the parameter's range."""
    if spec.high is not None:
        return spec.high if spec.high_open else spec.high * 2.0 + 1.0
    return spec.low if spec.low_open else spec.low - 1.0


SCALARS = [s for s in PlantParams.specs() if s.low is not None or s.high is not None]


@pytest.mark.parametrize("spec", SCALARS, ids=[s.name for s in SCALARS])
def test_a_parameter_out_of_its_range_is_refused_at_initialisation_in_the_plants_words(spec):
    bad = _outside(spec)
    if spec.kind is int:
        bad = int(bad)
    with pytest.raises(PlantParameterError) as python:
        PlantParams().with_overrides(**{spec.name: bad})
    a = FMIAdapter(FMU2, 0.001)
    try:
        a.set_initial_value(spec.name, bad)
        with pytest.raises(FMUCallError) as fmu:
            a.exit_initialization_mode(0.0)
    finally:
        a.close()
    words = f"it must be {spec.allowed()}"
    assert words in str(python.value)
    assert f"parameter {spec.name} = {bad:g} is invalid: {words}" in str(fmu.value)


@pytest.mark.parametrize("name,value", [("caster_x_RB", -2.5), ("caster_y_LF", 3.0)])
def test_a_caster_coordinate_out_of_range_is_refused_by_its_name(name, value):
    with FMIAdapter(FMU2, 0.001) as a:
        a.set_initial_value(name, value)
        with pytest.raises(FMUCallError, match=f"parameter {name} = {value:g} is invalid: it must "
                                               r"be a number in \[-2, 2\] m"):
            a.exit_initialization_mode(0.0)


@pytest.mark.parametrize("values,python_words,fmu_words", [
    ({"s_adh": 0.2}, "s_adh must not exceed s_slide", "s_adh must not exceed s_slide"),
    ({"v_adh_min": 0.08}, "v_adh_min must not exceed v_slide_min",
     "v_adh_min must not exceed v_slide_min"),
    ({"caster_x_LF": 0.03}, "the LF swivel axis", "caster_x_LF = 0.03: the LF swivel axis"),
    ({"x_G": 0.38}, "the centre of gravity must lie inside",
     "x_G = 0.38, y_G = 0 m: the centre of gravity must lie inside"),
    ({"y_G": -0.24}, "the centre of gravity must lie inside",
     "x_G = 0, y_G = -0.24 m: the centre of gravity must lie inside"),
])
def test_parameters_that_do_not_fit_together_are_refused_as_the_plant_refuses_them(
        values, python_words, fmu_words):
    overrides = dict(values)
    if "caster_x_LF" in overrides:
        overrides = {"caster_x": (overrides.pop("caster_x_LF"), 0.4, -0.4, -0.4)}
    with pytest.raises(PlantParameterError, match=python_words):
        PlantParams().with_overrides(**overrides)
    with FMIAdapter(FMU2, 0.001) as a:
        for name, value in values.items():
            a.set_initial_value(name, value)
        with pytest.raises(FMUCallError, match=fmu_words):
            a.exit_initialization_mode(0.0)


def test_the_centre_of_gravity_just_inside_the_margin_is_accepted_by_both():
    PlantParams(x_G=0.35)  # 0.05 inside the front axes, more than the trail 0.04
    with start(FMU2, 0.001, x_G=0.35) as a:
        a.do_step()


@BOTH
def test_fmpy_validates_it_clean(fmu):
    done = subprocess.run([sys.executable, "-m", "fmpy", "validate", fmu], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "No problems found" in done.stdout


def test_its_sources_are_the_plants_own_files_and_an_importer_rebuilds_it(tmp_path):
    with zipfile.ZipFile(FMU2) as z:
        for name in ("plant.c", "plant.h", "plant_run.c", "plant_run.h"):
            assert z.read(f"sources/{name}") == (ROOT / "src/as_sim/csrc" / name).read_bytes()
        assert z.read("sources/model.c") == (ROOT / "src/as_sim/fmu/model.c").read_bytes()
    # `fmpy compile` builds the binary from sources/ alone, and the rebuild runs the same model
    rebuilt = tmp_path / "DevKitPlant.fmu"
    with zipfile.ZipFile(FMU2) as z, zipfile.ZipFile(rebuilt, "w") as out:
        for item in z.infolist():
            if not item.filename.startswith("binaries/"):
                out.writestr(item, z.read(item))
    done = subprocess.run([sys.executable, "-m", "fmpy", "compile", str(rebuilt)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    import fmpy
    settings = {"stop_time": 0.5, "step_size": 0.001, "output": ["I_L", "theta"],
                "start_values": {"m": 150.0, "v_cmd": 0.2, "w_cmd": 0.5}}
    a = fmpy.simulate_fmu(FMU2, **settings)
    b = fmpy.simulate_fmu(str(rebuilt), **settings)
    assert (a["I_L"] == b["I_L"]).all() and (a["theta"] == b["theta"]).all()
    assert a["theta"][-1] > 0.05  # it moved


def test_the_noise_is_seeded_and_normal():
    plant = Plant(seed=11)
    z = []
    import ctypes
    lib = plant._lib
    a, b = ctypes.c_double(), ctypes.c_double()
    for _ in range(50_000):
        lib.plant_run_normal_pair(plant._rref, ctypes.byref(a), ctypes.byref(b))
        z += [a.value, b.value]
    n = len(z)
    mean = sum(z) / n
    var = sum((x - mean) ** 2 for x in z) / (n - 1)
    assert abs(mean) < 4.0 / math.sqrt(n)
    assert abs(var - 1.0) < 0.02
    tail = sum(abs(x) > 3.0 for x in z) / n
    assert tail == pytest.approx(0.0027, rel=0.25)
    # the draws of a step: sigma_rel times the generator's normals, held for tau_xi
    p1, p2, p3 = Plant(seed=5), Plant(seed=5), Plant(seed=6)
    for plant_ in (p1, p2, p3):
        plant_.step(0.0, 0.0)
    assert list(p1.state.xi) == list(p2.state.xi) != list(p3.state.xi)
    first = list(p1.state.xi)
    for _ in range(9):
        p1.step(0.0, 0.0)
    assert list(p1.state.xi) == first
    p1.step(0.0, 0.0)
    assert list(p1.state.xi) != first
    assert all(abs(x) < 6 * PlantParams().sigma_rel for x in first)


@pytest.mark.parametrize("seed", [-1, 2**64, 1.5, True, "3"])
def test_a_seed_the_generator_cannot_take_is_refused(seed):
    from as_sim import PlantError
    with pytest.raises(PlantError, match="seed .* is invalid: it must be an integer in"):
        Plant(seed=seed)
