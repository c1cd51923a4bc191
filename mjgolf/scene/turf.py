r"""The golf turf of the ``physics.turf = "penner"`` law: a ball that bounces, slides and rolls like a real one.

**Bounce.** Penner's fit to Haake's measurements on a green gives the normal restitution of a vertical drop
as a function of the impact speed v (m/s), :math:`e(v) = 0.510 - 0.0375 v + 0.000903 v^2` (A. R. Penner,
"The run of a golf ball", Can. J. Phys. 80 (2002) 931): 0.47 at 1 m/s, 0.35 at 5, 0.19 at 12. A single
MuJoCo spring-damper gives one restitution at every speed: along the contact the damping is :math:`d b` and
the stiffness :math:`d^2 k` for any impedance d(r), so their ratio never changes. The turf is therefore two
layers on the ball. The ball's own geom meets the ground through a lightly damped spring (`OUTER`, e about
0.445), the only contact while the ball sinks less than `CORE_DEPTH` (impacts below about 2.5 m/s, the roll,
rest). A massless core sphere `CORE_DEPTH` smaller meets the ground too, through a heavily damped spring
whose impedance ramps in over `CORE_SOLIMP`'s width; harder impacts reach it, and e falls to 0.19 at
12 m/s. Physically: a compliant grass layer on a dissipative soil. The seven numbers were fitted by least
squares to e(v) at 1, 2.4, 5, 8 and 12 m/s on a plane; `tests/test_physics.py` measures e in the compiled
scene on the green and on the cup floor against Penner's curve. A contact lasts 12-15 steps of 0.5 ms.

**Friction.** Turf sliding friction ``terrain.friction`` = 0.4 (Penner 2002) with condim 3 and an elliptic
cone (exact Coulomb).

**Rolling.** A constant deceleration :math:`(5/7) (\mu_r / r) g` is what a Stimpmeter measures. MuJoCo's
rolling friction (condim 6) makes the ball chatter: it stays saturated while the ball rolls, and its
reference acceleration :math:`-b \mu_r \omega` turns into a normal push much larger than g. Here the
resistance is instead a constant torque :math:`\mu_r m g` on the ball's three rotational degrees of
freedom (``dof_frictionloss``, set on the compiled model by `apply_rolling_resistance`), with
:math:`\mu_r` = ``terrain.rolling_friction``. It gives the Stimpmeter's constant deceleration exactly on a
level green; it does not scale with the normal force (cos of a green's slope >= 0.998). Those are the ball's
body axes (``physics.rolling_law = "body"``, the presets'), which is exact for a ball that rolls about one of
them and does not spin: a roll about another axis meets up to 1.41 times the torque (a roll 13 deg off the axis
runs 2.6 % shorter), and as a joint's friction it also slows a spin in flight, by :math:`\mu_r m g / I`
(87 rad/s^2 on the regulation ball). The presets' face is frictionless, so their ball does not spin. The
``travel`` law, for a gripping face (``physics.face_friction``), acts only while the ball has a contact, and
there about the axes of its travel: before each step `roll_contact` turns the ball's frame (a uniform sphere's
orientation is otherwise free) so that its x axis runs along its horizontal velocity.
"""

from __future__ import annotations

import math
import weakref

import mujoco
import numpy as np

from mjgolf.config import Config
from mjgolf.scene import registry

__all__ = [
    "CORE_BIT",
    "CORE_DEPTH",
    "CORE_SOLIMP",
    "CORE_SOLREF",
    "OUTER_SOLIMP",
    "OUTER_SOLREF",
    "LINER_SOLREF",
    "add_ball_core",
    "apply_rolling_resistance",
    "ground_contact",
    "is_penner",
    "liner_contact",
    "mark_travel_law",
    "roll_contact",
]

OUTER_SOLREF = (0.007825601870702706, 0.29682481090445906)  # (time constant s, damping ratio), fitted
OUTER_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)  # near-constant impedance: the height field's prisms stay benign
CORE_DEPTH = 0.003150625308204953  # m, the core's radius is the ball's less this, fitted
CORE_SOLREF = (0.0012315883314336024, 2.617004965929344)  # fitted
CORE_SOLIMP = (0.0001, 0.99, 0.002884289937170304, 0.5, 2.9038050493707157)  # fitted ramp
# the core collides with the ground only: its contype bit is in the ground geoms' conaffinity and in no other
CORE_BIT = 8
# The cup's wall is a plastic liner, not turf: one lightly damped spring, without the core layer. Its damping
# ratio is set by the published capture speed over the cup's centre, 1.63 m/s (Holmes, Am. J. Phys. 59 (1991)
# 129): 0.2 gives 1.60 m/s, and so does any ratio in 0.15-0.25 with a time constant of 3-8 ms; at 0.3-0.4 the
# cup catches 1.9-2.1 m/s, as the turf law does (docs/physics.md)
LINER_SOLREF = (0.004, 0.2)
# the numeric a scene of physics.rolling_law = "travel" carries (the torque, N m); per model seen by `roll_contact`:
# id -> (model ref, (ball body, ball qpos, ball dof, torque) or None)
TRAVEL_LAW = "mjgolf_rolling_law_travel"
TRAVEL_MIN_SPEED = 1e-3  # m/s: below it the ball's frame is not turned
_TRAVEL: dict[int, tuple[weakref.ref, tuple[int, int, int, float] | None]] = {}


def is_penner(cfg: Config) -> bool:
    return cfg.physics.turf == "penner"


def ground_contact(cfg: Config) -> dict[str, object]:
    """The geom attributes of every ground piece (height field, hole pieces, floor) under the penner law."""
    t = cfg.terrain
    return {
        "contype": 0,
        "conaffinity": 1 | CORE_BIT,
        "condim": 3,
        "priority": 1,
        "solref": list(OUTER_SOLREF),
        "solimp": list(OUTER_SOLIMP),
        "friction": [t.friction, 0.005, 0.0],
    }


def liner_contact(cfg: Config) -> dict[str, object]:
    """The geom attributes of the cup's wall under the penner law: the ground's, with the liner's single layer."""
    return {**ground_contact(cfg), "conaffinity": 1, "solref": list(LINER_SOLREF)}


def add_ball_core(ball: mujoco.MjsBody, cfg: Config) -> None:
    """The ball's massless core sphere (geom ``ball_core``), the turf's second layer."""
    ball.add_geom(
        name="ball_core",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[cfg.ball.radius - CORE_DEPTH, 0, 0],
        mass=0.0,
        contype=CORE_BIT,
        conaffinity=0,
        condim=3,
        priority=2,
        friction=[cfg.terrain.friction, 0.0, 0.0],
        solref=list(CORE_SOLREF),
        solimp=list(CORE_SOLIMP),
        group=3,
        rgba=[1, 1, 1, 0],
    )


def apply_rolling_resistance(model: mujoco.MjModel, cfg: Config) -> None:
    """Set the rolling resistance torque mu_r m g on the ball's rotational dofs of a compiled model. Under the
    ``travel`` law (see `mark_travel_law`) it starts off: `roll_contact` turns it on while the ball touches."""
    dof = int(model.joint("ball").dofadr[0])
    torque = cfg.terrain.rolling_friction * cfg.ball.mass * cfg.sim.gravity
    model.dof_frictionloss[dof + 3 : dof + 6] = 0.0 if cfg.physics.rolling_law == "travel" else torque


def mark_travel_law(spec: mujoco.MjSpec, cfg: Config) -> None:
    """Write the rolling torque into a scene spec as the numeric `TRAVEL_LAW`, under ``physics.rolling_law =
    "travel"``: the compiled model, and any copy of it, carries the law to `roll_contact`."""
    if cfg.physics.rolling_law != "travel":
        return
    torque = cfg.terrain.rolling_friction * cfg.ball.mass * cfg.sim.gravity
    mine = spec.numeric(TRAVEL_LAW)
    if mine is None:
        spec.add_numeric(name=TRAVEL_LAW, data=[torque])
    else:
        mine.data = [torque]


def roll_contact(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Before a step, for a model that carries `TRAVEL_LAW` (`mjgolf.scene.ground.follow` calls it; nothing for any
    other): the rolling resistance off while the ball is in the air; while it has a contact, on, with the ball's body
    frame turned (a uniform sphere's orientation is otherwise free) to its travel: x along its horizontal velocity,
    z up. The resistance then acts about the axis it rolls about, whatever its line or its spin."""
    hit = registry.lookup(_TRAVEL, model) or _remember(model)
    if hit[1] is None:
        return
    body, qa, da, torque = hit[1]
    n = data.ncon
    on = False
    if n:
        b1 = model.geom_bodyid[data.contact.geom1[:n]]
        b2 = model.geom_bodyid[data.contact.geom2[:n]]
        on = bool(np.any((b1 == body) | (b2 == body)))
    model.dof_frictionloss[da + 3 : da + 6] = torque if on else 0.0
    if on:
        _face_travel(data, qa, da)


def _face_travel(data: mujoco.MjData, qa: int, da: int) -> None:
    """Turn the ball's frame to its travel (yaw only), keeping its angular velocity in the world."""
    vx, vy = float(data.qvel[da]), float(data.qvel[da + 1])
    if vx * vx + vy * vy < TRAVEL_MIN_SPEED**2:
        return  # at rest or dropping straight: the frame stays
    w = np.empty(3)
    mujoco.mju_rotVecQuat(w, data.qvel[da + 3 : da + 6], data.qpos[qa + 3 : qa + 7])  # body -> world
    yaw = math.atan2(vy, vx)
    c, s = math.cos(yaw), math.sin(yaw)
    data.qpos[qa + 3 : qa + 7] = (math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw))
    data.qvel[da + 3 : da + 6] = (c * w[0] + s * w[1], -s * w[0] + c * w[1], w[2])  # world -> the new body frame


def _remember(model: mujoco.MjModel) -> tuple[weakref.ref, tuple[int, int, int, float] | None]:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, TRAVEL_LAW)
    entry = None
    if i >= 0:
        ball = model.joint("ball")
        torque = float(model.numeric_data[model.numeric_adr[i]])
        entry = (int(ball.bodyid[0]), int(ball.qposadr[0]), int(ball.dofadr[0]), torque)
    return registry.remember(_TRAVEL, model, entry)
