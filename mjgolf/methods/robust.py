r"""``forward+yaw+dr`` (``best+dr``): ``forward+yaw`` with the forward model fitted under domain randomisation.

No practice swings: the plan of `mjgolf.methods.forward` (shot, Newton inversion in the yaw frame,
re-solves from the predicted launch point, the nominal pose turned by :math:`\psi`), with the cubic
forward model of `mjgolf.sysid.dr` in place of the nominal one. That model was fitted on strikes that
each played in a world drawn at the ``realistic`` mismatch level (`mjgolf.strike.randomized`), so it
predicts the world-averaged launch :math:`\bar v(\dot q) = E_\theta[v(\dot q; \theta)]` and the command
:math:`\dot q` solves :math:`\bar v(\dot q) = v_0` (in speed-in-plane and vertical speed) instead of the
nominal :math:`v(\dot q; \theta_0) = v_0`. The trial's own world is one draw :math:`\theta` that the
method never sees: what it gains is the mean offset of the worlds from the nominal one, not their spread.

The randomised set is a separate cache artefact (`mjgolf.sysid.dr.dr_dir`), made current by the method's
``prepare`` hook in the evaluation's parent process and only read (`mjgolf.sysid.dr.load_dr`) in the trials.
"""

from __future__ import annotations

import dataclasses
import functools

from mjgolf.config import Config
from mjgolf.methods.base import Plan, TrialContext, models_for, robot_method
from mjgolf.methods.forward import plan_with
from mjgolf.sysid.dr import DR_LEVEL, DrModel, dr_dir, load_dr, prepare_dr
from mjgolf.sysid.dr import FILES as DR_FILES

__all__ = ["LEVEL", "METHOD", "dr_model_for", "plan", "prepare"]

LEVEL = DR_LEVEL  # the mismatch level the model's worlds are drawn at


@functools.lru_cache(maxsize=4)
def dr_model_for(cfg: Config) -> DrModel:
    """The randomised model of `cfg`, loaded and checked once per process (read-only, `load_dr`)."""
    return load_dr(cfg, LEVEL, standoff=models_for(cfg).standoff)


def prepare(cfg: Config) -> None:
    """Make the randomised set of `cfg` current (parent process only; builds it if missing or stale)."""
    prepare_dr(cfg, LEVEL)


def plan(ctx: TrialContext) -> Plan:
    return plan_with(ctx, dr_model_for(ctx.cfg).forward, models_for(ctx.cfg).standoff)


METHOD = dataclasses.replace(
    robot_method("forward+yaw+dr", plan, f"Forward model fitted on {LEVEL}-randomised strikes, inverted, yaw frame."),
    prepare=prepare,
    artefacts=lambda cfg: [dr_dir(cfg, LEVEL) / name for name in DR_FILES],
)
