r"""One evaluation trial: build the scene for a hole, let a method launch the ball, judge the outcome.

Methods
-------
A method is a callable ``method(ctx: TrialContext) -> Launch``. It receives the compiled scene and
its `MjData`, already reset to the ``home`` keyframe (robot at home, ``data.ctrl`` from the key, ball
at rest on the tee), and must leave ``ctx.data`` in the state from which `mjgolf.judge.judge` takes
over, e.g. with the ball launched, or after simulating the robot's strike itself. It records its
own stage timings (host seconds) in ``ctx.timings`` and returns JSON-serialisable record fields in
`Launch.info`.

`METHODS` maps names to methods; `register_method` adds one. Modules listed in `METHOD_MODULES`
(``mjgolf.pipeline``, the robot methods) are imported on the first look-up, so that methods they
register exist in every process, including spawned worker processes.

The oracle
----------
``oracle`` skips the robot: it solves the direct-shooting problem for :math:`v_0` from the ball on the
tee to the hole's rim centre (`mjgolf.shoot.Shooter`), sets the ball's linear velocity to
:math:`v_0` and lets MuJoCo simulate the flight, landing and roll. The robot stays at home under
its position actuators. The oracle therefore measures the ceiling set by the shooting target and
the terrain physics alone.
"""

from __future__ import annotations

import functools
import importlib
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjgolf.config import Config
from mjgolf.errors import ConfigError, PreHitInfeasible, ShootingInfeasible, SimulationError
from mjgolf.judge import TIME_LIMIT, judge
from mjgolf.scene import Scene, ball_start, build_scene
from mjgolf.shoot import Shooter
from mjgolf.terrain import check_hole
from mjgolf.video import NullRecorder, Recorder, VideoRecorder

__all__ = [
    "INFEASIBLE",
    "METHODS",
    "METHOD_MODULES",
    "Launch",
    "TrialContext",
    "TrialMethod",
    "get_method",
    "method_names",
    "oracle",
    "register_method",
    "run_trial",
    "shooter_for",
    "trial_seed",
]

INFEASIBLE = "infeasible"  # result class of a trial whose method could not produce a shot
METHOD_MODULES: tuple[str, ...] = ("mjgolf.pipeline",)


@dataclass
class TrialContext:
    """What a method gets: the scene and its data (reset to ``home``), the trial's seed and RNG."""

    cfg: Config
    scene: Scene
    data: mujoco.MjData
    index: int
    seed: int
    rng: np.random.Generator
    timings: dict[str, float] = field(default_factory=dict)  # stage -> host seconds; methods add theirs
    # call ``recorder.capture(data)`` after every step of your own simulation loops (videos, viewer)
    recorder: Recorder = field(default_factory=NullRecorder)

    @property
    def shooter(self) -> Shooter:
        """The per-process cached direct-shooting solver for `cfg`."""
        return shooter_for(self.cfg)


@dataclass(frozen=True)
class Launch:
    """What a method returns.

    `info`: JSON-serialisable fields merged into the trial record (e.g. ``v0``, ``shot``).
    `control`: optional per-step callback ``control(model, data)`` while the judge simulates.
    `launch_dir_xy`: the direction the misses are named in; default from the tee to the hole.
    """

    info: dict[str, Any] = field(default_factory=dict)
    control: Callable[[mujoco.MjModel, mujoco.MjData], None] | None = None
    launch_dir_xy: tuple[float, float] | None = None


TrialMethod = Callable[[TrialContext], Launch]
METHODS: dict[str, TrialMethod] = {}


def register_method(name: str) -> Callable[[TrialMethod], TrialMethod]:
    """Decorator: ``@register_method("ransac")`` adds a method to `METHODS`."""

    def deco(fn: TrialMethod) -> TrialMethod:
        METHODS[name] = fn
        return fn

    return deco


@functools.cache
def _load_method_modules() -> None:
    for mod in METHOD_MODULES:
        try:
            importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name != mod:  # the module exists but one of its imports is missing
                raise


def method_names() -> list[str]:
    """Names of all registered methods, sorted."""
    _load_method_modules()
    return sorted(METHODS)


def get_method(name: str) -> TrialMethod:
    """The method called `name`; `ConfigError` listing the valid names if there is none."""
    _load_method_modules()
    try:
        return METHODS[name]
    except KeyError:
        raise ConfigError(f"unknown method {name!r}; valid methods: {', '.join(method_names())}") from None


@functools.lru_cache(maxsize=4)
def shooter_for(cfg: Config) -> Shooter:
    """One `Shooter` per config and process (building the NLP costs a few ms; solves are independent)."""
    return Shooter(cfg)


def trial_seed(run_seed: int, index: int) -> int:
    """The seed of trial `index` of a run with seed `run_seed` (independent streams per trial)."""
    return int(np.random.SeedSequence([int(run_seed), int(index)]).generate_state(1, dtype=np.uint32)[0])


def floats(v: Any) -> list[float]:
    return [float(x) for x in np.asarray(v, float).reshape(-1)]


@register_method("oracle")
def oracle(ctx: TrialContext) -> Launch:
    """Launch the ball with the direct-shooting v0 straight from the tee (no robot motion)."""
    t0 = time.perf_counter()
    sol = ctx.shooter.solve(ball_start(ctx.cfg), ctx.scene.hole_pos)
    ctx.timings["shoot"] = time.perf_counter() - t0
    model, data = ctx.scene.model, ctx.data
    dof = int(model.joint("ball").dofadr[0])
    data.qvel[dof:dof + 3] = sol.v0
    data.qvel[dof + 3:dof + 6] = 0.0
    return Launch(info={"v0": floats(sol.v0), "shot": shot_info(sol)})


def shot_info(sol: Any) -> dict[str, Any]:
    """The record fields of a `mjgolf.shoot.ShotSolution`."""
    return {
        "iterations": int(sol.iterations),
        "max_violation": float(sol.max_violation),
        "solve_time": float(sol.solve_time),
        "flight_time": float(sol.flight_time),
        "landing_pos": floats(sol.landing_pos),
        "landing_angle": float(sol.landing_angle),
    }


def run_trial(method: str, hole_xy: tuple[float, float], cfg: Config, index: int, seed: int,
              time_limit: float = TIME_LIMIT, video_path: str | Path | None = None,
              video_options: Mapping[str, Any] | None = None, recorder: Recorder | None = None) -> dict[str, Any]:
    """Run one trial of `method` on the hole at `hole_xy`; return its JSON-serialisable record.

    Record fields: ``index, method, seed, hole [x, y, z], result, success, v0, shot, landing,
    miss_distance, final_pos, judge`` (the full `JudgeResult`), ``error`` (message or None) and
    ``timings`` (host seconds per stage: ``build``, the method's own, ``simulate``, ``total``).
    A method that raises `ShootingInfeasible` or `PreHitInfeasible` gives result ``infeasible``,
    `SimulationError` gives ``unstable``; other errors propagate.

    `video_path`: write an MP4 of the trial there (`mjgolf.video.VideoRecorder` with `video_options`,
    e.g. ``{"width": 64, "height": 48, "fps": 10}``) and add ``video`` (the path) to the record.
    `recorder`: any other recorder (``capture(data)`` each step, ``close(data)`` at the end), e.g. a
    viewer. Recording happens inside the timed stages, so it inflates their timings.
    """
    fn = get_method(method)
    t_start = time.perf_counter()
    hole_xy = check_hole(cfg, hole_xy)
    scene = build_scene(cfg, hole_xy)
    data = mujoco.MjData(scene.model)
    scene.reset(data)
    data.ctrl[:] = scene.model.key("home").ctrl
    ctx = TrialContext(cfg, scene, data, int(index), int(seed), np.random.default_rng(int(seed)))
    if video_path is not None and recorder is not None:
        raise ValueError("run_trial takes video_path or recorder, not both")
    if video_path is not None:
        recorder = VideoRecorder(scene.model, video_path, spec=scene.spec, **dict(video_options or {}))
    if recorder is not None:
        ctx.recorder = recorder
    ctx.timings["build"] = time.perf_counter() - t_start
    try:
        return _run_trial(fn, method, ctx, time_limit, t_start, video_path)
    finally:
        ctx.recorder.close(data)


def _run_trial(fn: TrialMethod, method: str, ctx: TrialContext, time_limit: float, t_start: float,
               video_path: str | Path | None) -> dict[str, Any]:
    cfg, scene, data, index, seed = ctx.cfg, ctx.scene, ctx.data, ctx.index, ctx.seed
    hole_pos = np.asarray(scene.hole_pos, float)
    record: dict[str, Any] = {
        "index": int(index),
        "method": method,
        "seed": int(seed),
        "hole": floats(hole_pos),
        "result": None,
        "success": False,
        "v0": None,
        "shot": None,
        "landing": None,
        "miss_distance": None,
        "final_pos": None,
        "judge": None,
        "error": None,
    }
    if video_path is not None:
        record["video"] = str(video_path)
    rec = ctx.recorder
    rec.capture(data)  # the start: robot at home, ball on the tee
    try:
        launch = fn(ctx)
    except (ShootingInfeasible, PreHitInfeasible, SimulationError) as exc:
        record["result"] = "unstable" if isinstance(exc, SimulationError) else INFEASIBLE
        record["error"] = str(exc)
    else:
        record.update(launch.info)
        tee = ball_start(cfg)[:2]
        direction = launch.launch_dir_xy if launch.launch_dir_xy is not None else hole_pos[:2] - tee
        control = launch.control
        if not isinstance(rec, NullRecorder):

            def control(model: mujoco.MjModel, data: mujoco.MjData, inner: Any = launch.control) -> None:
                if inner is not None:
                    inner(model, data)
                rec.capture(data)

        res = judge(scene.model, data, hole_pos, cfg, np.asarray(direction, float), time_limit=time_limit,
                    control=control)
        ctx.timings["simulate"] = res.wall_time
        jd = res.to_dict()
        record.update(result=jd["result"], success=res.success, landing=jd["landing"],
                      miss_distance=jd["miss_distance"], final_pos=jd["final_pos"], judge=jd)
    record["failure_class"] = failure_class(record)
    ctx.timings["total"] = time.perf_counter() - t_start
    record["timings"] = {k: float(v) for k, v in ctx.timings.items()}
    return record


BAD_STRIKE_SPEED = 0.7  # a launch slower than this fraction of |v0| is the paper's "bad strike"
FAILURE_CLASSES = ("success", "bad_strike", "inaccurate_launch", "infeasible", "unstable", "timeout")


def failure_class(record: dict[str, Any]) -> str:
    """The paper's two failure scenarios (Sec. V) beside the judge's terminal classes.

    ``bad_strike``: the club did not strike the ball as expected (no clean contact, or a launch
    slower than `BAD_STRIKE_SPEED` |v0|); ``inaccurate_launch``: a reasonable launch that missed
    (also every miss of the oracle, which has no strike).
    """
    result = record.get("result")
    if result == "success":
        return "success"
    if result in ("infeasible", "unstable", "timeout"):
        return str(result)
    outcome = record.get("strike_outcome")
    if outcome is not None:
        v0 = np.asarray(record.get("v0") or [np.nan] * 3, float)
        vl = np.asarray(record.get("v_launch") or [np.nan] * 3, float)
        if outcome != "ok" or not np.linalg.norm(vl) >= BAD_STRIKE_SPEED * np.linalg.norm(v0):
            return "bad_strike"
    return "inaccurate_launch"
