r"""The whole system (paper Sec. IV-D): the robot methods of `mjgolf.eval`.

One trial runs in a single MuJoCo simulation of the full scene, from ``home`` to rest:

1. the hole is sampled or read and its scene built (`mjgolf.trial.run_trial`);
2. the direct shooting gives the launch velocity :math:`v_0` (`mjgolf.shoot`);
3. the pre-hit pose and its collision-free trajectory are planned and executed
   (`mjgolf.prehit.plan_prehit`, `execute_prehit`);
4. a system-identification model predicts the strike command :math:`(\dot q_1, \dot q_2)` from
   :math:`v_0` (`mjgolf.sysid`);
5. the two strike joints are velocity-commanded for `strike.STEPS` steps, exactly as in the
   dataset (`strike.enter_strike_mode`); the launch is read with the same position test;
6. the judge simulates the flight, landing and roll until rest (`mjgolf.judge`).

Methods ``ransac`` and ``mlp`` are the paper's: the inverse maps fitted on the strike dataset of
one nominal pre-hit pose (`mjgolf.collect`), applied to the world-frame :math:`v_0`.

Sysid models live in the cache folder of `mjgolf.collect.cache_dir` (``$MJGOLF_CACHE``, default
``~/.cache/mjgolf/<preset>-<config key>/``). If they are missing, the first trial that needs them
runs ``collect`` with the default backend, under a file lock so that parallel workers collect once.
"""

from __future__ import annotations

import contextlib
import fcntl
import functools
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mjgolf import canonical, strike
from mjgolf.config import Config
from mjgolf.dataset import OUTCOMES, StrikeDataset
from mjgolf.prehit import execute_prehit, plan_prehit
from mjgolf.scene import ball_start
from mjgolf.sysid import fit_fingerprint, fit_models, split_holdout
from mjgolf.trial import Launch, TrialContext, floats, register_method, shot_info

SYSID_FILES = {"ransac": "ransac.json", "mlp": "mlp.npz"}
HOLDOUT = 0.2  # fraction of the ok strikes held out for accuracy reports (as in mjgolf.sysid.fit_models)


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def sysid_folder(cfg: Config) -> Path:
    """The cache folder that holds the dataset and the fitted models; collects them if missing."""
    from mjgolf import collect

    folder = collect.cache_dir(cfg)
    with _locked(folder.parent / f".{folder.name}.lock"):
        missing = [f for f in (*SYSID_FILES.values(), "strikes.npz", "meta.json") if not (folder / f).exists()]
        stale = not missing and _fingerprint(folder) != strike.code_fingerprint()
        if missing or stale:
            why = "the strike code changed since" if stale else "no sysid models in"
            print(f"mjgolf: {why} {folder}; running mjgolf.collect first", file=sys.stderr)
            collect.collect(cfg, out=folder, log=lambda s: print(s, file=sys.stderr))
            (folder / "forward.json").unlink(missing_ok=True)
        elif _read_json(folder / "sysid_report.json").get("fit_code") != fit_fingerprint():
            print(f"mjgolf: the sysid fitting code changed since {folder} was fitted; refitting", file=sys.stderr)
            ds = StrikeDataset.load(folder)
            print(fit_models(ds, folder, seed=int(ds.meta.get("seed", 0))).summary(), file=sys.stderr)
    return folder


def _read_json(path: Path) -> dict[str, Any]:
    import json

    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return d if isinstance(d, dict) else {}


def _fingerprint(folder: Path) -> str | None:
    return _read_json(folder / "meta.json").get("code_fingerprint")


@functools.lru_cache(maxsize=8)
def sysid_model(cfg: Config, name: str) -> Any:
    from mjgolf.sysid import load_model

    return load_model(sysid_folder(cfg) / SYSID_FILES[name])


def strike_in_scene(ctx: TrialContext, qdot: np.ndarray) -> strike.StrikeResult:
    """Run the strike in the live trial simulation (the same window and position test as the dataset).

    Snapshot k holds the state at :math:`t_k = k h` that step k starts from: the ball's velocity is
    read before the step, the body poses (computed by the step's forward pass) after it.
    """
    model, data = ctx.scene.model, ctx.data
    geo = strike.BallGeoms.from_model(model)
    recorder = ctx.recorder
    saved = strike.enter_strike_mode(model, data, qdot)
    n = strike.STEPS
    p = np.empty((n, 3))
    v = np.empty((n, 3))
    bp = np.empty((n, len(geo.bodies), 3))
    br = np.empty((n, len(geo.bodies), 3, 3))
    dof = geo.ball_dof
    for k in range(n):
        v[k] = data.qvel[dof : dof + 3]
        mujoco.mj_step(model, data)
        p[k] = data.xpos[geo.ball_body]
        bp[k] = data.xpos[geo.bodies]
        br[k] = data.xmat[geo.bodies].reshape(-1, 3, 3)
        recorder.capture(data)
    strike.exit_strike_mode(model, data, saved)
    d_head, d_other = strike.snapshot_distances(np, geo, p, bp, br)
    raw = strike.classify(np, d_head[None], d_other[None], p[None], v[None])
    return strike.finish(raw, ctx.cfg)


@dataclass(frozen=True)
class Plan:
    """What a method decides before the robot moves."""

    v0: np.ndarray  # (3,) desired launch (world, m/s)
    qdot: np.ndarray  # (2,) predicted command (rad/s)
    v_aim: np.ndarray  # (3,) face normal of the pre-hit goal pose (world)
    q_goal: np.ndarray | None  # known goal configuration, or None for the IK
    shot: Any  # the ShotSolution used
    extra: dict[str, Any]


def _paper_plan(ctx: TrialContext, name: str) -> Plan:
    """The paper: pose normal along v0 (IK), command from the inverse map of world-frame v0."""
    sol = ctx.shooter.solve(ball_start(ctx.cfg), ctx.scene.hole_pos)
    qdot = np.asarray(sysid_model(ctx.cfg, name).predict(sol.v0), float).reshape(2)
    return Plan(sol.v0, qdot, sol.v0, None, sol, {})


def _yaw_plan(ctx: TrialContext, inverse: str) -> Plan:
    """The nominal pose turned about the tee (`mjgolf.canonical`); command from the canonical launch.

    ``inverse = "ransac"``: the paper's RANSAC map applied to the launch rotated into the nominal
    frame. ``inverse = "forward"``: Newton inversion of the forward model, with the shot re-solved
    from the predicted launch point.
    """
    cfg = ctx.cfg
    so = nominal(cfg)
    fm = forward_model(cfg)
    sol = ctx.shooter.solve(ball_start(cfg), ctx.scene.hole_pos)
    v_nom, _ = fm.predict(fm.mean)
    if inverse == "ransac":
        psi = float(np.arctan2(sol.v0[1], sol.v0[0]) - np.arctan2(v_nom[1], v_nom[0]))
        qdot = np.asarray(sysid_model(cfg, "ransac").predict(canonical.Rz(-psi) @ sol.v0), float).reshape(2)
        extra: dict[str, Any] = {"psi": psi}
    else:
        qdot = fm.mean.copy()
        for _ in range(3):
            cmd = canonical.invert(fm, sol.v0, qdot)
            qdot, psi = cmd.qdot, cmd.psi
            sol = ctx.shooter.solve(cmd.p_sep, ctx.scene.hole_pos)
        cmd = canonical.invert(fm, sol.v0, qdot)
        qdot, psi = cmd.qdot, cmd.psi
        extra = {"psi": psi, "v_pred": floats(cmd.v_pred), "p_sep_pred": floats(cmd.p_sep),
                 "inversion_residual": cmd.residual}
    q_goal = canonical.rotate_config(so.q_goal, psi)
    return Plan(sol.v0, qdot, canonical.Rz(psi) @ so.v0, q_goal, sol, extra)


@functools.lru_cache(maxsize=4)
def nominal(cfg: Config) -> strike.Standoff:
    """The nominal pre-hit pose of the dataset (cached with it)."""
    return strike.nominal_standoff(cfg, sysid_folder(cfg) / "standoff.json")


@functools.lru_cache(maxsize=4)
def forward_model(cfg: Config) -> canonical.ForwardModel:
    """The forward model of the nominal pose, fitted on the cached dataset (and cached beside it)."""
    folder = sysid_folder(cfg)
    path = folder / "forward.json"
    ds_file = folder / "strikes.npz"
    if path.exists() and path.stat().st_mtime >= ds_file.stat().st_mtime:
        return canonical.ForwardModel.load(path)
    ds = StrikeDataset.load(folder)
    fit_idx, _ = split_holdout(ds, HOLDOUT, int(ds.meta.get("seed", 0)))
    mask = np.zeros(len(ds), bool)
    mask[fit_idx] = True
    fm = canonical.ForwardModel.from_dataset(ds, mask)  # the same strikes as the inverse models
    fm.save(path)
    return fm


def robot_trial(ctx: TrialContext, plan_fn) -> Launch:
    """Plan (`plan_fn(ctx) -> Plan`), then execute the pre-hit and the strike in the trial simulation."""
    cfg, scene, data = ctx.cfg, ctx.scene, ctx.data
    t0 = time.perf_counter()
    plan = plan_fn(ctx)
    qdot_cmd = np.clip(plan.qdot, -strike.QDOT_LIMIT, strike.QDOT_LIMIT)
    ctx.timings["shoot_sysid"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    kw = {} if plan.q_goal is None else {"q_goal": plan.q_goal, "backswing_distance": nominal(cfg).backswing}
    pre = plan_prehit(scene, plan.v_aim, **kw)
    ctx.timings["prehit_plan"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    pre = execute_prehit(scene, data, pre, on_step=ctx.recorder.capture)
    ctx.timings["prehit_execute"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    res = strike_in_scene(ctx, qdot_cmd)
    ctx.timings["strike"] = time.perf_counter() - t0
    v_launch = res.v_ball[0]
    sol = plan.shot
    info = {
        "v0": floats(plan.v0),
        "shot": shot_info(sol),
        "qdot_pred": floats(plan.qdot),
        "qdot_cmd": floats(qdot_cmd),
        "strike_outcome": OUTCOMES[int(res.outcome[0])],
        "v_launch": floats(v_launch),
        "p_sep": floats(res.p_sep[0]),
        "launch_err": float(np.linalg.norm(v_launch - plan.v0)),
        "prehit_pos_err_m": float(pre.pos_err),
        "prehit_rot_err_deg": float(pre.rot_err_deg),
        "prehit_min_clearance_m": float(pre.executed_clearance.min_distance),
        "ball_disturbance_m": float(pre.ball_disturbance_m),
        "prehit_duration_s": float(pre.duration),
        **plan.extra,
    }
    return Launch(info=info)


def _method(plan_fn, name: str, doc: str):
    def method(ctx: TrialContext) -> Launch:
        return robot_trial(ctx, plan_fn)

    method.__name__ = name.replace("+", "_")
    method.__doc__ = doc
    return method


METHOD_PLANS = {
    "ransac": (functools.partial(_paper_plan, name="ransac"), "The paper: RANSAC inverse map of world v0."),
    "mlp": (functools.partial(_paper_plan, name="mlp"), "The paper: RANSAC + MLP inverse map of world v0."),
    "ransac+yaw": (functools.partial(_yaw_plan, inverse="ransac"), "RANSAC in the canonical (yaw) frame."),
    "forward+yaw": (functools.partial(_yaw_plan, inverse="forward"), "Forward model inverted, yaw frame."),
}
BEST = "forward+yaw"  # `--method best`: the best method without practice swings
for _name, (_fn, _doc) in METHOD_PLANS.items():
    register_method(_name)(_method(_fn, _name, _doc))
register_method("best")(_method(METHOD_PLANS[BEST][0], "best", f"Alias of {BEST}."))
