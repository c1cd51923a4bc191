r"""Pre-hit: bring the club face behind the ball with its normal along the launch velocity.

The stage has four steps; `plan_prehit` runs the first three, `execute_prehit` the fourth.

1. **Goal pose** (`solve_goal`). Differential IK with mink for the base slides and all seven arm
   joints at once. A `mink.FrameTask` drives the hitting frame (site ``club_face``) to the desired
   :math:`T_{WH}` of `mjgolf.frames` (z along :math:`v_0`, origin at the contact point
   :math:`p_c = p_b - r\,\hat v_0` on the ball's surface); a `mink.PostureTask` pulls towards the
   nominal stance `NOMINAL_Q` (base beside and behind the tee), weighted ten times more on the base
   slides than on the arm joints. Each iteration solves the QP

   .. math::
       \min_{\Delta q}\; \|J_H \Delta q + e_H\|^2 + \sum_j w_j (\Delta q_j + q_j - \bar q_j)^2
       + \mu \|\Delta q\|^2 \quad \text{s.t.} \quad
       q_{\min} + m \le q + \Delta q \le q_{\max} - m, \quad |\Delta q_j| \le \delta_j, \quad
       \dot d_k \Delta q \ge -\gamma (d_k - d_{\min}),

   where :math:`e_H = \log(T_{WH}^{-1} T_{WH}(q))` and the last rows are mink's
   `CollisionAvoidanceLimit` for every geom pair :math:`k` of `PlanningModel.ik_pairs` within
   `IK_DETECTION` of each other. The posture term is dropped after `POSTURE_ITERS` iterations so
   that the face converges exactly; the loop stops when the face is within `POS_TOL` and
   `ROT_TOL`, and raises `PreHitInfeasible` if the error stalls. mink's collision bound is
   :math:`\gamma (d - d_{\min}) / \Delta t` on the *step* :math:`\Delta q`, so the IK integrates with
   :math:`\Delta t = 1` (a mink "velocity" limit is then a bound on the step per iteration).

2. **Stand-off** (`backswing`). Joint 7 turns back by :math:`\Delta q_7 = -s/\kappa`, with
   :math:`\kappa = n^\top J_{p,7}` the face-normal speed per unit joint-7 rate (-0.10 m/rad for this
   club, whose face centre sits 0.10 m from the joint-7 axis along the face): the backswing
   distance :math:`s` is the face's travel along its normal at the rate it has at the ball (the
   face centre, 0.1011 m from the axis, moves 1.1 % farther along its arc). Because the whole club
   is rigid with respect to the joint-7 axis, the club's stand-off pose, and so its clearance to
   the ball and the tee, depends only on :math:`v_0` and :math:`s`. For the court's steep launches
   (about 74 deg elevation) the contact point lies 16 deg from the ball's bottom, 17 mm from the
   tee top (6 mm for the regulation ball); the tee post then pierces the 60 mm x 50 mm face until
   the head has swung about 45 mm (paper ball) or 55 mm (regulation ball) back. With
   `DEFAULT_BACKSWING` = 0.07 m the head clears the tee by at least 14 mm for either ball.

3. **Trajectory** from the start configuration (``home``) to the stand-off, the paper's eq. (5):
   minimum time :math:`T` with :math:`|\dot q_j| \le v_{\max,j}` and no collision. The path is
   piecewise linear in joint space; each segment is time-scaled rest to rest with the minimum-time
   trapezoidal profile of its path parameter :math:`s \in [0, 1]` under
   :math:`|\dot q_j| = |\Delta q_j|\, \dot s \le v_{\max,j}` and
   :math:`|\ddot q_j| = |\Delta q_j|\, |\ddot s| \le a_{\max,j}` (an acceleration bound the paper
   omits; it keeps the reference trackable). Candidate paths, tried in order of increasing
   :math:`T` until one keeps `PLAN_CLEARANCE` everywhere:
   ``direct`` (start, stand-off); ``swing`` (start, approach, stand-off) where the approach pose
   has joint 7 turned a further `APPROACH_SWING` back, so the head closes in on the ball along its
   own arc; ``retract`` (start, retreat, approach, stand-off) where the retreat pose is the
   approach pose with the club pulled `RETRACT_DISTANCE` back along its shaft and up.
   Collision is checked densely by conservative advancement (`segment_clearance`): the signed
   distance :math:`d_k` of geom pair :math:`k` changes by at most :math:`\sum_j W_{kj} |\Delta q_j|`
   (`PlanningModel.rates`: lever-arm bounds of the joints between the two geoms), so from a check
   with distances :math:`d_k` the path may advance by :math:`\min_k (d_k - d_{\text{floor}}) / L_k`
   before the next one, which certifies :math:`d_k \ge d_{\text{floor}}` = `CLEARANCE_MIN`
   everywhere in between; near obstacles the checks get dense, far from them sparse.

4. **Execution** (`execute_prehit`): the position servos follow the trajectory in the full scene
   with velocity and inverse-dynamics feed-forward,
   :math:`u_j = q_{r,j} + (\tau_{\mathrm{ff},j} + k_{v,j}\dot q_{r,j})/k_{p,j}` with
   :math:`\tau_{\mathrm{ff}}` from ``mj_inverse`` at :math:`(q_r, \dot q_r, \ddot q_r)`; then the
   robot holds the stand-off until every joint speed is below `SETTLE_QVEL`.

Usage (shoot -> plan -> execute -> strike)::

    scene = build_scene(cfg, hole_xy)
    v0 = Shooter(cfg).solve(ball_start(cfg), hole_pos).v0
    plan = plan_prehit(scene, v0)              # IK + trajectory, raises PreHitInfeasible
    data = mujoco.MjData(scene.model); scene.reset(data)
    result = execute_prehit(scene, data, plan)  # data now rests at plan.q_standoff
    # strike from data (joint 7 at negative speed), backswing result.backswing_distance

The planning model (`planning_model`, cached per config) is shared mutable state: use one per process.

Clearance pairs (`PlanningModel.clearance_pairs`): the base and every arm link against the ball
and the tee, the arm links and the club against the ground (z = 0; the terrain is flat within
``terrain.flat_radius`` of the tee) and against the base, the club against links 0 to 5, and all
non-adjacent pairs of arm links. The IK uses the same pairs except the club against the ball and
the tee, which the target alone fixes (at the goal the face touches the ball and the tee pierces
the head).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mink
import mujoco
import numpy as np

from mjgolf.config import Config
from mjgolf.errors import PreHitInfeasible
from mjgolf.frames import T_world_frame, T_world_hit, contact_point, pose_error
from mjgolf.scene import ARM_JOINTS, BASE_JOINTS, Scene, ball_start, build_spec

__all__ = [
    "A_MAX",
    "DEFAULT_BACKSWING",
    "NOMINAL_Q",
    "ROBOT_JOINTS",
    "V_MAX",
    "IKResult",
    "PlanningModel",
    "PreHitResult",
    "Trajectory",
    "backswing",
    "clearance",
    "execute_prehit",
    "face_normal_rate",
    "face_pose_error",
    "path_clearance",
    "plan_prehit",
    "planning_model",
    "segment_clearance",
    "solve_goal",
    "time_scale",
]

FACE_SITE = "club_face"
ROBOT_JOINTS = (*BASE_JOINTS, *ARM_JOINTS)  # order of the robot coordinates q (9,) used here

# --- IK -------------------------------------------------------------------------------------------
POS_TOL = 1e-5  # m
ROT_TOL = 1e-4  # rad
MAX_ITERS = 2000  # a safety net only; convergence is judged on the tolerances
STALL_ITERS = 150  # raise if the face error has not dropped by STALL_RATIO over this many iterations
STALL_RATIO = 0.99
POSTURE_ITERS = 100  # iterations with the posture task; afterwards the face task alone
POSTURE_COST_ARM = 1e-3  # posture weight w_j of the arm joints, relative to the face task's unit cost
POSTURE_BASE_FACTOR = 10.0  # the base slides' posture weight is this times the arm's
IK_STEP = (0.05, 0.1)  # max step per iteration: base slides (m), arm joints (rad)
IK_DAMPING = 1e-6
LIMIT_MARGIN = 0.05  # rad / m kept from every joint limit at the goal and stand-off
IK_CLEARANCE = 0.015  # m, d_min of the IK's collision-avoidance limit (> PLAN_CLEARANCE)
IK_DETECTION = 0.05  # m, pairs closer than this enter the IK's QP

# Nominal goal (base_x, base_y, joint1..7) for the court centre: base 1 m beside and 0.5 m behind the
# tee, every joint at least 0.65 rad inside its limits, joint 7 near the middle of its range. Used as
# the IK's initial guess and posture target. Found once by IK from random seeds (best joint margin).
NOMINAL_Q = (-0.48, -1.0, 1.43, 1.44, -0.9, -1.11, -0.21, -1.15, -0.29)

# --- Stand-off and path ---------------------------------------------------------------------------
DEFAULT_BACKSWING = 0.07  # m, s of `backswing` (joint 7 turned back 0.7 rad); see the module docstring for why not less
FOLLOW_THROUGH = 1.0  # rad of joint-7 range kept beyond the goal in the striking direction
APPROACH_SWING = 0.6  # rad, joint 7 turned further back at the approach via-point
RETRACT_DISTANCE = 0.15  # m, retreat via-point: club pulled back along its shaft ...
RETRACT_LIFT = 0.10  # m ... and lifted
CLEARANCE_MIN = 0.005  # m, acceptance: no pair closer than this along the path
PLAN_CLEARANCE = 0.010  # m, the planner's requirement (margin for tracking errors)
CLEARANCE_FLOOR = CLEARANCE_MIN  # m, conservative advancement certifies d >= this between checks
MIN_ADVANCE = 5e-4  # m, smallest step of the conservative advancement
DIST_MAX = 0.2  # m, distances are capped at this value

# Joint speed limits: KUKA LBR iiwa 14 R820 rated axis speeds (deg/s) A1..A7 = 85, 85, 100, 75, 130,
# 135, 135; the base slides 1 m/s. Accelerations are our choice (the paper's eq. (5) bounds only
# speeds): 5 rad/s^2 for the arm, 2 m/s^2 for the base.
V_MAX = dict(zip(ROBOT_JOINTS, (1.0, 1.0, *np.radians([85, 85, 100, 75, 130, 135, 135]).tolist()), strict=True))
A_MAX = dict(zip(ROBOT_JOINTS, (2.0, 2.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0, 5.0), strict=True))
SAMPLE_DT = 0.01  # s, spacing of the stored trajectory samples

# --- Execution ------------------------------------------------------------------------------------
SETTLE_QVEL = 1e-4  # rad/s (m/s for the base): the robot has settled when every joint is slower
SETTLE_HOLD = 0.05  # s the speeds must stay below SETTLE_QVEL
MAX_SETTLE = 3.0  # s of holding at most


# ==================================================================================================
# Planning model
# ==================================================================================================


@dataclass
class PlanningModel:
    """A kinematic copy of the robot for IK and distance queries (nq = nv = 9, `ROBOT_JOINTS`).

    Built from the scene spec: the ball and the tee are mocap bodies (static obstacles that mink's
    pair filter keeps against the base), a plane ``ground`` at z = 0 stands for the flat terrain
    near the tee, and every collision geom of the robot, club, ball, tee and ground has contype =
    conaffinity = 1 (mink drops pairs that fail that test). Contacts and limits are disabled, so
    ``mj_inverse`` on it gives the robot's inverse dynamics.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    cfg: Config
    ik_pairs: list[tuple[list[str], list[str]]]  # name groups for mink.CollisionAvoidanceLimit
    clearance_pairs: np.ndarray  # (P, 2) geom ids checked along paths
    rates: np.ndarray  # (P, 9) W_kj: bound of |d dist_k / d q_j| (m per rad, or m per m for the slides)
    env: np.ndarray  # (P,) bool: the pair is robot or club against the ball, the tee or the ground
    kappa: float  # face-normal rate of joint 7 (m/rad; -0.10 for this club, constant as the club is rigid)
    _bounds: dict = field(default_factory=dict, repr=False)

    def set_ball(self, p_ball: np.ndarray) -> None:
        """Move the ball obstacle (its centre) to `p_ball` (world)."""
        self.data.mocap_pos[self.model.body("ball").mocapid[0]] = np.asarray(p_ball, float)

    def pair_name(self, k: int) -> str:
        g1, g2 = self.clearance_pairs[k]
        return f"{_geom_label(self.model, int(g1))}/{_geom_label(self.model, int(g2))}"


def _geom_label(model: mujoco.MjModel, g: int) -> str:
    return model.geom(g).name or model.body(int(model.geom_bodyid[g])).name


def _arm_geom_names(n_links: int = 8) -> list[str]:
    return [f"link{i}_collision" for i in range(n_links)]


@functools.lru_cache(maxsize=8)
def planning_model(cfg: Config) -> PlanningModel:
    """The (cached) planning model of `cfg`; see `PlanningModel`."""
    spec, _ = build_spec(cfg, None, with_terrain=False)
    for key in list(spec.keys):
        spec.delete(key)
    spec.delete(spec.joint("ball"))
    spec.body("ball").mocap = True
    tee = spec.geom("tee")
    tee_size, tee_pos = list(tee.size), list(tee.pos)
    spec.delete(tee)
    tee_body = spec.worldbody.add_body(name="tee", pos=tee_pos, mocap=True)
    tee_body.add_geom(name="tee", type=mujoco.mjtGeom.mjGEOM_BOX, size=tee_size)
    spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1])
    for i in range(8):
        geoms = [g for g in spec.body(f"link{i}").geoms if g.group == 3]
        if len(geoms) != 1:
            raise RuntimeError(f"expected one collision geom on link{i}, found {len(geoms)}")
        geoms[0].name = f"link{i}_collision"
    obstacles = {"base", "ball", "tee", "ground", "shaft", "hosel", "club_head", *_arm_geom_names()}
    for g in spec.geoms:
        on = g.name in obstacles
        g.contype, g.conaffinity = int(on), int(on)
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_LIMIT
    model = spec.compile()
    if tuple(model.joint(i).name for i in range(model.njnt)) != ROBOT_JOINTS or model.nq != len(ROBOT_JOINTS):
        raise RuntimeError("planning model joints do not match ROBOT_JOINTS")
    data = mujoco.MjData(model)

    links = _arm_geom_names()
    club = ["shaft", "hosel", "club_head"]
    common = [
        (links[2:] + club, ["base"]),
        (["base", *links], ["ball", "tee"]),
        (links[1:] + club, ["ground"]),
        (club, links[:7]),
        *[([links[i]], links[i + 2 :]) for i in range(6)],
    ]
    path_groups = [*common, (club, ["ball", "tee"])]
    # mink's filter (same body or weld, parent and child, contype/conaffinity) also defines the path pairs.
    ids = mink.CollisionAvoidanceLimit(model=model, geom_pairs=path_groups).geom_id_pairs
    pairs = np.array(sorted(ids), dtype=int)

    env_ids = {model.geom(n).id for n in ("ball", "tee", "ground")}
    env = np.array([bool({int(a), int(b)} & env_ids) for a, b in pairs])
    kappa = face_normal_rate(model, np.array(NOMINAL_Q))
    pm = PlanningModel(model, data, cfg, common, pairs, _pair_rates(model, pairs), env, kappa)
    pm.set_ball(ball_start(cfg))
    return pm


def _static(model: mujoco.MjModel, body: int) -> bool:
    return model.body_weldid[body] == 0 or model.body_mocapid[body] >= 0


def _pair_rates(model: mujoco.MjModel, pairs: np.ndarray) -> np.ndarray:
    r"""W (P, nv): :math:`|\dot d_k| \le \sum_j W_{kj} |\dot q_j|` for the signed distance of each pair.

    The distance depends only on the pose of the moving geom relative to the other one: for a geom
    against a static obstacle every joint above the geom counts, for two robot geoms only the joints
    between them. A slide moves the geom by its own displacement (W = 1); a hinge on body b moves a
    point of geom g by at most the rate times the point's distance from the joint, bounded by the
    chain length from b (the joints sit at body origins, plus ``jnt_pos``) to g's body plus
    :math:`|p_g| + r_g` (geom offset and bounding radius).
    """
    W = np.zeros((len(pairs), model.nv))
    for k, (g1, g2) in enumerate(pairs):
        b1, b2 = int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])
        chain2 = _chain(model, b2)
        if _static(model, b1) or b1 in chain2:  # g2 moves relative to g1
            g, top = int(g2), (-1 if _static(model, b1) else b1)
        else:  # g1 moves relative to g2 (static or an ancestor)
            g, top = int(g1), (-1 if _static(model, b2) else b2)
        length = float(np.linalg.norm(model.geom_pos[g])) + float(model.geom_rbound[g])
        for b in _chain(model, int(model.geom_bodyid[g])):
            if b == top:
                break
            for j in range(model.body_jntadr[b], model.body_jntadr[b] + model.body_jntnum[b]):
                slide = model.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE
                W[k, model.jnt_dofadr[j]] = 1.0 if slide else length + float(np.linalg.norm(model.jnt_pos[j]))
            length += float(np.linalg.norm(model.body_pos[b]))
    return W


def _chain(model: mujoco.MjModel, body: int) -> list[int]:
    """`body` and its ancestors, up to (excluding) the world."""
    out = []
    while body != 0:
        out.append(body)
        body = int(model.body_parentid[body])
    return out


def _robot_qpos_index(model: mujoco.MjModel) -> np.ndarray:
    """qpos addresses of `ROBOT_JOINTS` in `model` (a scene model)."""
    return np.array([model.joint(n).qposadr[0] for n in ROBOT_JOINTS])


# ==================================================================================================
# Clearance
# ==================================================================================================


def _lower_bounds(pm: PlanningModel, q: np.ndarray) -> np.ndarray:
    """Forward kinematics at q, then bounding-sphere lower bounds of every pair's distance.

    Planes (rbound 0) use the signed height of the other geom's centre less its bounding radius.
    """
    m, d, c = pm.model, pm.data, pm._bounds
    d.qpos[:] = q
    mujoco.mj_kinematics(m, d)
    g1, g2 = pm.clearance_pairs[:, 0], pm.clearance_pairs[:, 1]
    if "rsum" not in c:
        plane = m.geom_type == mujoco.mjtGeom.mjGEOM_PLANE
        c["planes"] = [(np.nonzero(plane[a])[0], a, b) for a, b in ((g1, g2), (g2, g1)) if plane[a].any()]
        c["rsum"] = m.geom_rbound[g1] + m.geom_rbound[g2]
    x = d.geom_xpos
    lb = np.linalg.norm(x[g1] - x[g2], axis=1) - c["rsum"]
    for k, gp, go in c["planes"]:
        normal = d.geom_xmat[gp[k]][:, [2, 5, 8]]
        lb[k] = np.einsum("ij,ij->i", normal, x[go[k]] - x[gp[k]]) - m.geom_rbound[go[k]]
    return lb


def _exact(pm: PlanningModel, k: int, distmax: float) -> float:
    """min(distance, distmax) of pair k. ``mj_geomDistance`` returns distmax for any distance below a
    negative distmax, so the cap passed to it is kept positive."""
    g1, g2 = pm.clearance_pairs[k]
    fromto = pm._bounds.setdefault("fromto", np.empty(6))
    dist = mujoco.mj_geomDistance(pm.model, pm.data, int(g1), int(g2), max(distmax, 1e-4), fromto)
    return float(min(dist, distmax))


def _check(pm: PlanningModel, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Distances of all pairs at q: (lower bounds, which are exact, minima, their pairs).

    Minima (capped at `DIST_MAX`) and pair indices (-1: none within the cap) are for all pairs and
    for the environment pairs (`PlanningModel.env`). Exact distances are computed in increasing
    order of the bounds until a bound exceeds the minimum of its category, so both minima are
    exact; the other entries are valid lower bounds.
    """
    lb = _lower_bounds(pm, q)
    tight = np.zeros(len(lb), bool)
    best, arg = np.full(2, DIST_MAX), np.full(2, -1)  # [all, env]
    for k in np.argsort(lb):
        cat = int(pm.env[k])
        if lb[k] >= best[1]:
            break
        if lb[k] >= best[0] and not cat:
            continue
        dist = _exact(pm, int(k), float(best[cat]))
        lb[k] = max(lb[k], dist)
        if dist < best[cat]:
            tight[k] = True
            best[cat], arg[cat] = dist, k
            if dist < best[0]:
                best[0], arg[0] = dist, k
    return lb, tight, best, arg


def _advance(pm: PlanningModel, dist: np.ndarray, tight: np.ndarray, travel) -> float:
    """Largest step keeping every pair above `CLEARANCE_FLOOR` by the rate bound, refining bounds lazily.

    ``travel(step)`` (vectorised over pairs) gives each pair's worst-case distance change for a step;
    the step that exhausts pair k's budget ``dist_k - CLEARANCE_FLOOR`` comes from ``travel.inverse``.
    """
    while True:
        steps = travel.inverse(dist - CLEARANCE_FLOOR)
        k = int(np.argmin(steps))
        if tight[k]:
            return float(steps[k])
        dist[k] = max(dist[k], _exact(pm, k, 10.0))
        tight[k] = True


class _SegmentTravel:
    """Pair travel along q(s) = qa + s (qb - qa): L_k s with L = W |qb - qa|."""

    def __init__(self, pm: PlanningModel, qa: np.ndarray, qb: np.ndarray):
        self.L = pm.rates @ np.abs(qb - qa)

    def inverse(self, budget: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.where(self.L > 0, np.maximum(budget, 0.0) / self.L, np.inf)


def clearance(pm: PlanningModel, q: np.ndarray, env: bool = False) -> tuple[float, int]:
    """Smallest signed distance over `pm.clearance_pairs` at robot configuration q, capped at `DIST_MAX`.

    Returns (distance m, index of the closest pair or -1 if all are beyond `DIST_MAX`); with
    ``env`` only over the robot and club against the ball, the tee and the ground.
    """
    _, _, best, arg = _check(pm, q)
    return float(best[int(env)]), int(arg[int(env)])


@dataclass(frozen=True)
class ClearanceReport:
    """Minimum clearance along a path and the pairs that attain it."""

    min_distance: float  # m, smallest checked distance over all pairs (capped at DIST_MAX)
    pair: str  # "geom/geom" of the closest pair ("" if none within DIST_MAX)
    min_env: float  # m, the same over the robot and club against the ball, the tee and the ground
    env_pair: str
    certified: float  # m, a lower bound of every pair's distance anywhere along the path
    checks: int  # number of configurations checked


class _Minimum:
    """Running minima over checks, for all pairs and for the environment pairs."""

    def __init__(self, pm: PlanningModel):
        self.pm, self.best, self.arg, self.checks = pm, np.full(2, np.inf), np.full(2, -1), 0

    def add(self, best: np.ndarray, arg: np.ndarray) -> None:
        self.checks += 1
        better = best < self.best
        self.best[better], self.arg[better] = best[better], arg[better]

    def report(self, certified: float) -> ClearanceReport:
        names = [self.pm.pair_name(int(a)) if a >= 0 else "" for a in self.arg]
        return ClearanceReport(float(self.best[0]), names[0], float(self.best[1]), names[1], certified, self.checks)


def segment_clearance(
    pm: PlanningModel, qa: np.ndarray, qb: np.ndarray, stop_below: float = -np.inf
) -> ClearanceReport:
    r"""Clearance along the straight joint-space segment from qa to qb by conservative advancement.

    Pair k's distance changes by at most :math:`L_k\,\Delta s`, :math:`L_k = \sum_j W_{kj}|q_{b,j} - q_{a,j}|`,
    so a check at s with distances :math:`d_k` covers :math:`[s, s + \min_k (d_k - d_{\text{floor}})/L_k]`
    (at least `MIN_ADVANCE` / max L); the next check lies at its end. Stops early once the
    minimum falls below `stop_below`.
    """
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    travel = _SegmentTravel(pm, qa, qb)
    ds_min = MIN_ADVANCE / max(float(travel.L.max()), 1e-12)
    s, cert, acc = 0.0, np.inf, _Minimum(pm)
    while True:
        dist, tight, best, arg = _check(pm, qa + s * (qb - qa))
        acc.add(best, arg)
        if best[0] < stop_below or s >= 1.0:
            cert = min(cert, float(best[0]))
            break
        ds = min(max(_advance(pm, dist, tight, travel), ds_min), 1.0 - s)
        cert = min(cert, float(np.min(dist - travel.L * ds)))
        s = 1.0 if s + ds >= 1.0 - 1e-12 else s + ds
    return acc.report(cert)


class _SampleTravel:
    """Pair travel along a sampled path from sample i: E[j] - E[i] with E the cumulative W |dq|."""

    def __init__(self, pm: PlanningModel, qs: np.ndarray):
        steps = np.abs(np.diff(qs, axis=0)) @ pm.rates.T  # (n - 1, P)
        self.E = np.vstack([np.zeros(len(pm.rates)), np.cumsum(steps, axis=0)])
        self.i = 0

    def inverse(self, budget: np.ndarray) -> np.ndarray:
        """Per pair, the number of samples ahead of i that stay within the budget."""
        rel = self.E[self.i :] - self.E[self.i]
        return np.array(
            [np.searchsorted(rel[:, k], max(budget[k], 0.0), side="right") - 1 for k in range(rel.shape[1])],
            dtype=float,
        )


def path_clearance(pm: PlanningModel, qs: np.ndarray) -> ClearanceReport:
    """Clearance along a dense sequence of robot configurations (rows of qs), e.g. an executed path.

    Conservative advancement over the sample index, the path taken as straight between samples:
    after a check at sample i the next one is the last sample up to which every pair's cumulative
    worst-case travel stays within its budget (at least the next sample).
    """
    qs = np.asarray(qs, float)
    travel = _SampleTravel(pm, qs)
    i, cert, acc = 0, np.inf, _Minimum(pm)
    while True:
        travel.i = i
        dist, tight, best, arg = _check(pm, qs[i])
        acc.add(best, arg)
        if i == len(qs) - 1:
            cert = min(cert, float(best[0]))
            break
        j = min(i + max(int(_advance(pm, dist, tight, travel)), 1), len(qs) - 1)
        cert = min(cert, float(np.min(dist - (travel.E[j] - travel.E[i]))))
        i = j
    return acc.report(cert)


# ==================================================================================================
# Goal pose and stand-off
# ==================================================================================================


@dataclass(frozen=True)
class IKResult:
    q: np.ndarray  # (nq,) full configuration of the model passed in (ball untouched)
    pos_err: float  # m
    rot_err: float  # rad
    iterations: int
    solve_time: float  # s


def face_pose_error(model: mujoco.MjModel, q: np.ndarray, target: mink.SE3) -> tuple[float, float]:
    """(position error m, rotation error rad) of the hitting frame at configuration q."""
    cfg = mink.Configuration(model=model, q=q)
    err = (cfg.get_transform_frame_to_world(frame_name=FACE_SITE, frame_type="site").inverse() @ target).log()
    return float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))


def _ik_failure_reason(pm: PlanningModel, conf: mink.Configuration, coll: mink.CollisionAvoidanceLimit) -> str:
    """Why the IK stalled: base slides or joints at their limits, or active collision pairs."""
    m, q = pm.model, conf.q
    reasons = []
    base_blocked = False
    for j, name in enumerate(ROBOT_JOINTS):
        lo, hi = m.jnt_range[j]
        if min(q[j] - lo, hi - q[j]) < LIMIT_MARGIN + 1e-3:
            base_blocked |= name in BASE_JOINTS
            what = "base slide" if name in BASE_JOINTS else "joint"
            reasons.append(f"{what} {name} at its limit ({q[j]:.3f} in [{lo:.3f}, {hi:.3f}])")
    if base_blocked:
        reasons.insert(0, "the target needs the base out of its slide range")
    fromto = np.empty(6)
    for g1, g2 in coll.geom_id_pairs:
        dist = mujoco.mj_geomDistance(m, conf.data, g1, g2, IK_DETECTION, fromto)
        if dist < IK_CLEARANCE + 2e-3:
            reasons.append(f"collision limit active: {_geom_label(m, g1)}/{_geom_label(m, g2)} at {dist * 1e3:.1f} mm")
    return "; ".join(reasons) if reasons else "no limit active (target out of reach)"


def solve_goal(
    model: mujoco.MjModel,
    q_start: np.ndarray,
    v0: np.ndarray,
    p_ball: np.ndarray,
    cfg: Config,
    posture_cost: float | None = None,
    q_posture: np.ndarray | None = None,
    joint7_range: tuple[float, float] | None = None,
    avoid_collisions: bool = True,
    seed: np.ndarray | None = None,
) -> IKResult:
    r"""Differential IK for the goal pose: the face touches the ball at :math:`p_b - r\hat v_0`, normal along v0.

    Args:
        model: a scene model (qpos: base_x, base_y, joint1..7, then the ball); only the robot
            joints are solved for, the rest of ``q_start`` is copied through.
        q_start: a configuration of ``model`` (nq,); its non-robot coordinates (the ball) are copied
            into the result.
        v0: desired launch velocity (world, m/s).
        p_ball: ball centre (world, m).
        cfg: the configuration the scene was built from (ball radius, planning model).
        posture_cost: posture weight of the arm joints (base slides: `POSTURE_BASE_FACTOR` times
            more); default `POSTURE_COST_ARM`.
        q_posture: posture target in robot coordinates (9,); default `NOMINAL_Q`.
        joint7_range: bounds of joint 7 at the goal (default: its range less `LIMIT_MARGIN`).
        avoid_collisions: add mink's `CollisionAvoidanceLimit` on `PlanningModel.ik_pairs`.
        seed: initial guess in robot coordinates (9,); default `NOMINAL_Q`, so that the goal is a
            function of the target alone (from ``home`` the IK can stall against the limits). Pass
            the robot part of q_start to start from there.

    Raises:
        PreHitInfeasible: the IK stalled; the message names the active limits.
    """
    t0 = time.perf_counter()
    pm = planning_model(cfg)
    pm.set_ball(p_ball)
    idx = _robot_qpos_index(model)
    q_full = np.asarray(q_start, float).copy()
    m = pm.model
    target = T_world_hit(v0, contact_point(p_ball, v0, cfg.ball.radius))
    conf = mink.Configuration(model=m, q=np.array(NOMINAL_Q if seed is None else seed, float))
    conf.data.mocap_pos[:] = pm.data.mocap_pos
    conf.update()
    face = mink.FrameTask(frame_name=FACE_SITE, frame_type="site", position_cost=1.0, orientation_cost=1.0)
    face.set_target(transform_target_to_world=target)
    w_arm = POSTURE_COST_ARM if posture_cost is None else posture_cost
    w = np.array([POSTURE_BASE_FACTOR * w_arm if n in BASE_JOINTS else w_arm for n in ROBOT_JOINTS])
    posture = mink.PostureTask(model=m, cost=w)
    posture.set_target(target_q=np.asarray(NOMINAL_Q if q_posture is None else q_posture, float))
    config_limit = mink.ConfigurationLimit(model=m, min_distance_from_limits=LIMIT_MARGIN)
    if joint7_range is not None:
        j7 = m.joint("joint7").qposadr[0]
        config_limit.lower[j7] = max(config_limit.lower[j7], joint7_range[0])
        config_limit.upper[j7] = min(config_limit.upper[j7], joint7_range[1])
        if config_limit.lower[j7] >= config_limit.upper[j7]:
            raise PreHitInfeasible(f"joint-7 range {joint7_range} leaves no room inside the joint limits")
        conf.q[j7] = np.clip(conf.q[j7], config_limit.lower[j7], config_limit.upper[j7])
        conf.update()
    steps = {n: IK_STEP[0] if n in BASE_JOINTS else IK_STEP[1] for n in ROBOT_JOINTS}
    limits: list[mink.Limit] = [config_limit, mink.VelocityLimit(model=m, velocities=steps)]
    coll = mink.CollisionAvoidanceLimit(
        model=m,
        geom_pairs=pm.ik_pairs,
        minimum_distance_from_collisions=IK_CLEARANCE,
        collision_detection_distance=IK_DETECTION,
    )
    if avoid_collisions:
        limits.append(coll)
    history: list[float] = []
    pe = re = math.inf
    for it in range(1, MAX_ITERS + 1):
        tasks = [face, posture] if it <= POSTURE_ITERS else [face]
        try:
            vel = mink.solve_ik(
                configuration=conf, tasks=tasks, dt=1.0, solver="daqp", damping=IK_DAMPING, limits=limits
            )
        except mink.NoSolutionFound as exc:
            raise PreHitInfeasible(f"pre-hit IK has no feasible step: {_ik_failure_reason(pm, conf, coll)}") from exc
        conf.integrate_inplace(velocity=vel, dt=1.0)
        e = face.compute_error(configuration=conf)
        pe, re = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
        if pe < POS_TOL and re < ROT_TOL:
            q_full[idx] = conf.q
            return IKResult(q_full, pe, re, it, time.perf_counter() - t0)
        history.append(pe + 0.1 * re)
        if it > POSTURE_ITERS + STALL_ITERS and history[-1] > STALL_RATIO * history[-1 - STALL_ITERS]:
            break
    raise PreHitInfeasible(
        f"pre-hit pose unreachable for launch direction {np.round(v0 / np.linalg.norm(v0), 3).tolist()}: "
        f"IK stalled at {pe * 1000:.1f} mm / {np.degrees(re):.2f} deg; {_ik_failure_reason(pm, conf, coll)}"
    )


def face_normal_rate(model: mujoco.MjModel, q: np.ndarray, joint: str = "joint7") -> float:
    """kappa = n^T J_p[:, joint]: face-centre speed along its normal per rad/s of `joint`."""
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_forward(model, data)
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, None, model.site(FACE_SITE).id)
    n = data.site(FACE_SITE).xmat.reshape(3, 3)[:, 2]
    return float(n @ jacp[:, model.joint(joint).dofadr[0]])


def backswing(
    model: mujoco.MjModel, q_goal: np.ndarray, distance: float = DEFAULT_BACKSWING, joint: str = "joint7"
) -> np.ndarray:
    r"""The stand-off configuration: `joint` turned back by distance / |kappa| rad, away from the ball.

    :math:`q_{\text{stand-off}} = q_{\text{goal}} - (s/\kappa)\, e_{\text{joint}}`, see `face_normal_rate`:
    s is the face's travel along its normal at the impact rate (for joint 7 of this club, 0.1 m per rad).
    """
    kappa = face_normal_rate(model, q_goal, joint)
    if abs(kappa) < 1e-3:
        raise PreHitInfeasible(f"{joint} does not move the face along its normal at the goal pose")
    q = np.asarray(q_goal, float).copy()
    q[model.joint(joint).qposadr[0]] -= distance / kappa
    return q


# ==================================================================================================
# Trajectory
# ==================================================================================================


def _trapezoid(v: float, a: float) -> float:
    """Duration of the rest-to-rest minimum-time profile of s from 0 to 1 with |s'| <= v, |s''| <= a."""
    return 2.0 / math.sqrt(a) if v * v >= a else 1.0 / v + v / a


@dataclass(frozen=True)
class Trajectory:
    r"""Piecewise-linear joint path through `waypoints`, each segment a rest-to-rest trapezoid in s.

    Robot coordinates `ROBOT_JOINTS` (base m, arm rad). Segment k runs from `starts[k]` for
    `durations[k]` with path-speed and path-acceleration limits `s_vel[k]`, `s_acc[k]`:
    :math:`q(t) = W_k + s(t - t_k)(W_{k+1} - W_k)`. `times`, `q` are samples every `SAMPLE_DT`
    (and at the end).
    """

    waypoints: np.ndarray  # (K + 1, 9)
    durations: np.ndarray  # (K,) s
    s_vel: np.ndarray  # (K,) 1/s
    s_acc: np.ndarray  # (K,) 1/s^2
    labels: tuple[str, ...]  # names of the waypoints
    times: np.ndarray  # (n,) s
    q: np.ndarray  # (n, 9)

    @property
    def duration(self) -> float:
        return float(self.durations.sum())

    @property
    def starts(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])

    def evaluate(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, qdot, qddot) at time t (clamped to [0, duration])."""
        starts = self.starts
        k = int(np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.durations) - 1))
        tau = float(np.clip(t - starts[k], 0.0, self.durations[k]))
        T, v, a = float(self.durations[k]), float(self.s_vel[k]), float(self.s_acc[k])
        ta = min(v / a, T / 2.0)
        vpk = a * ta
        if tau < ta:
            s, sd, sdd = 0.5 * a * tau**2, a * tau, a
        elif tau <= T - ta:
            s, sd, sdd = 0.5 * a * ta**2 + vpk * (tau - ta), vpk, 0.0
        else:
            r = T - tau
            s, sd, sdd = 1.0 - 0.5 * a * r**2, a * r, -a
        if tau >= T:
            s, sd, sdd = 1.0, 0.0, 0.0
        dq = self.waypoints[k + 1] - self.waypoints[k]
        return self.waypoints[k] + s * dq, sd * dq, sdd * dq


def time_scale(
    waypoints: Sequence[np.ndarray],
    labels: Sequence[str] | None = None,
    v_max: dict[str, float] | None = None,
    a_max: dict[str, float] | None = None,
) -> Trajectory:
    r"""Minimum-time rest-to-rest time scaling of the joint path through `waypoints` (robot coordinates).

    Segment k with :math:`\Delta = W_{k+1} - W_k` gets
    :math:`\dot s_{\max} = \min_j v_{\max,j}/|\Delta_j|`, :math:`\ddot s_{\max} = \min_j a_{\max,j}/|\Delta_j|`
    and the duration :math:`T_k = 1/\dot s_{\max} + \dot s_{\max}/\ddot s_{\max}` (or
    :math:`2/\sqrt{\ddot s_{\max}}` when the cruise speed is not reached).
    """
    W = np.array([np.asarray(w, float) for w in waypoints])
    vm = np.array([(v_max or V_MAX)[n] for n in ROBOT_JOINTS])
    am = np.array([(a_max or A_MAX)[n] for n in ROBOT_JOINTS])
    K = len(W) - 1
    durs, sv, sa = np.zeros(K), np.ones(K), np.ones(K)
    for k in range(K):
        dq = np.abs(W[k + 1] - W[k])
        moving = dq > 1e-12
        if moving.any():  # a segment of zero length takes no time
            sv[k] = float(np.min(vm[moving] / dq[moving]))
            sa[k] = float(np.min(am[moving] / dq[moving]))
            durs[k] = _trapezoid(sv[k], sa[k])
    names = tuple(labels) if labels is not None else tuple(f"w{k}" for k in range(len(W)))
    traj = Trajectory(W, durs, sv, sa, names, np.zeros(0), np.zeros((0, W.shape[1])))
    times = np.append(np.arange(0.0, traj.duration, SAMPLE_DT), traj.duration)
    q = np.array([traj.evaluate(t)[0] for t in times])
    return dataclasses.replace(traj, times=times, q=q)


# ==================================================================================================
# Plan and execute
# ==================================================================================================


@dataclass(frozen=True)
class PreHitResult:
    """Plan (and, after `execute_prehit`, execution) of the pre-hit stage.

    Configurations `q_start`, `q_goal`, `q_standoff` are full qpos vectors of the scene model;
    `trajectory` is in robot coordinates `ROBOT_JOINTS`. Execution fields are None until executed.
    """

    v0: np.ndarray  # (3,) desired launch velocity, world m/s
    p_ball: np.ndarray  # (3,) ball centre used for the target, world m
    backswing_distance: float  # m, s of `backswing`
    q_start: np.ndarray  # (nq,)
    q_goal: np.ndarray  # (nq,) face touching the ball
    q_standoff: np.ndarray  # (nq,) the end of the trajectory
    T_world_face_standoff: mink.SE3  # target pose of the hitting frame at the stand-off
    trajectory: Trajectory
    path: str  # which candidate path was taken: "direct", "swing" or "retract"
    ik: IKResult  # the goal IK
    planned_clearance: ClearanceReport
    ik_time: float  # s (host), goal IK
    plan_time: float  # s (host), stand-off, via-points, time scaling and collision checks
    # execution
    pos_err: float | None = None  # m, face position vs T_world_face_standoff after settling
    rot_err_deg: float | None = None  # deg
    executed_clearance: ClearanceReport | None = None
    ball_disturbance_m: float | None = None  # m, ball displacement during the execution
    settled: bool | None = None  # joint speeds fell below SETTLE_QVEL within MAX_SETTLE
    settle_time: float | None = None  # s (simulated) of holding after the trajectory
    tracking_err: float | None = None  # max over the trajectory and joints of |q - q_ref| (rad, m for the base)
    exec_sim_time: float | None = None  # s (simulated), trajectory plus settling
    exec_wall_time: float | None = None  # s (host)

    @property
    def duration(self) -> float:
        """Trajectory duration T (s)."""
        return self.trajectory.duration

    @property
    def planning_time(self) -> float:
        """IK plus trajectory planning (host s)."""
        return self.ik_time + self.plan_time


def _check_launch(v0: np.ndarray) -> np.ndarray:
    v0 = np.asarray(v0, float)
    if v0.shape != (3,) or not np.all(np.isfinite(v0)) or np.linalg.norm(v0) == 0.0:
        raise PreHitInfeasible(f"launch velocity must be a finite non-zero 3-vector, got {v0}")
    u = v0 / np.linalg.norm(v0)
    if u[2] <= 0.0:
        raise PreHitInfeasible(
            f"launch direction {np.round(u, 3).tolist()} points downwards (or level): "
            "the face would drive the ball into the tee"
        )
    if u[0] < 0.0:
        raise PreHitInfeasible(
            f"launch direction {np.round(u, 3).tolist()} points backwards (-x, away from the "
            "court); the robot's stance behind the tee only serves forward shots"
        )
    return v0


def _retreat_pose(pm: PlanningModel, q_app: np.ndarray) -> np.ndarray | None:
    """IK for the approach pose's club pulled back along its shaft and lifted; None if it fails."""
    m = pm.model
    conf = mink.Configuration(model=m, q=q_app.copy())
    conf.data.mocap_pos[:] = pm.data.mocap_pos
    conf.update()
    T = conf.get_transform_frame_to_world(frame_name="club", frame_type="body")
    shaft = T.rotation().as_matrix()[:, 2]  # club z: from the flange towards the head
    offset = -RETRACT_DISTANCE * shaft + np.array([0.0, 0.0, RETRACT_LIFT])
    target = mink.SE3.from_rotation_and_translation(rotation=T.rotation(), translation=T.translation() + offset)
    task = mink.FrameTask(frame_name="club", frame_type="body", position_cost=1.0, orientation_cost=1.0)
    task.set_target(transform_target_to_world=target)
    posture = mink.PostureTask(model=m, cost=1e-3)
    posture.set_target(target_q=q_app)
    steps = {n: IK_STEP[0] if n in BASE_JOINTS else IK_STEP[1] for n in ROBOT_JOINTS}
    limits = [
        mink.ConfigurationLimit(model=m, min_distance_from_limits=LIMIT_MARGIN),
        mink.VelocityLimit(model=m, velocities=steps),
    ]
    for _ in range(300):
        vel = mink.solve_ik(
            configuration=conf, tasks=[task, posture], dt=1.0, solver="daqp", damping=IK_DAMPING, limits=limits
        )
        conf.integrate_inplace(velocity=vel, dt=1.0)
        e = task.compute_error(configuration=conf)
        if np.linalg.norm(e[:3]) < 1e-3 and np.linalg.norm(e[3:]) < 1e-2:
            return conf.q.copy()
    return None


def _merge(reports: Sequence[ClearanceReport]) -> ClearanceReport:
    """The clearance of a path from those of its segments."""
    lo = min(reports, key=lambda r: r.min_distance)
    lo_env = min(reports, key=lambda r: r.min_env)
    return ClearanceReport(
        lo.min_distance,
        lo.pair,
        lo_env.min_env,
        lo_env.env_pair,
        min(r.certified for r in reports),
        sum(r.checks for r in reports),
    )


def _path_report(pm: PlanningModel, traj: Trajectory) -> ClearanceReport:
    """Clearance along every segment of `traj`; stops at the first segment that comes below `PLAN_CLEARANCE`."""
    reports = []
    for a, b in zip(traj.waypoints[:-1], traj.waypoints[1:], strict=True):
        reports.append(segment_clearance(pm, a, b, stop_below=PLAN_CLEARANCE))
        if reports[-1].min_distance < PLAN_CLEARANCE:
            break
    return _merge(reports)


def _needed_backswing(
    pm: PlanningModel, model: mujoco.MjModel, q_goal: np.ndarray, idx: np.ndarray, start: float
) -> float | None:
    """Smallest backswing (5 mm grid above `start`, up to 0.25 m) whose stand-off keeps `PLAN_CLEARANCE`."""
    for d in np.arange(start + 0.005, 0.2501, 0.005):
        if clearance(pm, backswing(model, q_goal, float(d))[idx])[0] >= PLAN_CLEARANCE:
            return float(d)
    return None


def plan_prehit(
    scene: Scene,
    v0: np.ndarray,
    backswing_distance: float = DEFAULT_BACKSWING,
    q_start: np.ndarray | None = None,
    p_ball: np.ndarray | None = None,
    q_goal: np.ndarray | None = None,
) -> PreHitResult:
    """Plan the pre-hit: goal IK, stand-off, collision-free minimum-time trajectory from `q_start`.

    Args:
        scene: the trial (or strike) scene; its model's qpos layout is used for the results.
        v0: desired launch velocity (world, m/s), e.g. ``Shooter(cfg).solve(p_ball, p_hole).v0``.
        backswing_distance: s (m) of `backswing`: joint 7 turns back by s / 0.1 m rad from the goal.
        q_start: start configuration (nq,), default the ``home`` keyframe.
        p_ball: ball centre (world), default `mjgolf.scene.ball_start`.
        q_goal: a known goal configuration (nq,) whose face already meets the ball with its normal
            along `v0` (e.g. a yaw-rotated copy of a solved one); the IK is then skipped. Its roll about
            the normal is free (a rotated pose keeps its own y axis), so only the contact point and the
            normal are checked.

    Raises:
        PreHitInfeasible: the launch direction is not served (downwards, backwards), the IK fails
            (reason: base slide range, joint limits, collisions), the stand-off or the start comes
            closer than `PLAN_CLEARANCE` to anything (for the club against the tee the message gives
            the backswing that would clear it), or no candidate path keeps `PLAN_CLEARANCE`.
    """
    t0 = time.perf_counter()
    v0 = _check_launch(v0)
    if not backswing_distance > 0.0:
        raise PreHitInfeasible(f"backswing_distance must be > 0, got {backswing_distance}")
    cfg, model = scene.cfg, scene.model
    pm = planning_model(cfg)
    p_ball = ball_start(cfg) if p_ball is None else np.asarray(p_ball, float)
    pm.set_ball(p_ball)
    idx = _robot_qpos_index(model)
    q_start = np.asarray(model.key("home").qpos if q_start is None else q_start, float).copy()

    # Joint-7 room: the stand-off and approach lie on the side of -kappa, the follow-through beyond the goal.
    j7 = ROBOT_JOINTS.index("joint7")
    lo7, hi7 = pm.model.jnt_range[j7] + np.array([LIMIT_MARGIN, -LIMIT_MARGIN])
    back = backswing_distance / abs(pm.kappa) + APPROACH_SWING  # rad
    j7_range = (lo7 + FOLLOW_THROUGH, hi7 - back) if pm.kappa < 0 else (lo7 + back, hi7 - FOLLOW_THROUGH)
    if q_goal is None:
        ik = solve_goal(model, q_start, v0, p_ball, cfg, joint7_range=j7_range)
    else:
        conf = mink.Configuration(model, np.asarray(q_goal, float))
        T_face = conf.get_transform_frame_to_world(FACE_SITE, "site").as_matrix()
        n = v0 / np.linalg.norm(v0)
        pe = float(np.linalg.norm(T_face[:3, 3] - contact_point(p_ball, v0, cfg.ball.radius)))
        re = float(np.arccos(np.clip(T_face[:3, 2] @ n, -1.0, 1.0)))
        if pe > 10 * POS_TOL or re > 10 * ROT_TOL:
            raise PreHitInfeasible(
                f"the given goal pose is {pe * 1e3:.2f} mm / {np.degrees(re):.3f} deg off the target"
            )
        ik = IKResult(np.asarray(q_goal, float).copy(), pe, re, 0, 0.0)
    t_ik = time.perf_counter() - t0

    t1 = time.perf_counter()
    q_goal = ik.q
    q_stand = backswing(model, q_goal, backswing_distance)
    r_stand, r_start = q_stand[idx], q_start[idx]
    r_app = r_stand.copy()
    r_app[j7] -= float(np.sign(pm.kappa)) * APPROACH_SWING
    d_stand, k_stand = clearance(pm, r_stand)
    if d_stand < PLAN_CLEARANCE:
        pair = pm.pair_name(k_stand)
        msg = f"at the stand-off ({backswing_distance * 100:.1f} cm backswing) {pair} are {d_stand * 1e3:.1f} mm apart"
        if any(c in pair for c in ("club_head", "hosel", "shaft")) and any(o in pair for o in ("ball", "tee")):
            need = _needed_backswing(pm, model, q_goal, idx, backswing_distance)
            msg += (
                f"; a backswing_distance of {need:.3f} m would clear it"
                if need is not None
                else "; no backswing up to 0.25 m clears it"
            )
        raise PreHitInfeasible(msg + f" (need >= {PLAN_CLEARANCE * 1e3:.0f} mm)")
    d_start, k_start = clearance(pm, r_start)
    if d_start < PLAN_CLEARANCE:
        raise PreHitInfeasible(
            f"the start configuration is too close: {pm.pair_name(k_start)} at "
            f"{d_start * 1e3:.1f} mm (need >= {PLAN_CLEARANCE * 1e3:.0f} mm)"
        )
    pm.data.qpos[:] = r_stand
    mujoco.mj_kinematics(pm.model, pm.data)
    T_face = T_world_frame(pm.model, pm.data, FACE_SITE, "site")

    candidates = sorted(
        [
            (time_scale([r_start, r_stand], ["start", "stand-off"]), "direct"),
            (time_scale([r_start, r_app, r_stand], ["start", "approach", "stand-off"]), "swing"),
        ],
        key=lambda c: c[0].duration,
    )
    tried: list[tuple[str, ClearanceReport]] = []
    for attempt in range(2):
        if attempt == 1:  # both short paths collide: add the retreat via-point
            r_ret = _retreat_pose(pm, r_app)
            if r_ret is None:
                break
            labels = ["start", "retreat", "approach", "stand-off"]
            candidates = [(time_scale([r_start, r_ret, r_app, r_stand], labels), "retract")]
        for traj, name in candidates:
            rep = _path_report(pm, traj)
            if rep.min_distance >= PLAN_CLEARANCE:
                return PreHitResult(
                    v0=v0,
                    p_ball=p_ball,
                    backswing_distance=backswing_distance,
                    q_start=q_start,
                    q_goal=q_goal,
                    q_standoff=q_stand,
                    T_world_face_standoff=T_face,
                    trajectory=traj,
                    path=name,
                    ik=ik,
                    planned_clearance=rep,
                    ik_time=t_ik,
                    plan_time=time.perf_counter() - t1,
                )
            tried.append((name, rep))
    detail = ", ".join(f"'{n}' {r.min_distance * 1e3:.1f} mm ({r.pair})" for n, r in tried)
    raise PreHitInfeasible(
        f"no collision-free approach to the stand-off (need >= {PLAN_CLEARANCE * 1e3:.0f} mm): {detail}"
    )


def _servo_gains(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(actuator ids, robot-coordinate index, kp, kv) of the position servos on `ROBOT_JOINTS`."""
    act, rob, kp, kv = [], [], [], []
    for a in range(model.nu):
        if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT:
            continue
        name = model.joint(int(model.actuator_trnid[a, 0])).name
        if name not in ROBOT_JOINTS:
            continue
        g, b = model.actuator_gainprm[a, 0], model.actuator_biasprm[a, :3]
        if not (b[0] == 0.0 and abs(b[1] + g) < 1e-9 * max(1.0, g)):
            raise ValueError(f"actuator {model.actuator(a).name} is not a position servo")
        act.append(a), rob.append(ROBOT_JOINTS.index(name)), kp.append(g), kv.append(-b[2])
    if sorted(rob) != list(range(len(ROBOT_JOINTS))):
        raise ValueError("every robot joint needs one position servo")
    return np.array(act), np.array(rob), np.array(kp), np.array(kv)


def execute_prehit(
    scene: Scene, data: mujoco.MjData, result: PreHitResult, on_step: Callable[[mujoco.MjData], None] | None = None
) -> PreHitResult:
    r"""Drive the position servos along `result.trajectory` in `scene`, hold the stand-off until settled.

    ``data`` must be at the trajectory's start (e.g. freshly reset to ``home``); it is left at the
    settled stand-off with ``ctrl`` holding it, ready for the strike. Per simulation step the servo
    of joint j gets :math:`u_j = q_{r,j} + (\tau_{\mathrm{ff},j} + k_{v,j} \dot q_{r,j}) / k_{p,j}`.

    `on_step(data)`, if given, is called after every simulation step (e.g. a video recorder).

    Returns `result` with the execution fields: face pose error against
    `PreHitResult.T_world_face_standoff`, minimum clearance along the executed path (in the
    planning model, ball obstacle at the ball's position before the motion), the ball's displacement
    ``ball_disturbance_m``, whether and when the robot settled, and simulated and host times.
    """
    t0 = time.perf_counter()
    model, pm = scene.model, planning_model(scene.cfg)
    idx = _robot_qpos_index(model)
    dof = np.array([model.joint(n).dofadr[0] for n in ROBOT_JOINTS])
    traj = result.trajectory
    if np.max(np.abs(data.qpos[idx] - traj.waypoints[0])) > 1e-3:
        raise ValueError("data is not at the trajectory's start configuration")
    act, rob, kp, kv = _servo_gains(model)
    p_ball0 = data.body("ball").xpos.copy()
    pm.set_ball(p_ball0)
    inv = mujoco.MjData(pm.model)
    h = model.opt.timestep

    def command(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> None:
        inv.qpos[:], inv.qvel[:], inv.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(pm.model, inv)
        data.ctrl[act] = q[rob] + (inv.qfrc_inverse[rob] + kv * qd[rob]) / kp

    n_steps = int(math.ceil(traj.duration / h))
    path = np.empty((n_steps + int(MAX_SETTLE / h) + 2, len(ROBOT_JOINTS)))
    path[0] = data.qpos[idx]
    n = 1
    track = 0.0
    for k in range(n_steps):
        ref = traj.evaluate(k * h)
        track = max(track, float(np.max(np.abs(data.qpos[idx] - ref[0]))))
        command(*ref)
        mujoco.mj_step(model, data)
        if on_step is not None:
            on_step(data)
        path[n] = data.qpos[idx]
        n += 1
    q_end = traj.waypoints[-1]
    command(q_end, np.zeros_like(q_end), np.zeros_like(q_end))
    calm, settled, t_hold = 0, False, 0.0
    while t_hold < MAX_SETTLE:
        mujoco.mj_step(model, data)
        if on_step is not None:
            on_step(data)
        t_hold += h
        path[n] = data.qpos[idx]
        n += 1
        calm = calm + 1 if np.max(np.abs(data.qvel[dof])) < SETTLE_QVEL else 0
        if calm * h >= SETTLE_HOLD:
            settled = True
            break
    mujoco.mj_forward(model, data)
    pe, re = pose_error(T_world_frame(model, data, FACE_SITE, "site"), result.T_world_face_standoff)
    executed = path_clearance(pm, path[:n])
    disturbance = float(np.linalg.norm(data.body("ball").xpos - p_ball0))
    return dataclasses.replace(
        result,
        pos_err=pe,
        rot_err_deg=float(np.degrees(re)),
        executed_clearance=executed,
        ball_disturbance_m=disturbance,
        settled=settled,
        settle_time=t_hold,
        tracking_err=track,
        exec_sim_time=n_steps * h + t_hold,
        exec_wall_time=time.perf_counter() - t0,
    )
