"""The ceiling of a green-blind shot, by its launch elevation: planned on the model's green, struck perfectly.

`best` plans on the model's green and cannot read the trial's (`experiments.golf.green_speed`). A chip that lands
short and rolls 5.5 m needs a launch speed that moves with the green's speed, so even a perfect strike of its plan
misses where the green is much slower or faster than the model's (``oracle`` with ``play.oracle_world=false``).
A higher shot carries further and rolls less, so it should feel the green less. This asks how much, whatever the
arm can reach: for each trial of one method in a run folder and each elevation, the roll-in planner solves the
launch at that elevation alone on the model's green (as the run's own planner does, `RollInPlanner.solve`), and
the ball alone is launched at it in the trial's world, rebuilt from the record's perturbation
(`experiments.golf.speed_bias.replay`).

Each replay line in ``replays.jsonl`` of the output folder holds, per elevation, whether it holed, the launch speed
and the carry (the first landing's distance from the tee); an interrupted study resumes. ``shot_ceiling.md``
holds the table: holed (Wilson 95 %), on greens within 5 % of the model's and on greens 10 % or more slower, with
the median launch speed, carry and roll. The spin of a gripping face is not modelled: the launches have none.

    python -m experiments.golf.shot_ceiling runs/golf-curve/level-realistic --elevations 30,40,48,56 \\
        --out docs/results/golf-ceiling
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments.golf.green_speed import Run
from experiments.golf.speed_bias import StudyFolderError, option_floats, planner_config, replay, report, resumable
from mjgolf.aim.planner import planner_for
from mjgolf.config import Config
from mjgolf.run.stats import wilson_interval
from mjgolf.scene.build import ball_start
from mjgolf.trial.record import TrialRecord

ELEVATIONS = (30.0, 40.0, 48.0, 56.0)  # deg: a bump and run, the preset's chip, a pitch, the wedge's full loft
NEAR, SLOW = 0.05, 0.10  # the green-speed groups of the table: within 5 % of the model's, 10 % or more slower


@dataclass(frozen=True)
class Ceiling:
    """One trial's perfect strikes, one per elevation."""

    index: int
    green_factor: float  # the world's rolling resistance over the model's (> 1: a slower green)
    holed: tuple[bool, ...]
    speed: tuple[float, ...]  # m/s, the launch
    carry: tuple[float, ...]  # m, the first landing's horizontal distance from the tee
    distance: float  # m, from the tee to the hole


def at_elevation(cfg: Config, elevation: float) -> Config:
    """`cfg` whose roll-in launches at `elevation` degrees only."""
    play = dataclasses.replace(cfg.play, roll_elevation=float(elevation), roll_retries=())
    return dataclasses.replace(cfg, play=play)


def _one(job: tuple[Config, Config, TrialRecord, tuple[float, ...]]) -> Ceiling:
    cfg, world_nominal, rec, elevations = job
    p_ball, p_hole = ball_start(cfg), np.asarray(rec.hole, float)
    holed, speed, carry = [], [], []
    for el in elevations:
        sol = planner_for(at_elevation(cfg, el)).solve(p_ball, p_hole)
        holed.append(replay(world_nominal, rec, np.asarray(sol.v0, float))[0])
        speed.append(float(np.linalg.norm(sol.v0)))
        carry.append(float(np.linalg.norm(np.asarray(sol.landing_pos)[:2] - p_ball[:2])))
    factor = rec.perturbation.rolling_friction / world_nominal.terrain.rolling_friction
    dist = float(np.linalg.norm(p_hole[:2] - p_ball[:2]))
    return Ceiling(rec.index, float(factor), tuple(holed), tuple(speed), tuple(carry), dist)


def study(run: Run, method: str, out: Path, elevations: Sequence[float] = ELEVATIONS, jobs: int = 1) -> list[Ceiling]:
    """Every trial of `method` in `run` at each of `elevations` (those already in ``out/replays.jsonl`` read back)."""
    cfg, world_nominal = planner_config(run)
    if cfg.play.shot != "roll":
        raise StudyFolderError(f"{run[0]} plays the {cfg.play.shot!r} shot; this study needs the roll-in ('roll')")
    what = {"run": str(run[0]), "method": method, "elevations": [float(e) for e in elevations]}
    recs = [r for r in run[2] if r.method == method and r.perturbation is not None]
    todo = [(r.index, (cfg, world_nominal, r, tuple(float(e) for e in elevations))) for r in recs]

    def decode(d: dict) -> Ceiling:
        return Ceiling(
            d["index"], d["green_factor"], tuple(d["holed"]), tuple(d["speed"]), tuple(d["carry"]), d["distance"]
        )

    done = resumable(out, what, _one, todo, decode, jobs, f"{method} holes")
    return [done[k] for k in sorted(done)]


def _count(rows: list[Ceiling], j: int) -> str:
    k, n = sum(r.holed[j] for r in rows), len(rows)
    return f"{k}/{n}" if n else "-"


def table(rows: list[Ceiling], elevations: Sequence[float]) -> str:
    """Holed per elevation (Wilson 95 %), by the green's speed, with the shot's median speed, carry and roll."""
    n = len(rows)
    near = [r for r in rows if abs(r.green_factor - 1.0) <= NEAR]
    slow = [r for r in rows if r.green_factor >= 1.0 + SLOW]
    lines = [
        "| elevation | launch speed, median | carry, median | roll, median | holed [Wilson 95 %] "
        f"| greens within {100 * NEAR:.0f} % | greens {100 * SLOW:.0f} % or more slower |",
        "|---|---|---|---|---|---|---|",
    ]
    for j, el in enumerate(elevations):
        k = sum(r.holed[j] for r in rows)
        lo, hi = wilson_interval(k, n)
        speed = float(np.median([r.speed[j] for r in rows]))
        carry = float(np.median([r.carry[j] for r in rows]))
        roll = float(np.median([r.distance - r.carry[j] for r in rows]))
        lines.append(
            f"| {el:g} deg | {speed:.2f} m/s | {carry:.2f} m | {roll:.2f} m | {k}/{n} [{100 * lo:.1f}, {100 * hi:.1f}] "
            f"| {_count(near, j)} | {_count(slow, j)} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="an mjgolf.eval run folder of the golf game played in a world apart")
    ap.add_argument("--method", default="best", help="whose holes and worlds to replay (default: best)")
    ap.add_argument("--elevations", default=",".join(f"{e:g}" for e in ELEVATIONS), help="deg, comma-separated")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("runs/golf-ceiling"))
    args = ap.parse_args(argv)
    els = option_floats("shot_ceiling", "--elevations", args.elevations, 0.0, 90.0, "degrees")
    if els is None:
        return 2

    def call(run: Run) -> list[Ceiling]:
        return study(run, args.method, args.out, els, args.jobs)

    title = f"A perfect strike of a green-blind plan, by elevation: `{args.run}` ({args.method}'s holes)"
    return report("shot_ceiling", args.run, args.method, args.out, call, title, lambda rows: table(rows, els))


if __name__ == "__main__":
    raise SystemExit(main())
