"""Practice against the tracker's noise: does ``best+practice`` still read the green and the strike when the ball
tracker is a real one?

The golf preset's tracker has 1 mm of white noise per axis and frame (``play.tracker_sigma``), which is optimistic
for a camera that follows a ball 8 m across a green. A stadium's multi-camera tracker is specified to a mean 3-D
error under 5 mm (the ITF's test of electronic line calling; Hawk-Eye advertises 3.6 mm), about 3 mm per axis.
Runs of the same holes and worlds at several noises (``--set play.tracker_sigma=S``) are compared here, paired by
hole with the first folder given:

* holed, with the Wilson 95 % interval, and the failure classes;
* the green's reading: |read / true - 1| of the practice's green-speed factor (median and 95th percentile);
* the launch error |v_launch - v0| (median), the strike against the corrected plan;
* the holes gained and lost against the first folder.

    python -m experiments.golf.tracker_noise runs/golf-curve/level-realistic runs/trk-0.003 runs/trk-0.010 \\
        --method best+practice --out docs/results/golf-tracker
"""

from __future__ import annotations

import sys
from collections import Counter
from collections.abc import Callable

import numpy as np

from experiments.golf.green_speed import Run, read_runs, runs_parser, write_report
from mjgolf.run.stats import wilson_interval
from mjgolf.trial.record import TrialRecord

TRACK_SIGMA_DEFAULT = 1e-3  # m, `mjgolf.config.PlayParams.tracker_sigma`: a run folder from before the key has it


def sigma_of(run: Run) -> float:
    """The run's tracker noise, m (the resolved config's ``play.tracker_sigma``)."""
    return float(run[1].get("play", {}).get("tracker_sigma", TRACK_SIGMA_DEFAULT))


def _mine(run: Run, method: str) -> dict[int, TrialRecord]:
    return {r.index: r for r in run[2] if r.method == method}


def green_errors(run: Run, method: str) -> np.ndarray:
    """|read / true - 1| of the green-speed factor, one per trial with a practice reading."""
    model = run[1]["terrain"]["rolling_friction"]
    out = []
    for r in _mine(run, method).values():
        gp = r.swing.green_practice if r.swing is not None else None
        if gp is None or r.perturbation is None or not np.isfinite(gp.green_factor):
            continue
        out.append(abs(gp.green_factor / (r.perturbation.rolling_friction / model) - 1.0))
    return np.array(out)


def row(run: Run, base: Run, method: str) -> dict[str, object]:
    """One folder's line of the table, paired with `base` by hole index."""
    mine, ref = _mine(run, method), _mine(base, method)
    n, k = len(mine), sum(r.success for r in mine.values())
    lo, hi = wilson_interval(k, n) if n else (0.0, 0.0)
    g = green_errors(run, method)
    err = [r.swing.launch_err for r in mine.values() if r.swing is not None and r.swing.launch_err is not None]
    common = sorted(set(mine) & set(ref))
    fails = Counter(str(r.failure_class) for r in mine.values() if not r.success)
    return {
        "sigma_mm": 1e3 * sigma_of(run),
        "holed": f"{k}/{n} [{100 * lo:.1f}, {100 * hi:.1f}]",
        "failures": ", ".join(f"{c} {f}" for f, c in fails.most_common()) or "-",
        "green_median": float(np.median(g)) if len(g) else float("nan"),
        "green_p95": float(np.percentile(g, 95)) if len(g) else float("nan"),
        "launch_err_median": float(np.median(err)) if err else float("nan"),
        "lost": sum(ref[i].success and not mine[i].success for i in common),
        "gained": sum(mine[i].success and not ref[i].success for i in common),
        "paired": len(common),
    }


def table(runs: list[Run], method: str) -> str:
    def cells(run: Run, d: dict[str, object]) -> list[str]:
        return [
            f"{d['sigma_mm']:.1f} mm",
            f"`{run[0].name}`",
            str(d["holed"]),
            str(d["failures"]),
            f"{100 * d['green_median']:.2f} % / {100 * d['green_p95']:.2f} %",
            f"{1e3 * d['launch_err_median']:.0f} mm/s",
            f"{d['lost']} / {d['gained']} ({d['paired']})",
        ]

    head = ["tracker noise", "folder", "holed [Wilson 95 %]", "failures", "green read error, median / 95th pct"]
    head += ["launch error, median", "lost / gained (paired)"]
    return paired_table(f"`{method}`, paired by hole with `{runs[0][0].name}`", head, runs, method, cells)


def paired_table(
    title: str, head: list[str], runs: list[Run], method: str, cells: Callable[[Run, dict[str, object]], list[str]]
) -> str:
    """A markdown table of one line per run: `cells` of the run and its `row` against the first run."""
    lines = [title, "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(cells(run, row(run, runs[0], method))) + " |" for run in runs]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = runs_parser(__doc__, "mjgolf.eval run folders; the first is the pairing's base", "runs/golf-tracker")
    ap.add_argument("--method", default="best+practice", help="the method compared (default: best+practice)")
    args = ap.parse_args(argv)
    runs = read_runs(args.runs, "tracker_noise")
    if runs is None:
        return 2
    if not _mine(runs[0], args.method):
        print(f"tracker_noise: error: {runs[0][0]} has no {args.method!r} records", file=sys.stderr)
        return 2
    write_report(
        args.out, "tracker_noise.md", "# Practice against the tracker's noise\n\n" + table(runs, args.method) + "\n"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
