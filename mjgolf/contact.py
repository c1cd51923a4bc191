r"""Contact parameters that realise a coefficient of restitution in MuJoCo.

MuJoCo has no restitution attribute. A contact is a spring-damper on the penetration r,
:math:`\ddot r = -k r - b \dot r` (negative `solref` = (-k, -b), with impedance close to 1), and
the restitution follows from k, b and the timestep. We choose the stiffness so that half an
oscillation of the *discrete* spring lasts exactly `n_half` steps: for semi-implicit Euler that is
:math:`\omega h = 2 \sin(\pi / (2 n))`. Then the exit speed is independent of where inside a step
the contact began, so neighbouring strikes do not scatter. The damping b is then found by
bisection on a measured two-body impact until the measured restitution equals the target.

Terrain contacts use MuJoCo's positive `solref` = (timeconst, dampratio); the damping ratio is
calibrated the same way on a measured drop.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import mujoco
import numpy as np

SOLIMP_HARD = (0.999, 0.999, 0.001, 0.5, 2.0)
N_HALF = 6  # steps per half oscillation of the club-ball contact


class SpringDamper(NamedTuple):
    stiffness: float  # 1/s^2 (per unit effective mass)
    damping: float  # 1/s
    solref: tuple[float, float]
    solimp: tuple[float, float, float, float, float]
    restitution: float  # measured


def _impact_xml(h: float, solref, solimp, m_head: float, m_ball: float, r: float) -> str:
    sr = " ".join(f"{v:.10g}" for v in solref)
    si = " ".join(f"{v:.10g}" for v in solimp)
    return f"""<mujoco><option timestep="{h}" gravity="0 0 0" integrator="Euler"/><worldbody>
    <body name="head"><joint type="slide" axis="1 0 0"/>
    <geom type="box" size="0.015 0.04 0.03" mass="{m_head}" condim="1" solref="{sr}" solimp="{si}"/></body>
    <body name="ball"><freejoint/><geom type="sphere" size="{r}" mass="{m_ball}" condim="1" solref="{sr}"
    solimp="{si}"/></body></worldbody></mujoco>"""


def measure_impact(model: mujoco.MjModel, speed: float, gap: float) -> float:
    """Restitution (relative exit over approach speed) of the head-on box-ball impact model."""
    d = mujoco.MjData(model)
    r = model.geom_size[1, 0]
    d.qpos[0] = -(r + 0.015 + gap)
    d.qvel[0] = speed
    h = model.opt.timestep
    for _ in range(int((gap / speed + 0.02) / h) + 2):
        mujoco.mj_step(model, d)
    return float((d.qvel[1] - d.qvel[0]) / speed)


@functools.lru_cache(maxsize=32)
def club_ball_contact(
    restitution: float, timestep: float, m_head: float = 0.25, m_ball: float = 0.002, radius: float = 0.06
) -> SpringDamper:
    """Calibrate (k, b) so that a head-on impact has the given restitution at `timestep`."""
    omega = 2.0 * np.sin(np.pi / (2 * N_HALF)) / timestep
    k = omega**2 / SOLIMP_HARD[0]

    def e_of(b: float) -> float:
        xml = _impact_xml(timestep, (-k, -b), SOLIMP_HARD, m_head, m_ball, radius)
        return measure_impact(mujoco.MjModel.from_xml_string(xml), 5.0, 0.3 * 5.0 * timestep)

    lo, hi = 0.0, 2.0 * omega
    for _ in range(40):
        b = 0.5 * (lo + hi)
        if e_of(b) > restitution:
            lo = b
        else:
            hi = b
    b = 0.5 * (lo + hi)
    return SpringDamper(k, b, (-k, -b), SOLIMP_HARD, e_of(b))


def _drop_xml(h: float, solref, radius: float, mass: float, condim: int, friction, cell: float) -> str:
    """A ball over a flat height field with the terrain's grid spacing `cell`: a ball wider than a
    cell meets several coincident prisms, which changes the response, so the calibration must see
    the same geometry."""
    sr = " ".join(f"{v:.10g}" for v in solref)
    fr = " ".join(f"{v:.10g}" for v in friction)
    elev = " ".join(["0.5"] * 25)
    return f"""<mujoco><option timestep="{h}" integrator="Euler"/>
    <asset><hfield name="flat" nrow="5" ncol="5" size="{2 * cell} {2 * cell} 0.1 0.1" elevation="{elev}"/></asset>
    <worldbody>
    <geom type="hfield" hfield="flat" pos="0 0 -0.05" condim="{condim}" friction="{fr}" priority="1" solref="{sr}"
    solimp="0.99 0.999 0.001"/>
    <body pos="{0.3 * cell} {0.2 * cell} {radius + 0.3}"><freejoint/>
    <geom type="sphere" size="{radius}" mass="{mass}" condim="1"/></body>
    </worldbody></mujoco>"""


def measure_drop(model: mujoco.MjModel) -> float:
    """Restitution of a ball dropped on the ground: peak rebound speed over impact speed.

    The peak (not the speed when the contact list empties) is the rebound: an overdamped contact
    releases the ball while it is still slightly inside the surface.
    """
    d = mujoco.MjData(model)
    h = model.opt.timestep
    v_in, v_up = None, 0.0
    for _ in range(int(0.8 / h)):
        vz = d.qvel[2]
        mujoco.mj_step(model, d)
        if d.ncon > 0 and v_in is None:
            v_in = -vz
        elif v_in is not None:
            v_up = max(v_up, float(d.qvel[2]))
            if d.qvel[2] < 0 and d.ncon == 0:
                break
    return v_up / v_in if v_in else 0.0


@functools.lru_cache(maxsize=32)
def terrain_contact(
    restitution: float,
    timestep: float,
    radius: float = 0.06,
    mass: float = 0.002,
    condim: int = 6,
    friction: tuple[float, float, float] = (1.0, 0.005, 0.006),
    cell: float = 0.04,
) -> SpringDamper:
    """Positive solref (timeconst, dampratio) with the damping ratio calibrated to `restitution`.

    The calibration drop uses the same condim and friction as the real contact: with a pyramidal
    friction cone the normal response depends on them. Damping ratios above 1 (overdamped) are
    allowed; a target below what a damping ratio of 10 reaches keeps that value.
    """
    timeconst = 4.0 * timestep

    def e_of(zeta: float) -> float:
        xml = _drop_xml(timestep, (timeconst, zeta), radius, mass, condim, friction, cell)
        return measure_drop(mujoco.MjModel.from_xml_string(xml))

    lo, hi = 0.05, 10.0
    if e_of(hi) > restitution:
        lo = hi
    for _ in range(40):
        if hi - lo < 1e-4:
            break
        z = 0.5 * (lo + hi)
        if e_of(z) > restitution:
            lo = z
        else:
            hi = z
    zeta = 0.5 * (lo + hi)
    omega = 1.0 / (timeconst * zeta)
    return SpringDamper(omega**2, 2 * zeta * omega, (timeconst, zeta), (0.99, 0.999, 0.001, 0.5, 2.0), e_of(zeta))
