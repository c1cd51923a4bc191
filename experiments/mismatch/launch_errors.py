"""Where a mismatch run's launch errors come from: per method, the launch error in the shot frame and its
correlation with the ball's true placement, and the practice swings used.

    python experiments/mismatch/launch_errors.py RUN_DIR [RUN_DIR ...]

For every method of the runs' ``results.jsonl``: holed / trials, the RMS and median of the launch error
along / across / up the shot (m/s, the shot frame of the planned launch v0), the correlation of the
along error with the tee offset along the shot and with the tee height, and the practice swings used
(K = 1 / 2 / 3). Prints a markdown table.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from mjgolf.sysid import Rz


def _rows(paths: list[Path]) -> dict[str, list[dict]]:
    by: dict[str, list[dict]] = defaultdict(list)
    for p in paths:
        for line in (p / "results.jsonl").read_text().splitlines():
            r = json.loads(line)
            if r.get("v_launch") and r.get("perturbation"):
                by[r["method"]].append(r)
    return by


def _stats(rs: list[dict]) -> list[str]:
    err, along_off, height = [], [], []
    for r in rs:
        v0 = np.asarray(r["v0"], float)
        rot = Rz(-float(np.arctan2(v0[1], v0[0])))
        err.append(rot @ (np.asarray(r["v_launch"], float) - v0))
        off = np.asarray([*r["perturbation"]["tee_offset"], 0.0])
        along_off.append((rot @ off)[0])
        height.append(r["perturbation"]["tee_height"])
    e = np.array(err)
    rms = np.sqrt(np.mean(e**2, axis=0))
    med = np.median(np.abs(e), axis=0)
    c_off = np.corrcoef(e[:, 0], along_off)[0, 1] if len(rs) > 2 else float("nan")
    c_h = np.corrcoef(e[:, 0], height)[0, 1] if len(rs) > 2 else float("nan")
    ks = [r.get("practice_swings") for r in rs if r.get("practice_swings") is not None]
    k = " / ".join(str(ks.count(i)) for i in (1, 2, 3)) if ks else "-"
    holed = sum(bool(r["success"]) for r in rs)
    return [
        f"{holed}/{len(rs)}",
        " / ".join(f"{x:.3f}" for x in rms),
        " / ".join(f"{x:.3f}" for x in med),
        f"{c_off:+.2f}",
        f"{c_h:+.2f}",
        k,
    ]


def main(argv: list[str]) -> int:
    if not argv:
        print(__doc__)
        return 2
    by = _rows([Path(a) for a in argv])
    head = [
        "method",
        "holed",
        "RMS launch error along / across / up (m/s)",
        "median |error|",
        "corr(along error, tee offset along)",
        "corr(along error, tee height)",
        "K = 1 / 2 / 3",
    ]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for m in sorted(by):
        print(f"| {m} | " + " | ".join(_stats(by[m])) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
