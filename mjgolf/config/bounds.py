"""The allowed range of every value that scales the work or the geometry (`BOUNDS`), and `validate`, which
refuses a config outside them with a `ConfigError` naming the field, its value and the range."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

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
    Config,
    CourtParams,
    RobotParams,
    TerrainParams,
)
from mjgolf.errors import ConfigError

MAX_HFIELD_CELLS = 1_000_000  # height-field samples: the bump field is evaluated as (cells x 96) float64 arrays
SEED_RANGE = (0, 2**32)  # numpy seeds, [lo, hi)


@dataclass(frozen=True)
class Bound:
    """An allowed interval; `open_lo` / `open_hi` exclude the end."""

    lo: float
    hi: float
    unit: str = ""
    open_lo: bool = False
    open_hi: bool = False

    def contains(self, v: float) -> bool:
        above = v > self.lo if self.open_lo else v >= self.lo
        below = v < self.hi if self.open_hi else v <= self.hi
        return bool(above and below)

    def __str__(self) -> str:
        text = f"{'(' if self.open_lo else '['}{self.lo:g}, {self.hi:g}{')' if self.open_hi else ']'}"
        return f"{text} {self.unit}".rstrip()


# the ranges (see the module docstring) are wide around both presets; they keep a trial's memory and time bounded
BOUNDS: dict[str, Bound] = {
    # a ball lighter or smaller than this has an inertia MuJoCo refuses (mjMINVAL) or no sensible shot
    "ball.radius": Bound(0.005, 0.2, "m"),
    "ball.mass": Bound(1e-4, 1.0, "kg"),
    "ball.tee_height": Bound(0.0, 2.0, "m", open_lo=True),
    "ball.restitution": Bound(0.0, 1.0),
    "hole.cup_radius": Bound(0.0, 1.0, "m", open_lo=True),
    "hole.cup_depth": Bound(0.0, 2.0, "m", open_lo=True),
    "hole.funnel_top_radius": Bound(0.0, 3.0, "m", open_lo=True),
    "hole.funnel_height": Bound(0.0, 2.0, "m"),
    "hole.segments": Bound(8, 256),
    "terrain.seed": Bound(*SEED_RANGE, open_hi=True),
    "terrain.restitution": Bound(0.0, 1.0),
    "terrain.friction": Bound(0.0, 10.0),
    "terrain.rolling_friction": Bound(0.0, 1.0, "m"),
    "terrain.bump_std": Bound(0.0, 1.0, "m"),
    "terrain.bump_length": Bound(0.1, 100.0, "m"),
    "terrain.flat_radius": Bound(0.0, 10.0, "m"),
    "terrain.blend": Bound(0.0, 10.0, "m", open_lo=True),
    "terrain.hole_flat_radius": Bound(0.0, 10.0, "m", open_lo=True),
    "terrain.resolution": Bound(0.005, 0.5, "m"),
    "court.half_size": Bound(0.5, 10.0, "m"),
    "shoot.theta_max": Bound(0.0, math.pi / 2, "rad", open_lo=True, open_hi=True),
    "shoot.n_steps": Bound(2, 2000),
    "shoot.delta_r": Bound(0.0, 1.0, "m", open_lo=True),
    "shoot.delta_z": Bound(0.0, 1.0, "m", open_lo=True),
    "sim.timestep": Bound(1e-5, 0.002, "s"),
    "sim.drag_alpha": Bound(0.0, 10.0, "1/s"),
    "sim.gravity": Bound(1.0, 100.0, "m/s^2"),  # below 1 m/s^2 a shot flies for minutes to hours
    "robot.ring_height": Bound(0.1, 1.5, "m"),
    "physics.air_density": Bound(0.0, 10.0, "kg/m^3"),
    "physics.drag_coefficient": Bound(0.0, 2.0),
    "play.practice_swings": Bound(1, 20),
    "play.roll_elevation": Bound(-10.0, 60.0, "deg"),
    "play.roll_past": Bound(0.0, 3.0, "m"),
    "robot.backswing": Bound(0.005, 0.25, "m"),
    "robot.peg_height": Bound(0.005, 0.06, "m"),
    "physics.face_friction": Bound(0.0, 2.0),
    "physics.impratio": Bound(1.0, 100.0),
    "play.practice_frames": Bound(4, 2400),
    "play.tracker_sigma": Bound(0.0, 0.05, "m"),
    "play.drive_margin": Bound(0.0, 2.0),
    "robot.velocity_filter_hz": Bound(0.0, 1000.0, "Hz"),
}
SPEED_LIMIT = 100.0  # m/s, largest |shoot.v_min| and |shoot.v_max| component


def _field(cfg: Config, key: str) -> Any:
    group, name = key.split(".")
    return getattr(getattr(cfg, group), name)


def hfield_shape(t: TerrainParams) -> tuple[int, int]:
    """(rows along y, columns along x) of the height-field grid, as `mjgolf.scene.terrain` builds it."""
    (x0, x1), (y0, y1) = t.x_range, t.y_range
    return int(round((y1 - y0) / t.resolution)) + 1, int(round((x1 - x0) / t.resolution)) + 1


def validate(cfg: Config) -> None:
    """Raise `ConfigError` naming the parameter, its value and its allowed range."""
    for key, bound in BOUNDS.items():
        v = _field(cfg, key)
        if not (math.isfinite(v) and bound.contains(v)):
            raise ConfigError(f"{key} must lie in {bound}, got {v!r}")
    if cfg.robot.limits not in LIMIT_MODES:
        raise ConfigError(f"robot.limits must be one of {', '.join(LIMIT_MODES)}, got {cfg.robot.limits!r}")
    for key, value, laws in (
        ("physics.drag", cfg.physics.drag, DRAG_LAWS),
        ("physics.turf", cfg.physics.turf, TURF_LAWS),
        ("physics.ground", cfg.physics.ground, GROUND_LAWS),
        ("physics.rolling_law", cfg.physics.rolling_law, ROLLING_LAWS),
    ):
        if value not in laws:
            raise ConfigError(f"{key} must be one of {', '.join(laws)}, got {value!r}")
    if cfg.play.mismatch not in MISMATCH_LEVELS:
        raise ConfigError(f"play.mismatch must be one of {', '.join(MISMATCH_LEVELS)}, got {cfg.play.mismatch!r}")
    if cfg.play.shot not in SHOTS:
        raise ConfigError(f"play.shot must be one of {', '.join(SHOTS)}, got {cfg.play.shot!r}")
    if cfg.play.green_meter not in GREEN_METERS:
        raise ConfigError(f"play.green_meter must be one of {', '.join(GREEN_METERS)}, got {cfg.play.green_meter!r}")
    if cfg.play.practice_loop not in PRACTICE_LOOPS:
        loops = ", ".join(PRACTICE_LOOPS)
        raise ConfigError(f"play.practice_loop must be one of {loops}, got {cfg.play.practice_loop!r}")
    if not all(math.isfinite(w) and w > 0 for w in cfg.play.practice_weight):
        got = list(cfg.play.practice_weight)
        raise ConfigError(f"play.practice_weight must be three positive numbers, got {got}")
    lo, hi = BOUNDS["play.roll_elevation"].lo, BOUNDS["play.roll_elevation"].hi
    if not all(isinstance(e, (int, float)) and lo <= e <= hi for e in cfg.play.roll_retries):
        got = list(cfg.play.roll_retries)
        raise ConfigError(f"play.roll_retries must be elevations in [{lo:g}, {hi:g}] deg, got {got}")
    if cfg.robot.limits != "datasheet" and cfg.robot.ring_height != RobotParams.ring_height:
        raise ConfigError(
            f"robot.ring_height is the ring tee's height, used with robot.limits=datasheet only; with robot.limits="
            f"{cfg.robot.limits} the tee is ball.tee_height (got robot.ring_height={cfg.robot.ring_height:g})"
        )
    if cfg.robot.limits != "golf" and cfg.robot.peg_height != RobotParams.peg_height:
        raise ConfigError(
            f"robot.peg_height is the tee peg's height, used with robot.limits=golf only; with robot.limits="
            f"{cfg.robot.limits} it has no effect (got robot.peg_height={cfg.robot.peg_height:g})"
        )
    b, h, t, c, s = cfg.ball, cfg.hole, cfg.terrain, cfg.court, cfg.shoot
    if b.radius >= h.cup_radius:
        raise ConfigError(f"ball.radius must be < hole.cup_radius ({h.cup_radius:g} m), got {b.radius:g}")
    if h.funnel_top_radius < h.cup_radius:
        raise ConfigError(
            f"hole.funnel_top_radius must be >= hole.cup_radius ({h.cup_radius:g} m), got {h.funnel_top_radius:g}"
        )
    if h.cup_depth < 2 * b.radius:
        raise ConfigError(f"hole.cup_depth must be >= the ball diameter ({2 * b.radius:g} m), got {h.cup_depth:g}")
    if t.hole_flat_radius < h.funnel_top_radius:
        raise ConfigError(
            f"terrain.hole_flat_radius must be >= hole.funnel_top_radius ({h.funnel_top_radius:g} m), "
            f"got {t.hole_flat_radius:g}"
        )
    for lo, hi in zip(s.v_min, s.v_max, strict=True):
        if not (math.isfinite(lo) and math.isfinite(hi) and -SPEED_LIMIT <= lo < hi <= SPEED_LIMIT):
            raise ConfigError(
                f"shoot.v_min {list(s.v_min)} and shoot.v_max {list(s.v_max)} must satisfy "
                f"-{SPEED_LIMIT:g} <= v_min < v_max <= {SPEED_LIMIT:g} m/s in every component"
            )
    _validate_extent(t, c, h.funnel_top_radius)


def _validate_extent(t: TerrainParams, c: CourtParams, funnel_top_radius: float) -> None:
    (x0, x1), (y0, y1) = t.x_range, t.y_range
    if not all(math.isfinite(v) for v in (x0, x1, y0, y1, *c.center)):
        raise ConfigError(f"terrain.x_range, terrain.y_range and court.center must be finite, got {x0, x1, y0, y1}")
    if not (x0 < x1 and y0 < y1):
        raise ConfigError(f"terrain.x_range and y_range must be increasing, got {t.x_range} and {t.y_range}")
    rows, cols = hfield_shape(t)
    if rows * cols > MAX_HFIELD_CELLS:
        finest = math.sqrt((x1 - x0) * (y1 - y0) / MAX_HFIELD_CELLS)
        raise ConfigError(
            f"terrain.resolution {t.resolution:g} m gives a {cols} x {rows} height field, more than "
            f"{MAX_HFIELD_CELLS:,} cells; for this extent it must be >= {finest:.3g} m"
        )
    cx, cy = c.center
    r = c.half_size + funnel_top_radius + 1.0
    need_x = (min(-1.0, cx - r), cx + r)
    need_y = (-r - abs(cy), r + abs(cy))
    if not (x0 < need_x[0] and x1 > need_x[1] and y0 < need_y[0] and y1 > need_y[1]):
        raise ConfigError(
            f"terrain.x_range {t.x_range} and y_range {t.y_range} must cover the tee and the court "
            f"(court.center {c.center}, court.half_size {c.half_size:g} m) with the funnel and a 1 m margin: "
            f"x beyond ({need_x[0]:g}, {need_x[1]:g}), y beyond ({need_y[0]:g}, {need_y[1]:g})"
        )
