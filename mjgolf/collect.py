r"""``python -m mjgolf.collect``: collect the strike dataset for system identification (paper Sec. IV-C).

Usage::

    python -m mjgolf.collect [--n 8192] [--seed 0] [--backend auto|mjx|cpu] [--preset paper]
                             [--set GROUP.FIELD=VALUE ...] [--out DIR] [--batch B] [--no-fit]
                             [--x64] [--no-noise]

Writes ``strikes.npz`` (``qdot``, ``v_ball``, ``outcome`` and the extras ``p_sep``, ``t_sep``,
``t_touch``, ``clearance``; see `mjgolf.strike.StrikeResult`) and ``meta.json`` to ``--out``, by
default the cache folder ``$MJGOLF_CACHE/<preset>-<config key>/`` with ``MJGOLF_CACHE`` defaulting
to ``~/.cache/mjgolf``; then fits the RANSAC and MLP inverse models there (`mjgolf.sysid`) unless
``--no-fit``. The same cache folder keeps ``standoff.json`` (the nominal pre-hit pose) and
``sampler.json`` (the sampling distribution), both invalidated when the config or the code that
determines them changes.

Sampling distribution
---------------------
Commands are drawn from a Gaussian :math:`\dot q \sim N(\mu, \Sigma)` with ``numpy``
``default_rng(seed)``. The paper chose its mean and variance by hand so that the ball lands near
the hole; here they follow from the court (`design_sampler`):

1. the shooter solves the launch :math:`v_{0,i}` for a 5 x 5 grid of holes spanning the court (at
   the court-centre hole height);
2. for each, damped Gauss-Newton (`_solve_commands`, forward-difference Jacobians, all holes in one
   batch, started from the impulse-law command `strike.nominal_command`) finds the command
   :math:`\dot q_i` whose launch is closest to :math:`v_{0,i}`;
3. :math:`\mu = \mathrm{mean}(\dot q_i)`, :math:`\Sigma = 1.5\, \mathrm{cov}(\dot q_i) +
   (1\ \mathrm{rad/s})^2 I`: the inflation makes the samples cover the whole court with a
   margin; the floor makes them span both command directions (the court maps to an almost
   one-dimensional set of commands, see below).

With the pre-hit pose fixed for the court-centre launch, the two strike joints (both turning the
face about axes that are horizontal there) control the launch speed and elevation but hardly its
azimuth: the grid's best launches have :math:`v_y` between -0.06 and -0.01 m/s, while holes
1.5 m off the court's axis need :math:`|v_y| \approx 0.7` m/s. The Gauss-Newton solution
therefore matches :math:`v_x, v_z` (to 0.01 m/s for most holes, 0.24 m/s at worst, where the
response's kinks stall it) and leaves the lateral part as the residual ``court_err`` (recorded in
``meta.json``); lateral holes need their own pre-hit pose. The design always uses the MuJoCo C
backend, so the distribution does not depend on ``--backend``.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from mjgolf import strike
from mjgolf.cli import add_config_args, config_from_args, run_cli
from mjgolf.config import Config
from mjgolf.dataset import OK, OUTCOMES, StrikeDataset
from mjgolf.errors import ConfigError, PreHitInfeasible
from mjgolf.strike import StrikeResult, StrikeSetup

PROG = "mjgolf.collect"
GRID = 5  # court holes per side for the sampler design
GN_ITERATIONS = 12  # Gauss-Newton iterations per court hole
FD_STEP = 0.5  # rad/s, forward-difference step of the Jacobian
MAX_STEP = 10.0  # rad/s, largest Gauss-Newton step
INFLATE = 1.5  # covariance inflation
COV_FLOOR = 1.0  # (rad/s)^2, added to the covariance diagonal


def cache_root() -> Path:
    """``$MJGOLF_CACHE``, default ``~/.cache/mjgolf``."""
    return Path(os.environ.get("MJGOLF_CACHE") or "~/.cache/mjgolf").expanduser()


def cache_dir(cfg: Config) -> Path:
    """The config's cache folder ``<cache_root>/<preset>-<cfg.key()>``."""
    return cache_root() / f"{cfg.name}-{cfg.key()}"


# ------------------------------------------------------------------------------------------ sampler


class SamplerDesign(NamedTuple):
    """The sampling Gaussian and how it was found (see the module docstring)."""

    mean: np.ndarray  # (2,) rad/s
    cov: np.ndarray  # (2, 2) (rad/s)^2
    q_impulse: np.ndarray  # (G, 2) impulse-law commands of the court-grid launches (the starts)
    court_v0: np.ndarray  # (G, 3) m/s, shooter launches of the court grid
    court_qdot: np.ndarray  # (G, 2) rad/s, the commands whose launch is closest to them
    court_v: np.ndarray  # (G, 3) m/s, the launches of court_qdot
    court_err: np.ndarray  # (G,) m/s, |court_v - court_v0| (NaN if not a clean hit)

    def to_json(self) -> dict[str, Any]:
        return {k: np.asarray(v).tolist() for k, v in self._asdict().items()}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> SamplerDesign:
        return cls(*(np.asarray(d[k], float) for k in cls._fields))


def court_launches(cfg: Config, hole_z: float, grid: int = GRID) -> np.ndarray:
    """Shooter launch velocities (grid^2, 3) for a grid of holes over the court at height hole_z."""
    from mjgolf.scene import ball_start
    from mjgolf.shoot import Shooter

    (cx, cy), h = cfg.court.center, cfg.court.half_size
    u = np.linspace(-1.0, 1.0, grid)
    shooter = Shooter(cfg)
    return np.array(
        [shooter.solve(ball_start(cfg), np.array([cx + h * a, cy + h * b, hole_z])).v0 for a in u for b in u]
    )


def _solve_commands(
    run: Callable[[np.ndarray], StrikeResult], targets: np.ndarray, q_init: np.ndarray, iterations: int = GN_ITERATIONS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Damped Gauss-Newton for :math:`\min_q |v(q) - v_{0,i}|` per target, all targets in one batch.

    Each iteration strikes every current command and its two forward-difference neighbours
    (`FD_STEP` rad/s) and takes the least-squares step, clipped to `MAX_STEP` rad/s. Returns
    (commands (G, 2), their launches (G, 3), ok mask (G,)).
    """
    q, q_good = q_init.copy(), q_init.copy()
    g = len(q)
    for _ in range(iterations):
        probe = np.concatenate([q, q + [FD_STEP, 0.0], q + [0.0, FD_STEP]])
        res = run(probe)
        v, ok = res.v_ball.reshape(3, g, 3), (res.outcome == OK).reshape(3, g).all(axis=0)
        jac = np.stack([(v[1] - v[0]) / FD_STEP, (v[2] - v[0]) / FD_STEP], axis=-1)  # (G, 3, 2)
        for i in range(g):
            if not ok[i]:  # not a clean hit: back-track half-way to the last clean command
                q[i] = 0.5 * (q[i] + q_good[i])
                continue
            q_good[i] = q[i]
            step = np.linalg.lstsq(jac[i], targets[i] - v[0, i], rcond=None)[0]
            q[i] += step * min(1.0, MAX_STEP / max(float(np.linalg.norm(step)), 1e-12))
    res = run(q)
    return q, res.v_ball, res.outcome == OK


def design_sampler(
    setup: StrikeSetup, standoff: strike.Standoff, run: Callable[[np.ndarray], StrikeResult], grid: int = GRID
) -> SamplerDesign:
    """Mean and covariance of the command Gaussian so that the launches cover the court."""
    v0s = court_launches(setup.cfg, float(standoff.hole_pos[2]), grid)
    q_init = np.array([strike.nominal_command(setup, v) for v in v0s])
    q, v, ok = _solve_commands(run, v0s, q_init)
    if ok.sum() < 3:
        raise PreHitInfeasible(
            f"only {int(ok.sum())} of {len(q)} court-grid commands hit the ball cleanly; cannot design the sampler"
        )
    err = np.where(ok, np.linalg.norm(v - v0s, axis=1), np.nan)
    cov = INFLATE * np.cov(q[ok].T) + COV_FLOOR * np.eye(2)
    return SamplerDesign(q[ok].mean(axis=0), cov, q_init, v0s, q, v, err)


def load_or_design(
    setup: StrikeSetup, standoff: strike.Standoff, run: Callable[[np.ndarray], StrikeResult], cache_file: Path | None
) -> SamplerDesign:
    """`design_sampler`, cached in `cache_file` (keyed by the config and the code fingerprint)."""
    key = f"{setup.cfg.key()}-{strike.code_fingerprint()}-{strike.file_hash(__file__)}"
    if cache_file is not None and cache_file.exists():
        try:
            d = json.loads(cache_file.read_text())
            if d.get("key") == key:
                return SamplerDesign.from_json(d["design"])
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            pass
    design = design_sampler(setup, standoff, run)
    if cache_file is not None:
        cache_file.parent.mkdir(parents=True, exist_ok=True)
        tmp = cache_file.with_suffix(".tmp")
        tmp.write_text(json.dumps({"key": key, "design": design.to_json()}))
        tmp.replace(cache_file)
    return design


# ------------------------------------------------------------------------------------------ collect


@dataclass
class CollectResult:
    dataset: StrikeDataset
    out: Path
    noise: strike.NoiseFloor | None
    sysid: Any | None  # mjgolf.sysid.SysidReport


def _versions() -> dict[str, str | None]:
    out: dict[str, str | None] = {"python": sys.version.split()[0]}
    for dist in ("mujoco", "mujoco-mjx", "jax", "jaxlib", "numpy"):
        try:
            out[dist] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[dist] = None
    return out


def _start_fit_warm_up(n: int) -> None:
    """`mjgolf.sysid.warm_up_fit` for n strikes, in a daemon thread (no-op without the sysid
    dependencies). XLA compiles without the GIL, beside the GIL-free rollout threads. Started after
    the set-up, whose imports (mink's qpsolvers probes for JAX) must not race the thread's."""
    try:
        from mjgolf.sysid import warm_up_fit
    except ImportError:
        return
    def run() -> None:
        # A thread that imports (pure Python, holding the GIL) makes the main thread wait up to a whole
        # switch interval (5 ms) for the GIL after every numpy call of the strike post-processing.
        old = sys.getswitchinterval()
        sys.setswitchinterval(1e-4)
        try:
            warm_up_fit(n)
        finally:
            sys.setswitchinterval(old)

    threading.Thread(target=run, name="mlp-warm-up", daemon=True).start()


def collect(
    cfg: Config,
    n: int = 8192,
    seed: int = 0,
    backend: str = "auto",
    out: Path | None = None,
    batch: int | None = None,
    fit: bool = True,
    x64: bool = False,
    noise: bool = True,
    log: Callable[[str], None] = print,
) -> CollectResult:
    """Sample `n` commands, strike, save the dataset (and fit the sysid models); see the module docstring."""
    from tqdm import tqdm

    from mjgolf.backends import CpuBackend, make_backend, resolve_backend

    t_start = time.perf_counter()
    if n < 1:
        raise ConfigError(f"--n must be >= 1, got {n}")
    if batch is not None and batch < 1:
        raise ConfigError(f"--batch must be >= 1, got {batch}")
    cache = cache_dir(cfg)
    out = Path(out) if out is not None else cache
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} exists and is not a folder")
    backend = resolve_backend(backend)
    standoff = strike.nominal_standoff(cfg, cache / "standoff.json")
    setup = strike.make_setup(cfg, standoff.q)
    cpu = CpuBackend(setup, batch=batch if backend == "cpu" else None)
    design = load_or_design(setup, standoff, cpu.run, cache / "sampler.json")
    be = cpu if backend == "cpu" else make_backend(backend, setup, batch, x64=x64)
    t_setup = time.perf_counter() - t_start
    if fit:  # import JAX and compile the MLP trainer on a spare thread while the strikes run
        _start_fit_warm_up(n)

    qdot = np.random.default_rng(seed).multivariate_normal(design.mean, design.cov, size=n)
    chunks = [qdot[i : i + be.batch] for i in range(0, n, be.batch)]
    parts: list[StrikeResult] = []
    t0 = time.perf_counter()
    with tqdm(total=n, unit="strike", desc=f"{PROG} ({be.name})", disable=None) as bar:
        for res in be.run_chunks(chunks):
            parts.append(res)
            bar.update(len(res.outcome))
    t_run = time.perf_counter() - t0
    compile_time = float(be.compile_time) if be.name == "mjx" else 0.0
    res = StrikeResult.concat(parts)
    rate = n / max(t_run - compile_time, 1e-9)

    t0 = time.perf_counter()
    nf = strike.noise_floor(be.run, design.mean, design.cov) if noise else None
    t_noise = time.perf_counter() - t0
    counts = {name: int(np.sum(res.outcome == i)) for i, name in enumerate(OUTCOMES)}
    meta: dict[str, Any] = {
        "n": n,
        "seed": seed,
        "backend": be.name,
        "device": be.device,
        "batch": be.batch,
        "versions": _versions(),
        "config": cfg.to_dict(),
        "config_key": cfg.key(),
        "preset": cfg.name,
        "code_fingerprint": strike.code_fingerprint(),
        "q_standoff": standoff.q.tolist(),
        "q_goal": standoff.q_goal.tolist(),
        "v0_center": standoff.v0.tolist(),
        "hole_center": standoff.hole_pos.tolist(),
        "strike": {
            "steps": strike.STEPS,
            "read_steps": strike.READ_STEPS,
            "timestep": cfg.sim.timestep,
            "kv": list(strike.KV),
            "qdot_limit": strike.QDOT_LIMIT,
            "settle_steps": strike.SETTLE_STEPS,
            "backswing": standoff.backswing,
            "joints": list(strike.STRIKE_JOINTS),
        },
        "sampler": design.to_json(),
        "outcomes": counts,
        "timing": {
            "setup_s": t_setup,
            "compile_s": compile_time,
            "collect_s": t_run,
            "strikes_per_s": rate,
            "noise_s": t_noise,
        },
        "noise_floor": nf._asdict() if nf else None,
    }
    extras = {"p_sep": res.p_sep, "t_sep": res.t_sep, "t_touch": res.t_touch, "clearance": res.clearance}
    ds = StrikeDataset(qdot, res.v_ball, res.outcome, meta, extras)
    ds.save(out)
    log(
        f"{PROG}: {n} strikes on {be.device}: {counts['ok']} ok, {counts['no_contact']} no contact, "
        f"{counts['double_hit']} double hit; {rate:.0f} strikes/s"
        + (f" (+ {compile_time:.1f} s compile)" if be.name == "mjx" else "")
    )
    log(
        f"{PROG}: sampler mean {np.round(design.mean, 2).tolist()} rad/s, std "
        f"{np.round(np.sqrt(np.diag(design.cov)), 2).tolist()} rad/s; court-grid launch error median "
        f"{np.nanmedian(design.court_err):.3f} m/s"
    )
    if nf:
        log(f"{PROG}: {nf.summary()}")

    report = None
    if fit:
        try:
            from mjgolf.sysid import fit_models
        except ImportError as exc:
            log(f"{PROG}: mjgolf.sysid is not available ({exc}); skipped fitting")
        else:
            t0 = time.perf_counter()
            report = fit_models(ds, out, seed=seed)
            meta["timing"]["fit_s"] = time.perf_counter() - t0
            log(report.summary())
    meta["timing"]["wall_s"] = time.perf_counter() - t_start
    ds.meta = meta
    (out / "meta.json").write_text(json.dumps(meta, indent=2, sort_keys=True, default=str))
    log(f"{PROG}: wrote {out / 'strikes.npz'} and meta.json in {meta['timing']['wall_s']:.1f} s")
    return CollectResult(ds, out, nf, report)


class _Parser(argparse.ArgumentParser):
    """Bad arguments give one line ``mjgolf.collect: error: ...`` and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"{PROG}: error: {message}", file=sys.stderr)
        raise SystemExit(2)


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Collect the strike dataset (joint-velocity commands -> ball launches).")
    p.add_argument("--n", type=int, default=8192, help="number of strikes (default 8192)")
    p.add_argument("--seed", type=int, default=0, help="numpy seed of the commands (default 0)")
    p.add_argument(
        "--backend",
        choices=["auto", "mjx", "cpu"],
        default="auto",
        help="auto: MJX if a GPU is present, else cpu (MuJoCo C rollout)",
    )
    add_config_args(p)
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="output folder (default $MJGOLF_CACHE/<preset>-<config key>, MJGOLF_CACHE=~/.cache/mjgolf)",
    )
    p.add_argument(
        "--batch", type=int, default=None, help="strikes per chunk (default: cpu 1024, MJX 8192 on GPU, 64 on CPU)"
    )
    p.add_argument("--no-fit", action="store_true", help="do not fit the sysid models")
    p.add_argument("--x64", action="store_true", help="MJX in float64 (default float32)")
    p.add_argument("--no-noise", action="store_true", help="skip the noise-floor measurement")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return run_cli(
        PROG,
        lambda: collect(
            config_from_args(args),
            n=args.n,
            seed=args.seed,
            backend=args.backend,
            out=args.out,
            batch=args.batch,
            fit=not args.no_fit,
            x64=args.x64,
            noise=not args.no_noise,
        ),
    )


if __name__ == "__main__":
    raise SystemExit(main())
