r"""The strike: one definition of the hitting stage that every simulation backend shares.

Paper Sec. III-C-3: from the pre-hit (stand-off) configuration the last two arm joints are
velocity-commanded, :math:`\dot q = (\dot q_1, \dot q_2)` with q1 = ``joint7`` (the last joint) and
q2 = ``joint6`` (the second-last), while the other joints and the base stay under their position
servos, and the launch velocity of the ball is recorded.

Strike mode (velocity servos)
-----------------------------
`strike_model` / `enter_strike_mode` turn actuators ``actuator7`` and ``actuator6`` into velocity
servos with a feed-forward of the joint's viscous damping b (0.5 N m s/rad),
:math:`\tau = k_v (u - \dot q) + b u` (``gainprm[0] = kv + b``, ``biasprm = (0, 0, -kv)``), so that
the steady state is exactly :math:`\dot q = u` (a plain servo would settle at
:math:`k_v u / (k_v + b)`, 7 % slow for joint 7); the feed-forward does not change the feedback.
MuJoCo's Euler integrator treats actuator damping explicitly, so per joint the velocity error shrinks by
:math:`1 - \beta` per step with :math:`\beta = h k_v / I_{\mathrm{eff}}`, where
:math:`I_{\mathrm{eff}} = 1 / (M^{-1})_{ii}` is the inertia the joint feels with all other joints
free. Stable for :math:`0 < \beta < 2`, without overshoot for :math:`\beta < 1`. Over random arm
poses :math:`I_{\mathrm{eff}} \in [0.0068, 0.0083]` kg m^2 for joint 7 (never below its armature
0.005) and :math:`[0.038, 0.078]` kg m^2 for joint 6, so `KV` = (7, 40) N m s/rad gives
:math:`\beta \in [0.42, 0.51]` and :math:`[0.26, 0.53]`: time constants
:math:`\tau = -h / \ln(1 - \beta)` of 0.7 ms and at most 1.7 ms. Joint 7 reaches 90 % of the
command within 2 ms, joint 6 within 4 ms, and both are within 0.15 rad/s after 10 ms; the slow
tail is the recoil of the position-held wrist (joint 5) and the coupling of the two joints.
(``tests/test_strike.py`` checks the spectral radius of the semi-implicit Euler map with all
explicit servo gains over random poses.)

The force limits of the two servos are switched off in strike mode: the paper commands about
-50 rad/s, twenty times the real iiwa's 2.36 rad/s, and the 40 N m of the real wrist drives would
need about 11 ms and 0.3 rad (3 cm of face travel) to reach that speed, so the launch would depend
on the drive's limit as much as on the command. The control range becomes +-`QDOT_LIMIT`.

Timeline and launch velocity
----------------------------
A strike starts from `StrikeSetup`: the robot at rest at ``q_standoff`` (the ball has settled on
the tee for `SETTLE_STEPS` steps with the robot held there) and runs exactly `STEPS` = 66 steps
(33 ms of 0.5 ms). From the pre-hit stage's 7 cm backswing the head meets the ball after about
15 ms at the dataset's mean command and leaves it about 4 ms later (3.2-5.5 ms over the dataset:
the cubic contact of `mjgolf.contact` lasts longer at lower speed; the slowest sampled commands
touch at 23.5 ms and are read at 31 ms); see ``meta.json`` of a dataset for the spread.
Snapshot k is the state at :math:`t_k = k h` (positions and velocities that step k starts from).
At every snapshot the *position test* `geom_distances` computes the signed distance from the
ball's surface to every geom the ball can collide with (exact signed distance functions of the
club-head box, capsules, cylinders and spheres, `local_distances`, of the ball centre in each geom's
frame: from the body poses in MJX and the trial simulation, from MuJoCo's frame sensors in the CPU
rollout); the same numpy/JAX code serves both backends, so they classify identically.

* touch: the first snapshot with head distance < 0 (MuJoCo's contact is active exactly then);
* separation: the first later snapshot :math:`k_s` with head distance >= 0. The separation instant
  :math:`t_{sep}` interpolates the head distance's zero crossing between :math:`t_{k_s - 1}` and
  :math:`t_{k_s}`, so it varies continuously with the command;
* reading: the ball velocity :math:`v_r` at :math:`t_r = t_{k_s} + ` `READ_STEPS` h (2 ms later) is
  back-propagated exactly to the separation instant with the closed-form flight of
  `mjgolf.flight` (gravity and Stokes drag), :math:`\Delta = t_r - t_{sep}`,

  .. math:: v_{sep} = v_\infty + (v_r - v_\infty) e^{\alpha \Delta}, \qquad
            p_{sep} = p_r - v_\infty \Delta - (v_{sep} - v_\infty) \frac{1 - e^{-\alpha\Delta}}{\alpha},

  :math:`v_\infty = g / \alpha`. The launch ``v_ball`` is :math:`v_{sep}`, ``p_sep`` its position.

Outcomes
--------
``no_contact``: the head never touched the ball, or its contact did not end early enough for the
reading to fall inside the window (too slow a command). ``double_hit``: a second head contact
phase after the separation, or the ball touched any other robot geom (shaft, hosel, arm, base) at
any time in the window. ``ok`` otherwise. For failed strikes ``v_ball`` holds the best available
reading (at the reading time if the ball separated in time, else at the end of the window) and
``p_sep``, ``t_sep`` are NaN without such a separation.

Notes on the physics
--------------------
The launch is not the impulse law along the face normal of the goal pose. From the 7 cm stand-off
the head's outer half (farther from the joint-7 axis) meets the 60 mm ball first, and the face
turns during the ~4 ms contact (about 0.2 rad over the first 3 ms) while the ball rolls outwards
across it: at the impulse-law command (joint 7 alone) the contact runs from 10 to 24 mm off the
face centre and the ball leaves about 10 % faster and 12 deg steeper than :math:`(1 + e)` x face
speed along the goal normal. The commands whose launches match the shooter's (`mjgolf.collect`) use joint 6 to aim,
which puts the contact on the head's outer edge (x = 30 mm).

The launch is continuous in the command. The club-ball contact force of `mjgolf.contact` ramps
from zero at first touch (a penetration-dependent impedance), so a contact that starts or ends a
step earlier changes the launch by only a few 1e-5 m/s; the former hard spring-damper gave the ball
a damper kick :math:`b\, v_n h` of about 0.04 m/s in its first step however shallow the
penetration, so the launch jumped by that much wherever the first step changed. What `noise_floor`
still sees (a coarse-line maximum of about 9e-3 m/s) is the kink where the rolling contact crosses
the head's outer edge (x = 30 mm): the box's normal turns from the face's to the edge's there.
"""

from __future__ import annotations

import copy
import functools
import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import mujoco
import numpy as np

from mjgolf import flight
from mjgolf.config import Config
from mjgolf.dataset import DOUBLE_HIT, NO_CONTACT, OK
from mjgolf.errors import PreHitInfeasible
from mjgolf.scene import Scene, ball_start, build_scene, build_strike_scene

STRIKE_JOINTS = ("joint7", "joint6")  # column order of qdot: q1 (last joint), q2 (second-last)
STRIKE_ACTUATORS = ("actuator7", "actuator6")
KV = (7.0, 40.0)  # N m s/rad, velocity-servo gains of (joint7, joint6); see the module docstring
QDOT_LIMIT = 120.0  # rad/s, control range of the velocity servos in strike mode
STEPS = 66  # simulation steps of one strike (33 ms at 0.5 ms)
READ_STEPS = 4  # the launch is read this many steps (2 ms) after the separation snapshot
SETTLE_STEPS = 200  # steps (0.1 s) the ball settles on the tee before a strike
CLEARANCE = 0.005  # m, minimum ball clearance of the non-head robot geoms at the stand-off
_GEOM_TYPES = {
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
}
_SOURCES = (
    "mjgolf/strike.py",
    "mjgolf/prehit.py",
    "mjgolf/frames.py",
    "mjgolf/scene.py",
    "mjgolf/contact.py",
    "mjgolf/shoot.py",
    "mjgolf/flight.py",
    "mjcf/iiwa14.xml",
    "mjcf/club.xml",
)


# ---------------------------------------------------------------------------------------- strike mode


class SavedActuators(NamedTuple):
    """Position-servo parameters of the strike actuators, as `enter_strike_mode` found them."""

    ids: tuple[int, int]
    gainprm: np.ndarray  # (2, 10)
    biasprm: np.ndarray  # (2, 10)
    ctrlrange: np.ndarray  # (2, 2)
    ctrllimited: np.ndarray  # (2,)
    forcelimited: np.ndarray  # (2,)


def strike_actuator_ids(model: mujoco.MjModel) -> tuple[int, int]:
    """Actuator ids of (joint7, joint6): the columns of qdot."""
    return model.actuator(STRIKE_ACTUATORS[0]).id, model.actuator(STRIKE_ACTUATORS[1]).id


def _set_velocity_mode(model: mujoco.MjModel) -> SavedActuators:
    ids = strike_actuator_ids(model)
    i = list(ids)
    saved = SavedActuators(
        ids,
        model.actuator_gainprm[i].copy(),
        model.actuator_biasprm[i].copy(),
        model.actuator_ctrlrange[i].copy(),
        model.actuator_ctrllimited[i].copy(),
        model.actuator_forcelimited[i].copy(),
    )
    for a, kv in zip(ids, KV, strict=True):
        model.actuator_gainprm[a, :] = 0.0
        model.actuator_gainprm[a, 0] = kv + model.dof_damping[model.jnt_dofadr[model.actuator_trnid[a, 0]]]
        model.actuator_biasprm[a, :] = 0.0
        model.actuator_biasprm[a, 2] = -kv
        model.actuator_ctrlrange[a] = (-QDOT_LIMIT, QDOT_LIMIT)
        model.actuator_ctrllimited[a] = 1
        model.actuator_forcelimited[a] = 0
    return saved


def strike_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of `model` with ``actuator7``/``actuator6`` as velocity servos (gain `KV`, no force limit)."""
    m = copy.copy(model)
    _set_velocity_mode(m)
    return m


def enter_strike_mode(model: mujoco.MjModel, data: mujoco.MjData, qdot: np.ndarray) -> SavedActuators:
    r"""Switch a live simulation to strike mode *in place* and command ``qdot = (qdot7, qdot6)`` rad/s.

    Mutates `model` (the two actuators become velocity servos, as in `strike_model`) and sets their
    ``data.ctrl``; the other actuators keep their targets. Returns the old parameters for
    `exit_strike_mode`. Run the strike for `STEPS` steps to match the dataset.
    """
    qdot = np.asarray(qdot, float).reshape(2)
    saved = _set_velocity_mode(model)
    data.ctrl[list(saved.ids)] = qdot
    return saved


def exit_strike_mode(model: mujoco.MjModel, data: mujoco.MjData, saved: SavedActuators) -> None:
    """Restore the position servos saved by `enter_strike_mode`; they hold the joints where they are now."""
    ids = list(saved.ids)
    model.actuator_gainprm[ids] = saved.gainprm
    model.actuator_biasprm[ids] = saved.biasprm
    model.actuator_ctrlrange[ids] = saved.ctrlrange
    model.actuator_ctrllimited[ids] = saved.ctrllimited
    model.actuator_forcelimited[ids] = saved.forcelimited
    for a, (lo, hi) in zip(ids, saved.ctrlrange, strict=True):
        data.ctrl[a] = np.clip(data.qpos[model.jnt_qposadr[model.actuator_trnid[a, 0]]], lo, hi)


# ---------------------------------------------------------------------------------- position test


@dataclass(frozen=True)
class BallGeoms:
    """Host-side description of the geoms the ball can collide with, for `geom_distances`.

    Bodies are listed in `bodies` (their poses are the inputs); geom i sits on ``bodies[body[i]]`` at
    local pose (``pos[i]``, ``rot[i]``) and has MuJoCo size ``size[i]``. Geoms are grouped by type
    (`groups` maps a type name to a slice of the geom axis); ``head`` is the club-head's index.
    """

    bodies: np.ndarray  # (nb,) body ids whose poses are tracked
    geoms: np.ndarray  # (ng,) geom ids, in this order
    body: np.ndarray  # (ng,) index into `bodies`
    pos: np.ndarray  # (ng, 3) geom position in its body
    rot: np.ndarray  # (ng, 3, 3) geom orientation in its body
    size: np.ndarray  # (ng, 3)
    groups: tuple[tuple[str, int, int], ...]  # (type name, start, stop)
    head: int
    names: tuple[str, ...]
    ball_body: int
    ball_dof: int  # first dof (linear velocity) of the ball's free joint
    ball_radius: float

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> BallGeoms:
        ball = model.geom("ball")
        bid = int(ball.bodyid[0])
        head = model.geom("club_head").id
        cand = []
        for g in range(model.ngeom):
            if g == ball.id or int(model.geom_bodyid[g]) == 0:  # the ball itself; world geoms (the tee)
                continue
            if not (model.geom_contype[g] & ball.conaffinity[0] or model.geom_conaffinity[g] & ball.contype[0]):
                continue
            t = int(model.geom_type[g])
            if t not in _GEOM_TYPES:
                raise ValueError(f"geom {g} ({model.geom(g).name!r}) of type {t} has no signed distance here")
            cand.append(g)
        order = sorted(cand, key=lambda g: (list(_GEOM_TYPES).index(int(model.geom_type[g])), g))
        bodies = sorted({int(model.geom_bodyid[g]) for g in order})
        groups, start = [], 0
        for t, name in _GEOM_TYPES.items():
            n = sum(int(model.geom_type[g]) == t for g in order)
            if n:
                groups.append((name, start, start + n))
                start += n
        rot = np.zeros((len(order), 3, 3))
        for i, g in enumerate(order):
            mujoco.mju_quat2Mat(rot[i].reshape(9), model.geom_quat[g])
        names = tuple(model.geom(g).name or f"{model.body(int(model.geom_bodyid[g])).name}/geom{g}" for g in order)
        return cls(
            np.array(bodies),
            np.array(order),
            np.array([bodies.index(int(model.geom_bodyid[g])) for g in order]),
            model.geom_pos[order].copy(),
            rot,
            model.geom_size[order].copy(),
            tuple(groups),
            order.index(head),
            names,
            bid,
            int(model.jnt_dofadr[model.body_jntadr[bid]]),
            float(ball.size[0]),
        )


def _sdf(xp: Any, kind: str, p: Any, s: Any) -> Any:
    """Exact signed distance from local points p (..., n, 3) to n geoms of one type with sizes s (n, 3)."""
    if kind == "sphere":
        return xp.sqrt(xp.sum(p * p, axis=-1)) - s[:, 0]
    if kind == "capsule":
        z = xp.clip(p[..., 2], -s[:, 1], s[:, 1])
        return xp.sqrt(p[..., 0] ** 2 + p[..., 1] ** 2 + (p[..., 2] - z) ** 2) - s[:, 0]
    if kind == "cylinder":
        r = xp.sqrt(p[..., 0] ** 2 + p[..., 1] ** 2) - s[:, 0]
        a = xp.abs(p[..., 2]) - s[:, 1]
        out = xp.sqrt(xp.maximum(r, 0.0) ** 2 + xp.maximum(a, 0.0) ** 2)
        return out + xp.minimum(xp.maximum(r, a), 0.0)
    q = xp.abs(p) - s  # box
    return xp.sqrt(xp.sum(xp.maximum(q, 0.0) ** 2, axis=-1)) + xp.minimum(xp.max(q, axis=-1), 0.0)


def geom_distances(xp: Any, geo: BallGeoms, p_ball: Any, body_pos: Any, body_rot: Any) -> Any:
    r"""Signed distances (..., ng) from the ball's surface to the geoms of `geo`; < 0 means penetration.

    ``p_ball`` (..., 3) is the ball centre, ``body_pos`` (..., nb, 3) and ``body_rot`` (..., nb, 3, 3)
    the world poses of ``geo.bodies`` (MuJoCo's ``xpos``, ``xmat``). The ball centre in geom i's
    frame is :math:`p_i = R_{g,i}^\top (R_b^\top (p - x_b) - x_{g,i})`, and the distance is the
    geom's exact SDF at :math:`p_i` minus the ball radius. `xp` is ``numpy`` or ``jax.numpy``.
    """
    pb = xp.einsum("...bji,...bj->...bi", body_rot, p_ball[..., None, :] - body_pos)  # ball in body frames
    x, r = pb[..., geo.body, :] - geo.pos, geo.rot
    pg = x[..., 0:1] * r[:, 0, :] + x[..., 1:2] * r[:, 1, :] + x[..., 2:3] * r[:, 2, :]  # ball in geom frames
    return local_distances(xp, geo, pg)


def local_distances(xp: Any, geo: BallGeoms, pg: Any) -> Any:
    """Signed distances (..., ng) of the ball's surface, given its centre pg (..., ng, 3) in each geom frame."""
    parts = [_sdf(xp, kind, pg[..., a:b, :], geo.size[a:b]) for kind, a, b in geo.groups]
    return xp.concatenate(parts, axis=-1) - geo.ball_radius


def split_distances(xp: Any, geo: BallGeoms, d: Any) -> tuple[Any, Any]:
    """(head distance (...,), smallest distance of any other robot geom (...,)) from distances (..., ng)."""
    others = [i for i in range(d.shape[-1]) if i != geo.head]
    return d[..., geo.head], xp.min(d[..., others], axis=-1)


def snapshot_distances(xp: Any, geo: BallGeoms, p_ball: Any, body_pos: Any, body_rot: Any) -> tuple[Any, Any]:
    """(head distance (...,), smallest distance of any other robot geom (...,)) of the position test."""
    return split_distances(xp, geo, geom_distances(xp, geo, p_ball, body_pos, body_rot))


class RawStrike(NamedTuple):
    """Per-strike output of `classify` (any leading batch shape); `finish` turns it into a `StrikeResult`."""

    outcome: Any  # int, codes of mjgolf.dataset.OUTCOMES
    k_touch: Any  # int, first head-contact snapshot (-1 if none)
    k_sep: Any  # int, separation snapshot (-1 if none)
    frac: Any  # float in (0, 1], zero crossing of the head distance between k_sep - 1 and k_sep
    p_read: Any  # (3,) ball position at the reading snapshot
    v_read: Any  # (3,) ball velocity at the reading snapshot
    clearance: Any  # float, smallest distance of any non-head robot geom over the window (m)


def classify(xp: Any, d_head: Any, d_other: Any, p_ball: Any, v_ball: Any) -> RawStrike:
    """Classify strikes from their snapshot series: d_head, d_other (..., T), p_ball, v_ball (..., T, 3).

    Pure array code (no loops over time) for ``numpy`` and ``jax.numpy``; see the module docstring.
    """
    n_t = d_head.shape[-1]
    k = xp.arange(n_t)
    touch = d_head < 0.0
    touched = xp.any(touch, axis=-1)
    k_touch = xp.argmax(touch, axis=-1)
    after = (k > k_touch[..., None]) & ~touch & touched[..., None]
    separated = xp.any(after, axis=-1)
    k_sep = xp.argmax(after, axis=-1)
    k_read = k_sep + READ_STEPS
    readable = separated & (k_read <= n_t - 1)
    second = xp.any(touch & (k > k_sep[..., None]), axis=-1) & separated
    hit_other = xp.any(d_other < 0.0, axis=-1)
    outcome = xp.where(touched & readable, xp.where(second | hit_other, DOUBLE_HIT, OK), NO_CONTACT)
    k_sep_safe = xp.maximum(k_sep, 1)
    d0 = xp.take_along_axis(d_head, (k_sep_safe - 1)[..., None], axis=-1)[..., 0]
    d1 = xp.take_along_axis(d_head, k_sep_safe[..., None], axis=-1)[..., 0]
    frac = xp.where(separated, xp.clip(-d0 / xp.where(d1 - d0 > 0, d1 - d0, 1.0), 0.0, 1.0), 0.0)
    k_r = xp.where(readable, k_read, n_t - 1)[..., None, None]
    p_read = xp.take_along_axis(p_ball, k_r, axis=-2)[..., 0, :]
    v_read = xp.take_along_axis(v_ball, k_r, axis=-2)[..., 0, :]
    return RawStrike(
        outcome.astype(xp.int8),
        xp.where(touched, k_touch, -1),
        xp.where(readable, k_sep, -1),
        frac,
        p_read,
        v_read,
        xp.min(d_other, axis=-1),
    )


class StrikeResult(NamedTuple):
    """Strikes (N of them); times are seconds from the strike's start, positions/velocities world frame."""

    v_ball: np.ndarray  # (N, 3) m/s, launch velocity at the separation instant (see outcome)
    p_sep: np.ndarray  # (N, 3) m, ball centre at the separation instant (NaN without separation)
    t_sep: np.ndarray  # (N,) s, separation instant (NaN without separation)
    t_touch: np.ndarray  # (N,) s, first head-contact snapshot (NaN if none)
    outcome: np.ndarray  # (N,) int8, codes of mjgolf.dataset.OUTCOMES
    clearance: np.ndarray  # (N,) m, smallest ball distance of the non-head robot geoms

    @classmethod
    def concat(cls, parts: list[StrikeResult]) -> StrikeResult:
        return cls(*(np.concatenate(arrs) for arrs in zip(*parts, strict=True)))


def finish(raw: RawStrike, cfg: Config) -> StrikeResult:
    """Back-propagate the readings to the separation instant with the exact flight (numpy, host side)."""
    h = cfg.sim.timestep
    r = RawStrike(*(np.asarray(a) for a in raw))
    sep = r.k_sep >= 0
    t_sep = np.where(sep, (r.k_sep - 1 + r.frac) * h, np.nan)
    delta = np.where(sep, (r.k_sep + READ_STEPS) * h - t_sep, 0.0)
    back = flight.state_at(r.p_read, r.v_read, -delta, cfg.sim.drag_alpha, cfg.sim.gravity)
    p_sep = np.where(sep[:, None], back.pos, np.nan)
    t_touch = np.where(r.k_touch >= 0, r.k_touch * h, np.nan)
    return StrikeResult(back.vel, p_sep, t_sep, t_touch, r.outcome.astype(np.int8), r.clearance.astype(float))


# ---------------------------------------------------------------------------------------- stand-off


class Standoff(NamedTuple):
    """The nominal pre-hit (stand-off) configuration for the court-centre launch."""

    q: np.ndarray  # (nq,) stand-off configuration (ball entries untouched)
    q_goal: np.ndarray  # (nq,) face touching the ball, normal along v0
    v0: np.ndarray  # (3,) m/s, court-centre launch velocity from the shooter
    hole_pos: np.ndarray  # (3,) m, court-centre hole
    backswing: float  # m, the face's travel along its normal from the stand-off to the ball


def standoff_problems(model: mujoco.MjModel, q: np.ndarray, head_touch: bool = False) -> list[str]:
    """What is wrong with configuration q as a strike start: ball inside or within `CLEARANCE` of a
    non-head robot geom, the head inside the ball (unless `head_touch`), joints outside their range."""
    geo = BallGeoms.from_model(model)
    d = mujoco.MjData(model)
    d.qpos[:] = q
    mujoco.mj_kinematics(model, d)
    dist = geom_distances(np, geo, d.xpos[geo.ball_body], d.xpos[geo.bodies], d.xmat[geo.bodies].reshape(-1, 3, 3))
    out = [
        f"{geo.names[i]} {1000 * dist[i]:.1f} mm from the ball"
        for i in range(len(dist))
        if i != geo.head and dist[i] < CLEARANCE
    ]
    if not head_touch and dist[geo.head] < 0:
        out.append(f"club head {1000 * -dist[geo.head]:.1f} mm inside the ball")
    for j in range(model.njnt):
        if model.jnt_limited[j]:
            v = q[model.jnt_qposadr[j]]
            lo, hi = model.jnt_range[j]
            if not lo <= v <= hi:
                out.append(f"{model.joint(j).name} = {v:.3f} outside [{lo:.3f}, {hi:.3f}]")
    return out


def solve_standoff(cfg: Config, backswing: float | None = None) -> Standoff:
    r"""The stand-off for the court-centre launch of the shooter: ``prehit.solve_goal`` from the home
    key, then ``prehit.backswing`` by `backswing` (default ``prehit.DEFAULT_BACKSWING``, the pre-hit
    stage's own, so that the dataset's strikes start where the pipeline's do). Raises
    `PreHitInfeasible` if the pose fails `standoff_problems`.
    """
    from mjgolf.prehit import DEFAULT_BACKSWING, solve_goal
    from mjgolf.prehit import backswing as turn_back
    from mjgolf.shoot import Shooter

    s = DEFAULT_BACKSWING if backswing is None else float(backswing)
    model = build_strike_scene(cfg).model
    hole_pos = build_scene(cfg).hole_pos
    p_ball = ball_start(cfg)
    v0 = Shooter(cfg).solve(p_ball, hole_pos).v0
    goal = solve_goal(model, model.key("home").qpos.copy(), v0, p_ball, cfg).q
    q = turn_back(model, goal, s)
    problems = standoff_problems(model, goal, head_touch=True) + standoff_problems(model, q)
    if problems:
        raise PreHitInfeasible(f"invalid stand-off for the court-centre launch: {'; '.join(problems)}")
    return Standoff(q, goal, v0, hole_pos, s)


def file_hash(path: str | Path) -> str:
    """Short sha256 of a file's bytes ("" for a missing file)."""
    p = Path(path)
    return hashlib.sha256(p.read_bytes()).hexdigest()[:12] if p.exists() else ""


def code_fingerprint() -> str:
    """Hash of the sources that determine the stand-off and the strike physics (cache invalidation)."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for rel in _SOURCES:
        p = root / rel
        h.update(rel.encode())
        h.update(p.read_bytes() if p.exists() else b"")
    return h.hexdigest()[:12]


def nominal_standoff(cfg: Config, cache_file: Path | None = None) -> Standoff:
    """`solve_standoff`, cached in memory per config and, if `cache_file` is given, on disk (JSON,
    invalidated by a change of the config or of the sources in `code_fingerprint`)."""
    key = f"{cfg.key()}-{code_fingerprint()}"
    if cache_file is not None and cache_file.exists():
        try:
            d = json.loads(cache_file.read_text())
            if d.get("key") == key:
                return Standoff(
                    np.array(d["q"]),
                    np.array(d["q_goal"]),
                    np.array(d["v0"]),
                    np.array(d["hole_pos"]),
                    float(d["backswing"]),
                )
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            pass  # unreadable cache: recompute
    st = _standoff_cached(cfg)
    if cache_file is not None:
        cache_file.parent.mkdir(parents=True, exist_ok=True)
        tmp = cache_file.with_suffix(".tmp")
        tmp.write_text(
            json.dumps(
                {
                    "key": key,
                    "q": st.q.tolist(),
                    "q_goal": st.q_goal.tolist(),
                    "v0": st.v0.tolist(),
                    "hole_pos": st.hole_pos.tolist(),
                    "backswing": st.backswing,
                }
            )
        )
        tmp.replace(cache_file)
    return st


@functools.lru_cache(maxsize=8)
def _standoff_cached(cfg: Config) -> Standoff:
    return solve_standoff(cfg)


# ------------------------------------------------------------------------------------------- set-up


@dataclass(frozen=True)
class StrikeSetup:
    """Everything a backend needs: the strike-mode model and the settled initial state.

    ``ctrl0`` holds the position targets (``q_standoff``) of the held actuators; the two strike
    actuators' entries are replaced by each strike's command (`controls`).
    """

    cfg: Config
    scene: Scene  # the strike scene (position mode), for its spec
    model: mujoco.MjModel  # strike mode
    q_standoff: np.ndarray  # (nq,)
    qpos0: np.ndarray  # (nq,) settled
    qvel0: np.ndarray  # (nv,) zeros
    ctrl0: np.ndarray  # (nu,)
    geo: BallGeoms
    act: tuple[int, int]  # actuator ids of (joint7, joint6)

    def data0(self, model: mujoco.MjModel | None = None) -> mujoco.MjData:
        """A fresh MjData at the initial state (forward kinematics done)."""
        m = model or self.model
        d = mujoco.MjData(m)
        d.qpos[:] = self.qpos0
        d.qvel[:] = self.qvel0
        d.ctrl[:] = self.ctrl0
        mujoco.mj_forward(m, d)
        return d

    def controls(self, qdot: np.ndarray) -> np.ndarray:
        """(N, nu) controls for commands qdot (N, 2)."""
        u = np.tile(self.ctrl0, (len(qdot), 1))
        u[:, self.act[0]] = qdot[:, 0]
        u[:, self.act[1]] = qdot[:, 1]
        return u


def hold_ctrl(model: mujoco.MjModel, q: np.ndarray) -> np.ndarray:
    """Position-servo targets that hold configuration q (actuator order of the scene)."""
    u = np.zeros(model.nu)
    for a in range(model.nu):
        u[a] = q[model.jnt_qposadr[model.actuator_trnid[a, 0]]]
    return u


def make_setup(cfg: Config, q_standoff: np.ndarray) -> StrikeSetup:
    """Strike-mode model and initial state: the robot held at q_standoff while the ball settles on the
    tee for `SETTLE_STEPS` steps (position mode), then all velocities zeroed."""
    scene = build_strike_scene(cfg)
    m0 = scene.model
    q = np.asarray(q_standoff, float).copy()
    ball = m0.jnt_qposadr[m0.joint("ball").id]
    q[ball : ball + 7] = m0.key("home").qpos[ball : ball + 7]  # ball on the tee
    d = mujoco.MjData(m0)
    d.qpos[:] = q
    d.ctrl[:] = hold_ctrl(m0, q)
    mujoco.mj_forward(m0, d)
    for _ in range(SETTLE_STEPS):
        mujoco.mj_step(m0, d)
    problems = standoff_problems(m0, d.qpos)
    if problems:
        raise PreHitInfeasible(f"invalid strike start: {'; '.join(problems)}")
    model = strike_model(m0)
    act = strike_actuator_ids(model)
    ctrl0 = hold_ctrl(m0, q)
    ctrl0[list(act)] = 0.0
    return StrikeSetup(cfg, scene, model, q, d.qpos.copy(), np.zeros(m0.nv), ctrl0, BallGeoms.from_model(model), act)


def nominal_command(setup: StrikeSetup, v0: np.ndarray) -> np.ndarray:
    r"""Impulse-law guess of the command for launch speed |v0|: the face must move along its normal at
    :math:`|v_0| / (1 + e)`, i.e. :math:`\dot q_7 = |v_0| / ((1 + e) \kappa)` (``prehit.face_normal_rate``,
    the same all along joint 7's arc); joint 6 at rest."""
    from mjgolf.prehit import face_normal_rate

    kappa = face_normal_rate(setup.scene.model, setup.q_standoff, STRIKE_JOINTS[0])
    return np.array([np.linalg.norm(v0) / ((1.0 + setup.cfg.ball.restitution) * kappa), 0.0])


# ---------------------------------------------------------------------------------------- noise floor


class NoiseFloor(NamedTuple):
    """Launch noise of a backend (m/s). ``repeat_max``: largest deviation among identical commands.
    ``neighbour_*``: deviation of neighbouring commands (spacing ``delta`` rad/s along random lines) from
    the line's least-squares linear response, RMS and max over ok strikes; ``coarse_*`` the same with
    spacing ``coarse_delta`` and a quadratic response (it also crosses the 0.5 ms separation steps)."""

    repeat_max: float
    neighbour_rms: float
    neighbour_max: float
    coarse_rms: float
    coarse_max: float
    delta: float
    coarse_delta: float
    n_lines: int
    n_points: int
    n_strikes: int

    def summary(self) -> str:
        return (
            f"noise floor: repeat {self.repeat_max:.2e} m/s; neighbours (delta {self.delta:g} rad/s) RMS "
            f"{self.neighbour_rms:.2e}, max {self.neighbour_max:.2e} m/s; coarse (delta {self.coarse_delta:g} "
            f"rad/s) RMS {self.coarse_rms:.2e}, max {self.coarse_max:.2e} m/s"
        )


def _line_residuals(v: np.ndarray, ok: np.ndarray, n_points: int, degree: int) -> np.ndarray:
    """Residual norms of a polynomial fit along each line; v (L * n_points, 3)."""
    v = v.reshape(-1, n_points, 3)
    ok = ok.reshape(-1, n_points).all(axis=1)
    if not ok.any():
        return np.array([np.nan])
    x = np.arange(n_points) - (n_points - 1) / 2
    a = np.vander(x, degree + 1)
    coef, *_ = np.linalg.lstsq(a, v[ok].transpose(1, 0, 2).reshape(n_points, -1), rcond=None)
    res = (a @ coef).reshape(n_points, -1, 3).transpose(1, 0, 2) - v[ok]
    return np.linalg.norm(res, axis=-1).ravel()


def noise_floor(
    run: Callable[[np.ndarray], StrikeResult],
    mean: np.ndarray,
    cov: np.ndarray,
    n_lines: int = 32,
    n_points: int = 9,
    delta: float = 1e-3,
    coarse_delta: float = 0.05,
    repeats: int = 8,
    seed: int = 0,
) -> NoiseFloor:
    """Measure the launch noise floor of `run` (commands (N, 2) -> `StrikeResult`) around N(mean, cov).

    One batch: `repeats` copies of the mean command, then `n_lines` lines of `n_points` commands at
    spacing `delta` and as many at `coarse_delta`, each line through a base command drawn from the
    distribution along a random unit direction.
    """
    rng = np.random.default_rng(seed)
    base = rng.multivariate_normal(mean, cov, size=n_lines)
    ang = rng.uniform(0.0, 2 * np.pi, n_lines)
    direc = np.column_stack([np.cos(ang), np.sin(ang)])
    x = np.arange(n_points) - (n_points - 1) / 2
    lines = [
        (base[:, None, :] + dlt * x[None, :, None] * direc[:, None, :]).reshape(-1, 2) for dlt in (delta, coarse_delta)
    ]
    qdot = np.concatenate([np.tile(mean, (repeats, 1)), *lines])
    res = run(qdot)
    rep = res.v_ball[:repeats]
    nl = n_lines * n_points
    fine = _line_residuals(res.v_ball[repeats : repeats + nl], res.outcome[repeats : repeats + nl] == OK, n_points, 1)
    coarse = _line_residuals(res.v_ball[repeats + nl :], res.outcome[repeats + nl :] == OK, n_points, 2)
    return NoiseFloor(
        float(np.max(np.linalg.norm(rep - rep[0], axis=1))),
        float(np.sqrt(np.mean(fine**2))),
        float(np.max(fine)),
        float(np.sqrt(np.mean(coarse**2))),
        float(np.max(coarse)),
        delta,
        coarse_delta,
        n_lines,
        n_points,
        len(qdot),
    )
