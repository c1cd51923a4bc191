"""Play trials of a run folder again, as the run played them or with config changes, against their records.

For each ``--index`` and method, the trial is rebuilt from the folder's ``config.json`` and ``holes.csv`` (its
preset, ``--set`` and ``--world-set``, mismatch level, seed and hole: its world, its seeds and its hole are the
run's) and played with this checkout. Extra ``--set`` changes go to the planner's config as in ``mjgolf.eval``.
Each line gives the verdict then and now, and whether the new record equals the stored one apart from its timings,
solve times and provenance (the check that a change of code left a trial as it was).

    python -m experiments.golf.replay_trial runs/golf-curve/level-realistic --method best --index 0 3
    python -m experiments.golf.replay_trial .devruns/spin-s2 --method best+practice --index 19 \\
        --set play.drive_margin=0.95
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from experiments.golf.green_speed import read_runs
from mjgolf.config import get_preset, parse_overrides
from mjgolf.errors import ConfigError, MjgolfError
from mjgolf.trial.play import run
from mjgolf.trial.record import TrialRecord, trial_seed
from mjgolf.world import perturbation as world

VOLATILE = ("timings", "provenance", "solve_time", "wall_time")  # keys that differ between two equal plays


def stable(obj: Any) -> Any:
    """A record's JSON without the keys that differ between two plays of the same trial (`VOLATILE`)."""
    if isinstance(obj, dict):
        return {k: stable(v) for k, v in obj.items() if k not in VOLATILE}
    if isinstance(obj, list):
        return [stable(v) for v in obj]
    return obj


def replay(folder: Path, meta: dict, rec: TrialRecord, extra: list[str]) -> TrialRecord:
    """Play `rec`'s trial again, with the run's config and `extra` overrides."""
    cfg = get_preset(meta.get("preset", "paper"), parse_overrides([*meta.get("set", []), *extra]))
    mismatch, world_set = meta.get("mismatch"), list(meta.get("world_set", []))
    world_cfg = world.world_config(cfg, world_set) if world_set or mismatch is not None else None
    seed = int(meta["seed"])
    p = None if world_cfg is None else world.trial_perturbation(mismatch or "none", seed, rec.index, world_cfg)
    hole = (float(rec.hole[0]), float(rec.hole[1]))
    return run(rec.method, hole, cfg, rec.index, trial_seed(seed, rec.index), world_cfg=world_cfg, perturbation=p)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="an mjgolf.eval run folder")
    ap.add_argument("--method", default="best")
    ap.add_argument("--index", type=int, nargs="+", required=True, help="the trials' indices")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="an extra config override")
    ap.add_argument("--out", type=Path, help="also write the new records here, one JSON line each")
    args = ap.parse_args(argv)
    runs = read_runs([args.run], "replay_trial")
    if runs is None:
        return 2
    folder, _, recs = runs[0]
    meta = json.loads((folder / "config.json").read_text())["run"]
    by_key = {(r.method, r.index): r for r in recs}
    missing = [i for i in args.index if (args.method, i) not in by_key]
    if missing:
        print(f"replay_trial: error: {folder} has no {args.method!r} record of index {missing[0]}", file=sys.stderr)
        return 2
    try:
        parse_overrides(args.set)
        for i in args.index:
            old = by_key[(args.method, i)]
            new = replay(folder, meta, old, args.set)
            same = stable(new.to_json()) == stable(old.to_json())
            if args.out is not None:
                with args.out.open("a") as f:
                    f.write(json.dumps(new.to_json()) + "\n")
            both = old.final_pos is not None and new.final_pos is not None
            moved = float(np.linalg.norm(np.subtract(new.final_pos, old.final_pos))) if both else float("nan")
            print(
                f"{args.method} {i}: {old.failure_class} -> {new.failure_class}, final position moved {moved:.4f} m, "
                f"record {'identical' if same else 'changed'} apart from timings"
            )
    except ConfigError as exc:
        print(f"replay_trial: error: {exc}", file=sys.stderr)
        return 2
    except MjgolfError as exc:
        print(f"replay_trial: error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
