"""A gripping face against the frictionless one: the same holes and worlds, paired by hole.

The golf preset's face is frictionless, so its chip does not spin. A run with ``--set physics.face_friction=0.4
--set physics.impratio=10 --set physics.rolling_law=travel`` (and the chip launched lower, ``play.roll_elevation=32
play.roll_retries=36,30``) strikes with backspin, and its swing model and planner know it (docs/golf.md, "Spin").
This compares such runs with a base run on the holes they share, per method:

* holed, with the Wilson 95 % interval, and the failure classes;
* the launch error |v_launch - v0| (median) and the launch's elevation (median);
* where the ball first lands (median distance from the tee) and how far the misses stop from the hole along the line;
* the holes lost and gained against the base.

    python -m experiments.golf.spin_face runs/golf-curve/level-realistic runs/spin-s2 --out docs/results/golf-spin
"""

from __future__ import annotations

import math
import sys

import numpy as np

from experiments.golf.green_speed import Run, read_runs, runs_parser, write_report
from experiments.golf.tracker_noise import paired_table

METHODS = ("best", "best+practice")


def shared(runs: list[Run], method: str) -> list[Run]:
    """Each run with only the `method` trials of the holes every run has."""
    common = set.intersection(*({r.index for r in recs if r.method == method} for _, _, recs in runs))
    return [(f, cfg, [r for r in recs if r.method == method and r.index in common]) for f, cfg, recs in runs]


def extra(run: Run) -> dict[str, float]:
    """The face's friction and the chip's shape: elevation, landing, and the misses' stop along the line."""
    _, cfg, recs = run
    el = [math.degrees(math.asin(v[2] / np.linalg.norm(v))) for v in (r.swing.v_launch for r in recs if r.swing)]
    land = [math.hypot(*r.judge.landing[:2]) for r in recs if r.judge is not None and r.judge.landing is not None]
    miss = [abs(r.judge.along_track) for r in recs if not r.success and r.judge is not None]
    return {
        "face_friction": float(cfg.get("physics", {}).get("face_friction", 0.0)),
        "elevation": float(np.median(el)) if el else math.nan,
        "landing": float(np.median(land)) if land else math.nan,
        "miss_along": float(np.median(miss)) if miss else math.nan,
    }


def table(runs: list[Run], method: str) -> str:
    runs = shared(runs, method)

    def cells(run: Run, d: dict[str, object]) -> list[str]:
        e = extra(run)
        return [
            f"{e['face_friction']:g}",
            f"`{run[0].name}`",
            str(d["holed"]),
            str(d["failures"]),
            f"{1e3 * d['launch_err_median']:.0f} mm/s",
            f"{e['elevation']:.1f} deg",
            f"{e['landing']:.2f} m",
            f"{e['miss_along']:.2f} m",
            f"{d['lost']} / {d['gained']}",
        ]

    head = ["face friction", "folder", "holed [Wilson 95 %]", "failures", "launch error, median", "launch elevation"]
    head += ["first landing from the tee", "misses' stop along the line, median", "lost / gained"]
    title = f"`{method}` on the {len(runs[0][2])} holes every folder has, paired with `{runs[0][0].name}`"
    return paired_table(title, head, runs, method, cells)


def main(argv: list[str] | None = None) -> int:
    args = runs_parser(
        __doc__, "mjgolf.eval run folders; the first is the pairing's base", "runs/golf-spin"
    ).parse_args(argv)
    runs = read_runs(args.runs, "spin_face")
    if runs is None:
        return 2
    methods = [m for m in METHODS if all(any(r.method == m for r in recs) for _, _, recs in runs)]
    if not methods:
        print(f"spin_face: error: the folders share no trials of {', '.join(METHODS)}", file=sys.stderr)
        return 2
    text = "# A gripping face against the frictionless one\n\n" + "\n\n".join(table(runs, m) for m in methods) + "\n"
    write_report(args.out, "spin_face.md", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
