"""Evaluate golf methods on many holes: ``python -m mjgolf.eval``.

Examples (from the repo root)::

    python -m mjgolf.eval --method oracle --n 100 --seed 0 --out runs/oracle0
    python -m mjgolf.eval --method oracle --holes holes.csv --set terrain.bump_std=0.02
    python -m mjgolf.eval --resume --out runs/oracle0      # complete an interrupted run

A run folder holds ``config.json`` (the resolved config and the run's arguments), ``holes.csv``,
``results.jsonl`` (one JSON record a trial, appended and flushed as each trial finishes, in
completion order), ``summary.json`` and ``summary.md`` (rewritten after every trial). The summary is
computed from the records sorted by (method, index) and holds no wall-clock times, so a resumed run
gives the same ``summary.json`` as an uninterrupted one. When the run (or a ``--resume``) finishes,
`mjgolf.report.write_report` rewrites ``summary.md`` as the full report (failure classes, launch
errors, timings) and writes its figures (PNG). ``--video K`` renders ``video_<method>_<index>.mp4``
of the trials with index < K (`mjgolf.video`; in the worker processes with ``--jobs`` > 1).

``--resume`` completes an existing folder without redoing finished trials. Options not given on
the command line are taken from the folder's ``config.json``; options that are given must agree
with it (config, methods, seed and holes), else the run is refused.

Bad input gives a one-line ``mjgolf.eval: error: ...`` on stderr and exit status 2; an interrupt
(Ctrl-C, SIGTERM) exits with 130 and keeps every finished trial.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from mjgolf import __version__
from mjgolf.config import Config, get_preset, parse_overrides
from mjgolf.errors import ConfigError, MjgolfError
from mjgolf.holes import read_holes_csv, sample_holes, write_holes_csv
from mjgolf.stats import method_summary, wilson_interval

__all__ = ["PAPER_RESULTS", "RunPlan", "build_parser", "main", "plan_run", "run", "summarize"]

PROG = "mjgolf.eval"
DEFAULT_METHODS = ["oracle", "ransac", "mlp", "ransac+yaw", "best"]  # every method; best = forward+yaw
LOCK_NAME = ".lock"
# "Let the Golf Fly", Sec. IV-C: success rates on 100 trials each
PAPER_RESULTS: dict[str, tuple[str, int, int]] = {
    "ransac": ("RANSAC (paper)", 19, 100),
    "ransac_mlp": ("RANSAC+MLP (paper)", 17, 100),
}
OUTCOME_COLUMNS = ("success", "short", "long", "left", "right", "bounced_out", "unstable", "timeout", "infeasible")


class RunFolderError(MjgolfError):
    """The run folder cannot be used (exists already, missing, or differs from the request)."""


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

    @property
    def keys(self) -> list[tuple[str, int]]:
        return [(m, i) for m in self.methods for i in range(len(self.holes))]


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--method", default=None, help=f"comma-separated methods (default: {','.join(DEFAULT_METHODS)})")
    src = ap.add_mutually_exclusive_group()
    src.add_argument("--n", type=int, default=None, help="number of holes sampled on the court (default: 100)")
    src.add_argument("--holes", default=None, metavar="FILE.csv", help="read the holes from a CSV file (header x,y)")
    ap.add_argument("--seed", type=int, default=None, help="seed of the hole sampling and of the trials (default: 0)")
    ap.add_argument("--preset", default=None, help="config preset (default: paper)")
    ap.add_argument("--set", action="append", default=None, metavar="KEY=VALUE", dest="overrides",
                    help="config override, e.g. --set ball.radius=0.05 (repeatable)")
    ap.add_argument("--out", default=None, metavar="DIR", help="run folder (default: runs/<UTC timestamp>)")
    ap.add_argument("--jobs", type=int, default=None, help="worker processes (default: os.cpu_count(); 1: in-process)")
    ap.add_argument("--resume", action="store_true", help="complete the existing run folder given by --out")
    ap.add_argument("--video", type=int, default=0, metavar="K",
                    help="write video_<method>_<index>.mp4 of the first K trials of each method (default: 0)")
    return ap


def _parse_methods(text: str) -> tuple[str, ...]:
    from mjgolf.trial import get_method

    names = [s.strip() for s in text.split(",")]
    if not names or any(not s for s in names):
        raise ConfigError(f"--method must be a comma-separated list of names, got {text!r}")
    if len(set(names)) != len(names):
        raise ConfigError(f"--method lists a method twice: {text!r}")
    for name in names:
        get_method(name)
    return tuple(names)


def _load_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise RunFolderError(f"cannot read {path}: {exc}") from None


def plan_run(args: argparse.Namespace, now: _dt.datetime | None = None) -> RunPlan:
    """Resolve the arguments (and, with --resume, the stored run) into a validated `RunPlan`."""
    stored: dict[str, Any] | None = None
    if args.resume:
        if args.out is None:
            raise RunFolderError("--resume needs --out DIR, the run folder to complete")
        out = Path(args.out)
        if not (out / "config.json").is_file():
            raise RunFolderError(f"cannot resume {out}: no run there ({out / 'config.json'} is missing)")
        stored = _load_json(out / "config.json")
        if not isinstance(stored, dict) or not isinstance(stored.get("run"), dict) or "config" not in stored:
            raise RunFolderError(f"cannot resume {out}: {out / 'config.json'} is not an mjgolf.eval config")
    else:
        now = now or _dt.datetime.now(_dt.UTC)
        out = Path(args.out) if args.out is not None else Path("runs") / now.strftime("%Y%m%dT%H%M%SZ")
        if out.exists() and (not out.is_dir() or any(p.name != LOCK_NAME for p in out.iterdir())):
            raise RunFolderError(f"{out} exists and is not an empty folder; use --resume to complete a run there "
                                 "or choose another --out")
    old = stored["run"] if stored else {}

    def pick(value: Any, key: str, default: Any) -> Any:
        return value if value is not None else old.get(key, default)

    preset = pick(args.preset, "preset", "paper")
    overrides = pick(args.overrides, "set", [])
    cfg = get_preset(preset, parse_overrides(list(overrides)))
    methods = _parse_methods(args.method if args.method is not None else ",".join(old.get("methods", DEFAULT_METHODS)))
    seed = int(pick(args.seed, "seed", 0))
    jobs = args.jobs if args.jobs is not None else (os.cpu_count() or 1)
    if jobs < 1:
        raise ConfigError(f"--jobs must be >= 1, got {jobs}")
    holes_file: str | None
    if args.holes is not None:
        holes = read_holes_csv(args.holes, cfg)
        holes_file = str(args.holes)
    elif args.n is not None or args.seed is not None or not stored:
        n = args.n if args.n is not None else int(old.get("n", 100))
        if n <= 0:
            raise ConfigError(f"--n must be a positive number of holes, got {n}")
        holes = sample_holes(cfg, n, seed)
        holes_file = None
    else:  # resume with neither --holes, --n nor --seed: the folder's holes
        holes = read_holes_csv(out / "holes.csv", cfg)
        holes_file = old.get("holes_file")
    run_args = {"preset": preset, "set": list(overrides), "methods": list(methods), "seed": seed, "n": len(holes),
                "holes_file": holes_file}
    video = int(getattr(args, "video", 0) or 0)
    if video < 0:
        raise ConfigError(f"--video must be >= 0, got {video}")
    plan = RunPlan(out, cfg, methods, holes, seed, bool(args.resume), int(jobs), run_args, video)
    if stored is not None:
        _check_resumable(plan, stored)
    return plan


def _check_resumable(plan: RunPlan, stored: dict[str, Any]) -> None:
    out = plan.out
    diffs = []
    want = json.loads(plan.cfg.to_json())
    have = stored["config"]
    if want != have:
        keys = sorted(f"{g}.{k}" for g in want if isinstance(want[g], dict) for k in want[g]
                      if not isinstance(have.get(g), dict) or have[g].get(k) != want[g][k])
        keys += [g for g in want if not isinstance(want[g], dict) and have.get(g) != want[g]]
        diffs.append(f"config ({', '.join(keys) or 'structure'})")
    run = stored["run"]
    if list(plan.methods) != list(run.get("methods", [])):
        diffs.append(f"methods (stored {','.join(run.get('methods', []))}, requested {','.join(plan.methods)})")
    if plan.seed != run.get("seed"):
        diffs.append(f"seed (stored {run.get('seed')}, requested {plan.seed})")
    if not (out / "holes.csv").is_file():
        raise RunFolderError(f"cannot resume {out}: {out / 'holes.csv'} is missing")
    stored_holes = read_holes_csv(out / "holes.csv", plan.cfg) if not diffs else None
    if stored_holes is not None and not (stored_holes.shape == plan.holes.shape
                                         and np.array_equal(stored_holes, plan.holes)):
        diffs.append(f"holes (stored {len(stored_holes)} in holes.csv, requested {len(plan.holes)} that differ)")
    if diffs:
        raise RunFolderError(f"cannot resume {out}: the requested run differs from the stored one in "
                             f"{'; '.join(diffs)}; drop those options or use a new --out")


def _read_results(plan: RunPlan) -> dict[tuple[str, int], dict[str, Any]]:
    """Finished records of the folder, keyed by (method, index). A torn last line (interrupted
    write) or unreadable lines are dropped and the file is rewritten without them."""
    path = plan.out / "results.jsonl"
    if not path.exists():
        return {}
    text = path.read_text()
    lines = text.splitlines()
    wanted = set(plan.keys)
    done: dict[tuple[str, int], dict[str, Any]] = {}
    keep: list[str] = []
    dropped = 0
    for lineno, line in enumerate(lines, 1):
        try:
            rec = json.loads(line)
            key = (str(rec["method"]), int(rec["index"]))
        except (json.JSONDecodeError, KeyError, TypeError, ValueError):
            dropped += 1
            continue
        if key not in wanted:
            raise RunFolderError(f"cannot resume {plan.out}: results.jsonl line {lineno} is trial {key}, "
                                 "which this run does not contain")
        hole = rec.get("hole") or [np.nan, np.nan]
        if not np.allclose(hole[:2], plan.holes[key[1]], rtol=0, atol=1e-12):
            raise RunFolderError(f"cannot resume {plan.out}: results.jsonl line {lineno} has hole {hole[:2]}, "
                                 f"holes.csv has {plan.holes[key[1]].tolist()} for index {key[1]}")
        if key in done:
            dropped += 1
            continue
        done[key] = rec
        keep.append(line)
    if dropped or (text and not text.endswith("\n")):
        if dropped:
            print(f"{PROG}: note: dropped {dropped} unreadable or duplicate line(s) of {path}", file=sys.stderr)
        tmp = path.with_suffix(".jsonl.tmp")
        tmp.write_text("".join(line + "\n" for line in keep))
        os.replace(tmp, path)
    return done


def summarize(plan: RunPlan, records: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """The summary.json object; deterministic in the set of records (sorted by method, index)."""
    recs = sorted(records, key=lambda r: (str(r["method"]), int(r["index"])))
    n_holes = len(plan.holes)
    methods = {}
    for m in sorted(plan.methods):
        s = method_summary(r for r in recs if r["method"] == m)
        s["n_planned"] = n_holes
        methods[m] = s
    paper = {}
    for key, (label, k, n) in PAPER_RESULTS.items():
        lo, hi = wilson_interval(k, n)
        paper[key] = {"label": label, "n": n, "successes": k, "rate": k / n, "ci95": [lo, hi]}
    return {
        "methods": methods,
        "complete": all(v["n"] == n_holes for v in methods.values()),
        "n_holes": n_holes,
        "seed": plan.seed,
        "preset": plan.cfg.name,
        "config_key": plan.cfg.key(),
        "paper": paper,
    }


def _pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def summary_markdown(plan: RunPlan, summary: dict[str, Any]) -> str:
    """summary.md: success rates with Wilson 95 % intervals next to the paper's, and the outcomes."""
    lines = [
        f"# mjgolf evaluation `{plan.out.name}`",
        "",
        f"Preset `{plan.cfg.name}` (config key `{plan.cfg.key()}`), {summary['n_holes']} holes, seed {plan.seed}"
        + ("" if summary["complete"] else " (incomplete run)") + ".",
        "",
        "| method | successes / n | rate | Wilson 95% CI |",
        "|---|---|---|---|",
    ]
    rows = [(m, s) for m, s in summary["methods"].items()] + [(p["label"], p) for p in summary["paper"].values()]
    for name, s in rows:
        lo, hi = s["ci95"]
        lines.append(f"| {name} | {s['successes']}/{s['n']} | {_pct(s['rate'])} | [{_pct(lo)}, {_pct(hi)}] |")
    lines += ["", "| method | " + " | ".join(OUTCOME_COLUMNS) + " | median miss (m) |",
              "|---|" + "---|" * (len(OUTCOME_COLUMNS) + 1)]
    for m, s in summary["methods"].items():
        counts = [str(s["results"].get(c, 0)) for c in OUTCOME_COLUMNS]
        med = s["median_miss_distance"]
        lines.append(f"| {m} | " + " | ".join(counts) + f" | {'-' if med is None else f'{med:.3f}'} |")
    return "\n".join(lines) + "\n"


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def _write_summaries(plan: RunPlan, records: Iterable[dict[str, Any]]) -> dict[str, Any]:
    summary = summarize(plan, records)
    _write_atomic(plan.out / "summary.json", json.dumps(summary, indent=2, sort_keys=True) + "\n")
    _write_atomic(plan.out / "summary.md", summary_markdown(plan, summary))
    return summary


Task = tuple[str, tuple[float, float], Config, int, int, str | None]


def _run_task(task: Task) -> dict[str, Any]:
    from mjgolf.trial import run_trial

    method, hole, cfg, index, seed, video_path = task
    return run_trial(method, hole, cfg, index, seed, video_path=video_path)


def _worker_init() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C and terminates the pool


def _execute(tasks: list[Task], jobs: int, on_record: Callable[[dict[str, Any]], None]) -> None:
    """Run the tasks in-process (jobs == 1) or on a pool of 'spawn' worker processes; call
    `on_record` in this process for each record, in completion order."""
    if jobs <= 1 or len(tasks) <= 1:
        for task in tasks:
            on_record(_run_task(task))
        return
    ctx = mp.get_context("spawn")  # MuJoCo and CasADi hold native state: start workers afresh
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=ctx, initializer=_worker_init) as ex:
        futures = [ex.submit(_run_task, task) for task in tasks]
        try:
            for fut in as_completed(futures):
                on_record(fut.result())
        except BaseException:  # interrupt, a worker's error or a dead worker: stop the others now
            # the pool's manager thread may report the terminated workers as it dies; we exit anyway
            threading.excepthook = lambda args: None
            for fut in futures:
                fut.cancel()
            for proc in list((getattr(ex, "_processes", None) or {}).values()):
                proc.terminate()
            ex.shutdown(wait=False, cancel_futures=True)
            raise


def _lock_folder(out: Path) -> Any:
    """Hold an exclusive lock on the run folder (released when the process ends) so that two
    processes never append to the same results.jsonl."""
    fh = open(out / LOCK_NAME, "a")
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        return fh
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise RunFolderError(f"another mjgolf.eval process is running in {out}; wait for it or stop it first") from None
    return fh


def run(plan: RunPlan, progress: bool | None = None) -> dict[str, Any]:
    """Execute a plan: write the folder's files, run the missing trials, return the summary."""
    if not plan.resume:
        plan.out.mkdir(parents=True, exist_ok=True)
    lock = _lock_folder(plan.out)
    try:
        return _run_locked(plan, progress)
    finally:
        lock.close()


def _run_locked(plan: RunPlan, progress: bool | None) -> dict[str, Any]:
    from tqdm import tqdm

    from mjgolf.trial import trial_seed

    out = plan.out
    if not plan.resume:
        meta = {"config": plan.cfg.to_dict(), "config_key": plan.cfg.key(), "run": plan.run_args,
                "jobs": plan.jobs, "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
                "argv": sys.argv[1:], "mjgolf_version": __version__}
        write_holes_csv(out / "holes.csv", plan.holes)
        _write_atomic(out / "config.json", json.dumps(meta, indent=2, sort_keys=True) + "\n")
    done = _read_results(plan)
    todo = [k for k in plan.keys if k not in done]
    tasks: list[Task] = [(m, (float(plan.holes[i, 0]), float(plan.holes[i, 1])), plan.cfg, i, trial_seed(plan.seed, i),
                          str(out / f"video_{m}_{i}.mp4") if i < plan.video else None) for m, i in todo]
    records = dict(done)
    summary = _write_summaries(plan, records.values())
    bar = tqdm(total=len(plan.keys), initial=len(done), unit="trial", desc=PROG,
               disable=None if progress is None else not progress, file=sys.stderr, dynamic_ncols=True)
    with open(out / "results.jsonl", "a") as fh:

        def on_record(rec: dict[str, Any]) -> None:
            fh.write(json.dumps(rec, sort_keys=True) + "\n")
            fh.flush()
            records[(rec["method"], rec["index"])] = rec
            nonlocal summary
            summary = _write_summaries(plan, records.values())
            bar.set_postfix_str(", ".join(f"{m} {s['successes']}/{s['n']}" for m, s in summary["methods"].items()))
            bar.update(1)

        try:
            _execute(tasks, plan.jobs, on_record)
        finally:
            bar.close()
    from mjgolf.report import write_report

    write_report(out, records.values(), methods=plan.methods)  # summary.md with figures, replacing the short one
    return summary


def _on_sigterm(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    old_term = None
    try:
        old_term = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread
        pass
    t0 = time.perf_counter()
    plan = None
    if args.video:
        from mjgolf.video import prefer_offscreen_gl

        prefer_offscreen_gl()  # before MuJoCo is imported; worker processes inherit the choice
    try:
        plan = plan_run(args)
        summary = run(plan)
    except MjgolfError as exc:
        print(f"{PROG}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except BrokenProcessPool:
        where = f" --out {plan.out}" if plan is not None else ""
        print(f"{PROG}: error: a worker process died (a crash in native code?); finished trials are kept, "
              f"complete them with --resume{where}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        where = f" --out {plan.out}" if plan is not None else ""
        print(f"\n{PROG}: interrupted; finished trials are kept, complete them with --resume{where}", file=sys.stderr)
        return 130
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
    table = summary_markdown(plan, summary)
    print(table.rstrip())
    print(f"\n{sum(s['n'] for s in summary['methods'].values())} trials in {plan.out} "
          f"({time.perf_counter() - t0:.1f} s wall)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
