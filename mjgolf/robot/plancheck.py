r"""A stroke's own demand on the drives, read from its plan before it is played.

`mjgolf.robot.limits.LimitMonitor` judges the stroke as it is played. A planner choosing among shots needs the
same judgement before it commits to one: a shot whose stroke the drives cannot give is no shot. `planned_peak`
reads it from the plan (`mjgolf.robot.stroke.StrokePlan`) in the model's world, with the monitor's own limits:

* the planned joint speeds :math:`\dot q_k` against the datasheet's;
* the torque the actuators would apply if the servos tracked the plan exactly, the plan's feed-forward
  :math:`\tau_{ff,k} = M \ddot q + c` plus the gravity compensation at :math:`q_k` (the actuators carry it,
  ``actgravcomp``), against the torque-speed curve at :math:`\dot q_k`;
* the base's planned acceleration against its limit.

The servos' corrections in a world apart come on top, so a caller accepts a plan only below a margin
(``play.drive_margin``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from mjgolf.errors import PreHitInfeasible
from mjgolf.robot.limits import BASE_JOINTS
from mjgolf.robot.stroke import Stroke, StrokePlan

__all__ = ["PlannedPeak", "drive_law", "planned_peak"]


@dataclass(frozen=True)
class PlannedPeak:
    """The plan's peaks over its rows, as ratios of the limits the monitor uses (1 = at the limit)."""

    speed: float  # joint speed over the datasheet's
    applied: float  # feed-forward plus gravity compensation over the torque-speed curve at the planned speed
    base_accel: float  # the base's planned acceleration over its limit

    @property
    def ratio(self) -> float:
        return max(self.speed, self.applied, self.base_accel)


def gravity_torque(st: Stroke, q: np.ndarray) -> np.ndarray:
    """(K, n) the gravity compensation the actuators carry at each row of `q` (``limits.joints`` order)."""
    m, lim = st.model, st.limits
    data = mujoco.MjData(m)
    out = np.zeros_like(q)
    for k in range(len(q)):
        data.qpos[lim.qpos_adr] = q[k]
        mujoco.mj_forward(m, data)
        out[k] = data.qfrc_gravcomp[lim.dof_adr]
    return out * m.jnt_actgravcomp[[m.joint(j).id for j in lim.joints]]


def planned_peak(st: Stroke, plan: StrokePlan) -> PlannedPeak:
    """The peaks of `plan` (built by `st`) against the drives, over all its rows."""
    lim, qd = st.limits, plan.qd
    arm = np.isfinite(lim.torque)
    tau = plan.tau_ff + gravity_torque(st, plan.q)
    applied = np.abs(tau[:, arm]) / lim.torque_limit(qd)[:, arm]
    nb = len(BASE_JOINTS)
    return PlannedPeak(
        speed=float(np.max(np.abs(qd) / lim.velocity)),
        applied=float(np.max(applied)),
        base_accel=float(np.max(np.abs(plan.qdd[:, :nb]) / lim.acceleration[:nb])),
    )


def drive_law(
    st: Stroke, command_of: Callable[[np.ndarray], np.ndarray], q_start: np.ndarray
) -> Callable[[np.ndarray], float] | None:
    """For a shot planner (`mjgolf.aim.rollin.DriveLaw`): a launch's planned peak over the drives, the stroke of
    ``command_of(launch)`` planned from `q_start` (inf where no stroke can be planned); None where ``play.drive_margin``
    leaves the drives unchecked."""
    if st.cfg.play.drive_margin <= 0.0:
        return None

    def ratio(v0: np.ndarray) -> float:
        try:
            return planned_peak(st, st.plan(command_of(np.asarray(v0, float)), q_start=q_start)).ratio
        except PreHitInfeasible:
            return float("inf")

    return ratio
