r"""System identification of the datasheet swing: commanded launch -> launch, collected batched.

The swing of `mjgolf.robot.stroke` is parameterised by its commanded launch :math:`c` (m/s, world): its
direction sets the impact pose and face normal, its size the head speed by the impulse law. The
servos' tracking, the contact's compliance and the face's offset make the launch :math:`v` differ from
:math:`c` by a few per cent. The model

.. math:: v = f(c) = c + A\,\phi(\tilde c), \qquad \tilde c = (c - c_0) / s, \qquad
          \phi = (1, \tilde c_i, \tilde c_i \tilde c_j)_{i \le j} \in \mathbb{R}^{10}

is a quadratic correction fitted by least squares (`fit`) on swings whose commands are drawn
uniformly, seeded, in a box of (speed, elevation, azimuth) that covers the court's launches with a
margin (`command_box`). The shot is inverted by Newton's method on :math:`f(c) = v_0` from
:math:`c = v_0` (`SwingModel.invert`).

Collection (`collect`): each command's swing is planned on the host (`mjgolf.robot.stroke.Stroke.plan`,
starting at rest at the swing's start), and all of them are rolled out in one batched
``mujoco.rollout`` call on the CPU threads, open loop in the control (the servos close the loop). The
launch is the ball's velocity at the first step after which it flies freely: its acceleration matches
:math:`g - \alpha v` from there on (`launch_from_history`).

A face with friction (``physics.face_friction``) also spins the ball: its launch spin (world frame, rad/s) is
fitted as :math:`\omega = B\,\phi(\tilde c)` on the same swings (`SwingModel.spin`); a frictionless face's
model has none.

The model is cached as ``swing.json`` in the config's cache folder with the config key and the code
fingerprint of this module (`swing_model`); a stale or foreign file is refitted.
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from mjgolf.cache import cache_dir, code_fingerprint, read_json, write_json, write_lock
from mjgolf.config import Config
from mjgolf.errors import DatasetError, PreHitInfeasible
from mjgolf.robot.stroke import Stroke, stroke_for

__all__ = [
    "DEFAULT_N",
    "SwingModel",
    "collect",
    "command_box",
    "fit",
    "launch_from_history",
    "launch_index",
    "sample_commands",
    "swing_model",
]

DEFAULT_N = 400  # swings in the fitting set
DEFAULT_SEED = 12345  # the fitting set's seed (never an evaluation seed)
BOX_MARGIN = (0.06, math.radians(1.5), math.radians(2.0))  # speed (fraction), elevation, azimuth (rad)
AFTER = 0.03  # s simulated after the planned impact
FREE_TOL = 2.0  # m/s^2: acceleration residual of free flight
PILOT_N = 24  # swings that aim the box of a face with friction (`collect`), in each of
AIM_ROUNDS = 2
FILE = "swing.json"


def _features(z: np.ndarray) -> np.ndarray:
    z = np.atleast_2d(z)
    cols = [np.ones(len(z))] + [z[:, i] for i in range(3)]
    cols += [z[:, i] * z[:, j] for i in range(3) for j in range(i, 3)]
    return np.column_stack(cols)


def _spherical(c: np.ndarray) -> np.ndarray:
    c = np.atleast_2d(c)
    speed = np.linalg.norm(c, axis=1)
    return np.column_stack([speed, np.arcsin(c[:, 2] / speed), np.arctan2(c[:, 1], c[:, 0])])


def _cartesian(s: np.ndarray) -> np.ndarray:
    s = np.atleast_2d(s)
    ce = np.cos(s[:, 1])
    return s[:, :1] * np.column_stack([ce * np.cos(s[:, 2]), ce * np.sin(s[:, 2]), np.sin(s[:, 1])])


@dataclass(frozen=True)
class SwingModel:
    """:math:`v = c + A \\phi((c - c_0)/s)` (see the module docstring); `coef` is A^T, (10, 3)."""

    center: np.ndarray
    scale: np.ndarray
    coef: np.ndarray
    rms: float  # m/s, training residual RMS
    n: int
    spin_coef: np.ndarray | None = None  # B^T, (10, 3); None: the face does not spin the ball
    spin_rms: float = 0.0  # rad/s, the spin's training residual RMS

    def spin(self, c: np.ndarray) -> np.ndarray:
        """The launch spin (world rad/s) the swing of command `c` gives; zeros for a face without friction."""
        c = np.asarray(c, float)
        if self.spin_coef is None:
            return np.zeros(c.shape)
        return (_features((np.atleast_2d(c) - self.center) / self.scale) @ self.spin_coef).reshape(c.shape)

    def spin_law(self, bias: np.ndarray | None = None) -> Callable[[np.ndarray], np.ndarray] | None:
        """The launch spin as a law of the launch v (a planner's `mjgolf.aim.rollin.SpinLaw`): the spin of the
        command that gives v, that is inverts v less the launch `bias`; None for a face without friction."""
        if self.spin_coef is None:
            return None
        b = np.zeros(3) if bias is None else np.asarray(bias, float)
        return lambda v: self.spin(self.invert(np.asarray(v, float) - b))

    def predict(self, c: np.ndarray) -> np.ndarray:
        c = np.asarray(c, float)
        out = np.atleast_2d(c) + _features((np.atleast_2d(c) - self.center) / self.scale) @ self.coef
        return out.reshape(c.shape)

    def invert(self, v0: np.ndarray, iters: int = 30, tol: float = 1e-9) -> np.ndarray:
        """The command c with f(c) = v0, by Newton's method (finite-difference Jacobian) from c = v0."""
        v0 = np.asarray(v0, float)
        c = v0.copy()
        for _ in range(iters):
            r = self.predict(c) - v0
            if np.linalg.norm(r) < tol:
                break
            J = np.column_stack([(self.predict(c + 1e-6 * e) - self.predict(c - 1e-6 * e)) / 2e-6 for e in np.eye(3)])
            c = c - np.linalg.solve(J, r)
        return c

    def to_json(self) -> dict[str, Any]:
        out = {
            "center": self.center.tolist(),
            "scale": self.scale.tolist(),
            "coef": self.coef.tolist(),
            "rms": self.rms,
            "n": self.n,
        }
        if self.spin_coef is not None:
            out["spin_coef"], out["spin_rms"] = self.spin_coef.tolist(), self.spin_rms
        return out

    @classmethod
    def from_json(cls, obj: dict[str, Any]) -> SwingModel:
        m = cls(
            np.asarray(obj["center"], float),
            np.asarray(obj["scale"], float),
            np.asarray(obj["coef"], float),
            float(obj["rms"]),
            int(obj["n"]),
            None if obj.get("spin_coef") is None else np.asarray(obj["spin_coef"], float),
            float(obj.get("spin_rms", 0.0)),
        )
        if m.center.shape != (3,) or m.scale.shape != (3,) or m.coef.shape != (10, 3):
            raise ValueError("wrong array shapes")
        if m.spin_coef is not None and m.spin_coef.shape != (10, 3):
            raise ValueError("wrong spin shape")
        return m


def command_box(cfg: Config, stroke: Stroke) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of (speed m/s, elevation rad, azimuth rad) over the design launches (`mjgolf.aim.planner`: the
    shooter's, or the roll-in's flat-green estimates at each elevation it may choose) into the court's corners,
    centre and edge midpoints (flat ground), widened by `BOX_MARGIN`."""
    from mjgolf.aim.planner import design_launches  # casadi loads only when a set is collected

    cx, cy = cfg.court.center
    h = cfg.court.half_size
    pts = np.array([(cx + a * h, cy + b * h, 0.0) for a in (-1, 0, 1) for b in (-1, 0, 1)])
    sph = _spherical(design_launches(cfg, stroke.ball, pts))
    lo, hi = sph.min(axis=0), sph.max(axis=0)
    lo = lo - np.array([BOX_MARGIN[0] * lo[0], *BOX_MARGIN[1:]])
    hi = hi + np.array([BOX_MARGIN[0] * hi[0], *BOX_MARGIN[1:]])
    return lo, hi


def sample_commands(lo: np.ndarray, hi: np.ndarray, n: int, seed: int) -> np.ndarray:
    """(n, 3) commands drawn uniformly in the (speed, elevation, azimuth) box, seeded."""
    return _cartesian(np.random.default_rng(seed).uniform(lo, hi, size=(n, 3)))


def launch_index(v: np.ndarray, dt: float, gravity: float, alpha: float) -> int | None:
    """The step of the ball's launch in its (K, 3) velocity history: the first from which every later step is
    free flight, :math:`|(v_{k+1} - v_k)/dt - (g - \\alpha v_k)| <` `FREE_TOL`; None if it never flies."""
    g = np.array([0.0, 0.0, -gravity])
    resid = np.linalg.norm((v[1:] - v[:-1]) / dt - (g - alpha * v[:-1]), axis=1)
    bad = np.flatnonzero(resid > FREE_TOL)
    if len(bad) == 0 or bad[-1] + 1 >= len(v) - 2 or np.linalg.norm(v[bad[-1] + 1]) < 0.5:
        return None
    return int(bad[-1] + 1)


def launch_from_history(v: np.ndarray, dt: float, gravity: float, alpha: float) -> np.ndarray | None:
    """The ball's launch velocity from its (K, 3) velocity history (`launch_index`); None if it never flies."""
    k = launch_index(v, dt, gravity, alpha)
    return None if k is None else v[k].copy()


def collect(
    cfg: Config, n: int = DEFAULT_N, seed: int = DEFAULT_SEED, log: Callable[[str], None] | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(commands (m, 3), launches (m, 3), launch spins (m, 3), world rad/s) of `n` seeded swings, rolled out
    batched; swings that had no plan or no clean launch are left out."""
    st = stroke_for(cfg)
    lo, hi = command_box(cfg, st)
    if cfg.physics.face_friction > 0:
        lo, hi = _aimed_box(st, cfg, lo, hi, seed, log)
    return _swings(st, cfg, sample_commands(lo, hi, n, seed), log)


def _aimed_box(
    st: Stroke, cfg: Config, lo: np.ndarray, hi: np.ndarray, seed: int, log: Callable[[str], None] | None
) -> tuple[np.ndarray, np.ndarray]:
    """The command box moved so that its launches cover the design launches: a face with friction launches the
    ball below the face's normal (the spin takes part of the impulse along the face), so `PILOT_N` swings from the
    box measure the mean drop of the launch's elevation below the command's, and the box's elevations rise by it;
    the drop grows with the elevation, so it is measured again from the raised box (`AIM_ROUNDS` in all)."""
    shift = np.zeros(3)
    for k in range(AIM_ROUNDS):
        c, v, _ = _swings(st, cfg, sample_commands(lo + shift, hi + shift, PILOT_N, seed + 1 + k), log)
        if len(c) < PILOT_N // 2:
            raise DatasetError(f"only {len(c)} of {PILOT_N} pilot swings launched the ball; the box cannot be aimed")
        shift[1] = float(np.mean(_spherical(c)[:, 1] - _spherical(v)[:, 1]))
        if log:
            log(f"mjgolf.sysid.swingfit: the face launches {np.degrees(shift[1]):.2f} deg below its command")
    return lo + shift, hi + shift


def _swings(
    st: Stroke, cfg: Config, commands: np.ndarray, log: Callable[[str], None] | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`collect`'s rollout of the swings of `commands`."""
    from mujoco import rollout  # the rollout extension, only when a set is collected

    m, n = st.model, len(commands)
    plans, kept = [], []
    for i, c in enumerate(commands):
        try:
            plans.append(st.plan(c))
            kept.append(i)
        except PreHitInfeasible:
            continue
    if log:
        log(f"mjgolf.sysid.swingfit: planned {len(plans)} of {n} swings")
    extra = int(round(AFTER / st.dt))
    K = max(p.k_impact for p in plans) + extra
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(m)
    size = mujoco.mj_stateSize(m, spec)
    state0 = np.empty((len(plans), size))
    ctrl = np.empty((len(plans), K, m.nu))
    for j, p in enumerate(plans):
        mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
        d.qpos[st.limits.qpos_adr] = p.q[0]
        d.ctrl[:] = p.ctrl[0]
        mujoco.mj_forward(m, d)
        mujoco.mj_getState(m, d, state0[j], spec)
        rows = np.minimum(np.arange(K) + p.k_impact + extra - K, len(p.ctrl) - 1)
        ctrl[j] = p.ctrl[np.maximum(rows, 0)]
        state0[j, 0] = 0.0
    # align every swing's planned impact at step K - extra: a swing shorter than the longest starts later
    # (its first rows repeat its rest control); the state then starts at that swing's rest pose
    nthread = os.cpu_count() or 1
    states = np.empty((len(plans), K, size))
    pool = rollout.Rollout(nthread=nthread)
    try:
        pool.rollout(
            [m] * len(plans),
            [mujoco.MjData(m) for _ in range(nthread)],
            state0,
            ctrl,
            skip_checks=True,
            nstep=K,
            initial_warmstart=np.zeros((len(plans), m.nv)),
            state=states,
            sensordata=None,
        )
    finally:
        pool.close()
    ball = m.joint("ball")
    vel0 = 1 + m.nq + int(ball.dofadr[0])  # FULLPHYSICS: time, qpos, qvel, ...
    quat0 = 1 + int(ball.qposadr[0]) + 3
    out_c, out_v, out_w = [], [], []
    for j, i in enumerate(kept):
        k = launch_index(states[j, :, vel0 : vel0 + 3], st.dt, cfg.sim.gravity, cfg.sim.drag_alpha)
        if k is not None:
            out_c.append(commands[i])
            out_v.append(states[j, k, vel0 : vel0 + 3].copy())
            out_w.append(_world_spin(states[j, k, quat0 : quat0 + 4], states[j, k, vel0 + 3 : vel0 + 6]))
    if log:
        log(f"mjgolf.sysid.swingfit: {len(out_v)} clean launches")
    return np.array(out_c), np.array(out_v), np.array(out_w)


def _world_spin(quat: np.ndarray, omega_body: np.ndarray) -> np.ndarray:
    """A free joint's angular velocity (its body frame) in the world frame."""
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(omega_body, float), np.asarray(quat, float))
    return out


SPIN_NONE = 1e-6  # rad/s: launch spins below this everywhere are a frictionless face's (no spin model)


def fit(commands: np.ndarray, launches: np.ndarray, spins: np.ndarray | None = None) -> SwingModel:
    """Least-squares fit of the quadratic correction, and of the launch spin where the swings spun the ball
    (see the module docstring)."""
    if len(commands) < 20:
        raise DatasetError(f"the swing set has {len(commands)} clean launches; at least 20 are needed")
    center = commands.mean(axis=0)
    scale = commands.std(axis=0) + 1e-9
    X = _features((commands - center) / scale)
    coef, *_ = np.linalg.lstsq(X, launches - commands, rcond=None)
    rms = float(np.sqrt(np.mean((X @ coef + commands - launches) ** 2)))
    if spins is None or not np.max(np.abs(spins)) > SPIN_NONE:
        return SwingModel(center, scale, coef, rms, len(commands))
    spin_coef, *_ = np.linalg.lstsq(X, spins, rcond=None)
    spin_rms = float(np.sqrt(np.mean((X @ spin_coef - spins) ** 2)))
    return SwingModel(center, scale, coef, rms, len(commands), spin_coef, spin_rms)


def fingerprint() -> str:
    return code_fingerprint(__name__)


@functools.lru_cache(maxsize=2)
def swing_model(cfg: Config, log: Callable[[str], None] | None = None) -> SwingModel:
    """The cached swing model of `cfg` (fitted and written on the first call, or when stale)."""
    folder = cache_dir(cfg)
    path = folder / FILE
    fp = fingerprint()
    if path.exists():
        try:
            obj = read_json(path)
            if obj.get("config_key") == cfg.key() and obj.get("code_fingerprint") == fp:
                return SwingModel.from_json(obj["model"])
        except (DatasetError, KeyError, TypeError, ValueError):
            pass
    folder.mkdir(parents=True, exist_ok=True)
    with write_lock(folder):
        c, v, w = collect(cfg, log=log)
        model = fit(c, v, w)
        write_json(path, {"config_key": cfg.key(), "code_fingerprint": fp, "model": model.to_json()}, indent=1)
    if log:
        spin = f", spin {model.spin_rms:.2f} rad/s" if model.spin_coef is not None else ""
        log(f"mjgolf.sysid.swingfit: fitted on {model.n} swings, residual RMS {model.rms:.4f} m/s{spin}; wrote {path}")
    return model
