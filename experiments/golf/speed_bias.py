"""Would a firmer or a softer strike hole more? Each trial's launch, scaled in speed, replayed in its own world.

`best` cannot read the green, and the green's speed is most of its miss (`experiments.golf.green_speed`). A golfer
who does not know the green is told "never up, never in": hit a little firmer, since a ball that runs past still
has a chance and one that stops short has none. This asks how much that is worth here. For each trial of one
method in a run folder, the ball alone is launched in the trial's world (its green, ball, air and tee offset,
rebuilt from the record's perturbation) at (1 + b) times a launch, for each bias b:

* ``--launch strike``: the launch the robot actually gave the ball (`SwingInfo.v_launch`). It is replayed from the
  tee, while the real ball left the face a few millimetres on, so the replay at b = 0 agrees with the trial's own
  verdict only mostly; the table gives that agreement.
* ``--launch plan``: the launch the method planned (the record's ``v0``): a perfect strike of the plan.
* ``--launch strike-speed`` and ``strike-direction``: the plan with one part of the strike's error, its speed along
  the plan's direction or its direction at the plan's speed, which says which part misses.

Results are written line by line to ``replays.jsonl`` in the output folder, so an interrupted study resumes;
``speed_bias.md`` holds the table (holed per bias, Wilson 95 %).

    python -m experiments.golf.speed_bias runs/golf-curve/level-realistic --method best --launch strike \\
        --out docs/results/golf-bias
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Hashable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from tqdm import tqdm

from experiments.golf.green_speed import Run, read_runs
from mjgolf.config import Config, get_preset, parse_overrides
from mjgolf.errors import MjgolfError
from mjgolf.run.stats import wilson_interval
from mjgolf.scene.build import build_scene
from mjgolf.trial.judge import judge
from mjgolf.trial.record import TrialRecord
from mjgolf.world import perturbation as world
from mjgolf.world.apply import apply_config, apply_model, club_file, place_ball

BIASES = (-0.03, -0.015, 0.0, 0.015, 0.03, 0.045, 0.06)  # relative launch-speed changes replayed
LAUNCHES = ("strike", "plan", "strike-speed", "strike-direction")


class StudyFolderError(MjgolfError):
    """The output folder holds another study's replays."""


@dataclass(frozen=True)
class Replay:
    """One trial's replays: its verdict, its green-speed factor, and holed per bias."""

    index: int
    success: bool
    green_factor: float
    holed: tuple[bool, ...]


def planner_config(run: Run) -> tuple[Config, Config]:
    """The run's planner config and its nominal world (``--world-set`` applied), rebuilt from its config.json."""
    folder = run[0]
    meta = json.loads((folder / "config.json").read_text())["run"]
    cfg = get_preset(meta.get("preset", "paper"), parse_overrides(list(meta.get("set", []))))
    return cfg, world.world_config(cfg, list(meta.get("world_set", [])))


def launch_of(rec: TrialRecord, launch: str) -> np.ndarray:
    """The launch of `rec` to replay (`LAUNCHES`), world m/s: the strike's, the plan's, or the plan with one part of
    the strike's error: its speed along the plan's direction, or its direction at the plan's speed."""
    plan = np.asarray(rec.v0, float)
    if launch == "plan" or rec.swing is None:
        return plan
    strike = np.asarray(rec.swing.v_launch, float)
    if launch == "strike-speed":
        return plan * (np.linalg.norm(strike) / np.linalg.norm(plan))
    if launch == "strike-direction":
        return strike * (np.linalg.norm(plan) / np.linalg.norm(strike))
    return strike


def replay(world_nominal: Config, rec: TrialRecord, v: np.ndarray) -> tuple[bool, np.ndarray]:
    """Launch the ball alone at `v` in `rec`'s world, as a trial sets it up; (holed, final position)."""
    p = rec.perturbation
    w = apply_config(world_nominal, p)
    scene = build_scene(w, (float(rec.hole[0]), float(rec.hole[1])))
    apply_model(scene.model, p, club=club_file(w))
    data = mujoco.MjData(scene.model)
    scene.reset(data)
    data.ctrl[:] = scene.model.key("home").ctrl
    place_ball(scene.model, data, p)
    dof = int(scene.model.joint("ball").dofadr[0])
    data.qvel[dof : dof + 3] = v
    data.qvel[dof + 3 : dof + 6] = 0.0
    res = judge(scene.model, data, scene.hole_pos, w)
    return bool(res.success), np.asarray(res.final_pos, float)


def _one(job: tuple[Config, Config, TrialRecord, str, tuple[float, ...]]) -> Replay:
    cfg, world_nominal, rec, launch, biases = job
    v = launch_of(rec, launch)
    holed = tuple(replay(world_nominal, rec, (1.0 + b) * v)[0] for b in biases)
    factor = rec.perturbation.rolling_friction / world_nominal.terrain.rolling_friction
    return Replay(rec.index, bool(rec.success), float(factor), holed)


def resumable(
    out: Path,
    what: dict,
    fn: Callable[[Any], Any],
    todo: Sequence[tuple[int, Any]],
    decode: Callable[[dict], Any],
    jobs: int,
    desc: str,
    key: Callable[[Any], Hashable] = lambda rep: rep.index,
) -> dict[Hashable, Any]:
    """Run `fn` on each job of `todo` ((its key, job)) not yet in ``out/replays.jsonl``, `jobs` at a time,
    appending each result (a dataclass) as a line; every result by its `key` (default: its ``index``), those read
    back (`decode`) included. ``out/study.json`` holds `what`, so that another study's folder is refused."""
    path, head = out / "replays.jsonl", out / "study.json"
    if path.is_file() and (not head.is_file() or json.loads(head.read_text()) != what):
        raise StudyFolderError(f"{out} holds replays of another study (see {head}); give a new --out")
    head.write_text(json.dumps(what, indent=1) + "\n")
    done = {}
    if path.is_file():
        for line in path.read_text().splitlines():
            rep = decode(json.loads(line))
            done[key(rep)] = rep
    left = [job for i, job in todo if i not in done]
    with path.open("a") as f, ProcessPoolExecutor(max(1, jobs)) as pool:
        for rep in tqdm(pool.map(fn, left), total=len(left), desc=desc, disable=not left):
            f.write(json.dumps(rep.__dict__) + "\n")
            f.flush()
            done[key(rep)] = rep
    return done


def study(
    run: Run, method: str, launch: str, out: Path, biases: Sequence[float] = BIASES, jobs: int = 1
) -> list[Replay]:
    """Replay every trial of `method` in `run` (those already in ``out/replays.jsonl`` are read back)."""
    cfg, world_nominal = planner_config(run)
    what = {"run": str(run[0]), "method": method, "launch": launch, "biases": list(biases)}
    recs = [r for r in run[2] if r.method == method and r.perturbation is not None]
    todo = [(r.index, (cfg, world_nominal, r, launch, tuple(biases))) for r in recs]

    def decode(d: dict) -> Replay:
        return Replay(d["index"], d["success"], d["green_factor"], tuple(d["holed"]))

    done = resumable(out, what, _one, todo, decode, jobs, f"{method} replays")
    return [done[k] for k in sorted(done)]


def table(reps: list[Replay], biases: Sequence[float]) -> str:
    """Holed per bias (Wilson 95 %), the trials' own verdict, and the replay's agreement with it at b = 0."""
    n = len(reps)
    own = sum(r.success for r in reps)
    lines = ["| launch speed x | holed [Wilson 95 %] |", "|---|---|"]
    for j, b in enumerate(biases):
        k = sum(r.holed[j] for r in reps)
        lo, hi = wilson_interval(k, n)
        lines.append(f"| {1 + b:.3f} | {k}/{n} [{100 * lo:.1f}, {100 * hi:.1f}] |")
    lines.append("")
    lines.append(f"The trials themselves holed {own}/{n}.")
    if 0.0 in biases:
        j = list(biases).index(0.0)
        agree = sum(r.holed[j] == r.success for r in reps)
        lines.append(f"The replay at x = 1 agrees with the trial's verdict in {agree}/{n}.")
    return "\n".join(lines)


def run_study(prog: str, folder: Path, method: str, out: Path, call: Callable[[Run], list[Any]]) -> list[Any] | int:
    """A replay study's front end: read the run at `folder`, check it has `method` trials played in a world apart,
    and `call` the study on it; its rows, or the exit status after one line on stderr (2: the input, 1: the
    environment)."""
    runs = read_runs([folder], prog)
    if runs is None:
        return 2
    if not any(r.method == method and r.perturbation is not None for r in runs[0][2]):
        print(f"{prog}: error: {folder} has no {method!r} trial played in a world apart", file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    try:
        return call(runs[0])
    except StudyFolderError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except MjgolfError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 1


def floats_within(text: str, lo: float, hi: float) -> tuple[float, ...] | None:
    """The comma-separated numbers of `text`, each in (lo, hi); None if any is not (the caller names the option)."""
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        return None
    return values if values and all(lo < x < hi for x in values) else None


def option_floats(prog: str, option: str, text: str, lo: float, hi: float, what: str) -> tuple[float, ...] | None:
    """`floats_within` of an option's `text`; None after one line on stderr naming the option and the range."""
    values = floats_within(text, lo, hi)
    if values is None:
        print(f"{prog}: error: {option} must be {what} in ({lo:g}, {hi:g}), got {text!r}", file=sys.stderr)
    return values


def report(
    prog: str, folder: Path, method: str, out: Path, call: Callable[[Run], list[Any]], title: str, render: Callable
) -> int:
    """`run_study`, then ``out/<prog>.md``: `title`, a blank line and `render` of the rows (also printed); the exit
    status."""
    rows = run_study(prog, folder, method, out, call)
    if isinstance(rows, int):
        return rows
    text = f"# {title}\n\n{render(rows)}\n"
    (out / f"{prog}.md").write_text(text)
    print(text)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="an mjgolf.eval run folder played in a world apart (--mismatch)")
    ap.add_argument("--method", default="best")
    ap.add_argument("--launch", default="strike", help=f"which launch to replay: {', '.join(LAUNCHES)}")
    ap.add_argument("--biases", default=",".join(f"{b:g}" for b in BIASES), help="relative speed changes")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("runs/golf-bias"))
    args = ap.parse_args(argv)
    if args.launch not in LAUNCHES:
        print(f"speed_bias: error: --launch must be one of {', '.join(LAUNCHES)}, got {args.launch!r}", file=sys.stderr)
        return 2
    biases = option_floats("speed_bias", "--biases", args.biases, -0.5, 0.5, "fractions")
    if biases is None:
        return 2

    def call(run: Run) -> list[Replay]:
        return study(run, args.method, args.launch, args.out, biases, args.jobs)

    title = f"`{args.method}`'s {args.launch} launch, scaled, replayed in its world: `{args.run}`"
    return report("speed_bias", args.run, args.method, args.out, call, title, lambda reps: table(reps, biases))


if __name__ == "__main__":
    raise SystemExit(main())
