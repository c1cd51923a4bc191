r"""``+practice`` methods: up to `K_MAX` practice swings (five on ``regulation``, `SETTINGS`) in the trial's
own world before the real stroke.

A practice method wraps a base robot method: the base's plan (shot, pre-hit pose, command) is executed
up to the settled stand-off, then (`practice_adjust`) the robot makes practice strikes in a copy of the
live simulation (`mjgolf.practice.practice_strike`: the same perturbed world, a practice ball on the
tee, the real state untouched), observes each launch only through the 240 Hz / 1 mm ball tracker, and
corrects the command with `mjgolf.practice.practice_loop` (bias update plus Gauss-Newton on the base's
forward model, Broyden updates of its Jacobian error). The real stroke then uses the corrected command.

Only the two strike-joint rates are corrected; the yaw :math:`\psi` of the pose (already executed) stays.
The error is measured in the shot frame (x along the shot's azimuth, y across, z up) with the
`weight` of the preset's `PracticeSettings` (`SETTINGS`): the launch tolerances along, across and
vertical (m/s) that keep an 8 m shot in the cup's catch region, so a unit weighted error is about the
edge of success; the loop stops at `TOL`.

On ``regulation`` the tolerances are the cup's measured catch region (docs/regulation.md, section 2:
0.022 / 0.020 / 0.094 m/s), eight times tighter than the funnel's and of the order of the tracker's
noise over 0.1 s of flight (about 7 mm/s a component), so there the tracker watches 0.25 s of flight
(1.8 mm/s). The world's strike gain differs from the model's by 20-50 % there (the 46 g ball's strike
moves the launch by about 4.7 m/s per rad/s of the wrist), and three Broyden swings leave about one
hole in six outside the cup's region (a linear model of it with a 25 % gain error), so ``regulation``
allows five swings; the paper's funnel keeps three, its acceptance limit. Every regulation strike
also scatters by itself (below), which the Broyden loop, correcting from its best swing, takes for
signal; ``regulation`` therefore corrects by least squares over all its swings
(`mjgolf.practicefit.practice_loop_lsq`). Neither can beat the
strike's own scatter: the joint-sensor noise acts through the servo loop in every strike (launch std
about 0.012 m/s along at ``mild``, 0.062 m/s at ``realistic`` for the regulation ball;
experiments/mismatch/repeatability.py).

Generic over the base: a base needs its plan function and a *forward* callable
``forward_for(ctx, plan) -> (u -> v)``, the predicted world launch velocity of the strike command u
(2,) from the plan's pose. `yaw_forward` serves every method that strikes from the nominal pose
turned by ``plan.info.psi`` (``forward+yaw``, ``ransac+yaw``); `mjgolf.methods.local.forward_for` (the
local quadratic's tangent at the plan) serves ``local+yaw``, ``best`` on ``regulation``. A new base is
one line in `METHODS` here (registered in `mjgolf.methods` through this tuple).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from mjgolf import practice, practicefit, strike, world
from mjgolf.methods.base import Method, Plan, TrialContext, models_for, robot_method, vec
from mjgolf.methods.forward import plan as forward_plan
from mjgolf.methods.local import forward_for as local_forward_for
from mjgolf.methods.local import plan as local_plan
from mjgolf.methods.yaw import plan as yaw_plan
from mjgolf.record import PracticeInfo, PracticeSwingInfo
from mjgolf.sysid import Rz

K_MAX = 3  # practice swings at most (the paper preset, issue 16's acceptance)


class PracticeSettings(NamedTuple):
    """What a preset's practice loop uses: at most `k_max` swings, the launch-error `weight` (1 / (m/s)
    along, across, vertical in the shot frame) and the tracker's `frames` (at 240 Hz)."""

    k_max: int
    weight: tuple[float, float, float]
    frames: int
    loop: str = "broyden"  # "broyden": mjgolf.practice.practice_loop; "lsq": mjgolf.practicefit.practice_loop_lsq


# the paper's funnel: its catch region's launch tolerances (0.18 / 0.09 / 0.76 m/s) and 0.1 s of tracking
# (7 mm/s a component). The regulation cup: its measured catch region (docs/regulation.md, section 2:
# 0.022 / 0.020 / 0.094 m/s); 0.25 s of tracking, about 3 m of the flight (1.8 mm/s,
# `mjgolf.practice.predicted_cov`; the longer window's bias from the world's drag, 5 % at `realistic`, is
# about 2 mm/s horizontally and 7 mm/s vertically); five swings (see the module docstring)
SETTINGS = {
    "paper": PracticeSettings(K_MAX, (1 / 0.18, 1 / 0.09, 1 / 0.76), practice.TRACK_FRAMES),
    "regulation": PracticeSettings(5, (1 / 0.022, 1 / 0.020, 1 / 0.094), 60, "lsq"),
}


def practice_settings(preset: str) -> PracticeSettings:
    """The practice settings of `preset`; a preset not in `SETTINGS` uses the paper's."""
    return SETTINGS.get(preset, SETTINGS["paper"])


TOL = 0.25  # stop once |W (v_obs - v0)| is below this
SCALE = (1.0, 1.0)  # rad/s, the command's scale in the trust region
RADIUS = 3.0  # initial trust radius in scaled units (rad/s)
SUFFIX = "+practice"

ForwardFor = Callable[[TrialContext, Plan], practice.Forward]


def yaw_forward(ctx: TrialContext, plan: Plan) -> practice.Forward:
    """The forward model of the nominal pose, turned by the plan's yaw: u -> R_z(psi) v(u)."""
    fm = models_for(ctx.cfg).forward
    psi = float(plan.info.psi) if plan.info is not None and plan.info.psi is not None else 0.0
    rot = Rz(psi)

    def f(u: np.ndarray) -> np.ndarray:
        v, _ = fm.predict(np.asarray(u, float)[:2])
        return rot @ v

    return f


def practice_adjust(
    forward_for: ForwardFor, k_max: int | None = None
) -> Callable[[TrialContext, Plan, np.ndarray], tuple[np.ndarray, PracticeInfo]]:
    """The `mjgolf.methods.base.robot_trial` hook that runs the practice swings at the stand-off."""

    def adjust(ctx: TrialContext, plan: Plan, qdot_cmd: np.ndarray) -> tuple[np.ndarray, PracticeInfo]:
        p = ctx.perturbation if ctx.perturbation is not None else world.Perturbation.identity(ctx.judge_cfg)
        rng = ctx.noise if ctx.noise is not None else p.noise_rng()
        model, data = ctx.scene.model, ctx.data
        settings = practice_settings(ctx.cfg.name)
        v0_world = np.asarray(plan.v0, float)
        rot = Rz(-float(np.arctan2(v0_world[1], v0_world[0])))  # world -> shot frame
        f_world = forward_for(ctx, plan)

        def f_shot(u: np.ndarray) -> np.ndarray:
            return rot @ f_world(u)

        def strike_fn(u: np.ndarray) -> practice.PracticeObservation:
            ctx.check_deadline()
            u = np.clip(np.asarray(u, float), -strike.QDOT_LIMIT, strike.QDOT_LIMIT)
            return practice.practice_strike(model, data, u, ctx.cfg, p, rng, n_frames=settings.frames)

        def observe_fn(o: practice.PracticeObservation) -> np.ndarray | None:
            return None if o.estimate is None else rot @ o.estimate.v

        loop = practicefit.practice_loop_lsq if settings.loop == "lsq" else practice.practice_loop
        res = loop(
            strike_fn,
            observe_fn,
            f_shot,
            rot @ v0_world,
            np.asarray(qdot_cmd, float),
            k_max=k_max if k_max is not None else settings.k_max,
            tol=TOL,
            scale=np.asarray(SCALE),
            weight=np.asarray(settings.weight),
            radius=RADIUS,
        )
        history = tuple(
            PracticeSwingInfo(
                u=vec(h.u),
                v_obs=vec(rot.T @ np.asarray(h.v_obs)) if h.v_obs else (),
                v_true=vec(h.launch.result.v_ball[0]) if h.launch is not None else (),
                v_pred=vec(rot.T @ np.asarray(h.v_pred)),
                error=float(h.error),
                radius=float(h.radius),
            )
            for h in res.history
        )
        info = PracticeInfo(res.swings, bool(res.converged), history, (float(qdot_cmd[0]), float(qdot_cmd[1])))
        return np.asarray(res.u_final, float)[:2], info

    return adjust


def practice_method(base: str, plan_fn: Callable[[TrialContext], Plan], forward_for: ForwardFor) -> Method:
    """``<base>+practice``: the base's plan, then up to `K_MAX` practice swings (`SETTINGS` per preset)
    corrected with `forward_for`."""
    return robot_method(
        base + SUFFIX,
        plan_fn,
        f"{base} with up to {K_MAX} practice swings ({SETTINGS['regulation'].k_max} on regulation; launch tracker,"
        " Gauss-Newton/Broyden correction, least squares over the swings on regulation).",
        adjust=practice_adjust(forward_for),
    )


METHODS: tuple[Method, ...] = (
    practice_method("forward+yaw", forward_plan, yaw_forward),
    practice_method("ransac+yaw", yaw_plan, yaw_forward),
    practice_method("local+yaw", local_plan, local_forward_for),
)
