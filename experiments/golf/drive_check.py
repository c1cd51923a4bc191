"""How well a stroke's plan foretells its demand on the drives: planned peaks against the played ones.

A planner that checks a shot's stroke against the drives before choosing it (``play.drive_margin``,
`mjgolf.robot.plancheck`) reads the plan in the model's world. The trial plays it through servos in a world apart
(their noise, gains and the ball's impact), which add to it. For each robot trial of the run folders this rebuilds
the stroke of the trial's own command from home (`Stroke.plan`, as the trial did) and compares its planned peaks
with the monitor's record:

* joint speed over the datasheet's, planned and played;
* the applied torque over the torque-speed curve: the plan's feed-forward plus the gravity compensation, and the
  torque the actuators applied;
* the base's acceleration.

``drive_check.md`` gives, per run folder and method, the largest planned ratio, the played-minus-planned gap of
the applied torque (median, 95th percentile and largest) and the trials a margin would have refused. The lines go
to ``replays.jsonl`` as they come, so an interrupted study resumes.

    python -m experiments.golf.drive_check runs/golf-curve/level-realistic --out docs/results/golf-drives
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from experiments.golf.green_speed import Run, read_runs, runs_parser, write_report
from experiments.golf.speed_bias import StudyFolderError, planner_config, resumable
from mjgolf.config import Config
from mjgolf.errors import MjgolfError
from mjgolf.robot.plancheck import planned_peak
from mjgolf.robot.stroke import stroke_for
from mjgolf.trial.record import TrialRecord

MARGINS = (0.85, 0.95, 1.00)  # the margins whose refusals the report counts


@dataclass(frozen=True)
class Peaks:
    """One trial's stroke: its planned peaks and the monitor's."""

    key: str  # "method/index"
    success: bool
    planned: tuple[float, float, float]  # speed, applied torque over the curve, base acceleration
    played: tuple[float, float, float]


def _one(job: tuple[Config, TrialRecord]) -> Peaks:
    cfg, rec = job
    st, s = stroke_for(cfg), rec.swing
    q_home = st.model.key("home").qpos[st.limits.qpos_adr]  # where a trial's stroke starts
    pk = planned_peak(st, st.plan(np.asarray(s.command, float), q_start=q_home))
    played = (s.peak_joint_speed_ratio, s.peak_applied_torque_ratio or 0.0, s.peak_base_accel_ratio or 0.0)
    return Peaks(f"{rec.method}/{rec.index}", bool(rec.success), (pk.speed, pk.applied, pk.base_accel), played)


def study(run: Run, out: Path, jobs: int = 1) -> list[Peaks]:
    """Every robot trial of `run` (those already in ``out/replays.jsonl`` read back)."""
    cfg, _ = planner_config(run)
    recs = [r for r in run[2] if r.swing is not None and np.all(np.isfinite(r.swing.command))]
    todo = [(f"{r.method}/{r.index}", (cfg, r)) for r in recs]

    def decode(d: dict) -> Peaks:
        return Peaks(d["key"], d["success"], tuple(d["planned"]), tuple(d["played"]))

    done = resumable(out, {"run": str(run[0])}, _one, todo, decode, jobs, f"{run[0].name} strokes", lambda p: p.key)
    return [done[k] for k in sorted(done)]


def table(name: str, rows: list[Peaks]) -> list[str]:
    """One line per method of `rows`."""
    lines = []
    for method in sorted({r.key.split("/")[0] for r in rows}):
        mine = [r for r in rows if r.key.startswith(method + "/")]
        planned = np.array([max(r.planned) for r in mine])
        gap = np.array([r.played[1] - r.planned[1] for r in mine])
        refused = " / ".join(str(int(np.sum(planned > m))) for m in MARGINS)
        lines.append(
            f"| `{name}` | `{method}` | {len(mine)} | {planned.max():.3f} | {max(max(r.played) for r in mine):.3f} "
            f"| {np.median(gap):+.3f} / {np.percentile(gap, 95):+.3f} / {gap.max():+.3f} | {refused} |"
        )
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = runs_parser(__doc__, "mjgolf.eval run folders of the golf game", "runs/golf-drives")
    ap.add_argument("--jobs", type=int, default=1)
    args = ap.parse_args(argv)
    runs = read_runs(args.runs, "drive_check")
    if runs is None:
        return 2
    head = [
        "| run | method | trials | planned peak, largest | played peak, largest "
        "| applied torque, played - planned: median / 95th pct / largest "
        f"| refused at a margin of {' / '.join(f'{m:g}' for m in MARGINS)} |",
        "|---|---|---|---|---|---|---|",
    ]
    for run in runs:
        if not any(r.swing is not None for r in run[2]):
            print(f"drive_check: error: {run[0]} has no robot trial", file=sys.stderr)
            return 2
    try:
        for run in runs:
            sub = args.out / run[0].name
            sub.mkdir(parents=True, exist_ok=True)
            head += table(run[0].name, study(run, sub, args.jobs))
    except StudyFolderError as exc:
        print(f"drive_check: error: {exc}", file=sys.stderr)
        return 2
    except MjgolfError as exc:
        print(f"drive_check: error: {exc}", file=sys.stderr)
        return 1
    text = "# Planned against played peaks of the stroke\n\n" + "\n".join(head) + "\n"
    write_report(args.out, "drive_check.md", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
