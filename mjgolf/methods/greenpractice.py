r"""The golf mode's practice (``swing+practice``): up to ``play.practice_swings`` swings on the practice green
(`mjgolf.practice.green`), then the real shot re-planned with what they showed.

Every practice swing plays the command the model's plan gives (the shot on the model's green, inverted through the
swing model), at a fresh ball on the peg. From each the tracker reads the launch and the green's rolling
deceleration. Then:

* **the launch bias** :math:`b` is the mean over the swings of the tracker's launch less the swing model's
  prediction for the command (the world's strike, its head mass and servo gains, against the model's);
* **the green's speed**: the world's rolling resistance is the model's times the mean ratio of the decelerations
  read on the practice green and on the model's own level green (`GreenReading.factor`);
* **the strike's scatter** is the swings' launch speeds' sample standard deviation, at least the swing model's
  training residual; the shot is chosen for its chance under it (`plan_shot`).

The real shot is planned on the model's green with the rolling resistance read (`planner_for` of that config:
the terrain the paper assumes known, the model's ball and air), and its command inverts :math:`v_0 - b`.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from mjgolf.aim.planner import planner_for
from mjgolf.aim.rollin import DriveLaw, RollInPlanner, SpinLaw
from mjgolf.aim.shoot import Shooter, ShotSolution
from mjgolf.config import override
from mjgolf.methods.base import TrialContext, vec
from mjgolf.practice.green import GreenReading, GreenRig
from mjgolf.robot.plancheck import drive_law
from mjgolf.robot.stroke import Stroke
from mjgolf.scene.build import ball_start
from mjgolf.sysid.swingfit import SwingModel
from mjgolf.trial.golfrecord import GreenPracticeInfo, GreenSwingInfo, ShotChoiceInfo
from mjgolf.world import placement, tracker
from mjgolf.world.placement import BallPlacement

__all__ = ["PracticeOutcome", "plan_shot", "practise"]

BALL_STREAM, TRACKER_STREAM, FRAMES_STREAM = 1, 2, 4  # `mjgolf.world.placement.placement_rng` streams


@dataclass(frozen=True)
class PracticeOutcome:
    solution: ShotSolution  # the shot re-planned on the green read
    command: np.ndarray  # (3,) its command, the launch bias taken off
    scatter: float  # m/s, the strike's launch-speed std read (at least the swing model's residual)
    info: GreenPracticeInfo
    choice: ShotChoiceInfo | None
    readings: tuple[GreenReading, ...]


def plan_shot(
    planner: Shooter | RollInPlanner,
    p_ball: np.ndarray,
    p_hole: np.ndarray,
    speed_scatter: float,
    spin: SpinLaw | None = None,
    drives: DriveLaw | None = None,
) -> tuple[ShotSolution, ShotChoiceInfo | None]:
    """The preset's shot: chosen for its chance under `speed_scatter` where ``play.robust_choice`` asks for it and
    the planner can (`mjgolf.aim.rollin.RollInPlanner.choose`), else the planner's own solution. `spin`: the
    launch spin the swing gives each launch (`SwingModel.spin_law`; a face with friction), which the roll-in
    planner flies and bounces. `drives`: each launch's planned peak over the drives (`mjgolf.robot.plancheck`),
    against which the choice refuses a candidate."""
    spin = spin if isinstance(planner, RollInPlanner) else None  # only the roll-in planner takes a spin law
    if planner.cfg.play.robust_choice and hasattr(planner, "choose"):
        return planner.choose(p_ball, p_hole, speed_scatter, spin, drives)
    return planner.solve(p_ball, p_hole, spin), None


def _balls(ctx: TrialContext) -> Iterator[BallPlacement]:
    p = ctx.perturbation
    if p is None:
        while True:
            yield BallPlacement((0.0, 0.0, 0.0), ctx.cfg.ball.restitution, ctx.cfg.ball.mass)
    nominal = ctx.world_nominal if ctx.world_nominal is not None else ctx.judge_cfg
    rng = placement.placement_rng(p, BALL_STREAM)
    while True:
        yield placement.draw_practice_ball(p, nominal, rng)


def _rig(ctx: TrialContext, st: Stroke) -> tuple[GreenRig, tracker.TrackerBias]:
    p = ctx.perturbation
    tee = ball_start(ctx.judge_cfg)
    if p is None:
        bias = tracker.TrackerBias(center=tuple(float(x) for x in tee))
        return GreenRig(ctx.cfg, ctx.judge_cfg, None, st.limits, ctx.rng, ctx.rng, bias), bias
    bias = tracker.draw_tracker_bias(p.level, placement.placement_rng(p, TRACKER_STREAM), tee)
    noise = ctx.noise if ctx.noise is not None else p.noise_rng()
    frames = placement.placement_rng(p, FRAMES_STREAM)
    return GreenRig(ctx.cfg, ctx.judge_cfg, p, st.limits, noise, frames, bias), bias


def practise(ctx: TrialContext, st: Stroke, sm: SwingModel, command: np.ndarray) -> PracticeOutcome:
    """The practice swings of `command` and the re-planned shot (see the module docstring)."""
    cfg = ctx.cfg
    plan = st.plan(command)
    rig, bias_t = _rig(ctx, st)
    balls = _balls(ctx)
    readings = []
    for _ in range(cfg.play.practice_swings):
        ctx.check_deadline()
        readings.append(rig.swing(plan.ctrl, plan.q[0], command, next(balls)))
    launches = np.array([r.v_launch for r in readings])
    ok = np.all(np.isfinite(launches), axis=1)
    pred = sm.predict(command)
    bias = np.mean(launches[ok] - pred, axis=0) if ok.any() else np.zeros(3)
    factors = np.array([r.factor for r in readings])
    factor = float(np.mean(factors[np.isfinite(factors)])) if np.isfinite(factors).any() else 1.0
    speeds = np.linalg.norm(launches[ok], axis=1)
    scatter = max(float(np.std(speeds, ddof=1)) if len(speeds) >= 2 else 0.0, sm.rms)
    read = override(cfg, {"terrain.rolling_friction": cfg.terrain.rolling_friction * factor})
    drives = drive_law(st, lambda v: sm.invert(v - bias), ctx.data.qpos[st.limits.qpos_adr].copy())
    hole = ctx.scene.hole_pos
    sol, choice = plan_shot(planner_for(read), ball_start(cfg), hole, scatter, sm.spin_law(bias), drives)
    new_command = sm.invert(np.asarray(sol.v0, float) - bias)
    info = GreenPracticeInfo(
        swings=tuple(
            GreenSwingInfo(
                v_launch=vec(r.v_launch),
                decel=float(r.decel),
                decel_model=float(r.decel_model),
                ball_offset=vec(r.ball.offset),
                peak_ratio=float(r.peak_ratio),
                robot_contacts=int(r.contacts),
            )
            for r in readings
        ),
        green_factor=factor,
        launch_bias=vec(bias),
        command_before=vec(command),
        tracker_scale=bias_t.scale,
        tracker_rotation=vec(bias_t.rotation),
        tracker_latency=bias_t.latency,
    )
    return PracticeOutcome(sol, new_command, scatter, info, choice, tuple(readings))
