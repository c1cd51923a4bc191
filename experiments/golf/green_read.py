"""What `best` would hole if it knew the green: each trial planned on the world's green speed, replayed in its world.

`best` plans on the model's green; its misses are the green's speed and its own strike (`experiments.golf.green_speed`).
This separates the two. For each trial of one method in a run folder and each read error e, the roll-in planner
chooses the shot as the run's own planner does (`RollInPlanner.solve` of the run's config) on a green whose rolling
resistance is the world's times (1 + e), and the ball alone is launched in the trial's world, rebuilt from the
record (`experiments.golf.speed_bias.replay`):

* **perfect**: at the plan's launch;
* **own strike**: at the plan's launch plus the trial's own strike error (the record's launch less its plan), scaled
  with the launch speed. The replay starts the ball on the tee, where the real one left the face a few millimetres
  on, so it approximates the trial (`experiments.golf.speed_bias`, 87 of 100 verdicts agree at the trial's own
  launch).

Lines go to ``replays.jsonl`` of the output folder as they come, so an interrupted study resumes; ``green_read.md``
holds the table.

    python -m experiments.golf.green_read runs/golf-curve/level-realistic --errors 0,0.025 --jobs 2 \\
        --out docs/results/golf-read
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments.golf.green_speed import Run
from experiments.golf.shot_ceiling import NEAR, SLOW
from experiments.golf.speed_bias import option_floats, planner_config, replay, report, resumable
from mjgolf.aim.planner import planner_for
from mjgolf.config import Config, override
from mjgolf.run.stats import wilson_interval
from mjgolf.scene.build import ball_start
from mjgolf.trial.record import TrialRecord


@dataclass(frozen=True)
class Read:
    """One trial, planned on the green read with each error: holed with a perfect strike and with its own."""

    index: int
    success: bool  # the trial's own verdict
    green_factor: float  # the world's rolling resistance over the model's
    perfect: tuple[bool, ...]
    own: tuple[bool, ...]


def _one(job: tuple[Config, Config, TrialRecord, tuple[float, ...]]) -> Read:
    cfg, world_nominal, rec, errors = job
    factor = rec.perturbation.rolling_friction / world_nominal.terrain.rolling_friction
    v_plan = np.asarray(rec.v0, float)
    v_own = np.asarray(rec.swing.v_launch, float) if rec.swing is not None else v_plan  # oracle: no strike
    perfect, own = [], []
    for e in errors:
        read = override(cfg, {"terrain.rolling_friction": cfg.terrain.rolling_friction * factor * (1.0 + e)})
        v = np.asarray(planner_for(read).solve(ball_start(cfg), np.asarray(rec.hole, float)).v0, float)
        perfect.append(replay(world_nominal, rec, v)[0])
        own.append(replay(world_nominal, rec, v + (v_own - v_plan) * np.linalg.norm(v) / np.linalg.norm(v_plan))[0])
    return Read(rec.index, bool(rec.success), float(factor), tuple(perfect), tuple(own))


def study(run: Run, method: str, out: Path, errors: Sequence[float], jobs: int = 1) -> list[Read]:
    """Every trial of `method` in `run` with each read error (those already in ``out/replays.jsonl`` read
    back)."""
    cfg, world_nominal = planner_config(run)
    what = {"run": str(run[0]), "method": method, "errors": [float(e) for e in errors]}
    recs = [r for r in run[2] if r.method == method and r.perturbation is not None]
    todo = [(r.index, (cfg, world_nominal, r, tuple(float(e) for e in errors))) for r in recs]

    def decode(d: dict) -> Read:
        return Read(d["index"], d["success"], d["green_factor"], tuple(d["perfect"]), tuple(d["own"]))

    done = resumable(out, what, _one, todo, decode, jobs, f"{method} holes")
    return [done[k] for k in sorted(done)]


def _holed(rows: list[Read], pick) -> str:
    k, n = sum(pick(r) for r in rows), len(rows)
    if not n:
        return "-"
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} [{100 * lo:.1f}, {100 * hi:.1f}]"


def table(rows: list[Read], errors: Sequence[float]) -> str:
    """Holed per read error, struck perfectly and with the trial's own strike, overall and by the green."""
    near = [r for r in rows if abs(r.green_factor - 1.0) <= NEAR]
    slow = [r for r in rows if r.green_factor >= 1.0 + SLOW]
    lines = [
        f"| green read error | strike | holed [Wilson 95 %] | greens within {100 * NEAR:.0f} % "
        f"| greens {100 * SLOW:.0f} % or more slower |",
        "|---|---|---|---|---|",
    ]
    for j, e in enumerate(errors):
        for name, attr in (("perfect", "perfect"), ("the trial's own", "own")):

            def pick(r: Read, a: str = attr, i: int = j) -> bool:
                return getattr(r, a)[i]

            lines.append(
                f"| {100 * e:+.1f} % | {name} | {_holed(rows, pick)} | {_holed(near, pick)} | {_holed(slow, pick)} |"
            )
    lines.append("")
    lines.append(f"The trials themselves, on the model's green, holed {_holed(rows, lambda r: r.success)}.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="an mjgolf.eval run folder of the golf game played in a world apart")
    ap.add_argument("--method", default="best", help="whose holes, worlds and strikes to replay (default: best)")
    ap.add_argument("--errors", default="0", help="relative errors of the green's read speed, comma-separated")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("runs/golf-read"))
    args = ap.parse_args(argv)
    errs = option_floats("green_read", "--errors", args.errors, -0.5, 0.5, "fractions")
    if errs is None:
        return 2

    def call(run: Run) -> list[Read]:
        return study(run, args.method, args.out, errs, args.jobs)

    title = f"`{args.method}`'s holes planned on the green read: `{args.run}`"
    return report("green_read", args.run, args.method, args.out, call, title, lambda rows: table(rows, errs))


if __name__ == "__main__":
    raise SystemExit(main())
