"""The run folder of `mjgolf.eval`: the resolved `RunPlan`, the checks that a stored run may be resumed
with the requested options, reading its finished records, and atomic writes of its files."""

from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mjgolf import world
from mjgolf.config import Config
from mjgolf.errors import RecordError, RunFolderError
from mjgolf.holes import read_holes_csv
from mjgolf.record import TrialRecord

__all__ = ["RunPlan", "check_resumable", "read_results", "write_atomic"]


@dataclass(frozen=True)
class RunPlan:
    """Everything a run needs, resolved and validated."""

    out: Path
    cfg: Config
    methods: tuple[str, ...]
    holes: np.ndarray  # (n, 2) world-frame metres
    seed: int
    resume: bool
    jobs: int
    run_args: dict[str, Any]  # what config.json records besides the config
    video: int = 0  # videos of the trials with index < video (not part of the run's identity)
    world_cfg: Config | None = None  # the trials' world (--world-set); None: no world apart from cfg
    mismatch: str | None = None  # --mismatch level; None: not given

    def perturbation(self, index: int) -> world.Perturbation | None:
        """The perturbation trial `index` plays under, or None without --world-set / --mismatch."""
        if self.world_cfg is None:
            return None
        return world.trial_perturbation(self.mismatch or "none", self.seed, index, self.world_cfg)

    @property
    def keys(self) -> list[tuple[str, int]]:
        return [(m, i) for m in self.methods for i in range(len(self.holes))]


def check_resumable(plan: RunPlan, stored: dict[str, Any], extend: bool = False) -> None:
    """Refuse (`RunFolderError`, one line) a resume whose options differ from the stored run's.

    With `extend`, the requested holes may be more than the stored ones if the stored run drew seeded
    holes (no holes file) and they are the first rows of the requested ones.
    """
    out = plan.out
    diffs = []
    want = json.loads(plan.cfg.to_json())
    have = stored["config"]
    if want != have:
        have = have if isinstance(have, dict) else {}
        keys = sorted(
            f"{g}.{k}"
            for g in want
            if isinstance(want[g], dict)
            for k in want[g]
            if not isinstance(have.get(g), dict) or have[g].get(k) != want[g][k]
        )
        keys += [g for g in want if not isinstance(want[g], dict) and have.get(g) != want[g]]
        diffs.append(f"config ({', '.join(keys) or 'structure'})")
    run_meta = stored["run"]
    stored_methods = list(run_meta.get("methods", []))
    if sorted(plan.methods) != sorted(stored_methods):
        diffs.append(f"methods (stored {','.join(stored_methods)}, requested {','.join(plan.methods)})")
    for key, label in (("world_set", "--world-set"), ("mismatch", "--mismatch")):
        default: Any = [] if key == "world_set" else None
        if plan.run_args[key] != run_meta.get(key, default):
            diffs.append(f"{label} (stored {run_meta.get(key, default)!r}, requested {plan.run_args[key]!r})")
    if plan.seed != run_meta.get("seed"):
        diffs.append(f"seed (stored {run_meta.get('seed')}, requested {plan.seed})")
    if not (out / "holes.csv").is_file():
        raise RunFolderError(f"cannot resume {out}: {out / 'holes.csv'} is missing")
    stored_holes = read_holes_csv(out / "holes.csv", plan.cfg) if not diffs else None
    if stored_holes is not None and not (
        stored_holes.shape == plan.holes.shape and np.array_equal(stored_holes, plan.holes)
    ):
        n_old, n_new = len(stored_holes), len(plan.holes)
        grows = n_new > n_old and np.array_equal(stored_holes, plan.holes[:n_old])
        seeded = run_meta.get("holes_file") is None and plan.run_args.get("holes_file") is None
        if not (extend and grows and seeded):
            hint = "; --extend adds holes to a seeded run" if grows and seeded and not extend else ""
            diffs.append(f"holes (stored {n_old} in holes.csv, requested {n_new} that differ{hint})")
    if diffs:
        raise RunFolderError(
            f"cannot resume {out}: the requested run differs from the stored one in "
            f"{'; '.join(diffs)}; drop those options or use a new --out"
        )


def read_results(plan: RunPlan) -> dict[tuple[str, int], TrialRecord]:
    """Finished records of the folder, keyed by (method, index), each checked by `TrialRecord.from_json`.

    A torn last line (an interrupted write) and duplicates are dropped and the file is rewritten
    without them; any other invalid line is refused with its number."""
    path = plan.out / "results.jsonl"
    if not path.exists():
        return {}
    text = path.read_text()
    lines = text.splitlines()
    wanted = set(plan.keys)
    done: dict[tuple[str, int], TrialRecord] = {}
    keep: list[str] = []
    dropped = 0
    for lineno, line in enumerate(lines, 1):
        try:
            rec = TrialRecord.from_json(json.loads(line))
        except json.JSONDecodeError:
            if lineno == len(lines) and not text.endswith("\n"):  # torn by an interrupt
                dropped += 1
                continue
            raise RunFolderError(f"cannot resume {plan.out}: results.jsonl line {lineno} is not JSON") from None
        except RecordError as exc:
            raise RunFolderError(
                f"cannot resume {plan.out}: results.jsonl line {lineno} is not a trial record: {exc}"
            ) from None
        if rec.key not in wanted:
            raise RunFolderError(
                f"cannot resume {plan.out}: results.jsonl line {lineno} is trial {rec.key}, "
                "which this run does not contain"
            )
        if not np.allclose(rec.hole[:2], plan.holes[rec.index], rtol=0, atol=1e-12):
            raise RunFolderError(
                f"cannot resume {plan.out}: results.jsonl line {lineno} has hole "
                f"{list(rec.hole[:2])}, holes.csv has {plan.holes[rec.index].tolist()} "
                f"for index {rec.index}"
            )
        if rec.key in done:
            dropped += 1
            continue
        done[rec.key] = rec
        keep.append(line)
    if dropped or (text and not text.endswith("\n")):
        if dropped:
            print(f"mjgolf.eval: note: dropped {dropped} torn or duplicate line(s) of {path}", file=sys.stderr)
        write_atomic(path, "".join(line + "\n" for line in keep))
    return done


def write_atomic(path: Path, text: str) -> None:
    """Write `text` to `path` through a temporary file that is removed if the write fails."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
