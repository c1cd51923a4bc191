import math

import pytest

from mjgolf.config import get_preset, override, parse_overrides, preset_names
from mjgolf.errors import ConfigError, MjgolfError


def test_paper_preset_matches_the_paper():
    cfg = get_preset("paper")
    assert cfg.ball.radius == 0.06 and cfg.ball.mass == 0.002 and cfg.ball.tee_height == 0.35
    assert cfg.ball.restitution == 0.98 and cfg.terrain.restitution == 0.02
    assert cfg.hole.cup_radius == 0.14 and cfg.hole.funnel_top_radius == 0.70 and cfg.hole.funnel_height == 0.60
    assert cfg.sim.drag_alpha == 0.1
    assert math.isclose(math.degrees(cfg.shoot.theta_max), 13.5)
    assert cfg.shoot.n_steps == 300 and cfg.shoot.delta_r == 0.02
    assert cfg.court.center == (8.0, 0.0) and cfg.court.half_size == 1.5


def test_regulation_preset():
    cfg = get_preset("regulation")
    assert cfg.ball.radius == pytest.approx(0.021335) and cfg.ball.mass == pytest.approx(0.04593)
    assert cfg.hole.cup_radius == pytest.approx(0.054) and cfg.hole.funnel_height == 0.0
    assert set(preset_names()) == {"paper", "regulation"}


def test_overrides_apply_and_coerce():
    cfg = get_preset("paper", parse_overrides(["ball.radius=0.05", "terrain.seed=3", "court.center=[7.5, 0.5]"]))
    assert cfg.ball.radius == 0.05 and cfg.terrain.seed == 3 and cfg.court.center == (7.5, 0.5)
    assert cfg.key() != get_preset("paper").key()
    assert override(cfg, {"ball.radius": 0.06}).ball.radius == 0.06


@pytest.mark.parametrize(
    "overrides, words",
    [
        ({"ball.radius": -0.01}, "ball.radius must be > 0"),
        ({"hole.cup_radius": 0.05}, "ball.radius must be < hole.cup_radius"),
        ({"sim.timestep": 0.01}, "sim.timestep must be <= 0.002"),
        ({"ball.nope": 1}, "fields of ball"),
        ({"nope": 1}, "GROUP.FIELD"),
        ({"terrain.seed": 1.5}, "integer"),
    ],
)
def test_bad_values_name_the_allowed_range(overrides, words):
    with pytest.raises(ConfigError, match=words.replace(".", r"\.").replace("(", r"\(")):
        get_preset("paper", overrides)


def test_unknown_preset_lists_the_valid_ones():
    with pytest.raises(MjgolfError, match="valid presets: paper, regulation"):
        get_preset("pga")


def test_override_syntax():
    with pytest.raises(ConfigError, match="GROUP.FIELD=VALUE"):
        parse_overrides(["ball.radius"])
