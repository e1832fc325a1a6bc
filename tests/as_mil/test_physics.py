"""The vehicle model against the design note's acceptance criteria (§8) and
hand-computed cases (§2.6, §4.4, §6), plus properties every run must keep,
for the rigid model and for the compliant one (compliance = 1,
docs/compliance.md): every test takes the `model` fixture, whose
overrides every parameter set of the test carries. Where the compliant model
differs on purpose (its drive mode rings), the test says so and asserts what
the doc's §4 says instead."""
from __future__ import annotations

import math

import numpy as np
import pytest

from as_core.kinematics import caster_steady_state, wrap_angle
from as_core.profiles import Profile, Segment, scenario
from as_mil.mil import run_mil
from as_mil.outputs import summary
from as_sim import Plant, PlantParams
from as_sim.plant import normal_forces

CW_FINAL = [-0.9273, -2.0445, 1.0971, 2.2143]   # §2.6, exact steady state, d = 0.04
MODELS = {"rigid": {}, "compliant": {"compliance": 1}}


@pytest.fixture(scope="module", params=list(MODELS))
def model(request):
    """The overrides of the model under test."""
    return MODELS[request.param]


def compliant(model):
    return bool(model.get("compliance"))


def turn(model, mass, filt="off", direction=-1, **overrides):
    return run_mil(scenario("S_TURN", direction=direction),
                   PlantParams(m=mass).with_overrides(**model, **overrides), filt)


def window(run, t0, t1):
    return (run.t >= t0) & (run.t <= t1)


def breakaway(run, t0=5.0):
    idx = np.flatnonzero((run.t >= t0) & (np.abs(run.state["omega"]) > 0.05))
    return run.t[idx[0]] if idx.size else math.inf


def saturation_time(run, t0, t1):
    s = run.state[window(run, t0, t1)]
    at_limit = np.any(np.abs(s["T"]) >= run.params.T_max - 1e-9, axis=1)
    return at_limit.sum() * run.params.h


def rms_current(run, t0, t1):
    return float(np.sqrt(np.mean(run.state["I"][window(run, t0, t1)] ** 2)))


def bore_effort_and_energy(run, t0, t1):
    s = run.state
    h = run.params.h
    phi = np.unwrap(s["phi"], axis=0)
    omega_z = s["omega"][:, None] + np.gradient(phi, h, axis=0)  # absolute caster yaw rate
    sel = window(run, t0, t1)
    effort = float(np.sum(np.abs(s["T_bore"][sel])) * h)
    energy = float(np.sum(np.abs(s["T_bore"][sel] * omega_z[sel])) * h)
    return effort, energy


@pytest.fixture(scope="module")
def runs(model):
    return {
        "150": turn(model, 150), "200": turn(model, 200), "250": turn(model, 250),
        "200f": turn(model, 200, "reference"), "250f": turn(model, 250, "reference"),
        "250fmu": turn(model, 250, "fmu"), "150f": turn(model, 150, "reference"),
    }


# ------------------------------------------------------------ A1: Fig. 6

def test_a1_1_150_kg_turns_on_the_spot(runs):
    r = runs["150"]
    assert breakaway(r) <= 5.6
    assert r.state["theta"][-1] == pytest.approx(-2.5, rel=0.05)
    assert wrap_angle_all(r.state["phi"][-1]) == pytest.approx(CW_FINAL, abs=0.02)
    assert np.abs(r.state["T"]).max() < 8.0
    overshoot = (np.abs(r.state["omega"][window(r, 5.0, 13.0)]).max() - 0.5) / 0.5
    assert 0.05 <= overshoot <= 0.30     # the friction-release oscillation


def wrap_angle_all(angles):
    return [wrap_angle(a) for a in angles]


def test_a1_2_250_kg_locks(runs):
    r = runs["250"]
    sel = window(r, 5.0, 13.0)
    assert np.abs(r.state["omega"][sel]).max() < 0.01
    assert abs(r.state["theta"][-1]) < 0.005
    assert np.abs(r.state["phi"][-1]).max() < 0.01
    both = np.min(np.abs(r.state["T"]), axis=1) >= 7.9
    # saturated continuously from <= 5.5 s to >= 10.5 s
    start = np.flatnonzero((r.t >= 5.0) & both)[0]
    end = start + np.flatnonzero(~both[start:])[0]
    assert r.t[start] <= 5.5 and r.t[end] >= 10.5


def test_a1_4_the_regularised_law_of_eq_4_cannot_hold_250_kg(model):
    r = turn(model, 250, k_stic=1000.0)
    assert breakaway(r) <= 5.6


def test_a1_5_no_creep_under_constant_torques(model):
    plant = Plant(PlantParams(m=250, **model))
    for _ in range(10_000):
        plant.step_torque(5.0, -5.0)
    assert abs(plant.state.theta) < 1e-4
    assert np.abs(plant.caster_angles).max() < 1e-4


# ------------------------------------------------------------ A4: Fig. 10

@pytest.mark.parametrize("key", ["250f", "250fmu"])
def test_a4_250_kg_turns_with_the_filter(runs, key):
    r, unfiltered = runs[key], runs["250"]
    assert breakaway(r) <= 5.6
    assert abs(r.state["theta"][-1]) >= 0.9 * 2.5
    assert wrap_angle_all(r.state["phi"][-1]) == pytest.approx(CW_FINAL, abs=0.02)
    sel = window(r, 5.0, 13.0)
    xy = np.column_stack([r.state["X"][sel], r.state["Y"][sel]])
    assert np.linalg.norm(xy[-1] - xy[0]) <= 0.15
    assert saturation_time(r, 5.0, 7.0) <= 0.3
    assert rms_current(r, 5.0, 7.0) <= 0.7 * rms_current(unfiltered, 5.0, 7.0)


def test_a4_ccw_variant_turns_too(model):
    r = turn(model, 250, "reference", direction=+1)
    assert r.state["theta"][-1] >= 0.9 * 2.5


def test_fmu_and_reference_filters_drive_the_same_run(runs):
    a, b = runs["250f"], runs["250fmu"]
    assert np.max(np.abs(a.cmd - b.cmd)) <= 1e-9
    assert np.max(np.abs(a.state["theta"] - b.state["theta"])) <= 1e-6


# ------------------------------------------------------------ A5: Fig. 12

def test_a5_currents_at_turn_initiation_200_kg(runs):
    off, on = runs["200"], runs["200f"]
    peak_off = np.abs(off.state["I"]).max()
    peak_on = np.abs(on.state["I"]).max()
    assert peak_off >= 17.0                          # the paper's +-18 A
    assert peak_on <= 0.9 * peak_off
    assert rms_current(on, 5.0, 7.0) <= 0.8 * rms_current(off, 5.0, 7.0)
    effort_off, energy_off = bore_effort_and_energy(off, 5.0, 8.0)
    effort_on, energy_on = bore_effort_and_energy(on, 5.0, 8.0)
    assert effort_on <= 0.5 * effort_off
    assert energy_on <= 0.5 * energy_off


def test_a5_signature_of_the_filter(runs):
    off, on = runs["200"], runs["200f"]
    t0 = 5.0
    i_on = on.state["I"][on.t > t0]
    t_on = on.t[on.t > t0] - t0
    first = np.flatnonzero(np.abs(i_on).max(axis=1) > 0.1)[0]
    assert i_on[first, 0] > 0 and i_on[first, 1] > 0   # both first positive: forward first
    assert t_on[np.flatnonzero(i_on[:, 1] < -0.1)[0]] >= 0.3
    i_off = off.state["I"][off.t > t0]
    t_off = off.t[off.t > t0] - t0
    k = np.flatnonzero((i_off[:, 0] > 0) & (i_off[:, 1] < 0))[0]
    assert t_off[k] <= 0.020


def test_a5_at_150_kg_similar_ratios(runs):
    off, on = runs["150"], runs["150f"]
    assert np.abs(on.state["T"]).max() <= 0.85 * np.abs(off.state["T"]).max()
    assert bore_effort_and_energy(on, 5.0, 8.0)[0] <= 0.5 * bore_effort_and_energy(off, 5.0, 8.0)[0]


# ------------------------------------------------------------ A2: Fig. 7

def test_a2_reversal_flips_late_and_at_random(model):
    times, directions = [], []
    for seed in (1, 2, 3):
        r = run_mil(scenario("S_REV"), PlantParams(m=250, **model), "off", seed)
        flips = summary(r)["flip_times_s"]
        assert all(t is not None for t in flips.values())
        times.append(list(flips.values()))
        # the casters sit near 0 while the vehicle starts backward
        assert np.abs(r.state["phi"][window(r, 5.0, 6.0)]).max() < 0.1
        assert np.abs(np.abs(r.state["phi"][-1]) - math.pi).max() < 0.05
        directions.append(tuple(np.sign(r.state["phi"][np.searchsorted(r.t, min(flips.values()))
                                                      + 200])))
    times = np.array(times)
    assert times.min() >= 6.3                     # late: after -0.3 m/s is reached at 6 s
    assert np.ptp(times, axis=1).max() > 0.02     # not all at once
    assert len(set(directions)) > 1 or np.ptp(times[:, 0]) > 0.02   # differs between seeds


# ------------------------------------------------------------ A8: unit physics

def steady(model, v, w, seconds=10.0):
    params = PlantParams(m=200, mu_bore=0.0, sigma_rel=0.0, **model)
    r = run_mil(Profile("const", (Segment(0.0, 1e9, v, w, ramp=0.0),), seconds), params)
    return r, params


@pytest.mark.parametrize("v, w", [(0.0, -0.5), (0.0, 0.5), (0.3, 0.0)])
def test_a8_casters_settle_into_the_exact_steady_state(model, v, w):
    r, p = steady(model, v, w)
    for i in range(4):
        phi, w_c = caster_steady_state(v, w, p.caster_x[i], p.caster_y[i], p.r_c, p.trail)
        assert wrap_angle(r.state["phi"][-1, i] - phi) == pytest.approx(0.0, abs=1e-6)
        assert r.state["w_c"][-1, i] == pytest.approx(w_c, abs=1e-6)


def test_a8_arcs_settle_near_it(model):
    v, w = 0.3, -0.5
    r, p = steady(model, v, w)
    for i in range(4):
        phi, w_c = caster_steady_state(v, w, p.caster_x[i], p.caster_y[i], p.r_c, p.trail)
        assert abs(wrap_angle(r.state["phi"][-1, i] - phi)) <= 5e-3
        assert r.state["w_c"][-1, i] == pytest.approx(w_c, abs=0.02)


REFERENCE_FORCES = [
    (250, [0.0] * 4, [616.18, 616.18, 335.54, 335.54, 274.53, 274.53]),
    (250, [math.pi] * 4, [616.18, 616.18, 274.53, 274.53, 335.54, 335.54]),
    (250, CW_FINAL, [613.12, 613.13, 306.56, 306.56, 306.56, 306.56]),
    (150, [0.0] * 4, [369.71, 369.71, 201.32, 201.32, 164.72, 164.72]),
]


@pytest.mark.parametrize("mass, phi, forces", REFERENCE_FORCES)
def test_a8_normal_forces(model, mass, phi, forces):
    f = normal_forces(PlantParams(m=mass, **model), phi)
    assert f == pytest.approx(forces, abs=0.01)
    assert f.sum() == pytest.approx(mass * 9.81, abs=1e-9)


def test_a8_traction_limit_and_sliding(model):
    p = PlantParams(m=150, mu_A=0.05, mu_S=0.04, **model)
    r = run_mil(Profile("step", (Segment(0.0, 1e9, 0.3, 0.0, ramp=0.0),), 0.5), p)
    s = r.state
    f_long = np.abs(s["p"][:, [4, 6]]) / p.h
    assert np.all(f_long <= p.mu_A * s["F_N"][:, :2] + 1e-9)
    assert s["slip"].max() > p.v_slide_min
    assert s["sliding"].max() == 1


def test_a8_coasting_never_gains_energy(model):
    # with compliance the drive trains' twist energy counts too (mechanical_energy)
    plant = Plant(PlantParams(m=200, **model))
    plant.state.Vx = 0.3
    plant.state.Omega[:] = (3.0, 3.0)
    plant.state.Omega_m[:] = (3.0, 3.0)
    energy = [plant.mechanical_energy()]
    for _ in range(3000):
        plant.step_torque(0.0, 0.0)
        energy.append(plant.mechanical_energy())
    assert np.all(np.diff(energy) <= 1e-12)
    assert energy[-1] < energy[0]


@pytest.mark.parametrize("h", [0.0005, 0.002])
def test_a8_outcomes_do_not_depend_on_the_step(model, h):
    assert turn(model, 150, h=h).state["theta"][-1] == pytest.approx(-2.5, rel=0.05)
    assert abs(turn(model, 250, h=h).state["theta"][-1]) < 0.005
    assert abs(turn(model, 250, "reference", h=h).state["theta"][-1]) >= 0.9 * 2.5


# ------------------------------------------------------------ properties

@pytest.mark.parametrize("key", ["150", "250", "200f"])
def test_every_step_keeps_weight_and_bore_limits(runs, key):
    r = runs[key]
    s = r.state
    assert np.abs(s["F_N"].sum(axis=1) - r.params.m * r.params.g0).max() <= 1e-9
    limit = s["F_N"][:, 2:] * r.params.mu_bore * r.params.s_rep
    assert np.all(np.abs(s["T_bore"]) <= limit + 1e-9)


def test_the_static_threshold_hand_calculation(model):
    # §6: per-wheel torque to break away at phi = 0 is 40 T_max r_w / g; T_max per caster
    # at the mean caster load 0.5 m g / 4.
    p = PlantParams(**model)
    per_kg = 40 * 0.5 * 9.81 / 4 * p.mu_bore * p.s_rep * p.r_w / p.gauge
    assert 150 * per_kg == pytest.approx(5.41, abs=0.01)
    assert 250 * per_kg == pytest.approx(9.01, abs=0.01)
    assert 2 * (p.gauge / 2) * p.T_max / p.r_w / (40 * 0.5 * 9.81 / 4 * p.mu_bore * p.s_rep) \
        == pytest.approx(222, abs=1)


# ------------------------------------------------------------ A6, A7: the filter removes the randomness

def flips_with_directions(model, name, mass, filt, seed):
    r = run_mil(scenario(name), PlantParams(m=mass, **model), filt, seed)
    times = summary(r)["flip_times_s"]
    directions = []
    for i, t in enumerate(times.values()):
        k = np.searchsorted(r.t, t)
        directions.append(int(np.sign(r.state["phi"][k, i])))  # the side it swung through
    return np.array(list(times.values()), dtype=float), directions


@pytest.mark.parametrize("name, mass, command_start", [("S_REV", 250, 5.0), ("S_BF", 200, 5.0)])
def test_a6_a7_with_the_filter_the_flips_no_longer_depend_on_the_seed(model, name, mass,
                                                                      command_start):
    runs = [flips_with_directions(model, name, mass, "reference", seed) for seed in (1, 2, 3)]
    for times, directions in runs[1:]:
        assert np.abs(times - runs[0][0]).max() < 0.002
        assert directions == runs[0][1]
    assert runs[0][0].max() <= command_start + 1.3        # soon after the direction changes
    unfiltered = np.array([flips_with_directions(model, name, mass, "off", seed)[0]
                           for seed in (1, 2, 3)])
    assert unfiltered.min() > runs[0][0].max()              # without it they come later ...
    assert np.ptp(unfiltered, axis=0).max() > 0.05          # ... and at seed-dependent times


def test_a1_3_the_outcome_switches_between_about_210_and_240_kg(model):
    # §6: the static threshold is 222 kg; the prototype turned at 210 kg and locked at 240 kg.
    assert abs(turn(model, 210).state["theta"][-1]) >= 0.9 * 2.5
    assert abs(turn(model, 240).state["theta"][-1]) < 0.05
