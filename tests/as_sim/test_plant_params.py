"""PlantParams: every field's range, the combinations, and the C model's own
refusal of a centre of gravity the supports cannot carry."""
from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest

from as_sim import AsSimError, Plant, PlantError, PlantParameterError, PlantParams
from as_sim.params import plant_spec
from as_sim.plant import normal_forces


def bad_values(spec):
    """Values just outside each bound, NaN, and text."""
    out = [math.nan, "abc"]
    if spec.low is not None:
        out.append(spec.low if spec.low_open else spec.low - max(1e-6, abs(spec.low) * 0.01))
    if spec.high is not None:
        out.append(spec.high if spec.high_open else spec.high * 1.01 + 1e-6)
    return out


SCALARS = [f.name for f in fields(PlantParams) if not isinstance(f.default, tuple)]


@pytest.mark.parametrize("name", SCALARS)
def test_every_scalar_field_refuses_values_outside_its_range(name):
    spec = plant_spec(name)
    for value in bad_values(spec):
        with pytest.raises(PlantParameterError) as caught:
            PlantParams().with_overrides(**{name: value})
        message = str(caught.value)
        assert f"plant parameter {name} = " in message and "it must be" in message
        assert spec.allowed() in message


def test_the_defaults_are_valid_and_the_error_is_one_of_the_package():
    assert PlantParams().validate() == PlantParams()
    assert issubclass(PlantParameterError, AsSimError)
    assert issubclass(PlantParameterError, ValueError)


def test_examples_of_the_issue():
    with pytest.raises(PlantParameterError, match=r"m = -5 is invalid: it must be a number "
                                                  r"in \(0, 2000\] kg"):
        PlantParams(m=-5)
    with pytest.raises(PlantParameterError, match=r"m = 'abc'"):
        PlantParams().with_overrides(m="abc")
    with pytest.raises(PlantParameterError, match=r"mu_A = 2.5 .* in \[0, 2\]"):
        PlantParams(mu_A=2.5)
    with pytest.raises(PlantParameterError, match="pgs_sweeps = 30.5 .* an integer"):
        PlantParams(pgs_sweeps=30.5)     # not silently 30


def test_text_values_convert_as_the_cli_gives_them():
    p = PlantParams().with_overrides(m="150", pgs_sweeps="20", caster_x="0.5, 0.5, -0.5, -0.5")
    assert (p.m, p.pgs_sweeps, p.caster_x) == (150.0, 20, (0.5, 0.5, -0.5, -0.5))


def test_unknown_names_get_the_close_ones():
    with pytest.raises(PlantParameterError, match="unknown plant parameter 'mu_a'; did you mean "
                                                  r"mu_A\?$"):
        PlantParams().with_overrides(mu_a=0.5)


@pytest.mark.parametrize("value, words", [
    ((0.4, 0.4), "must be 4 numbers"),
    ((0.4, 0.4, -0.4, math.inf), "each value must be a number in"),
    ((0.4, 0.4, -0.4, 0.03), "RB swivel axis .* further than the trail 0.04"),
])
def test_caster_positions(value, words):
    with pytest.raises(PlantParameterError, match=words):
        PlantParams(caster_x=value)


def test_the_hysteresis_must_be_the_right_way_round():
    with pytest.raises(PlantParameterError, match="s_adh must not exceed s_slide"):
        PlantParams(s_adh=0.2)
    with pytest.raises(PlantParameterError, match="v_adh_min must not exceed v_slide_min"):
        PlantParams(v_adh_min=0.06)


# ------------------------------------------------------------ centre of gravity

@pytest.mark.parametrize("x_G, y_G", [(1.5, 0.0), (0.37, 0.0), (0.0, -0.22), (0.35, 0.215)])
def test_a_cog_outside_the_supports_minus_the_trail_is_refused(x_G, y_G):
    # casters at x = +-0.40, y = +-0.25 and trail 0.04: allowed |x| < 0.36, |y| < 0.21
    with pytest.raises(PlantParameterError) as caught:
        PlantParams(x_G=x_G, y_G=y_G)
    assert f"x_G = {x_G:g}, y_G = {y_G:g} m" in str(caught.value)
    assert "support polygon" in str(caught.value)


def test_the_message_gives_the_allowed_interval():
    with pytest.raises(PlantParameterError, match=r"x_G in \(-0.36, 0.36\) m at y_G = 0 m"):
        PlantParams(x_G=1.5)


def test_a_cog_inside_carries_on_every_support_at_any_caster_angle():
    p = PlantParams(x_G=0.35, y_G=0.2)
    for phi in ([0.0] * 4, [math.pi] * 4, [math.pi / 2] * 4, [-math.pi / 2] * 4):
        f = normal_forces(p, phi)
        assert np.all(f >= 0.0) and f.sum() == pytest.approx(p.m * p.g0)


def test_the_c_step_refuses_a_cog_the_supports_cannot_carry():
    # crafted past the Python check: the C structure itself gets x_G = 1.5
    plant = Plant(PlantParams(m=150))
    plant.step(0.1, 0.0)
    before = bytes(plant.state)
    plant._cparams.x_G = 1.5
    with pytest.raises(PlantError, match=r"x_G = 1.5, y_G = 0 m is outside the polygon of the "
                                         r"supports"):
        plant.step(0.1, 0.0)
    assert bytes(plant.state) == before            # refused before any state changed
    with pytest.raises(PlantError, match="x_G = 1.5"):
        plant.normal_forces_now()
    assert np.all(np.isnan(plant.state.F_N))       # no number that looks valid


def test_the_c_step_refuses_non_finite_torques():
    plant = Plant(PlantParams(m=150))
    with pytest.raises(PlantError, match="non-finite torques"):
        plant.step_torque(math.nan, 0.0)
    with pytest.raises(PlantError, match="non-finite command"):
        plant.step(math.inf, 0.0)
