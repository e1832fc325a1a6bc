"""The calibration's core without ROS and without bag files: MiL-made truth
(milbags) as the measured runs a bag gives, the replay, the fit and what it
says the bags determine."""
from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
from milbags import TRUTH, drive, truth_bag, truth_params

from as_mil.errors import UsageError
from as_mil.fit import (
    FITTABLE,
    Fit,
    Parametrisation,
    Replayer,
    SerialPool,
    check_names,
    draw_spread,
    make_pool,
)
from as_mil.measured import Units, bag_mass, measured_run
from as_mil.replay import ArrivalSchedule, ModelSeries, ReplayInput, replay
from as_sim import PlantParams

START = PlantParams()


def fit_of(runs, names, pool=None):
    pool = pool or SerialPool()
    return Fit(runs, names, START, lambda subset, par, seed: Replayer(subset, par, pool,
                                                                        None, seed))


def test_a_replay_of_the_truth_plant_with_its_seed_is_the_bag_it_made():
    bag = truth_bag("S_TURN", 200.0, seed=3, filtered=True)
    run = measured_run(bag, START)
    model = replay(ReplayInput.of(run), truth_params(200.0), seed=3)
    used = run.used
    assert used.sum() > 1000
    np.testing.assert_allclose(model.current, run.current[used], rtol=0, atol=1e-9)
    np.testing.assert_allclose(model.speed, run.speed[used], rtol=0, atol=1e-9)
    # and the start plant is not it: the fit has something to do
    start = replay(ReplayInput.of(run), START.with_overrides(m=200.0), seed=3)
    assert np.abs(start.current - run.current[used]).max() > 1.0


def test_the_measured_run_is_the_analysis_segments_on_the_plant_clock():
    run = measured_run(truth_bag("S_FIELD", 250.0), START)
    assert run.mass == 250.0 and not run.filter
    assert [w[0] for w in run.windows] == ["forward", "turn_cw after forward",
                                           "forward after turn_cw", "backward after forward",
                                           "forward after backward"]
    # the plant's clock starts one report period before the first report
    assert run.t[0] == pytest.approx(0.01, abs=1e-9)
    # the first command above as_core.motion.STILL (0.01 m/s) on the 0.3 m/s per s ramp
    assert run.windows[0][1] == pytest.approx(0.04, abs=1e-9)
    assert run.left_out == []


def test_a_cut_run_leaves_out_the_segment_it_cuts_and_says_so():
    run = measured_run(truth_bag("S_FIELD", 200.0, duration=14.0), START)
    assert [w[0] for w in run.windows] == ["forward", "turn_cw after forward"]
    assert run.left_out and all("segment 2 (forward after turn_cw" in line
                                for line in run.left_out)
    assert any("still moving at its last message" in line for line in run.left_out)


def test_the_units_of_another_engine_driver_read_to_the_same_series():
    bag = truth_bag("S_REV", 200.0)
    rpm = measured_run(bag, START)
    engine = bag.topics["/engine_data"]
    gear = START.N_g
    for side in ("speed_left", "speed_right"):
        engine.fields[side] = engine.fields[side] * (2 * np.pi / 60) / gear
    for side in ("current_left", "current_right"):
        engine.fields[side] = engine.fields[side] * 1000.0
    wheel = measured_run(bag, START, units=Units("rad/s", "wheel", 0.001))
    np.testing.assert_allclose(wheel.speed, rpm.speed, rtol=1e-12)
    np.testing.assert_allclose(wheel.current, rpm.current, rtol=1e-12)


def test_the_mass_is_the_names_or_the_options_and_a_contradiction_is_refused():
    assert bag_mass(200.0, None, "x.bag") == 200.0
    assert bag_mass(None, 180.0, "x.bag") == 180.0
    assert bag_mass(200.0, 200.0, "x.bag") == 200.0
    with pytest.raises(UsageError, match="x.bag: its name says 200 kg, --mass says 250 kg"):
        bag_mass(200.0, 250.0, "x.bag")
    with pytest.raises(UsageError, match="x.bag: no mass"):
        bag_mass(None, None, "x.bag")


def test_a_parameter_name_that_does_not_exist_or_is_measured_is_refused():
    assert check_names(["K_p", "k_t"]) == ("K_p", "k_t")
    with pytest.raises(UsageError, match="did you mean mu_bore"):
        check_names(["mu_bor"])
    with pytest.raises(UsageError, match="--fit r_w: not one the calibration fits"):
        check_names(["r_w"])
    with pytest.raises(UsageError, match="given twice"):
        check_names(["K_p", "K_p"])


def test_one_drive_from_rest_determines_the_drive_and_not_the_casters_bore_friction():
    # the first forward segment alone: the casters trail as they start and
    # never swivel, so their bore friction leaves the engine data as it is
    truth = {name: TRUTH[name] for name in ("K_p", "k_t", "mu_bore")}
    run = measured_run(truth_bag("S_REV", 200.0, START.with_overrides(m=200.0, **truth), seed=4,
                                 duration=5.5), START)
    assert [w[0] for w in run.windows] == ["forward"]
    result = fit_of([run], ("K_p", "k_t", "mu_bore")).run()
    by = {p.name: p for p in result.parameters}
    for name in ("K_p", "k_t"):
        p = by[name]
        assert p.determined, p
        assert p.value == pytest.approx(truth[name], rel=0.05)
        assert p.low <= truth[name] <= p.high
    assert not by["mu_bore"].determined
    assert by["mu_bore"].value is None and by["mu_bore"].low is None
    assert "mu_bore" not in result.calibrated
    assert result.fitted_errors[run.name]["current_rms_error"] < \
        result.start_errors[run.name]["current_rms_error"] / 5


@pytest.mark.slow
@pytest.mark.timeout(900)  # a whole calibration and three predictions: its speed is the bench's
def test_three_field_bags_recover_the_truth_vehicle_and_predict_other_runs():
    """Issue 18's acceptance on MiL-made truth: S_FIELD at 200 kg without and
    with the paper's filter and at 250 kg, the truth moved 20-40 %."""
    bags = [truth_bag("S_FIELD", 200.0, seed=2), truth_bag("S_FIELD", 200.0, seed=3,
                                                          filtered=True),
            truth_bag("S_FIELD", 250.0, seed=4)]
    runs = [measured_run(b, START) for b in bags]
    pool = make_pool(2, None)
    try:
        result = fit_of(runs, FITTABLE, pool).run()
    finally:
        pool.close()
    truth = {**{n: getattr(START, n) for n in FITTABLE}, **TRUTH}
    determined = [p for p in result.parameters if p.determined]
    # the strong ones at least (J_w and b_w act little on these runs: their
    # intervals are near the +-5 % of a determined parameter, either side)
    assert {p.name for p in determined} >= {"mu_bore", "k_stic", "K_p", "K_i", "k_t"}
    for p in determined:
        assert p.value == pytest.approx(truth[p.name], rel=0.05, abs=0.01 if p.name == "I_0"
                                        else 0.0), p
        assert p.low <= truth[p.name] <= p.high, p
    calibrated = START.with_overrides(**result.calibrated)
    for name, mass, seed in (("S_REV", 200.0, 5), ("S_BF", 200.0, 6), ("S_FIELD", 150.0, 7)):
        run = measured_run(truth_bag(name, mass, seed=seed), START)
        errors = {}
        for label, params in (("calibrated", calibrated), ("truth", PlantParams(**{
                **dataclasses.asdict(START), **truth}))):
            model = replay(ReplayInput.of(run), params.with_overrides(m=mass), seed=1)
            errors[label] = np.sqrt(np.mean((model.current - run.current[run.used]) ** 2)) \
                / np.sqrt(np.mean(run.current[run.used] ** 2))
        # within 5 % of the RMS current, or where the noise alone makes more (the
        # truth plant itself with another seed), no worse than the truth plant
        assert errors["calibrated"] <= max(0.05, 1.1 * errors["truth"]), (name, errors)


@dataclasses.dataclass(frozen=True)
class LateSchedule(ArrivalSchedule):
    """Every command 20 ms later than it was stamped (another schedule)."""

    late: float = 0.02
    name: str = "late"

    def command(self, replay_input, params):
        t, v, w = replay_input.command
        return super().command(dataclasses.replace(replay_input, command=(t + self.late, v, w)),
                               params)


def test_the_schedule_is_the_replays_argument_and_part_of_its_cache_key(tmp_path):
    run = measured_run(truth_bag(drive(), 200.0, seed=3), START)
    inp = ReplayInput.of(run)
    params = START.with_overrides(m=200.0, sigma_rel=0.0)  # no noise: time-invariant
    now, late = replay(inp, params, 1), replay(inp, params, 1, LateSchedule())
    # the late schedule's motion starts 20 ms (two reports) later, the same otherwise
    assert not np.array_equal(now.speed, late.speed)
    np.testing.assert_allclose(late.speed[2:], now.speed[:-2], atol=1e-9)
    par = Parametrisation((), START)
    for schedule in (ArrivalSchedule(), LateSchedule()):
        Replayer([run], par, SerialPool(), str(tmp_path), 1, schedule).models([np.zeros(0)])
    assert len(os.listdir(tmp_path)) == 2


def test_the_floor_is_two_draws_apart_over_the_rms_measured_current():
    run = measured_run(truth_bag(drive(), 200.0, seed=3), START)
    n = int(run.used.sum())
    measured_rms = np.sqrt(np.mean(run.current[run.used] ** 2))
    speed = np.zeros((n, 2))
    a = ModelSeries(speed, np.full((n, 2), 2.0))
    b = ModelSeries(speed, np.full((n, 2), 2.0) + np.array([0.3, -0.3]))  # 0.3 A apart, each
    assert draw_spread(a, b, run) == pytest.approx(0.3 / measured_rms, rel=1e-12)
    assert draw_spread(a, a, run) == 0.0
    # two draws of one plant on a straight drive (trailing casters: the micro-slip barely acts)
    inp, params = ReplayInput.of(run), truth_params(200.0)
    spread = draw_spread(replay(inp, params, seed=1), replay(inp, params, seed=2), run)
    assert 0.0 < spread < 0.05
