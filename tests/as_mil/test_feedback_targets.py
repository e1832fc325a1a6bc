"""The targets of issue 10, model-in-the-loop on S_FIELD: the feedback filter
(PathFilter.fmu, estimator 1, config/feedback.yaml: one tuning for every
load) at 150, 200 and 250 kg, seeds 1-3, against the unfiltered run; the
paper's filter stays as the issue measured it."""
from __future__ import annotations

import functools

import pytest

from as_mil.case import TARGETS, Case, run_case, target_failures, target_measures

MASSES = (150.0, 200.0, 250.0)
SEEDS = (1, 2, 3)


@functools.cache
def measured(filter: str, mass: float, seed: int) -> dict:
    return run_case(Case("S_FIELD", mass, seed, filter))


@functools.cache
def figures(filter: str, mass: float, seed: int) -> dict:
    return target_measures(measured(filter, mass, seed), measured("off", mass, seed))


@pytest.mark.parametrize("mass", MASSES)
@pytest.mark.parametrize("seed", SEEDS)
def test_the_feedback_filter_holds_every_target(mass, seed):
    f = figures("feedback", mass, seed)
    assert target_failures(f) == []
    # each one, spelled out (TARGETS is what target_failures judges by)
    assert f["time_at_torque_limit_s"] == 0.0               # |T| < T_max at every sample
    assert measured("feedback", mass, seed)["peak_torque_Nm"] < 8.0
    assert f["turn_peak_ratio"] <= 0.80 and f["turn_rms_ratio"] <= 0.75
    assert f["reversal_peak_ratio"] <= 1.5 and f["reversal_over_turn_peak"] <= 1.0
    assert f["turn_yaw_fraction"] >= 0.95 and f["turn_centre_travel_m"] <= 0.15
    assert f["reversal_flip_s"] <= 1.5


def test_at_250_kg_the_turn_on_the_spot_completes_where_without_a_filter_it_locks():
    for seed in SEEDS:
        assert figures("feedback", 250.0, seed)["turn_yaw_fraction"] >= 0.95
        unfiltered = measured("off", 250.0, seed)
        assert abs(unfiltered["turn_cw_after_forward_yaw_fraction"]) < 0.01   # locked (A1.2)


def test_at_250_kg_every_caster_flips_the_same_way_for_seeds_1_to_5_within_1_5_s():
    ways = [figures("feedback", 250.0, seed)["reversal_flip_directions"] for seed in range(1, 6)]
    assert set(ways[0]) == {"backward_after_forward", "forward_after_backward"}
    assert all(w == ways[0] for w in ways)
    assert all(d in (1, -1) for dirs in ways[0].values() for d in dirs)
    # the front casters swing one way, the rear the other (a curvature seeds them)
    assert ways[0]["backward_after_forward"][:2] == [-1, -1]
    assert ways[0]["backward_after_forward"][2:] == [1, 1]
    assert max(figures("feedback", 250.0, s)["reversal_flip_s"] for s in range(1, 6)) <= 1.5
    # without a filter the flips come later and their ways depend on the seed (A2)
    free = [figures("off", 250.0, seed)["reversal_flip_directions"] for seed in range(1, 6)]
    assert any(w != free[0] for w in free)


def test_the_papers_filter_is_still_what_the_issue_measured_at_200_kg():
    # issue 10: 0.23 + 0.59 + 0.59 s at the torque limit, turn peak 0.82x,
    # reversal peak 2.4x the unfiltered run (an independent implementation agrees)
    f = figures("paper", 200.0, 1)
    assert f["time_at_torque_limit_s"] == pytest.approx(0.23 + 0.59 + 0.59, abs=0.05)
    assert f["turn_peak_ratio"] == pytest.approx(0.82, abs=0.01)
    assert f["reversal_peak_ratio"] == pytest.approx(2.4, abs=0.05)
    assert {key.split(":")[0] for key in target_failures(f)} >= {
        TARGETS["time_at_torque_limit_s"][2], TARGETS["reversal_peak_ratio"][2]}


def test_a_case_refuses_what_it_cannot_run_naming_it():
    from as_mil.errors import MilError
    from as_sim.errors import PlantParameterError
    with pytest.raises(MilError, match="unknown filter 'fmu'; use one of off, paper, feedback"):
        run_case(Case(filter="fmu"))
    with pytest.raises(MilError, match="seed -1 is invalid: it must be an integer >= 0"):
        run_case(Case(seed=-1))
    with pytest.raises(MilError, match="unknown scenario 'S_X'"):
        run_case(Case(scenario="S_X"))
    with pytest.raises(PlantParameterError, match="plant parameter m = 0"):
        run_case(Case(mass=0.0))
    with pytest.raises(MilError, match="filter off takes no filter parameters"):
        run_case(Case(filter="off", filter_params={"w_max": 2.0}))
    with pytest.raises(MilError, match="unknown Path Filter parameter 'w_maxx'; did you mean "
                                       "w_max"):
        run_case(Case(filter_params={"w_maxx": 2.0}))


def test_a_tuning_is_a_case_and_its_measures_are_json_ready():
    import json
    loose = run_case(Case("S_FIELD", 200.0, 1, "feedback", {"torque_share": 1.0}))
    assert loose["filter_params"] == {"torque_share": 1.0}
    json.dumps(loose)
    base = measured("off", 200.0, 1)
    # a budget of all of T_max: the turn starts harder than at the default 0.4
    assert target_measures(loose, base)["turn_peak_ratio"] > \
        figures("feedback", 200.0, 1)["turn_peak_ratio"]
    assert {"transfer_time_s", "segments", "turn_cw_after_forward_peak_current_A",
            "backward_after_forward_flip_directions"} <= set(loose)
