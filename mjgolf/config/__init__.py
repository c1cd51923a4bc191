"""Configuration presets and overrides.

A `Config` is a frozen tree of dataclasses. Two presets exist:

* ``paper``: the values of "Let the Golf Fly" and its authors' public code
  (ball radius 0.06 m and mass 2 g, Stokes drag alpha = 0.1 1/s, a 0.14 m cup under a
  0.70 m x 0.60 m funnel, theta_max = 0.15*pi/2, 300 shooting steps, delta_r = 2 cm).
* ``regulation``: a real golf ball (R&A / USGA: diameter >= 42.67 mm, mass <= 45.93 g)
  and a regulation cup (108 mm diameter, >= 101.6 mm deep) with no funnel.

Overrides use dotted keys, e.g. ``{"ball.radius": 0.05}`` from Python or ``--set ball.radius=0.05`` on the command line.

Every value that scales the work (grid cells, steps, pieces) or the geometry has an allowed range
(`BOUNDS`; the height field has at most `MAX_HFIELD_CELLS` cells), and `validate` refuses a config
outside them with a `ConfigError` naming the field, its value and the range.
"""

from mjgolf.config.bounds import BOUNDS, MAX_HFIELD_CELLS, SEED_RANGE, SPEED_LIMIT, Bound, hfield_shape, validate
from mjgolf.config.params import (
    DRAG_LAWS,
    GREEN_METERS,
    GROUND_LAWS,
    LIMIT_MODES,
    MISMATCH_LEVELS,
    PRACTICE_LOOPS,
    ROLLING_LAWS,
    SHOTS,
    TURF_LAWS,
    BallParams,
    Config,
    CourtParams,
    HoleParams,
    PhysicsParams,
    PlayParams,
    RobotParams,
    ShootParams,
    SimParams,
    TerrainParams,
)
from mjgolf.config.presets import get_preset, override, parse_overrides, preset_names

__all__ = [
    "BOUNDS",
    "DRAG_LAWS",
    "GROUND_LAWS",
    "ROLLING_LAWS",
    "LIMIT_MODES",
    "MISMATCH_LEVELS",
    "MAX_HFIELD_CELLS",
    "GREEN_METERS",
    "PRACTICE_LOOPS",
    "SEED_RANGE",
    "SHOTS",
    "SPEED_LIMIT",
    "TURF_LAWS",
    "BallParams",
    "Bound",
    "Config",
    "CourtParams",
    "HoleParams",
    "PhysicsParams",
    "PlayParams",
    "RobotParams",
    "ShootParams",
    "SimParams",
    "TerrainParams",
    "get_preset",
    "hfield_shape",
    "override",
    "parse_overrides",
    "preset_names",
    "validate",
]
