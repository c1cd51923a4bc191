"""The application of a `mjgolf.world.perturbation.Perturbation`: the trial's world made real in the config, the
compiled model, the data and the signals (the draw itself is `mjgolf.world.perturbation`).

* **config** (`apply_config`): club-ball restitution, ball mass and radius, drag alpha, tee height,
  terrain restitution and rolling resistance. Build the trial's scene from the returned config; the
  contact calibration of `mjgolf.scene.contact` then realises the world's restitutions exactly.
* **compiled model** (`apply_model`): club head mass (the head's box solid gains or loses mass, the
  club body's mass, centre of mass and inertia are recomputed exactly) and the gains of the seven
  arm position servos. `perturb_strike_servos` scales the two velocity servos after
  `mjgolf.strike.enter_strike_mode` has set them.
* **data** (`place_ball`): the ball's offset on the tee.
* **signals**: the strike command per step, delayed and with a velocity-tracking (calibration) error
  (`strike_command`), and the joint state the controllers measure (`measure_joints`,
  `noisy_servo_ctrl`, `ServoNoise`); `perturbed_strike` is the whole strike in the perturbed world.

Frames: world frame of `mjgolf.scene.build` (x towards the court, z up, the tee at the origin).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import mujoco
import numpy as np

from mjgolf import strike
from mjgolf.config import Config, override, validate
from mjgolf.robot.modes import robot_mode
from mjgolf.scene.massprops import HEAD_GEOM, add_geom_mass, nominal_head_mass, scale_servo_gains
from mjgolf.scene.robot import ARM_ACTUATORS, STRIKE_ACTUATORS
from mjgolf.world.perturbation import Perturbation


def club_file(cfg: Config) -> str:
    """The MJCF file (in ``mjcf/``) of the club the scene of `cfg` holds (its robot mode's)."""
    return robot_mode(cfg).club_file


def apply_config(cfg: Config, p: Perturbation) -> Config:
    """The world config: `cfg` with the perturbation's config-valued fields written in, validated.

    The tee height's deviation moves the tee the ball sits on (the robot mode's ``tee_key``: the post's
    ``ball.tee_height``, the ring tee's ``robot.ring_height``)."""
    values: dict[str, Any] = {
        "ball.restitution": p.restitution,
        "ball.mass": p.ball_mass,
        "ball.radius": p.ball_radius,
        "ball.tee_height": p.tee_height,
        "sim.drag_alpha": p.drag_alpha,
        "terrain.restitution": p.terrain_restitution,
        "terrain.rolling_friction": p.rolling_friction,
    }
    tee_key = robot_mode(cfg).tee_key
    if tee_key != "ball.tee_height" and p.tee_height != cfg.ball.tee_height:
        values[tee_key] = robot_mode(cfg).tee_top(cfg) + (p.tee_height - cfg.ball.tee_height)
    world = override(cfg, values)
    validate(world)
    return world


def apply_model(
    model: mujoco.MjModel, p: Perturbation, data: mujoco.MjData | None = None, club: str = "club.xml"
) -> None:
    """Apply the model-level perturbation to a compiled scene model in place (call once, after building).

    Club head mass (`add_geom_mass` on ``club_head`` with dm = (scale - 1) x the nominal head mass) and
    the arm's position-servo gains (`scale_servo_gains` on ``actuator1..7``). The club-ball contact
    stays as calibrated for the nominal head mass, as a real club's would. `data` (if given) is used by
    ``mj_setConst``; a scratch one otherwise. `club`: the MJCF file of the scene's club (`club_file`).
    """
    if p.head_mass_scale != 1.0:
        add_geom_mass(model, model.geom(HEAD_GEOM).id, (p.head_mass_scale - 1.0) * nominal_head_mass(club))
        mujoco.mj_setConst(model, data if data is not None else mujoco.MjData(model))
    if any(s != 1.0 for s in p.servo_gain_scale):
        scale_servo_gains(model, ARM_ACTUATORS, p.servo_gain_scale)


def perturb_strike_servos(model: mujoco.MjModel, p: Perturbation) -> None:
    """Scale the strike's velocity servos (``actuator7``, ``actuator6``) by ``p.strike_gain_scale``.

    Call right after `mjgolf.strike.enter_strike_mode` (which writes the nominal velocity gains);
    `mjgolf.strike.exit_strike_mode` restores the position servos saved before.
    """
    scale_servo_gains(model, STRIKE_ACTUATORS, p.strike_gain_scale)


def tee_offset(p: Perturbation) -> tuple[float, float]:
    """(dx, dy) m: the ball centre's offset on the tee in the world frame."""
    return float(p.tee_offset[0]), float(p.tee_offset[1])


def place_ball(model: mujoco.MjModel, data: mujoco.MjData, p: Perturbation) -> None:
    """Move the ball (at rest on the tee, e.g. after ``Scene.reset``) by `tee_offset` and run forward."""
    adr = int(model.jnt_qposadr[model.joint("ball").id])
    dx, dy = tee_offset(p)
    if dx == 0.0 and dy == 0.0:
        return  # the identity leaves the data untouched (bit-identical trials)
    data.qpos[adr] += dx
    data.qpos[adr + 1] += dy
    mujoco.mj_forward(model, data)


def strike_command(qdot: np.ndarray, p: Perturbation, steps: int) -> np.ndarray:
    r"""(steps, 2) per-step command of the strike servos (joint7, joint6) for the planned ``qdot``.

    Step k gets :math:`u_k = 0` for :math:`k < d` (the command has not arrived: the velocity servos
    hold the joints still) and :math:`u_k = \mathrm{diag}(s)\, \dot q` afterwards, with d =
    ``p.strike_delay`` and s = ``p.strike_track_scale``. Run the strike ``STEPS + d`` steps so that the
    position test's window is as long after the command as in the dataset.
    """
    qdot = np.asarray(qdot, float).reshape(2)
    u = np.tile(qdot * np.asarray(p.strike_track_scale), (int(steps), 1))
    u[: min(int(p.strike_delay), int(steps))] = 0.0
    return u


def measure_joints(
    q: np.ndarray, qdot: np.ndarray, p: Perturbation, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Measured joint state: (q + N(0, q_noise^2), qdot + N(0, qd_noise^2)), independent per entry."""
    q = np.asarray(q, float)
    qdot = np.asarray(qdot, float)
    if p.q_noise == 0.0 and p.qd_noise == 0.0:
        return q.copy(), qdot.copy()
    return q + p.q_noise * rng.standard_normal(q.shape), qdot + p.qd_noise * rng.standard_normal(qdot.shape)


def noisy_servo_ctrl(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    actuators: Sequence[int],
    ctrl: np.ndarray,
    p: Perturbation,
    rng: np.random.Generator,
) -> np.ndarray:
    r"""Controls that make MuJoCo's affine servos act on a *measured* joint state.

    A joint actuator computes :math:`\tau = g_0 u + b_1 q + b_2 \dot q` from the true state. A drive that
    measures :math:`q_m = q + n_q`, :math:`\dot q_m = \dot q + n_{\dot q}` (`measure_joints`) applies
    :math:`g_0 u + b_1 q_m + b_2 \dot q_m`, which equals the true-state law at
    :math:`u' = u + (b_1 n_q + b_2 n_{\dot q}) / g_0`. Returns :math:`u'` for `actuators` (ids), given
    their intended controls `ctrl`; set ``data.ctrl[actuators] = u'`` before each ``mj_step``.
    (Position servo: :math:`u' = u - n_q - (k_v / k_p) n_{\dot q}`.)
    """
    ids = np.asarray(actuators, int)
    ctrl = np.asarray(ctrl, float)
    if p.q_noise == 0.0 and p.qd_noise == 0.0:
        return ctrl.copy()
    jnt = model.actuator_trnid[ids, 0]
    q = data.qpos[model.jnt_qposadr[jnt]]
    qd = data.qvel[model.jnt_dofadr[jnt]]
    qm, qdm = measure_joints(q, qd, p, rng)
    g0 = model.actuator_gainprm[ids, 0]
    b1, b2 = model.actuator_biasprm[ids, 1], model.actuator_biasprm[ids, 2]
    return ctrl + (b1 * (qm - q) + b2 * (qdm - qd)) / g0


class ServoNoise:
    """`noisy_servo_ctrl` for a fixed set of actuators, with their joint addresses and gains looked up once
    (the pre-hit calls it every step). Same draws, same result as `noisy_servo_ctrl` while the gains
    are those of construction time and `cutoff_hz` is 0; above 0 the measured velocity is low-passed first."""

    def __init__(
        self,
        model: mujoco.MjModel,
        actuators: Sequence[int],
        p: Perturbation,
        rng: np.random.Generator,
        cutoff_hz: float = 0.0,
    ):
        ids = np.asarray(actuators, int)
        jnt = model.actuator_trnid[ids, 0]
        self.qadr = model.jnt_qposadr[jnt].copy()
        self.dadr = model.jnt_dofadr[jnt].copy()
        self.g0 = model.actuator_gainprm[ids, 0].copy()
        self.b1 = model.actuator_biasprm[ids, 1].copy()
        self.b2 = model.actuator_biasprm[ids, 2].copy()
        self.p, self.rng, self.n = p, rng, len(ids)
        self.active = not (p.q_noise == 0.0 and p.qd_noise == 0.0)
        # the drive's first-order low-pass on the measured velocity (``robot.velocity_filter_hz``; 0: none)
        h = float(model.opt.timestep)
        self.beta = 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * h) if cutoff_hz > 0 else 1.0
        self.qd_filtered: np.ndarray | None = None
        self.reading: tuple[np.ndarray, np.ndarray] | None = None

    def __call__(self, data: mujoco.MjData, ctrl: np.ndarray) -> np.ndarray:
        ctrl = np.asarray(ctrl, float)
        if not self.active:
            self.reading = (data.qpos[self.qadr].copy(), data.qvel[self.dadr].copy())
            return ctrl.copy()
        q, qd = data.qpos[self.qadr], data.qvel[self.dadr]
        qm = q + self.p.q_noise * self.rng.standard_normal(self.n)
        qdm = qd + self.p.qd_noise * self.rng.standard_normal(self.n)
        if self.beta < 1.0:
            prev = self.qd_filtered
            self.qd_filtered = qdm.copy() if prev is None else prev + self.beta * (qdm - prev)
            qdm = self.qd_filtered
        self.reading = (qm, qdm)  # what the drive measured this step: joint positions and velocities
        return ctrl + (self.b1 * (qm - q) + self.b2 * (qdm - qd)) / self.g0


def perturbed_strike(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    qdot: np.ndarray,
    cfg: Config,
    p: Perturbation,
    rng: np.random.Generator,
    on_step: Callable[[mujoco.MjData], None] | None = None,
) -> strike.StrikeResult:
    r"""The strike of `mjgolf.strike` in the live simulation, in the perturbed world.

    As the trial's strike (`mjgolf.methods.base.strike_in_scene`; bit-identical to it for the identity
    perturbation): strike mode, one snapshot per step, the position test, the reading propagated back
    to the separation with the flight of `cfg` (the planner's: the robot's own reading). In addition
    the velocity servos' gains are scaled (`perturb_strike_servos`), the command of step k is
    `strike_command` (delay d and tracking error; the window is ``STEPS + d`` steps), and every arm
    servo acts on the measured joint state (`noisy_servo_ctrl`, noise from `rng`). Times in the result
    count from the strike's start, so ``t_sep`` includes the delay. `on_step(data)` runs after every step.
    """
    geo = strike.BallGeoms.from_model(model)
    saved = strike.enter_strike_mode(model, data, qdot)
    perturb_strike_servos(model, p)
    n = strike.STEPS + int(p.strike_delay)
    cmd = strike_command(qdot, p, n)
    arm = np.array([model.actuator(a).id for a in ARM_ACTUATORS])
    ctrl = data.ctrl[arm].copy()
    col = {a: i for i, a in enumerate(arm.tolist())}
    sid = [col[a] for a in saved.ids]
    pb = np.empty((n, 3))
    vb = np.empty((n, 3))
    bp = np.empty((n, len(geo.bodies), 3))
    br = np.empty((n, len(geo.bodies), 3, 3))
    dof = geo.ball_dof
    for k in range(n):
        ctrl[sid] = cmd[k]
        data.ctrl[arm] = noisy_servo_ctrl(model, data, arm, ctrl, p, rng)
        vb[k] = data.qvel[dof : dof + 3]
        mujoco.mj_step(model, data)
        pb[k] = data.xpos[geo.ball_body]
        bp[k] = data.xpos[geo.bodies]
        br[k] = data.xmat[geo.bodies].reshape(-1, 3, 3)
        if on_step is not None:
            on_step(data)
    strike.exit_strike_mode(model, data, saved)
    d_head, d_other = strike.snapshot_distances(np, geo, pb, bp, br)
    raw = strike.classify(np, d_head[None], d_other[None], pb[None], vb[None])
    return strike.finish(raw, cfg)
