"""Success against the world's green speed: why a method that cannot read the green misses, and by how much.

Each record stores the world it was played in; its ``rolling_friction`` over the planner's (the run's config) is
the green-speed factor that `mjgolf.world.perturbation` drew (log-normal, 15 % at ``realistic``). This groups the
trials of one or more run folders by that factor and gives each method's success rate per group (Wilson 95 %),
and the band of factors over which the method holes at least half its balls.

A run of ``oracle`` with ``--set play.oracle_world=false`` (the exact launch, planned on the model's green, into
the perturbed world) is the ceiling of any method that does not read the green: it strikes perfectly and still
plays the wrong green.

    python -m experiments.golf.green_speed runs/golf-s0 runs/ceil-s0 --out docs/results/golf-green
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from mjgolf.errors import MjgolfError
from mjgolf.run.report import RunReadError, read_run
from mjgolf.run.stats import wilson_interval
from mjgolf.trial.record import TrialRecord

EDGES = (0.0, 0.85, 0.90, 0.95, 1.0, 1.05, 1.10, 1.15, math.inf)  # green-speed factor (world / model rolling friction)


def _label(method: str, oracle_world: bool) -> str:
    return method if oracle_world or method != "oracle" else "oracle on the model's green"


Run = tuple[Path, dict, list[TrialRecord]]  # a run folder, its resolved config and its records


def read(folder: Path) -> Run:
    """The folder's config and records, read once (`RunReadError` for a folder that is not a run)."""
    return folder, _config(folder), read_run(folder)


def read_runs(folders: list[Path], prog: str) -> list[Run] | None:
    """The runs of `folders`; None after one line on stderr, from `prog`, naming the folder that is not a run."""
    try:
        return [read(folder) for folder in folders]
    except MjgolfError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return None


def runs_parser(doc: str, runs_help: str, out: str) -> argparse.ArgumentParser:
    """The command line of a study of run folders: the folders and ``--out`` (default `out`)."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help=runs_help)
    ap.add_argument("--out", type=Path, default=Path(out))
    return ap


def write_report(out: Path, name: str, text: str) -> None:
    """Write a study's markdown report `name` into `out` and print it."""
    out.mkdir(parents=True, exist_ok=True)
    (out / name).write_text(text)
    print(text)


def load(runs: list[Run]) -> dict[str, list[tuple[float, bool]]]:
    """(factor, holed) per method label, over all runs."""
    out: dict[str, list[tuple[float, bool]]] = defaultdict(list)
    for _, cfg, recs in runs:
        model = cfg["terrain"]["rolling_friction"]
        world = bool(cfg.get("play", {}).get("oracle_world", False))
        for r in recs:
            if r.perturbation is None:
                continue
            out[_label(r.method, world)].append((r.perturbation.rolling_friction / model, r.success))
    return out


def split_errors(run: Run) -> dict[str, dict[str, float]]:
    """Per robot method of `run` (records with a shot choice) beside its oracle: the sources of the speed error."""
    _, cfg, recs = run
    model = cfg["terrain"]["rolling_friction"]
    need = {r.index: float(np.linalg.norm(r.v0)) for r in recs if r.method == "oracle" and r.v0 is not None}
    rows: dict[str, list[tuple[float, float, float, float]]] = defaultdict(list)
    for r in recs:
        choice = r.swing.shot_choice if r.swing is not None else None
        if choice is None or r.index not in need or r.perturbation is None:
            continue
        c = choice.candidates[choice.chosen]
        v0 = float(np.linalg.norm(c.v0))
        rows[r.method].append(
            (
                math.log(r.perturbation.rolling_friction / model),
                math.log(v0 / need[r.index]),
                math.log(float(np.linalg.norm(r.swing.v_launch)) / v0),
                (c.catch_hi - c.catch_lo) / 2 / v0,
            )
        )
    return {method: summarise(np.array(rs)) for method, rs in rows.items()}


def summarise(a: np.ndarray) -> dict[str, float]:
    """Rows (ln green factor, ln plan / need, ln launch / plan, catch half-width): the error's sources."""
    slope, icpt = np.polyfit(a[:, 0], a[:, 1], 1)
    rest = a[:, 1] - (slope * a[:, 0] + icpt)
    return {
        "n": len(a),
        "plan": float(a[:, 1].std()),
        "green slope": float(slope),
        "green": float(abs(slope) * a[:, 0].std()),
        "rest of the world": float(rest.std()),
        "strike": float(a[:, 2].std()),
        "strike bias": float(a[:, 2].mean()),  # the part a model fitted over randomised worlds could take out
        "catch half-width": float(np.median(a[:, 3])),
    }


def split_table(folder: Path, split: dict[str, dict[str, float]]) -> str:
    keys = ["n", "plan", "green", "green slope", "rest of the world", "strike", "strike bias", "catch half-width"]
    lines = [
        f"`{folder.name}`: standard deviations of the log speed errors (strike bias: mean; catch: median)",
        "",
        "| method | " + " | ".join(keys) + " |",
        "|" + "---|" * (len(keys) + 1),
    ]
    for m, d in split.items():
        lines.append(f"| {m} | {d['n']} | " + " | ".join(f"{d[k]:.4f}" for k in keys[1:]) + " |")
    return "\n".join(lines)


def _config(folder: Path) -> dict:
    try:
        return json.loads((folder / "config.json").read_text())["config"]
    except (OSError, ValueError, KeyError) as exc:
        raise RunReadError(f"{folder} is not a run folder: {type(exc).__name__}: {exc}") from None


def _bin(f: float) -> int:
    return next(i for i in range(len(EDGES) - 1) if EDGES[i] <= f < EDGES[i + 1])


def _edge(i: int) -> str:
    lo, hi = EDGES[i], EDGES[i + 1]
    return f"< {hi:.2f}" if lo == 0 else (f">= {lo:.2f}" if math.isinf(hi) else f"{lo:.2f}-{hi:.2f}")


def table(data: dict[str, list[tuple[float, bool]]]) -> str:
    head = ["method", "all"] + [_edge(i) for i in range(len(EDGES) - 1)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, rows in data.items():
        cells = [_cell(sum(h for _, h in rows), len(rows))]
        for i in range(len(EDGES) - 1):
            mine = [h for f, h in rows if _bin(f) == i]
            cells.append(_cell(sum(mine), len(mine)))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _cell(k: int, n: int) -> str:
    if n == 0:
        return "-"
    lo, hi = wilson_interval(k, n)
    return f"{k}/{n} [{100 * lo:.0f}, {100 * hi:.0f}]"


def plot(data: dict[str, list[tuple[float, bool]]], path: Path) -> None:
    import matplotlib  # the plot only: the table needs no matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for j, (label, rows) in enumerate(data.items()):
        xs, ys, lo, hi = [], [], [], []
        for i in range(len(EDGES) - 1):
            mine = [(f, h) for f, h in rows if _bin(f) == i]
            if not mine:
                continue
            k, n = sum(h for _, h in mine), len(mine)
            a, b = wilson_interval(k, n)
            xs.append(sum(f for f, _ in mine) / n)
            ys.append(k / n)
            lo.append(k / n - a)
            hi.append(b - k / n)
        ax.errorbar(xs, ys, yerr=[lo, hi], marker="o", capsize=2, color=f"C{j}", label=label)
    ax.axvline(1.0, color="k", lw=0.6)
    ax.set_xlabel("green-speed factor: world / model rolling friction")
    ax.set_ylabel("holed (Wilson 95 %)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("Success against the world's green speed")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv: list[str] | None = None) -> int:
    args = runs_parser(__doc__, "mjgolf.eval run folders", "runs/golf-green").parse_args(argv)
    runs = read_runs(args.runs, "green_speed")
    if runs is None:
        return 2
    data = load(runs)
    text = "# Success against the green-speed factor\n\n" + table(data) + "\n"
    for run in runs:
        split = split_errors(run)
        if split:
            text += "\n" + split_table(run[0], split) + "\n"
    write_report(args.out, "green_speed.md", text)
    plot(data, args.out / "green_speed.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
