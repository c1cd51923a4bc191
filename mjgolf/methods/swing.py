r"""The datasheet mode's methods: a whole-arm swing within the iiwa 14 datasheet limits.

``swing``: the direct-shooting :math:`v_0` to the hole, the command :math:`c = f^{-1}(v_0)` of the
swing's fitted sysid model (`mjgolf.sysid.swingfit`), then the stroke of `mjgolf.robot.stroke` from home:
approach, hold, swing, follow-through, all executed by the actuators under the datasheet force ranges.
``swing+read`` (golf mode): the same, planned on the green's speed of the day as the ``play.green_meter``'s
test reads it on the trial's practice green (`mjgolf.practice.meter`), with no practice swing.
``swing+read+rehearse`` (golf mode): ``swing+read`` with the arm's drive gains read first by a ball-less
rehearsal of the stroke, from the joint encoders (`mjgolf.robot.rehearse`), and the feed-forward corrected for them.
``swing-nominal``: the same with :math:`c = v_0` (the impulse law alone, no sysid).

The method steps the trial's simulation until the ball has left the face (the launch) and hands the
rest of the stroke to the judge as its control callback; a `mjgolf.robot.limits.LimitMonitor` watches every
step of both. The trial turns a ratio above 1 into ``limit_violation`` and a robot contact into
``collision`` (`mjgolf.trial.play`).
"""

from __future__ import annotations

import sys
import time

import mujoco
import numpy as np

from mjgolf.aim.planner import planner_for
from mjgolf.aim.rollin import RollInPlanner
from mjgolf.aim.shoot import Shooter
from mjgolf.cache import cache_dir
from mjgolf.config import Config, override
from mjgolf.errors import PreHitInfeasible
from mjgolf.methods.base import Launch, Method, TrialContext, vec
from mjgolf.methods.greenpractice import plan_shot, practise
from mjgolf.practice.meter import get_meter, read_green
from mjgolf.robot.limits import LimitMonitor, touching
from mjgolf.robot.modes import robot_mode
from mjgolf.robot.plancheck import drive_law
from mjgolf.robot.rehearse import REHEARSAL_STREAM, corrected_plan, rehearse
from mjgolf.robot.stroke import Stroke, StrokePlan, stroke_for
from mjgolf.scene.build import ball_start
from mjgolf.sysid.swingfit import FILE as SWING_FILE
from mjgolf.sysid.swingfit import swing_model
from mjgolf.trial.golfrecord import GreenReadInfo, RehearsalInfo
from mjgolf.trial.record import ShotInfo, SwingInfo
from mjgolf.world import perturbation as world
from mjgolf.world import placement
from mjgolf.world.apply import ServoNoise

__all__ = ["METHODS", "SEPARATED_STEPS", "StrokeRunner"]

SEPARATED_STEPS = 4  # steps without face contact after which the ball has left the face
METER_STREAM = 5  # `mjgolf.world.placement.placement_rng` stream of the green meter's release scatter


class StrokeRunner:
    """Plays a `StrokePlan` on the trial's model row by row (holding the last row), watched by a monitor.

    In a world apart from the model (``ctx.perturbation``) the arm's servos act on the measured joint
    state (`mjgolf.world.apply.ServoNoise`, the trial's noise stream); the world's servo gains are already in
    the model (`mjgolf.world.apply.apply_model`), while the plan's feed-forward uses the nominal ones. The
    strike's velocity-loop calibration and command delay belong to the paper's velocity-servo strike and
    do not act on this position-servo stroke (a delay of the whole plan only shifts it in time)."""

    def __init__(self, ctx: TrialContext, plan: StrokePlan, monitor: LimitMonitor) -> None:
        self.ctx, self.plan, self.monitor = ctx, plan, monitor
        m = ctx.scene.model
        self.k = 0
        self.head, self.ball = m.geom("club_head").id, m.geom("ball").id
        self.ball_dof = int(m.jnt_dofadr[m.joint("ball").id])
        self.arm = np.array([m.actuator(a).id for a in world.ARM_ACTUATORS])
        p = ctx.perturbation
        self.noise = None
        if p is not None and not (p.q_noise == 0.0 and p.qd_noise == 0.0):
            rng = ctx.noise if ctx.noise is not None else p.noise_rng()
            self.noise = ServoNoise(m, self.arm, p, rng, ctx.cfg.robot.velocity_filter_hz)

    def control(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Set the next row's control (the judge's per-step callback, and `until_launch`'s)."""
        self.monitor.observe(model, data)
        data.ctrl[:] = self.plan.ctrl[min(self.k, len(self.plan.ctrl) - 1)]
        if self.noise is not None:
            data.ctrl[self.arm] = self.noise(data, data.ctrl[self.arm])
        self.k += 1

    def until_launch(self) -> np.ndarray:
        """Step until the ball has left the face (or the plan ended); return its launch velocity (NaN if none)."""
        ctx, m, d = self.ctx, self.ctx.scene.model, self.ctx.data
        touched, apart = False, 0
        while self.k < len(self.plan.ctrl):
            self.control(m, d)
            mujoco.mj_step(m, d)
            ctx.recorder.capture(d)
            if self.k % 500 == 0:
                ctx.check_deadline()
            if touching(d, self.head, self.ball):
                touched, apart = True, 0
            elif touched:
                apart += 1
                if apart >= SEPARATED_STEPS:
                    return self._launch(d)
        return np.full(3, np.nan)

    def _launch(self, d: mujoco.MjData) -> np.ndarray:
        """The ball's velocity now, taken back over the free steps since it left (gravity and drag)."""
        cfg = self.ctx.judge_cfg
        v = d.qvel[self.ball_dof : self.ball_dof + 3].copy()
        dt = float(self.ctx.scene.model.opt.timestep)
        g = np.array([0.0, 0.0, -cfg.sim.gravity])
        for _ in range(SEPARATED_STEPS):
            v = (v - g * dt) / (1.0 - cfg.sim.drag_alpha * dt)
        return v


def _green_read(ctx: TrialContext) -> tuple[Shooter | RollInPlanner, GreenReadInfo]:
    """The planner on the green's speed as the meter reads it in the trial's world (`mjgolf.practice.meter`)."""
    cfg, p = ctx.cfg, ctx.perturbation
    rng = placement.placement_rng(p, METER_STREAM) if p is not None else ctx.rng
    r = read_green(cfg, ctx.judge_cfg, get_meter(cfg.play.green_meter), rng)
    read = override(cfg, {"terrain.rolling_friction": cfg.terrain.rolling_friction * r.factor})
    return planner_for(read), GreenReadInfo(r.meter, r.lengths, r.reading, r.distance_model, r.factor)


def _rehearsed(ctx: TrialContext, st: Stroke, plan: StrokePlan, q_home: np.ndarray) -> tuple[StrokePlan, RehearsalInfo]:
    """`plan` corrected for the arm's drive gains that a ball-less rehearsal in the trial's world reads."""
    p = ctx.perturbation
    rng = placement.placement_rng(p, REHEARSAL_STREAM) if p is not None else ctx.rng
    p = p if p is not None else world.Perturbation.identity(ctx.cfg)  # the model's own world: exact sensors
    r = rehearse(st, plan, ctx.scene.model, q_home, p, rng, ctx.cfg.robot.velocity_filter_hz)
    return corrected_plan(st, plan, r.gains), RehearsalInfo(r.gains, r.residual, r.steps)


def _run(
    ctx: TrialContext, corrected: bool, practice: bool = False, read: bool = False, rehearsal: bool = False
) -> Launch:
    cfg = ctx.cfg
    t0 = time.perf_counter()
    choice = None
    shooter, green_read = _green_read(ctx) if read else (ctx.shooter, None)
    if read:
        ctx.timings["green_read"] = time.perf_counter() - t0
        t0 = time.perf_counter()
    # a face with friction spins the ball, and the roll-in planner flies and bounces that spin
    spin = swing_model(cfg).spin_law() if corrected and isinstance(shooter, RollInPlanner) else None
    st = stroke_for(cfg)
    q_home = ctx.data.qpos[st.limits.qpos_adr].copy()
    if practice or not corrected:
        sol = shooter.solve(ball_start(cfg), ctx.scene.hole_pos, spin)
    else:  # chosen for the strike's scatter as the swing model knows it (its training residual)
        sm = swing_model(cfg)
        drives = drive_law(st, sm.invert, q_home)
        sol, choice = plan_shot(shooter, ball_start(cfg), ctx.scene.hole_pos, sm.rms, spin, drives)
    v0 = np.asarray(sol.v0, float)
    command = swing_model(cfg).invert(v0) if corrected else v0
    ctx.timings["shoot_sysid"] = time.perf_counter() - t0
    outcome = None
    if practice:
        t_p = time.perf_counter()
        outcome = practise(ctx, st, swing_model(cfg), command)
        sol, command, choice = outcome.solution, outcome.command, outcome.choice
        v0 = np.asarray(sol.v0, float)
        ctx.timings["practice"] = time.perf_counter() - t_p
    t1 = time.perf_counter()
    plan = st.plan(command, q_start=q_home)
    ctx.timings["stroke_plan"] = time.perf_counter() - t1
    rehearsed = None
    if rehearsal:
        t_r = time.perf_counter()
        plan, rehearsed = _rehearsed(ctx, st, plan, q_home)
        ctx.timings["rehearsal"] = time.perf_counter() - t_r
    t2 = time.perf_counter()
    monitor = LimitMonitor(ctx.scene.model, st.limits, drives=robot_mode(cfg).drives)
    if outcome is not None:  # the practice swings count in the verdict
        for r in outcome.readings:
            monitor.fold(r.peak_ratio, r.contacts)
    runner = StrokeRunner(ctx, plan, monitor)
    v_launch = runner.until_launch()
    ctx.timings["stroke"] = time.perf_counter() - t2
    dt = st.dt

    def info() -> SwingInfo:
        return SwingInfo(
            command=vec(command),
            v_launch=vec(v_launch),
            launch_err=float(np.linalg.norm(v_launch - v0)),
            head_speed=float(np.linalg.norm(plan.v_head)),
            peak_arm_speed=float(np.max(np.abs(plan.qd_star))),
            swing_duration=float((plan.k_impact - plan.k_swing) * dt),
            stroke_duration=float(len(plan.ctrl) * dt),
            peak_joint_speed_ratio=monitor.speed_ratio,
            peak_joint_torque_ratio=monitor.torque_ratio,
            robot_contacts=monitor.contacts,
            first_contact=monitor.first_contact,
            peak_applied_torque_ratio=monitor.applied_ratio if monitor.drives else None,
            peak_base_accel_ratio=monitor.base_accel_ratio if monitor.drives else None,
            green_practice=outcome.info if outcome is not None else None,
            shot_choice=choice,
            green_read=green_read,
            rehearsal=rehearsed,
        )

    return Launch(
        v0=vec(v0), shot=ShotInfo.from_solution(sol), control=runner.control, swing_info=info, monitor=monitor
    )


def _swing(ctx: TrialContext) -> Launch:
    return _run(ctx, corrected=True)


def _read(ctx: TrialContext) -> Launch:
    return _run(ctx, corrected=True, read=True)


def _read_rehearse(ctx: TrialContext) -> Launch:
    return _run(ctx, corrected=True, read=True, rehearsal=True)


def _nominal(ctx: TrialContext) -> Launch:
    return _run(ctx, corrected=False)


def _practice(ctx: TrialContext) -> Launch:
    return _run(ctx, corrected=True, practice=True)


def _prepare(cfg: Config) -> None:
    """Fit the swing model before the trials; where the stroke itself cannot be built (no impact pose), say so
    in one line and let each trial end ``infeasible`` with the reason, so that the run still reports."""
    try:
        swing_model(cfg, lambda line: print(line, file=sys.stderr))
    except PreHitInfeasible as exc:
        print(f"mjgolf: the swing cannot be prepared, its trials end infeasible: {exc}", file=sys.stderr)


METHODS = (
    Method(
        "swing",
        "Datasheet whole-arm swing, command from the fitted swing model (robot.limits=datasheet).",
        _swing,
        prepare=_prepare,
        artefacts=lambda cfg: [cache_dir(cfg) / SWING_FILE],
        modes=("datasheet", "golf"),
    ),
    Method(
        "swing+practice",
        "Golf-mode swing after practice swings on the practice green: the launch bias and the green's speed read "
        "(robot.limits=golf).",
        _practice,
        prepare=_prepare,
        artefacts=lambda cfg: [cache_dir(cfg) / SWING_FILE],
        modes=("golf",),
    ),
    Method(
        "swing+read",
        "Golf-mode swing planned on the green's speed of the day, read by the green meter's test on the practice "
        "green (play.green_meter), with no practice swing (robot.limits=golf).",
        _read,
        prepare=_prepare,
        artefacts=lambda cfg: [cache_dir(cfg) / SWING_FILE],
        modes=("golf",),
    ),
    Method(
        "swing+read+rehearse",
        "Golf-mode swing+read with the arm's drive gains read by a ball-less rehearsal of the stroke from the joint "
        "encoders, and the feed-forward corrected for them; no practice swing (robot.limits=golf).",
        _read_rehearse,
        prepare=_prepare,
        artefacts=lambda cfg: [cache_dir(cfg) / SWING_FILE],
        modes=("golf",),
    ),
    Method(
        "swing-nominal",
        "Datasheet whole-arm swing commanded by the impulse law alone (no sysid).",
        _nominal,
        modes=("datasheet", "golf"),
    ),
)
