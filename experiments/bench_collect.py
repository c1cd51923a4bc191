"""Benchmark of the strike backends: strikes per second of the dataset collection (mjgolf.collect).

Usage (from the repo root)::

    python experiments/bench_collect.py [--quick] [--batches 1024,4096,16384,65536] [--n-cpu 6500]
                                        [--mjx-cpu-batch 32] [--no-mjx-cpu] [--preset paper]

Prints markdown tables: strikes/s of

* ``cpu``: MuJoCo C through ``mujoco.rollout`` on all cores (`mjgolf.backends.CpuBackend`);
* ``mjx`` on the CPU (one small batch; JAX's CPU devices);
* ``mjx`` on the GPU for each batch of ``--batches`` (if JAX sees a GPU; all GPUs, batch sharded);
* PyBullet stepping the same strike serially (``not installed`` without pybullet): an iiwa from
  ``pybullet_data`` with the club head fixed to its flange, the ball a backswing in front of the face, the
  last two joints velocity-controlled and the others held, 0.5 ms steps, `strike.STEPS` steps per
  strike from a saved state. It times the stepping only; its physics is not calibrated.

JIT compilation is timed separately from the steady-state rate (the rate excludes it). Then the
launch noise floor (`mjgolf.strike.noise_floor`) of the CPU backend. ``--quick`` runs the CPU
backends only, on small batches. Needs the stand-off and sampler caches of ``$MJGOLF_CACHE`` (made
by ``python -m mjgolf.collect``) or the project's dependencies to make them.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run from a checkout without installing

from mjgolf import strike  # noqa: E402
from mjgolf.backends import CpuBackend  # noqa: E402
from mjgolf.cli import add_config_args, config_from_args  # noqa: E402
from mjgolf.collect import cache_dir, load_or_design  # noqa: E402
from mjgolf.dataset import OK  # noqa: E402
from mjgolf.errors import MjgolfError  # noqa: E402

HEAD = ["backend", "device", "batch", "strikes", "compile s", "run s", "strikes/s", "ok"]


def table(title: str, rows: Sequence[Sequence[object]], head: Sequence[str] = HEAD) -> str:
    def cell(x: object) -> str:
        return f"{x:.4g}" if isinstance(x, float) else str(x)

    lines = [f"### {title}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows])


def _timed(be, qdot: np.ndarray) -> tuple[float, float]:
    """(wall s excluding compilation, ok fraction) of running qdot in the backend's chunks."""
    chunks = [qdot[i : i + be.batch] for i in range(0, len(qdot), be.batch)]
    t0 = time.perf_counter()
    outs = list(be.run_chunks(chunks))
    wall = time.perf_counter() - t0
    ok = float(np.mean(np.concatenate([o.outcome for o in outs]) == OK))
    return wall, ok


def bench_cpu(setup, qdot: np.ndarray) -> list[object]:
    be = CpuBackend(setup)
    be.run(qdot[:64])  # warm-up
    wall, ok = _timed(be, qdot)
    return ["cpu (rollout)", be.device, be.batch, len(qdot), 0.0, wall, len(qdot) / wall, ok]


def bench_mjx(setup, qdot: np.ndarray, batch: int, devices) -> list[object]:
    from mjgolf.backends import MjxBackend

    be = MjxBackend(setup, batch=batch, devices=devices)
    be.run(qdot[: be.batch])  # compile (timed inside) and warm-up
    n = max(len(qdot) // be.batch, 1) * be.batch
    q = np.resize(qdot, (n, 2))
    wall, ok = _timed(be, q)
    return ["mjx", be.device, be.batch, n, be.compile_time, wall, n / wall, ok]


def bench_pybullet(setup, qdot: np.ndarray, backswing: float) -> list[object] | None:
    """Serial PyBullet stepping of the strike; None if pybullet is not importable."""
    try:
        import pybullet as p
        import pybullet_data
    except ImportError:
        return None
    cfg, m = setup.cfg, setup.model
    cid = p.connect(p.DIRECT)
    try:
        p.setAdditionalSearchPath(pybullet_data.getDataPath())
        p.setGravity(0, 0, -cfg.sim.gravity)
        p.setPhysicsEngineParameter(fixedTimeStep=cfg.sim.timestep, numSolverIterations=50)
        base = setup.q_standoff[:2]
        arm_q = setup.q_standoff[2:9]
        robot = p.loadURDF("kuka_iiwa/model.urdf", [base[0], base[1], 0.15], useFixedBase=True)
        for j in range(7):
            p.resetJointState(robot, j, arm_q[j])
        # Club head (box, 0.25 kg) fixed to the flange at the club's offset; face along the flange's -y.
        half = m.geom_size[m.geom("club_head").id]
        off = np.array([0.10, 0.0, 0.30 + 0.045])
        ls = p.getLinkState(robot, 6, computeForwardKinematics=True)
        pos, orn = p.multiplyTransforms(ls[4], ls[5], off.tolist(), [0, 0, 0, 1])
        box = p.createCollisionShape(p.GEOM_BOX, halfExtents=half.tolist())
        head = p.createMultiBody(0.25, box, basePosition=pos, baseOrientation=orn)
        p.createConstraint(robot, 6, head, -1, p.JOINT_FIXED, [0, 0, 0], off.tolist(), [0, 0, 0])
        # Ball `backswing` in front of the face centre along its normal (-y of the head).
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        normal = -rot[:, 1]
        face = np.array(pos) + half[1] * normal
        sphere = p.createCollisionShape(p.GEOM_SPHERE, radius=cfg.ball.radius)
        ball_pos = face + (backswing + cfg.ball.radius) * normal
        ball = p.createMultiBody(cfg.ball.mass, sphere, basePosition=ball_pos.tolist())
        p.changeDynamics(ball, -1, restitution=cfg.ball.restitution, linearDamping=0, angularDamping=0)
        p.changeDynamics(head, -1, restitution=cfg.ball.restitution)
        state = p.saveState()
        n = min(len(qdot), 256)
        t0 = time.perf_counter()
        speeds = []
        for q in qdot[:n]:
            p.restoreState(state)
            p.setJointMotorControlArray(
                robot,
                list(range(5)),
                p.POSITION_CONTROL,
                targetPositions=arm_q[:5].tolist(),
                forces=[320, 320, 176, 176, 110],
            )
            p.setJointMotorControlArray(
                robot, [6, 5], p.VELOCITY_CONTROL, targetVelocities=[q[0], q[1]], forces=[1e4, 1e4]
            )
            for _ in range(strike.STEPS):
                p.stepSimulation()
            speeds.append(np.linalg.norm(p.getBaseVelocity(ball)[0]))
        wall = time.perf_counter() - t0
        moved = float(np.mean(np.array(speeds) > 0.1))
        return [
            "pybullet (serial)",
            f"PyBullet {p.getAPIVersion()}, 1 thread",
            1,
            n,
            0.0,
            wall,
            n / wall,
            f"ball moved {moved:.2f}",
        ]
    finally:
        p.disconnect(cid)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="CPU backends only, small batches")
    ap.add_argument("--batches", default="1024,4096,16384,65536", help="MJX batch sizes on the GPU")
    ap.add_argument("--n-cpu", type=int, default=None, help="strikes for the cpu backend (default 6500, quick 1024)")
    ap.add_argument("--mjx-cpu-batch", type=int, default=None, help="MJX-on-CPU batch (default 32, quick 8)")
    ap.add_argument("--no-mjx-cpu", action="store_true", help="skip MJX on the CPU (a minute of compilation)")
    ap.add_argument("--seed", type=int, default=0)
    add_config_args(ap)
    args = ap.parse_args(argv)
    try:
        cfg = config_from_args(args)
        batches = [int(b) for b in args.batches.split(",") if b.strip()]
        cache = cache_dir(cfg)
        standoff = strike.nominal_standoff(cfg, cache / "standoff.json")
        setup = strike.make_setup(cfg, standoff.q)
        design = load_or_design(setup, standoff, CpuBackend(setup).run, cache / "sampler.json")
    except (MjgolfError, ValueError) as exc:
        print(f"bench_collect: error: {exc}", file=sys.stderr)
        return 2
    rng = np.random.default_rng(args.seed)
    n_cpu = args.n_cpu or (1024 if args.quick else 6500)
    qdot = rng.multivariate_normal(design.mean, design.cov, size=max(n_cpu, max(batches, default=0), 64))

    rows = [bench_cpu(setup, qdot[:n_cpu])]
    gpus = []
    try:
        import jax

        gpus = [d for d in jax.devices() if d.platform == "gpu"]
        have_jax = True
    except Exception:  # noqa: BLE001 - no usable JAX: skip the MJX rows
        have_jax = False
    if have_jax and not args.no_mjx_cpu:
        import jax

        b = args.mjx_cpu_batch or (8 if args.quick else 32)
        rows.append(bench_mjx(setup, qdot[: 2 * b], b, jax.devices("cpu")[:1]))
    if have_jax and gpus and not args.quick:
        for b in batches:
            rows.append(bench_mjx(setup, qdot[: 2 * b] if len(qdot) >= 2 * b else np.resize(qdot, (2 * b, 2)), b, gpus))
    pb = bench_pybullet(setup, qdot, standoff.backswing)
    rows.append(pb if pb else ["pybullet (serial)", "not installed", "-", "-", "-", "-", "-", "-"])
    if not gpus:
        rows.append(
            ["mjx (GPU)", "no GPU visible to JAX" if have_jax else "JAX not installed", "-", "-", "-", "-", "-", "-"]
        )
    print(
        table(
            f"Strike collection throughput ({cfg.name} preset, {strike.STEPS} steps of "
            f"{cfg.sim.timestep * 1e3:g} ms per strike)",
            rows,
        )
    )
    print()
    nf = strike.noise_floor(CpuBackend(setup).run, design.mean, design.cov)
    print(
        table(
            "Launch noise floor (cpu backend, m/s)",
            [
                [
                    f"{nf.repeat_max:.2e}",
                    f"{nf.neighbour_rms:.2e}",
                    f"{nf.neighbour_max:.2e}",
                    f"{nf.coarse_rms:.2e}",
                    f"{nf.coarse_max:.2e}",
                ]
            ],
            [
                "repeat max",
                f"neighbour RMS (delta {nf.delta:g} rad/s)",
                "neighbour max",
                f"coarse RMS (delta {nf.coarse_delta:g}, quadratic)",
                "coarse max",
            ],
        )
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
