r"""The robot modes, registered in one place: what each one puts into the scene and what it runs.

A mode is one frozen `RobotMode` value, chosen by the config key ``robot.limits``; adding one means
one entry in `MODES` (and, where it needs them, its scene edits in a module of its own). Nothing
outside this registry asks which mode a config is in: the scene build (`mjgolf.scene.build`), the world's
perturbation (`mjgolf.world.perturbation`), the method registry (`mjgolf.methods`), ``mjgolf collect`` and
``mjgolf eval`` read the mode's fields.

``paper``: the paper's robot, club and strike (joints 6 and 7 as velocity servos without torque limits, the
ball on a post tee ``ball.tee_height`` high). ``datasheet``: the KUKA iiwa 14 R820 datasheet limits on every
joint for the whole trial (``mjcf/iiwa14_datasheet.xml``), a 45-inch driver (``mjcf/club_driver.xml``),
full collisions, the whole-arm swing of `mjgolf.robot.stroke`, and the ball on the ring tee of
`mjgolf.robot.ringtee` (top at ``robot.ring_height``). ``golf``: the same iiwa with its drives (reflected rotor
inertia, measured accelerations, a torque-speed curve; `mjgolf.robot.golf`), a sand wedge
(``mjcf/club_wedge.xml``), a golfer's level stroke (`mjgolf.robot.impact`) and the ball on a tee peg
(`mjgolf.robot.pegtee`, top at ``robot.peg_height``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import mujoco
import numpy as np

from mjgolf.config import LIMIT_MODES, Config
from mjgolf.errors import ConfigError
from mjgolf.robot import golf, limits
from mjgolf.robot.impact import IMPACT_LAWS, ImpactLaw
from mjgolf.robot.pegtee import add_peg_tee
from mjgolf.robot.posttee import add_post_tee
from mjgolf.robot.ringtee import add_ring_tee

__all__ = ["MODES", "RobotMode", "mode_names", "robot_mode"]


def _nothing(spec: mujoco.MjSpec) -> None:
    del spec


def _datasheet_robot(spec: mujoco.MjSpec) -> None:
    limits.attach_real_club(spec)
    limits.apply_datasheet(spec)


@dataclass(frozen=True)
class RobotMode:
    """One robot mode: its scene edits, its home, its tee and the methods it runs."""

    name: str
    summary: str
    club_file: str  # the MJCF file (in mjcf/) of the club the scene holds (the world's head-mass edit reads it)
    home_arm: tuple[float, ...]  # rad, joint1..7 of the `home` key
    home_base: tuple[float, float]  # m, base_x and base_y of the `home` key
    tee_key: str  # the config key of the tee's top (the ball's lowest point); a drawn tee-height deviation moves it
    add_tee: Callable[[mujoco.MjSpec, Config, np.ndarray], None]  # adds the tee under a ball centred at the point
    edit_robot: Callable[[mujoco.MjSpec], None]  # after the golfer is composed: club and limits
    finish: Callable[[mujoco.MjSpec], None]  # last: the collision bits of every geom
    strike_ground: bool  # the strike scene keeps a ground plane the robot must not touch
    limited: bool  # the datasheet limits are in the model (the whole-arm stroke needs them)
    default_methods: tuple[str, ...]  # the methods of a run without --method
    aliases: Mapping[str, str] = field(default_factory=dict)  # the mode's own aliases, before the preset's
    world_sets: bool = True  # --world-set runs in this mode
    strike_dataset: str | None = None  # why `mjgolf collect` has no two-joint strike dataset here (None: it has)
    impact: ImpactLaw = IMPACT_LAWS["square"]  # the whole-arm stroke's impact law (`mjgolf.robot.impact`)
    drives: bool = False  # the limit monitor also watches the applied torque's curve and the base's acceleration

    def tee_top(self, cfg: Config) -> float:
        """Height of the ball's lowest point on this mode's tee."""
        group, key = self.tee_key.split(".")
        return float(getattr(getattr(cfg, group), key))


# the paper robot's home: behind and left of the tee (also the `home` key of mjcf/iiwa14.xml)
HOME_ARM = (0.6, -0.3, 0.6, 1.2, -0.2, -1.3, -1.0)  # rad
HOME_BASE = (-0.7, -0.7)  # m
# the datasheet mode's home (45-inch driver): the base right of the tee, the arm upright, the club up
DATASHEET_HOME_ARM = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # rad
DATASHEET_HOME_BASE = (-0.8, -1.4)  # m

MODES: Mapping[str, RobotMode] = MappingProxyType(
    {
        "paper": RobotMode(
            name="paper",
            summary="the paper's strike on joints 6 and 7, no torque limits, the ball on a post tee",
            club_file="club.xml",
            home_arm=HOME_ARM,
            home_base=HOME_BASE,
            tee_key="ball.tee_height",
            add_tee=add_post_tee,
            edit_robot=_nothing,
            finish=_nothing,
            strike_ground=False,
            limited=False,
            default_methods=("oracle", "ransac", "mlp", "ransac+yaw", "best"),
        ),
        "datasheet": RobotMode(
            name="datasheet",
            summary="the iiwa 14's datasheet limits, a driver, full collisions, a whole-arm swing, a ring tee",
            club_file="club_driver.xml",
            home_arm=DATASHEET_HOME_ARM,
            home_base=DATASHEET_HOME_BASE,
            tee_key="robot.ring_height",
            add_tee=add_ring_tee,
            edit_robot=_datasheet_robot,
            finish=limits.apply_full_collisions,
            strike_ground=True,
            limited=True,
            default_methods=("oracle", "swing-nominal", "best"),
            # the paper's strikes break the datasheet 21-fold (experiments/datasheet/paper_strike.py)
            aliases={"best": "swing"},
            world_sets=False,
            strike_dataset=(
                "robot.limits=datasheet has no two-joint strike dataset; its swing model (mjgolf.sysid.swingfit) "
                "is collected and fitted by mjgolf eval"
            ),
        ),
        "golf": RobotMode(
            name="golf",
            summary="the iiwa 14 within its datasheet and drives, a sand wedge, full collisions, a golfer's level "
            "stroke, the ball on a tee peg",
            club_file="club_wedge.xml",
            home_arm=DATASHEET_HOME_ARM,
            home_base=DATASHEET_HOME_BASE,
            tee_key="robot.peg_height",
            add_tee=add_peg_tee,
            edit_robot=golf.edit_robot,
            finish=golf.finish,
            strike_ground=True,
            limited=True,
            default_methods=("oracle", "best", "best+practice"),
            # best: no practice shot; the green read by a meter, the drives by a ball-less rehearsal (docs/golf.md)
            aliases={"best": "swing+read+rehearse", "best+practice": "swing+practice"},
            world_sets=False,
            strike_dataset=(
                "robot.limits=golf has no two-joint strike dataset; its swing model (mjgolf.sysid.swingfit) "
                "is collected and fitted by mjgolf eval"
            ),
            impact=IMPACT_LAWS["level"],
            drives=True,
        ),
    }
)
assert tuple(MODES) == LIMIT_MODES  # the config's list of valid values is this registry's


def mode_names() -> list[str]:
    return list(MODES)


def robot_mode(cfg: Config) -> RobotMode:
    """The robot mode of `cfg` (``robot.limits``); `ConfigError` listing the modes for an unknown one."""
    mode = MODES.get(cfg.robot.limits)
    if mode is None:
        raise ConfigError(f"robot.limits must be one of {', '.join(MODES)}, got {cfg.robot.limits!r}")
    return mode
