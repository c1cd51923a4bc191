r"""A ball-less rehearsal of the stroke: the arm's drive gains read from its own joint encoders.

A drive's torque constant is known to a few per cent (servo drives' datasheets: 5-10 %; the world's
``servo_gain``). The arm's position servo :math:`\tau = s\,[k_p (u - \hat q) - k_v \hat{\dot q}]` on the measured
state :math:`\hat q, \hat{\dot q}` then scales its feed-forward torque by the drive's :math:`s` too, so the arm lags
or leads the plan and the head meets the ball off its planned speed and path: at ``realistic`` this is most of
the strike's scatter (docs/golf.md).

Before the ball is teed, the robot swings the planned stroke once through the empty tee (`rehearse`): in the
trial's world, with its drives and its joint-sensor noise (a stream of its own, `REHEARSAL_STREAM`), and with
no contact (no ball, no peg). Its drives log what they measured each step and the torque they were asked for,
:math:`f_k = k_p (u_k - \hat q_k) - k_v \hat{\dot q}_k` with the nominal gains; the world applied
:math:`s \odot f_k`. The fit (`fit_gains`) plays :math:`g \odot f_k` as open-loop torques in the robot's own model
from the hold before the swing (where the arm rests on its set point whatever its gains, its weight compensated),
and finds the seven gains :math:`g` whose swing passes through the logged positions, by least squares on
finite-difference sensitivities (step `GAIN_STEP`; Gauss-Newton from the nominal, `ITERATIONS` steps). Replaying
the logged torques carries the servos' response to the sensors' noise into the model, so what the fit leaves is the
encoders' own noise. The stroke is then played with the feed-forward divided by the gains read (`corrected_plan`),
so that the world's drive applies the torque the plan asked for.

What the robot sees is what a real one logs: its joint encoders and its drives' commands during a motion of its
own, with the sensors' noise. The rehearsal never touches a ball, so it replays nothing of the shot; the green,
the ball and the cup are not read.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass

import mujoco
import numpy as np

from mjgolf.robot.stroke import Stroke, StrokePlan
from mjgolf.world import perturbation as world
from mjgolf.world.apply import ServoNoise

__all__ = [
    "GAIN_STEP",
    "REHEARSAL_STREAM",
    "DriveLog",
    "Rehearsal",
    "corrected_plan",
    "drive_log",
    "fit_gains",
    "rehearse",
]

REHEARSAL_STREAM = 6  # `mjgolf.world.placement.placement_rng` stream of the rehearsal's joint-sensor noise
GAIN_STEP = 0.02  # relative step of a gain in the sensitivities
# the drives' torque-constant tolerance, one standard deviation: servo drives' datasheets give 5-10 %
# (`mjgolf.world.perturbation`, ``servo_gain``)
GAIN_PRIOR = 0.05
ITERATIONS = 2  # Gauss-Newton steps of the fit
AFTER_IMPACT = 10  # steps of the log past the planned impact
HOLD_MEAN = 40  # steps of the hold before the swing averaged for the fit's first guess of the arm's pose
STATE_STEP = 1e-4  # rad and rad/s, the step of the swing's initial state in the sensitivities


@dataclass(frozen=True)
class DriveLog:
    """The arm drives' log of a swing (``actuator1..7``): per step k, the joint positions measured and the torque
    asked of the drive (nominal gains)."""

    q: np.ndarray  # (K, 7) rad
    torque: np.ndarray  # (K, 7) N m


@dataclass(frozen=True)
class Rehearsal:
    """The gains read by a rehearsal (``actuator1..7``, over the nominal) and the fit's residual."""

    gains: tuple[float, ...]
    residual: float  # rad, rms of the encoders' log less the fitted model's swing
    steps: int  # steps fitted


def _dry(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of `model` without contacts: the rehearsal swings through the empty tee."""
    m = copy.copy(model)
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return m


def _arm(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """The arm actuators' ids and their joints' qpos addresses."""
    ids = np.array([model.actuator(a).id for a in world.ARM_ACTUATORS])
    return ids, model.jnt_qposadr[model.actuator_trnid[ids, 0]].copy()


def _nominal_gains(st: Stroke) -> tuple[np.ndarray, np.ndarray]:
    """The arm servos' nominal (kp, kv), ``actuator1..7`` order."""
    ids, _ = _arm(st.model)
    m = st.model
    return m.actuator_gainprm[ids, 0].copy(), -m.actuator_biasprm[ids, 2].copy()


def drive_log(
    st: Stroke,
    model: mujoco.MjModel,
    q_start: np.ndarray,
    ctrl: np.ndarray,
    steps: int,
    noise: ServoNoise,
) -> DriveLog:
    """Play `ctrl`'s first `steps` rows from rest at `q_start` (robot joints) in `model` with no contact, the arm's
    servos on `noise`'s measured state, and log what the drives measured and were asked (`DriveLog`)."""
    m = _dry(model)
    d = mujoco.MjData(m)
    d.qpos[st.limits.qpos_adr] = q_start
    mujoco.mj_forward(m, d)
    ids, _ = _arm(m)
    kp, kv = _nominal_gains(st)
    q_log, f_log = np.empty((steps, len(ids))), np.empty((steps, len(ids)))
    for k in range(steps):
        d.ctrl[:] = ctrl[min(k, len(ctrl) - 1)]
        d.ctrl[ids] = noise(d, d.ctrl[ids])
        qm, qdm = noise.reading
        u = ctrl[min(k, len(ctrl) - 1), ids]
        q_log[k], f_log[k] = qm, kp * (u - qm) - kv * qdm
        mujoco.mj_step(m, d)
    return DriveLog(q_log, f_log)


def _torque_model(st: Stroke) -> tuple[mujoco.MjModel, np.ndarray, np.ndarray]:
    """`st`'s model without contact, its arm actuators turned to plain torque motors; their ids and qpos addresses."""
    m = _dry(st.model)
    ids, adr = _arm(m)
    m.actuator_gainprm[ids, :] = 0.0
    m.actuator_gainprm[ids, 0] = 1.0
    m.actuator_biasprm[ids, :] = 0.0
    m.actuator_ctrllimited[ids] = 0  # the servos' set-point range; the force range stays
    return m, ids, adr


def _replay(
    st: Stroke, plan: StrokePlan, torque: np.ndarray, gains: np.ndarray, q0: np.ndarray, qd0: np.ndarray
) -> np.ndarray:
    """(K, 7) arm positions after each step of the model played from the arm at `q0`, `qd0` (the rest of the robot
    at the hold's set point, at rest) with the arm torques `gains` * `torque` (K, 7) and the plan's swing controls
    on the other actuators."""
    m, ids, adr = _torque_model(st)
    d = mujoco.MjData(m)
    d.qpos[st.limits.qpos_adr] = plan.q[plan.k_swing]
    d.qpos[adr] = q0
    d.qvel[m.jnt_dofadr[m.actuator_trnid[ids, 0]]] = qd0
    mujoco.mj_forward(m, d)
    out = np.empty_like(torque)
    ctrl = plan.ctrl[plan.k_swing :]
    for k in range(len(torque)):
        d.ctrl[:] = ctrl[min(k, len(ctrl) - 1)]
        d.ctrl[ids] = gains * torque[k]
        mujoco.mj_step(m, d)
        out[k] = d.qpos[adr]
    return out


def fit_gains(
    st: Stroke, plan: StrokePlan, log: DriveLog, sensor_noise: float, iterations: int = ITERATIONS
) -> Rehearsal:
    """The arm's gains whose logged torques, replayed in `st`'s own model from the hold before the swing, pass the
    swing through the logged positions (`log`: the whole stroke's, from home; its readings' noise `sensor_noise`,
    rad). The arm's state at the swing's start is fitted with them: the readings locate it only to the sensors'
    noise, and the replay has no feedback. Each gain has the drives' tolerance `GAIN_PRIOR` as its prior, so that
    a joint the swing hardly loads keeps about its nominal gain."""
    k0, n = plan.k_swing, len(world.ARM_ACTUATORS)
    torque, target = log.torque[k0:-1], log.q[k0 + 1 :]  # the reading after each step played
    theta = np.concatenate([np.ones(n), log.q[k0 - HOLD_MEAN : k0].mean(axis=0), np.zeros(n)])
    steps = np.concatenate([GAIN_STEP * np.ones(n), STATE_STEP * np.ones(2 * n)])

    def run(th: np.ndarray) -> np.ndarray:
        return _replay(st, plan, torque, th[:n], th[n : 2 * n], th[2 * n :])

    for _ in range(iterations):
        base = run(theta)
        cols = []
        for j in range(len(theta)):
            th = theta.copy()
            th[j] += steps[j]
            cols.append(((run(th) - base) / steps[j]).ravel())
        w = 1.0 / max(sensor_noise, 1e-7)
        a = np.vstack([w * np.stack(cols, axis=1), np.eye(n, len(theta)) / GAIN_PRIOR])
        b = np.concatenate([w * (target - base).ravel(), (1.0 - theta[:n]) / GAIN_PRIOR])
        delta, *_ = np.linalg.lstsq(a, b, rcond=None)
        theta = theta + delta
    residual = float(np.sqrt(np.mean((target - run(theta)) ** 2)))
    return Rehearsal(tuple(float(g) for g in theta[:n]), residual, len(target))


def rehearse(
    st: Stroke,
    plan: StrokePlan,
    world_model: mujoco.MjModel,
    q_start: np.ndarray,
    p: world.Perturbation,
    rng: np.random.Generator,
    cutoff_hz: float = 0.0,
) -> Rehearsal:
    """Swing `plan` once in `world_model` (the world `p`, its sensors' noise drawn from `rng`) with no contact,
    from rest at `q_start` to just past the planned impact, and read the arm's gains from the drives' log."""
    steps = min(plan.k_impact + AFTER_IMPACT, len(plan.ctrl))
    ids, _ = _arm(world_model)
    log = drive_log(st, world_model, q_start, plan.ctrl, steps, ServoNoise(world_model, ids, p, rng, cutoff_hz))
    return fit_gains(st, plan, log, p.q_noise)


def corrected_plan(st: Stroke, plan: StrokePlan, gains: tuple[float, ...]) -> StrokePlan:
    """`plan` with each arm drive's feed-forward torque divided by its gain read (`Rehearsal.gains`)."""
    scale = np.ones(len(st.actuators))
    arm = {st.model.actuator(a).id: g for a, g in zip(world.ARM_ACTUATORS, gains, strict=True)}
    for i, a in enumerate(st.actuators):
        scale[i] = arm.get(int(a), 1.0)
    ctrl = plan.ctrl.copy()
    ctrl[:, st.actuators] = st.controls(plan.q, plan.qd, plan.tau_ff / scale)[:, st.actuators]
    return dataclasses.replace(plan, ctrl=ctrl)
