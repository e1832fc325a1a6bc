"""Issue 12: the compliant vehicle model (elastic drive trains) and the inertial
load transfer, against the rigid baseline, the linearised model of
docs/compliance.md and hand calculations.

The rigid acceptance tests run for the compliant model too (test_physics.py,
the `model` fixture); this file holds what is new."""
from __future__ import annotations

import ctypes
import math
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

from as_core.profiles import Profile, Segment, scenario
from as_mil.compliance import current_oscillation, decay, yaw_load_inertia, yaw_mode
from as_mil.fig12 import main as fig12_main
from as_mil.mil import run_mil
from as_mil.mil_cli import main as mil_main
from as_sim import Plant, PlantError, PlantParameterError, PlantParams
from as_sim.plant import CState, normal_forces, typed

ROOT = pathlib.Path(__file__).resolve().parents[2]

# The last commit of the rigid model before issue 12: its plant.c is the
# reference the rigid default must reproduce bit for bit.
RIGID_BASELINE = "c9df05e"
NEW_STATE_FIELDS = ("Omega_m", "twist", "T_drive", "a_G")
FIG12_DRIVE = {"k_drive": 40.0, "c_drive": 0.1}   # doc §4.2: the drive that rings


def s_turn(mass, filt="off", **overrides):
    return run_mil(scenario("S_TURN", direction=-1),
                   PlantParams(m=mass).with_overrides(**overrides), filt)


def old_fields():
    return [name for name, _ in CState._fields_ if name not in NEW_STATE_FIELDS]


def same_states(a, b):
    """Every field of every step equal, bit for bit (not the structs' padding)."""
    return all(np.array_equal(a[name], b[name]) for name, _ in CState._fields_)


# ------------------------------------------------------------ compliance = 0 is the rigid model

@pytest.fixture(scope="module")
def baseline_lib(tmp_path_factory):
    """The vehicle-model library with the rigid baseline's plant.c, compiled
    from git as CMake compiles it, with today's run (plant_run.c: the noise,
    the start state) and MiL loop (mil_loop.c) around it: so both of
    as_mil.mil's loops step the baseline."""
    if shutil.which("git") is None or shutil.which("cc") is None:
        pytest.skip("needs git and a C compiler to rebuild the rigid baseline")
    folder = tmp_path_factory.mktemp("baseline")
    done = subprocess.run(["git", "-C", str(ROOT), "show",
                           f"{RIGID_BASELINE}:src/as_sim/csrc/plant.c"],
                          capture_output=True, check=False)
    if done.returncode != 0:
        pytest.skip(f"commit {RIGID_BASELINE} is not in this checkout's history")
    (folder / "plant.c").write_bytes(done.stdout)
    # today's headers: its structs are the prefixes of today's (fields are only appended)
    csrc = ROOT / "src" / "as_sim" / "csrc"
    lib = folder / "libbaseline.so"
    subprocess.run(["cc", "-O3", "-DNDEBUG", "-fPIC", "-std=c99", "-O2", "-shared",
                    f"-I{csrc}", f"-I{ROOT / 'src' / 'as_core' / 'include' / 'as_core'}",
                    str(folder / "plant.c"), str(csrc / "plant_run.c"),
                    str(csrc / "mil_loop.c"), "-o", str(lib), "-lm"], check=True)
    return typed(ctypes.CDLL(str(lib)))


def use_lib(plant, lib):
    plant._lib, plant._step = lib, lib.plant_run_step


def run_with(lib, profile, params, filt="off", seed=1, monkeypatch=None):
    original = Plant.__init__

    def init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        use_lib(self, lib)
    monkeypatch.setattr(Plant, "__init__", init)
    try:
        return run_mil(profile, params, filt, seed)
    finally:
        monkeypatch.setattr(Plant, "__init__", original)


@pytest.mark.parametrize("name, mass, filt, seed", [
    ("S_TURN", 200, "off", 1), ("S_TURN", 200, "reference", 1), ("S_REV", 250, "off", 2),
    ("S_BF", 200, "reference", 3)])
def test_the_rigid_default_is_the_baseline_bit_for_bit(baseline_lib, monkeypatch, name, mass,
                                                        filt, seed):
    params = PlantParams(m=mass)
    old = run_with(baseline_lib, scenario(name), params, filt, seed, monkeypatch)
    new = run_mil(scenario(name), params, filt, seed)
    for field in old_fields():
        assert np.array_equal(old.state[field], new.state[field]), field
    assert np.array_equal(old.cmd, new.cmd)


def test_torque_mode_is_the_baseline_bit_for_bit(baseline_lib):
    plants = [Plant(PlantParams(m=200)), Plant(PlantParams(m=200))]
    use_lib(plants[0], baseline_lib)
    for k in range(3000):
        torque = (6.0 * math.sin(k * 1e-3), -5.0)
        for plant in plants:
            plant.step_torque(*torque)
        for field in old_fields():
            a, b = getattr(plants[0].state, field), getattr(plants[1].state, field)
            assert (list(a) if hasattr(a, "__len__") else a) == \
                   (list(b) if hasattr(b, "__len__") else b), (k, field)


def test_the_rigid_model_ignores_the_new_parameters():
    plain = s_turn(200)
    other = s_turn(200, k_drive=3.0, c_drive=7.0, J_motor=0.019, z_G=1.5)
    assert same_states(plain.state, other.state)
    # and reports the motors as the wheels, without twist
    assert np.array_equal(plain.state["Omega_m"], plain.state["Omega"])
    assert not plain.state["twist"].any()


def test_a_load_transfer_without_height_is_the_static_model_bit_for_bit():
    assert same_states(s_turn(200, load_transfer=1, z_G=0.0).state, s_turn(200).state)


# ------------------------------------------------------------ the parameters

def test_the_switches_are_0_or_1():
    for name in ("compliance", "load_transfer"):
        for bad in (2, -1, 0.5, "yes"):
            with pytest.raises(PlantParameterError, match=f"plant parameter {name} = "):
                PlantParams().with_overrides(**{name: bad})


def test_the_motor_inertia_is_part_of_the_wheel_inertia_with_compliance():
    with pytest.raises(PlantParameterError, match=r"J_motor = 0.02, J_w = 0.02 .* must be less "
                                                  r"than J_w"):
        PlantParams(compliance=1, J_motor=0.02)
    assert PlantParams(compliance=0, J_motor=0.02).J_motor == 0.02   # unused by the rigid model


def test_mil_takes_compliance_by_set(capsys):
    assert mil_main(["--mass", "200", "--set", "compliance=1", "--set", "load_transfer=1",
                     "--duration", "6"]) == 0
    assert "S_TURN 200 kg filter=off seed=1" in capsys.readouterr().out
    assert mil_main(["--set", "compliance=2"]) == 2
    assert "argument --set: plant parameter compliance = 2 is invalid" in capsys.readouterr().err


# ------------------------------------------------------------ the elastic drive train

def test_a_locked_drive_holds_the_limit_torque_in_its_twist():
    # 250 kg locked: the controller saturates at T_max; at rest the twist
    # spring carries it, so twist = T_max / k_drive (hand calculation). The
    # stalled wheel micro-slips (design note §8), so "at rest" to 1e-3.
    r = s_turn(250, compliance=1)
    p = r.params
    k = np.searchsorted(r.t, 9.0)
    assert np.abs(r.state["T"][k]) == pytest.approx([p.T_max, p.T_max], rel=1e-3)
    assert r.state["T_drive"][k] == pytest.approx(r.state["T"][k], rel=1e-3)
    assert r.state["twist"][k] == pytest.approx(r.state["T_drive"][k] / p.k_drive, rel=1e-3)
    assert np.abs(r.state["twist"][k]) == pytest.approx([p.T_max / p.k_drive] * 2, rel=1e-3)
    assert np.abs(r.state["Omega_m"][k]).max() < 0.05        # wound up, at rest


def test_stiff_springs_need_no_smaller_step():
    # a drive train 2000 times stiffer (motor mode near 2 kHz, above 1/h)
    # stays stable at h = 2 ms and gives the rigid model's outcome
    for h in (0.001, 0.002):
        r = s_turn(150, compliance=1, k_drive=1e6, h=h)
        assert np.isfinite(r.state["I"]).all()
        assert r.state["theta"][-1] == pytest.approx(s_turn(150, h=h).state["theta"][-1],
                                                     abs=0.01)
        assert np.abs(np.diff(r.state["I"], axis=0)).max() < 1.0   # no step-to-step ringing


def step_response(params, t_step=8.0, end=14.0):
    """The left motor current's answer to a step of the turn command from
    -0.5 to -0.55 rad/s after a steady turn on the spot."""
    half_step = 0.5 * params.h       # so that no tick falls between the segments
    profile = Profile("step", (Segment(0.0, t_step + half_step, 0.0, -0.5, ramp=0.0),
                               Segment(t_step + half_step, 1e9, 0.0, -0.55, ramp=0.0)), end)
    r = run_mil(profile, params)
    return current_oscillation(r.t, r.state["I"][:, 0], (t_step + 0.05, end),
                               (end - 1.0, end), after=t_step, swing=0.01, amplitude=0.05)


@pytest.mark.parametrize("k_drive", [30.0, 40.0, 60.0])
def test_the_linearised_model_predicts_the_drive_mode(k_drive):
    # doc §2.3: the step response at a steady turn is the linear drive mode
    params = PlantParams(m=200, compliance=1, k_drive=k_drive, c_drive=0.1)
    mode = yaw_mode(params)
    frequency, damping = decay(step_response(params).extrema[:3])
    assert frequency == pytest.approx(mode.frequency, rel=0.05)
    assert damping == pytest.approx(mode.damping, rel=0.15)


def test_the_hand_calculation_of_the_soft_drive_limit():
    # doc §2.3: with the motor's loop much faster than the mode, the spring
    # k in series with the controller's damping K_p gives
    # omega_n = sqrt(k / J_L) and zeta = sqrt(k J_L) / (2 K_p) (c, b_w, K_i small)
    params = PlantParams(m=200, compliance=1, k_drive=20.0, c_drive=0.0, K_i=1e-6, b_w=0.0)
    J_L = yaw_load_inertia(params)
    omega_n = math.sqrt(params.k_drive / J_L)
    zeta = math.sqrt(params.k_drive * J_L) / (2.0 * params.K_p)
    mode = yaw_mode(params)
    assert mode.frequency == pytest.approx(omega_n * math.sqrt(1 - zeta ** 2) / (2 * math.pi),
                                           rel=0.03)
    assert mode.damping == pytest.approx(zeta, rel=0.03)


def test_a_drive_as_stiff_as_a_real_one_does_not_ring_under_the_design_driver():
    # doc §2.4: the default drive train (500 N m/rad) leaves the design
    # note's PI (K_p = 15 N m s/rad) at the rigid model's damping
    compliant, rigid = yaw_mode(PlantParams(m=200, compliance=1)), yaw_mode(PlantParams(m=200))
    assert compliant.damping > 0.9 and compliant.damping == pytest.approx(rigid.damping, abs=0.02)
    r = s_turn(200, compliance=1)
    for side in (0, 1):
        osc = current_oscillation(r.t, r.state["I"][:, side], (5.0, 10.0), (9.0, 10.0))
        assert len(osc.within(3.0, 1.0)) < 3


# ------------------------------------------------------------ Fig. 12 with the drive that rings

@pytest.fixture(scope="module")
def fig12_runs():
    return {f: s_turn(200, f, compliance=1, **FIG12_DRIVE) for f in ("off", "reference")}


def test_fig12_the_currents_oscillate_after_break_away(fig12_runs):
    r = fig12_runs["off"]
    mode = yaw_mode(r.params)
    for side in (0, 1):
        osc = current_oscillation(r.t, r.state["I"][:, side], (5.0, 10.0), (9.0, 10.0))
        assert abs(osc.peak) >= 15.0                       # the break-away peak, at the limit
        counted = osc.within(3.0, 1.0)
        assert len(counted) >= 3                           # three extrema of 1 A in 3 s ...
        signs = np.sign([e.deviation for e in counted])
        assert np.all(signs[1:] == -signs[:-1])            # ... alternating ...
        mags = np.abs([e.deviation for e in counted])
        assert np.all(np.diff(mags) < 0.0)                 # ... decaying ...
        assert osc.last_above < 5.0                        # ... gone within 5 s
        frequency, damping = decay(osc.extrema[:3])
        assert frequency == pytest.approx(mode.frequency, rel=0.10)   # the linear mode
        assert damping == pytest.approx(mode.damping, rel=0.25)


def test_fig12_the_filter_does_not_halve_it_in_this_model(fig12_runs):
    # doc §4.3: the issue asks for <= 0.5; at 0.5 Hz the filter's own
    # transients excite the mode as much as the bore torque's release does
    def first(run):
        return max(abs(current_oscillation(run.t, run.state["I"][:, side], (5.0, 10.0),
                                           (9.0, 10.0)).extrema[0].deviation) for side in (0, 1))
    ratio = first(fig12_runs["reference"]) / first(fig12_runs["off"])
    assert 0.8 < ratio < 1.2


def test_fig12_command_writes_the_plot_and_the_numbers(tmp_path, capsys):
    out = tmp_path / "fig12"
    assert fig12_main(["--set", "k_drive=40", "--set", "c_drive=0.1", "--plot", f"{out}.png",
                       "--json", f"{out}.json"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("rigid: linearised drive mode 0.237 Hz")
    assert "compliant: linearised drive mode 0.542 Hz" in text
    assert (tmp_path / "fig12.png").stat().st_size > 20_000
    import json
    numbers = json.loads((tmp_path / "fig12.json").read_text())
    left = numbers["models"]["compliant"]["off"]["motors"]["left"]
    assert left["extrema_of_1A_within_3s"] >= 3 and left["measured"]["frequency_hz"] > 0.4


@pytest.mark.parametrize("argv, words", [
    (["--set", "k_drive=-1"], "argument --set: plant parameter k_drive = -1 is invalid"),
    (["--rigid-set", "nosuch=1"], "argument --rigid-set: unknown plant parameter 'nosuch'"),
    (["--rigid-set", "m=250"], "argument --rigid-set: m=250: the mass is --mass, not a "
                               "--rigid-set item"),
    (["--set", "m=250"], "argument --set: m=250: the mass is --mass, not a --set item"),
    (["--mass", "0"], "argument --mass: 0 is invalid: it must be a number in (0, 2000] kg"),
    (["--mass", "1e400"], "argument --mass: 1e400 is invalid: it must be a number in (0, 2000]"),
    (["--seed", "-1"], "argument --seed: -1 is invalid: it must be an integer >= 0"),
    (["--seed", "0x10"], "argument --seed: '0x10' is not an integer >= 0"),
    (["--filter", "off"], "argument --filter: invalid choice: 'off'"),
    (["--set", "compliance=0"], "argument --set: 'compliance=0': fig12 sets compliance itself"),
    (["--rigid-set", "compliance=1"], "argument --rigid-set: 'compliance=1': fig12 sets "
                                      "compliance itself"),
    (["--plot", "/no/such/dir/f.png"], "argument --plot: the folder /no/such/dir does not exist"),
])
def test_fig12_usage_errors_are_one_line(argv, words, capsys):
    assert fig12_main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("fig12: error: ") and words in err


# ------------------------------------------------------------ the inertial load transfer

def contact_points(params, phi):
    px = [0.0, 0.0] + [x - params.trail * math.cos(a) for x, a in zip(params.caster_x, phi,
                                                                      strict=True)]
    py = [0.5 * params.gauge, -0.5 * params.gauge] + [
        y - params.trail * math.sin(a) for y, a in zip(params.caster_y, phi, strict=True)]
    return np.array(px), np.array(py)


@pytest.mark.parametrize("name", ["S_TURN", "S_FIELD"])
def test_the_load_transfer_keeps_the_weight_and_balances_the_inertial_moment(name):
    # each step's forces carry m g0, and their moments about the CoG's foot
    # balance the inertial force -m a of the step before at the height z_G
    p = PlantParams(m=200, load_transfer=1, z_G=0.35)
    r = run_mil(scenario(name), p, "off")
    s = r.state
    assert np.abs(s["F_N"].sum(axis=1) - p.m * p.g0).max() <= 1e-9
    for k in range(1, len(r.t), 97):
        px, py = contact_points(p, s["phi"][k - 1])
        a_x, a_y = s["a_G"][k - 1]
        assert s["F_N"][k] @ px == pytest.approx(p.m * (p.g0 * p.x_G - a_x * p.z_G), abs=1e-9)
        assert s["F_N"][k] @ py == pytest.approx(p.m * (p.g0 * p.y_G - a_y * p.z_G), abs=1e-9)


def test_accelerating_forward_unloads_the_front_casters():
    p = PlantParams(m=200, load_transfer=1, z_G=0.35)
    r = run_mil(Profile("go", (Segment(0.0, 1e9, 0.3, 0.0, ramp=0.3),), 0.2), p)
    k = np.searchsorted(r.t, 0.1)
    assert r.state["a_G"][k - 1, 0] > 0.3                      # accelerating forward
    static = normal_forces(p, r.state["phi"][k - 1])
    front, rear = slice(2, 4), slice(4, 6)
    assert np.all(r.state["F_N"][k, front] < static[front])
    assert np.all(r.state["F_N"][k, rear] > static[rear])
    # the same as a static CoG moved back by a z_G / g0 (doc §3)
    a_x, a_y = r.state["a_G"][k - 1]
    moved = normal_forces(p.with_overrides(x_G=-a_x * p.z_G / p.g0, y_G=-a_y * p.z_G / p.g0),
                          r.state["phi"][k - 1])
    assert r.state["F_N"][k] == pytest.approx(moved, abs=1e-9)


def test_a_vehicle_that_would_tip_is_refused_with_the_figures():
    plant = Plant(PlantParams(m=20, load_transfer=1, z_G=2.0, mu_A=1.5, mu_S=1.2))
    with pytest.raises(PlantError, match=r"the vehicle tips over: the acceleration .* at the CoG "
                                         r"height z_G = 2 m"):
        for _ in range(2000):
            before = bytes(plant.state)
            plant.step_torque(8.0, 8.0)
    assert bytes(plant.state) == before                         # refused before any change


# ------------------------------------------------------------ the engine driver's report

def test_the_engine_driver_reports_the_motor_speeds():
    from as_sim.engine_sim import RPM_PER_RAD_S, EngineSimConfig, EngineSimulator
    config = EngineSimConfig.from_values({"mass": 200.0, "compliance": 1, "k_drive": 40.0})
    sim = EngineSimulator(config.params, start=0.0)
    sim.set_command(0.3, 0.0, 0.0)
    sim.advance_to(0.3)                         # accelerating: the drive trains twist
    s, p = sim.plant.state, sim.plant.params
    report = sim.report()
    assert report.speed_left == pytest.approx(s.Omega_m[0] * p.N_g * RPM_PER_RAD_S)
    assert abs(s.twist[0]) > 0.01 and s.Omega_m[0] != s.Omega[0]
    assert sim.measured()[0] == pytest.approx(p.r_w * (s.Omega_m[0] + s.Omega_m[1]) / 2)
