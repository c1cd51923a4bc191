"""The presets and the dotted-key overrides of a config (``--set GROUP.FIELD=VALUE``)."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from typing import Any

from mjgolf.config.bounds import validate
from mjgolf.config.params import (
    BallParams,
    Config,
    HoleParams,
    PhysicsParams,
    PlayParams,
    RobotParams,
    ShootParams,
    SimParams,
    TerrainParams,
)
from mjgolf.errors import ConfigError


def _paper() -> Config:
    return Config()


def _regulation() -> Config:
    return Config(
        name="regulation",
        # club-ball restitution 0.834: Penner's e = 0.86 - 0.0029 v at 9 m/s ("The physics of golf: the optimum
        # loft of a driver", Am. J. Phys. 69 (2001) 563, eq. 5); within 0.018 of it over 3-15 m/s (docs/physics.md)
        ball=BallParams(radius=0.021335, mass=0.04593, restitution=0.834),
        hole=HoleParams(cup_radius=0.054, cup_depth=0.1016, funnel_top_radius=0.054, funnel_height=0.0),
        # a green of stimpmeter 10 ft (USGA: > 9.5 ft fast, 8.5-9.5 medium). Turf: sliding friction 0.4 (Penner,
        # "The run of a golf ball", Can. J. Phys. 80 (2002) 931); rolling resistance mu_r = 0.00167 m, the
        # Stimpmeter's 10 ft: (5/7) (mu_r / r) g = 1.83^2 / (2 x 3.048) m/s^2
        terrain=TerrainParams(friction=0.4, rolling_friction=0.00167),
        sim=SimParams(drag_alpha=0.0),  # the air is the quadratic law of `physics`
        # the face is frictionless: with friction the ball flies spinning, and the rolling resistance's per-axis torque
        # then depends on the ball's orientation (docs/physics.md, "Spin")
        physics=PhysicsParams(drag="quadratic", turf="penner", ground="analytic"),
        # aim at the cup centre: the paper's 2 cm landing box lets the minimum-time shot land at the box corner
        # nearest the tee, (-2, +-2) cm from the centre, 2.8 cm of this cup's 3.3 cm margin (cup radius minus ball
        # radius); such landings clip the near lip and bounce out (docs/regulation.md, section 2)
        shoot=ShootParams(delta_r=0.002),
        # best: the court-band local model; the paper's forward+yaw cannot follow the heavier ball's strike
        # response (docs/regulation.md). Practice: the cup's measured catch region (docs/regulation.md, section 2:
        # 0.022 / 0.020 / 0.094 m/s); 0.25 s of tracking, about 3 m of the flight (1.8 mm/s; the longer window's
        # bias from the world's drag, 5 % at `realistic`, is about 2 mm/s horizontally and 7 mm/s vertically);
        # five swings (mjgolf.methods.practice)
        play=PlayParams(
            best="local+yaw",
            best_practice="local+yaw+practice",
            ball_rules=True,
            practice_swings=5,
            practice_weight=(1 / 0.022, 1 / 0.020, 1 / 0.094),
            practice_frames=60,
            practice_loop="lsq",
            # the turf bounces a fly-in shot out of the cup (docs/physics.md): roll it in (mjgolf.aim.rollin)
            shot="roll",
            # where no speed about the 8 deg solution holes (the ball trapped or turned by the bumps), another
            # elevation lands elsewhere and takes another line over them
            roll_retries=(12.0, 4.0, 16.0),
        ),
        # the roll-in's 4-5 m/s launch needs a head of about 2.5 m/s, which from the fly-in's 7 cm stand-off
        # reaches the ball after the 33 ms strike window; from 3 cm it meets the ball in about 15 ms. The low
        # launch meets the ball at its back, 10 mm clear of the post tee's top (mjgolf.prehit)
        robot=RobotParams(backswing=0.03),
    )


def _golf() -> Config:
    reg = _regulation()
    return dataclasses.replace(
        reg,
        name="golf",
        # the iiwa 14 within its datasheet and drives, a sand wedge, the ball on a tee peg (mjgolf.robot.golf)
        robot=RobotParams(limits="golf"),
        play=dataclasses.replace(
            reg.play,
            # a wedge's chip: launched at its dynamic loft, 56 deg less a forward shaft lean of 16 deg, it lands
            # on the level ground near the tee and runs to the hole (mjgolf.aim.rollin). A higher launch needs a
            # faster head than the arm gives level (mjgolf.robot.impact)
            roll_elevation=40.0,
            roll_retries=(44.0, 38.0),
            practice_swings=3,
            # the real game is played in a world apart from the model; the oracle's exact launch is the world's
            mismatch="realistic",
            oracle_world=True,
            # the chip's elevation is chosen for its chance under the strike's measured scatter
            robust_choice=True,
            # among the candidates whose stroke plans within 0.95 of the drives (mjgolf.robot.plancheck): the plan
            # reads the applied torque 0.04 below the played one in the median, 0.14 at most (docs/golf.md)
            drive_margin=0.95,
        ),
    )


_PRESETS = {"paper": _paper, "regulation": _regulation, "golf": _golf}


def preset_names() -> list[str]:
    return sorted(_PRESETS)


def get_preset(name: str, overrides: Mapping[str, Any] | None = None) -> Config:
    """Return preset `name` with dotted-key `overrides` applied, validated."""
    if name not in _PRESETS:
        raise ConfigError(f"unknown preset {name!r}; valid presets: {', '.join(preset_names())}")
    cfg = _PRESETS[name]()
    if overrides:
        cfg = override(cfg, overrides)
    validate(cfg)
    return cfg


def _coerce(value: Any, current: Any, key: str, any_length: bool = False) -> Any:
    """`value` (a JSON string or a Python value) as the type of `current`; `any_length`: a tuple of numbers of any
    length (``tuple[float, ...]``), given as a JSON list or as comma-separated numbers."""
    if isinstance(value, str):
        try:
            value = json.loads(value)
        except json.JSONDecodeError:
            pass
    if any_length:
        items = [v for v in value.split(",") if v.strip()] if isinstance(value, str) else value
        items = [items] if isinstance(items, (int, float)) else items
        if not isinstance(items, (list, tuple)):
            raise ConfigError(f"{key} must be a list of numbers, got {value!r}")
        return tuple(_coerce(v, 0.0, key) for v in items)
    if isinstance(current, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{key} must be true or false, got {value!r}")
        return value
    if isinstance(current, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key} must be an integer, got {value!r}")
        return value
    if isinstance(current, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key} must be a number, got {value!r}")
        return float(value)
    if isinstance(current, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(current):
            raise ConfigError(f"{key} must be a list of {len(current)} numbers, got {value!r}")
        return tuple(_coerce(v, c, key) for v, c in zip(value, current, strict=True))
    if isinstance(current, str):
        return str(value)
    raise ConfigError(f"{key} cannot be overridden")


def override(cfg: Config, overrides: Mapping[str, Any]) -> Config:
    """Return a copy of `cfg` with dotted keys replaced, e.g. ``{"ball.radius": 0.05}``."""
    for key, value in overrides.items():
        parts = key.split(".")
        groups = [f.name for f in dataclasses.fields(cfg) if dataclasses.is_dataclass(getattr(cfg, f.name))]
        if len(parts) != 2 or parts[0] not in groups:
            raise ConfigError(f"unknown config key {key!r}; keys look like GROUP.FIELD with GROUP in {groups}")
        group = getattr(cfg, parts[0])
        fields = {f.name: f for f in dataclasses.fields(group)}
        if parts[1] not in fields:
            raise ConfigError(f"unknown config key {key!r}; fields of {parts[0]}: {', '.join(fields)}")
        new_value = _coerce(value, getattr(group, parts[1]), key, "..." in str(fields[parts[1]].type))
        cfg = dataclasses.replace(cfg, **{parts[0]: dataclasses.replace(group, **{parts[1]: new_value})})
    return cfg


def parse_overrides(items: list[str] | None) -> dict[str, str]:
    """Parse ``KEY=VALUE`` strings from the command line."""
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise ConfigError(f"override {item!r} must look like GROUP.FIELD=VALUE")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip()
    return out
