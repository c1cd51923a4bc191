"""How far the robot's strike misses its plan: the launch's speed, elevation and azimuth against the plan's, per method.

Each swing record holds the launch the method planned (``v0``) and the one the ball left the face with
(``swing.v_launch``). Over the trials of one or more run folders this gives, per run and method, the mean and the
standard deviation of the relative speed error and of the elevation and azimuth errors (degrees), and the trials
holed. On the same holes and worlds, two methods' rows say what a change of the stroke did to its scatter (for
example ``swing+read`` against ``swing+read+rehearse``, whose rehearsal reads the drives' gains).

    python -m experiments.golf.strike_scatter runs/golf-read-s0 runs/golf-best-s0 --out docs/results/golf-scatter
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from experiments.golf.green_speed import Run, read_runs, runs_parser, write_report
from mjgolf.trial.record import TrialRecord

__all__ = ["Scatter", "launch_error", "scatter", "table"]


def launch_error(rec: TrialRecord) -> tuple[float, float, float] | None:
    """(speed / planned speed - 1, elevation error deg, azimuth error deg) of a swing record; None without a
    launch (no swing, or the ball never left the face)."""
    if rec.swing is None or rec.v0 is None:
        return None
    plan, got = np.asarray(rec.v0, float), np.asarray(rec.swing.v_launch, float)
    if not np.all(np.isfinite(got)):
        return None
    sp, sg = float(np.linalg.norm(plan)), float(np.linalg.norm(got))
    elevation = math.degrees(math.asin(got[2] / sg) - math.asin(plan[2] / sp))
    azimuth = math.degrees(math.atan2(got[1], got[0]) - math.atan2(plan[1], plan[0]))
    return sg / sp - 1.0, elevation, azimuth


@dataclass(frozen=True)
class Scatter:
    """One run's and method's strike errors: means and standard deviations of (speed, elevation, azimuth)."""

    run: str
    method: str
    n: int
    holed: int
    mean: tuple[float, float, float]
    sd: tuple[float, float, float]


def scatter(runs: Sequence[Run]) -> list[Scatter]:
    """A `Scatter` per run and swing method (the trials with a launch)."""
    rows = []
    for folder, _, recs in runs:
        for method in sorted({r.method for r in recs}):
            pairs = [(e, r.success) for r in recs if r.method == method and (e := launch_error(r)) is not None]
            if not pairs:
                continue
            err = np.array([e for e, _ in pairs])
            mean, sd = err.mean(axis=0), err.std(axis=0, ddof=1) if len(err) > 1 else np.zeros(3)
            rows.append(
                Scatter(folder.name, method, len(err), sum(s for _, s in pairs), tuple(mean), tuple(sd))  # type: ignore[arg-type]
            )
    return rows


def table(rows: Sequence[Scatter]) -> str:
    lines = [
        "| run | method | trials | holed | speed error, mean / sd | elevation (deg), mean / sd "
        "| azimuth (deg), mean / sd |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r.run} | {r.method} | {r.n} | {r.holed} | {100 * r.mean[0]:+.2f} % / {100 * r.sd[0]:.2f} % "
            f"| {r.mean[1]:+.3f} / {r.sd[1]:.3f} | {r.mean[2]:+.3f} / {r.sd[2]:.3f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = runs_parser(__doc__, "mjgolf.eval run folders with swing methods", "runs/golf-scatter")
    args = ap.parse_args(argv)
    runs = read_runs(args.runs, "strike_scatter")
    if runs is None:
        return 2
    rows = scatter(runs)
    if not rows:
        print("strike_scatter: error: no swing trial with a launch in the runs given", file=sys.stderr)
        return 2
    write_report(args.out, "strike_scatter.md", "# The strike against its plan\n\n" + table(rows) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
