r"""Pre-hit: put the club face against the ball with its normal along the launch velocity.

Stage 1 (`solve_goal`) solves differential IK with mink for the base slide joints and all seven
arm joints at once: a `FrameTask` drives the hitting frame (site ``club_face``) to the desired
:math:`T_{WH}` of `mjgolf.frames`, with the hitting point on the ball's surface, and a small
posture task regularises the redundancy. It stops on tolerance, not on an iteration count.

Stage 2 (`backswing`) stands the face off the ball by turning the striking joint 7 back, so that
the face travels `backswing` metres along its arc before it meets the ball in the goal pose:
:math:`\Delta q_7 = -s / \kappa` with :math:`\kappa = n^\top J_{p,7}` the face-normal speed per unit
joint-7 rate.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import mink
import mujoco
import numpy as np

from mjgolf.config import Config
from mjgolf.errors import PreHitInfeasible
from mjgolf.frames import T_world_hit, contact_point

FACE_SITE = "club_face"
POS_TOL = 1e-5  # m
ROT_TOL = 1e-4  # rad
MAX_ITERS = 2000  # a safety net only; convergence is judged on the tolerances


@dataclass(frozen=True)
class IKResult:
    q: np.ndarray  # (nq,) full configuration (ball untouched)
    pos_err: float  # m
    rot_err: float  # rad
    iterations: int
    solve_time: float  # s


def face_pose_error(model: mujoco.MjModel, q: np.ndarray, target: mink.SE3) -> tuple[float, float]:
    """(position error m, rotation error rad) of the hitting frame at configuration q."""
    cfg = mink.Configuration(model, q)
    err = (cfg.get_transform_frame_to_world(FACE_SITE, "site").inverse() @ target).log()
    return float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:]))


def solve_goal(model: mujoco.MjModel, q_start: np.ndarray, v0: np.ndarray, p_ball: np.ndarray, cfg: Config,
               posture_cost: float = 1e-3) -> IKResult:
    """Differential IK for the goal pose: the face touches the ball with its normal along v0."""
    t0 = time.perf_counter()
    target = T_world_hit(v0, contact_point(p_ball, v0, cfg.ball.radius))
    conf = mink.Configuration(model, np.asarray(q_start, float).copy())
    face = mink.FrameTask(frame_name=FACE_SITE, frame_type="site", position_cost=1.0, orientation_cost=1.0)
    face.set_target(target)
    posture = mink.PostureTask(model=model, cost=posture_cost)
    posture.set_target(np.asarray(q_start, float))
    limits = [mink.ConfigurationLimit(model=model)]
    dt = 0.05
    for it in range(1, MAX_ITERS + 1):
        # The posture task only shapes the approach; the final iterations polish the face pose alone.
        tasks = [face, posture] if it < 60 else [face]
        vel = mink.solve_ik(configuration=conf, tasks=tasks, dt=dt, solver="daqp", damping=1e-6, limits=limits)
        conf.integrate_inplace(vel, dt)
        e = face.compute_error(conf)
        pe, re = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
        if pe < POS_TOL and re < ROT_TOL:
            return IKResult(conf.q.copy(), pe, re, it, time.perf_counter() - t0)
    raise PreHitInfeasible(
        f"pre-hit pose unreachable for launch direction {np.round(v0 / np.linalg.norm(v0), 3).tolist()}: "
        f"IK stalled at {pe * 1000:.1f} mm / {np.degrees(re):.2f} deg"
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


def backswing(model: mujoco.MjModel, q_goal: np.ndarray, distance: float, joint: str = "joint7") -> np.ndarray:
    """The stand-off configuration: `joint` turned back so the face is `distance` m behind the ball."""
    kappa = face_normal_rate(model, q_goal, joint)
    if abs(kappa) < 1e-3:
        raise PreHitInfeasible(f"{joint} does not move the face along its normal at the goal pose")
    q = np.asarray(q_goal, float).copy()
    q[model.joint(joint).qposadr[0]] -= distance / kappa
    return q
