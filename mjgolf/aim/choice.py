"""The choice among a roll-in planner's candidate shots (`mjgolf.aim.rollin.RollInPlanner.choose`).

Each candidate is an elevation the planner solved, with its catch (the launch speeds about its solution that hole
in the planner's model), its chance under the strike's scatter, and the planned peak of its stroke over the drives
where they were checked (`mjgolf.robot.plancheck`). `pick` takes the candidate and says why, in the record's words.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["CHANCE_ENOUGH", "Candidate", "admitted", "pick"]

CHANCE_ENOUGH = 0.95  # `RollInPlanner.choose` takes the first candidate at least this likely to hole


@dataclass(frozen=True)
class Candidate:
    """One elevation `RollInPlanner.choose` tried."""

    elevation: float  # deg
    x: np.ndarray  # (speed m/s, azimuth rad) of its solution
    stop: Any  # its `mjgolf.aim.rollin.Stop` in the lidded scene
    holed: bool  # whether some speed about the solution holes in the open cup
    lo: float  # m/s, the catch
    hi: float
    p: float  # the chance under the scatter
    drive_ratio: float | None  # the planned peak of its stroke over the drives (None: not checked)


def admitted(c: Candidate, margin: float) -> bool:
    """Whether the drives allow `c`: unchecked, or its stroke planned within `margin`."""
    return c.drive_ratio is None or c.drive_ratio <= margin


def pick(found: list[Candidate], sigma: float, margin: float) -> tuple[int, str]:
    """The candidate to take among `found` (tried in order) under a launch-speed scatter `sigma` (m/s), and why.

    The largest chance among those the drives allow (a tie: the earlier); where the drives allow none, the one whose
    stroke demands least."""
    ok = [i for i, c in enumerate(found) if admitted(c, margin)]
    refused = [c for c in found if not admitted(c, margin)]
    note = "; refused for the drives: " + ", ".join(
        f"{c.elevation:g} deg (planned peak {c.drive_ratio:.2f} > {margin:g})" for c in refused
    )
    note = note if refused else ""
    if not ok:
        k = min(range(len(found)), key=lambda i: (float(found[i].drive_ratio or 0.0), i))
        return k, "every candidate's stroke plans beyond the drives; the least demanding" + note
    k = max(ok, key=lambda i: (found[i].p, -i))
    c = found[k]
    if c.p <= 0:
        return k, "no candidate holes in the planner's model; the first elevation's solution" + note
    why = "the first with a chance of at least" if c.p >= CHANCE_ENOUGH else "the best chance; none reached"
    reason = (
        f"{c.elevation:g} deg, {why} {CHANCE_ENOUGH:g}: its catch is {c.hi - c.lo:.3f} m/s of launch speed against a "
        f"scatter of {sigma:.3f} m/s (chance {c.p:.2f})"
    )
    return k, reason + note
