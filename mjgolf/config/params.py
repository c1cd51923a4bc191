"""The config's groups: frozen dataclasses with the ``paper`` preset's values as their defaults (each with its
source), and the `Config` that holds them."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class BallParams:
    radius: float = 0.06  # m, paper Sec. III-B
    mass: float = 0.002  # kg, authors' code
    tee_height: float = 0.35  # m, top of the tee above flat ground (authors' code)
    restitution: float = 0.98  # club-ball, authors' code


@dataclass(frozen=True)
class HoleParams:
    cup_radius: float = 0.14  # m, authors' code
    cup_depth: float = 0.20  # m below the funnel's bottom; not in the paper (our choice)
    funnel_top_radius: float = 0.70  # m, authors' code
    funnel_height: float = 0.60  # m, authors' code
    segments: int = 32  # convex wall pieces around the axis


@dataclass(frozen=True)
class TerrainParams:
    seed: int = 0
    restitution: float = 0.02  # terrain-ball, paper Sec. IV-A
    friction: float = 1.0  # terrain sliding friction, authors' code
    rolling_friction: float = 0.006  # m; rolling resistance mu_r / r = 0.1, like a slow green
    bump_std: float = 0.04  # m, standard deviation of the heights over the court
    bump_length: float = 1.2  # m, correlation length of the bumps
    flat_radius: float = 2.5  # m, flat (z = 0) disc around the tee where the robot stands
    blend: float = 1.5  # m, width of the ramp from the flat disc to the bumps
    hole_flat_radius: float = 0.9  # m, the green is level out to this radius around the hole
    x_range: tuple[float, float] = (-3.0, 13.0)  # m, extent of the height field
    y_range: tuple[float, float] = (-5.0, 5.0)
    resolution: float = 0.04  # m, height-field grid spacing


@dataclass(frozen=True)
class CourtParams:
    center: tuple[float, float] = (8.0, 0.0)  # m, paper Sec. IV-A: "approximately 8 m away"
    half_size: float = 1.5  # m, a 3 m x 3 m court


@dataclass(frozen=True)
class ShootParams:
    theta_max: float = 0.15 * math.pi / 2  # rad, 13.5 deg, paper Sec. IV-B
    n_steps: int = 300  # shooting steps N, authors' code
    delta_r: float = 0.02  # m, authors' code (the paper's text says 4 cm)
    delta_z: float = 0.001  # m, paper Sec. IV-B
    v_min: tuple[float, float, float] = (-20.0, -20.0, 0.0)  # m/s, bounds (1b)
    v_max: tuple[float, float, float] = (20.0, 20.0, 20.0)


@dataclass(frozen=True)
class SimParams:
    timestep: float = 0.0005  # s; see mjcf/scene.xml for why
    drag_alpha: float = 0.1  # 1/s, Stokes drag dv/dt = g - alpha v, paper Sec. IV-A
    gravity: float = 9.81  # m/s^2


LIMIT_MODES = ("paper", "datasheet", "golf")


@dataclass(frozen=True)
class RobotParams:
    """The robot's limits mode (issue 15).

    ``paper``: the paper's robot, club and strike (joints 6/7 velocity servos without torque limits, the
    ball on a post tee). ``datasheet``: the KUKA iiwa 14 R820 datasheet limits on every joint for the
    whole trial, a 45-inch driver, full collisions, the whole-arm swing of `mjgolf.robot.stroke`, and the ball
    on a ring tee (`mjgolf.robot.ringtee`) whose top is at `ring_height` instead of ``ball.tee_height``:
    a swing within the datasheet accelerates the head over about 0.25 m before the impact, from below
    the ball, which a ball 0.35 m above the ground does not leave room for (README, issue 15).
    """

    limits: str = "paper"  # one of LIMIT_MODES
    ring_height: float = 0.70  # m, top of the ring tee (the ball's lowest point) in the datasheet mode
    # m, the face's travel from the stand-off to the ball in the paper strike (mjgolf.prehit.backswing). 0.07 m
    # clears the post tee for the fly-in's 74 deg launches; a low launch meets the ball at its back, clear of
    # the tee, and a shorter backswing lets the slow head of a roll-in reach the ball inside the strike window
    backswing: float = 0.07
    # m, the golf mode's tee peg: the ball's lowest point above the turf (mjgolf.robot.pegtee). 45 mm: the
    # wedge's head then clears the turf by 15 mm through the ball (mjgolf.robot.impact)
    peg_height: float = 0.045
    # Hz, the drives' first-order low-pass on the measured joint velocity that the servos damp with, in the pre-hit,
    # the golf stroke and its practice (`mjgolf.world.apply.ServoNoise`); 0: none, the servos act on the raw
    # measured velocity (the presets' records). A study key (docs/golf.md, "Against mismatch")
    velocity_filter_hz: float = 0.0


DRAG_LAWS = ("stokes", "quadratic")
TURF_LAWS = ("single", "penner")
GROUND_LAWS = ("hfield", "analytic")
ROLLING_LAWS = ("body", "travel")


@dataclass(frozen=True)
class PhysicsParams:
    """The laws of the ball's air and turf. The defaults are the paper's: Stokes drag (``sim.drag_alpha``) and
    one spring-damper per ground contact calibrated to ``terrain.restitution``. ``regulation`` uses the golf
    laws of `mjgolf.scene.turf` and `mjgolf.scene.air` (docs/physics.md)."""

    drag: str = "stokes"  # one of DRAG_LAWS; "quadratic": a = -(rho A / 2m) C_d |v| v
    air_density: float = 1.204  # kg/m^3, dry air at 20 C and sea level (ISO 2533)
    # a dimpled ball below the drag crisis (Re < 3.9e4, 13.8 m/s for a 42.7 mm ball): 0.48-0.49 (Choi, Jeon &
    # Choi, Phys. Fluids 18 (2006) 041702, Fig. 1, after Bearman & Harvey, Aeronaut. Q. 27 (1976) 112)
    drag_coefficient: float = 0.49
    turf: str = "single"  # one of TURF_LAWS; "penner": the two-layer law of Penner's bounce e(v) (scene.turf)
    # one of GROUND_LAWS: what the ball rolls on, the height field's prisms or the terrain's own surface
    # (mjgolf.scene.ground: a plane tangent to it under the ball)
    ground: str = "hfield"
    # the club face's sliding friction on the ball; 0: the paper's frictionless face (condim 1), no spin. 0.4 is
    # above the (2/7) tan(loft) / (1 + e) a ball needs to leave a face lofted up to 60 deg rolling (Penner, Am. J.
    # Phys. 69 (2001) 563), which it then does with impratio 10 (docs/physics.md)
    face_friction: float = 0.0
    # MuJoCo's impratio (friction to normal impedance) for the whole scene; a face that must grip the ball within a
    # 6 ms impact needs 10 or more (docs/physics.md)
    impratio: float = 1.0
    # one of ROLLING_LAWS: the axes the turf's rolling resistance acts about (mjgolf.scene.turf). "body" (the
    # presets): the ball's body axes, in the air too, which is exact for a ball that does not spin. "travel": the
    # axes of the ball's travel over the green, only while it touches: the same on every line and for a spinning ball
    rolling_law: str = "body"


PRACTICE_LOOPS = ("broyden", "lsq")
MISMATCH_LEVELS = ("none", "mild", "realistic", "severe")  # mjgolf.world.perturbation.LEVELS
SHOTS = ("fly", "roll")
GREEN_METERS = ("stimpmeter", "pelzmeter")  # mjgolf.practice.meter.METERS


@dataclass(frozen=True)
class PlayParams:
    """How a preset plays, beyond its physics and its robot: what ``best`` and ``best+practice`` stand for, the
    legal limits of the balls a perturbed world draws, and the practice loop's settings.

    The practice weights are the launch tolerances of the hole's catch region along, across and up the shot
    (1 / (m/s)): the paper's funnel measures 0.18 / 0.09 / 0.76 m/s (docs/practice.md); the frames are the
    tracker's at 240 Hz (24: 0.1 s of flight, 7 mm/s a component)."""

    best: str = "forward+yaw+place"  # `--method best`: the best method without practice swings
    best_practice: str = "forward+yaw+place+practice"  # `--method best+practice`
    # a drawn ball keeps to the Rules of Golf (Equipment Rules, Part 4: mass <= 45.93 g, diameter >= 42.67 mm)
    ball_rules: bool = False
    practice_swings: int = 3  # at most
    practice_weight: tuple[float, float, float] = (1 / 0.18, 1 / 0.09, 1 / 0.76)
    practice_frames: int = 24
    # m, the ball tracker's white position noise per axis and frame (`mjgolf.practice.tracking`); a stadium's
    # multi-camera tracker is specified to a mean 3-D error under 5 mm (the ITF's test of electronic line
    # calling; Hawk-Eye advertises 3.6 mm), about 3 mm per axis
    tracker_sigma: float = 1e-3
    practice_loop: str = "broyden"  # one of PRACTICE_LOOPS (mjgolf.practice.loop / mjgolf.practice.fit)
    shot: str = "fly"  # one of SHOTS: "fly" into the hole (mjgolf.aim.shoot), "roll" in (mjgolf.aim.rollin)
    roll_elevation: float = 8.0  # deg above the horizontal, the roll-in shot's launch
    # deg, the elevations the roll-in planner tries next, in order, where no speed about its solution holes
    roll_retries: tuple[float, ...] = ()
    roll_past: float = 0.5  # m, where the roll-in shot's ball would stop beyond the cup's centre
    # the mismatch level of a run without --mismatch, one of MISMATCH_LEVELS
    mismatch: str = "none"
    # the oracle plans its exact launch in the trial's world (its green speed) instead of the model's
    oracle_world: bool = False
    # the whole-arm stroke's shot is chosen among the roll-in's elevations for its chance under the strike's scatter
    # (mjgolf.aim.rollin.RollInPlanner.choose) instead of the first that holes
    robust_choice: bool = False
    # the largest planned peak over the drives (mjgolf.robot.plancheck) a chosen shot's stroke may have: a candidate
    # whose stroke plans above it is refused (RollInPlanner.choose); 0 leaves the drives unchecked
    drive_margin: float = 0.0
    # the green-speed meter whose reading ``swing+read`` plans with, one of GREEN_METERS (mjgolf.practice.meter)
    green_meter: str = "pelzmeter"


# fields added after configs with caches existed: they leave the key while they have their defaults
_KEY_OPTIONAL = (
    ("robot", "peg_height"),
    ("play", "mismatch"),
    ("play", "oracle_world"),
    ("play", "robust_choice"),
    ("play", "tracker_sigma"),
    ("robot", "velocity_filter_hz"),
    ("physics", "rolling_law"),
    ("play", "drive_margin"),
    ("play", "green_meter"),
)


@dataclass(frozen=True)
class Config:
    name: str = "paper"
    ball: BallParams = field(default_factory=BallParams)
    hole: HoleParams = field(default_factory=HoleParams)
    terrain: TerrainParams = field(default_factory=TerrainParams)
    court: CourtParams = field(default_factory=CourtParams)
    shoot: ShootParams = field(default_factory=ShootParams)
    sim: SimParams = field(default_factory=SimParams)
    robot: RobotParams = field(default_factory=RobotParams)
    play: PlayParams = field(default_factory=PlayParams)
    physics: PhysicsParams = field(default_factory=PhysicsParams)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)

    def key(self) -> str:
        """A short stable hash of the whole config, for cache folders.

        The ``robot`` and ``play`` groups are left out while they have their defaults (the paper's), so the
        keys of configs from before the groups existed, and their caches, stay valid."""
        d = self.to_dict()
        for group, name in _KEY_OPTIONAL:
            if d[group][name] == dataclasses.asdict(type(getattr(self, group))())[name]:
                d[group].pop(name)
        if self.robot == RobotParams():
            d.pop("robot")
        if self.play == PlayParams():
            d.pop("play")
        if self.physics == PhysicsParams():
            d.pop("physics")
        return hashlib.sha256(json.dumps(d, indent=2, sort_keys=True).encode()).hexdigest()[:12]
