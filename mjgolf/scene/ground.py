r"""The analytic green (``physics.ground = "analytic"``): the ball meets a plane tangent to the terrain's own
surface under it, not the height field's triangles.

Why
---
MuJoCo collides a height field as a union of triangular prisms. A ball over a seam between prisms touches
several of them, and a prism whose top the ball overlaps only at its edge pushes along the line from that
edge to the ball's centre, tilted by up to tens of degrees. On a level height field a ball launched straight
along +x at 4.3 m/s, 8 deg up, stops 0.15-0.55 m off the line, and a change of 0.1 % in its speed moves its
stop by 0.3 m; on a box the same shots stop on the line, 1.0 m further, in order of their speed
(docs/physics.md). Over a 7 m roll that noise is chaos: a launch error of 0.4 mm/s moves the ball 6 cm
across the cup. A green is smooth at the ball's scale, so the height field stays for the picture and the
ball rolls on the surface the terrain defines, :math:`z = h(x, y)` (`mjgolf.scene.terrain.Terrain`).

How
---
A mocap body ``turf_plane`` carries a box (``HALF`` m a side from its centre, group 3) whose top face is the
tangent plane of :math:`h` at the ball's :math:`(x, y)`: `follow` puts it there before a step whenever the
ball has moved more than ``REFRESH`` m from the last tangent point (the plane's height error there is
:math:`\kappa d^2 / 2`, under a micrometre for the green's curvature). The box has the ground's contact
attributes (`mjgolf.scene.turf.ground_contact`), so the turf law is unchanged. Within ``lip`` of the hole's
centre, where the hole's own flat lip, wall and floor are (the green is level there, at the hole's height),
the box is parked far below and the ball meets those pieces. The height field no longer collides.

Every loop that steps a trial scene with a ball on the green calls `follow` (the judge, the roll-in
planner, the physics probes); a model without the plane is left alone.
"""

from __future__ import annotations

import math
import weakref

import mujoco
import numpy as np

from mjgolf.config import Config
from mjgolf.errors import SimulationError
from mjgolf.scene import registry, turf
from mjgolf.scene.terrain import LIP_CELLS, Terrain

__all__ = ["PLANE", "add_plane", "follow", "is_analytic", "register"]

PLANE = "turf_plane"
HALF = 0.08  # m, half side of the tangent box (under the lip's 0.16 m, so it never covers the cup)
THICK = 0.02  # m, half thickness
REFRESH = 0.003  # m of ball travel between tangent updates
PARK_Z = -10.0  # m, where the box waits while the ball is over the hole's pieces
FD = 1e-4  # m, central-difference step of the surface's gradient

# id(model) -> (a weak reference to the model, its follower), a `mjgolf.scene.registry`
_FOLLOWERS: dict[int, tuple[weakref.ref, _Follower | None]] = {}


def is_analytic(cfg: Config) -> bool:
    return cfg.physics.ground == "analytic"


def add_plane(spec: mujoco.MjSpec, contact: dict[str, object]) -> None:
    """The tangent box on its mocap body, parked; `contact` are the ground's geom attributes."""
    body = spec.worldbody.add_body(name=PLANE, mocap=True, pos=[0.0, 0.0, PARK_Z])
    body.add_geom(
        name=PLANE,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[HALF, HALF, THICK],
        pos=[0.0, 0.0, -THICK],
        group=3,
        rgba=[0.36, 0.62, 0.3, 0.0],
        **contact,
    )


class _Follower:
    def __init__(self, model: mujoco.MjModel, terrain: Terrain, cfg: Config) -> None:
        self.terrain = terrain
        self.mocap = int(model.body(PLANE).mocapid[0])
        self.qa = int(model.joint("ball").qposadr[0])
        self.hole = terrain.hole_xy
        self.lip = cfg.hole.funnel_top_radius + LIP_CELLS * cfg.terrain.resolution - 0.01
        self.xs = np.empty(5)
        self.ys = np.empty(5)

    def __call__(self, data: mujoco.MjData) -> None:
        x, y = float(data.qpos[self.qa]), float(data.qpos[self.qa + 1])
        pos = data.mocap_pos[self.mocap]
        if math.hypot(x - self.hole[0], y - self.hole[1]) < self.lip:
            if pos[2] != PARK_Z:
                pos[:] = (x, y, PARK_Z)
            return
        if pos[2] != PARK_Z and math.hypot(x - pos[0], y - pos[1]) < REFRESH:
            return
        self.xs[:] = (x, x + FD, x - FD, x, x)
        self.ys[:] = (y, y, y, y + FD, y - FD)
        h = self.terrain.surface_height(self.xs, self.ys)
        gx, gy = (h[1] - h[2]) / (2 * FD), (h[3] - h[4]) / (2 * FD)
        pos[:] = (x, y, h[0])
        # the rotation taking +z to the normal (-gx, -gy, 1)/|.|: about z x n, quaternion (1 + n_z, -n_y, n_x, 0)
        norm = math.sqrt(gx * gx + gy * gy + 1.0)
        nx, ny, nz = -gx / norm, -gy / norm, 1.0 / norm
        q = np.array([1.0 + nz, -ny, nx, 0.0])
        data.mocap_quat[self.mocap] = q / np.linalg.norm(q)


def register(model: mujoco.MjModel, terrain: Terrain, cfg: Config) -> None:
    """Let `follow` move `model`'s tangent box over `terrain` (a model without the box: `follow` does nothing)."""
    has_plane = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PLANE) >= 0
    _remember(model, _Follower(model, terrain, cfg) if has_plane else None)


def _remember(model: mujoco.MjModel, follower: _Follower | None) -> None:
    registry.remember(_FOLLOWERS, model, follower)


def follow(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Put `model`'s tangent box under the ball (see the module docstring); nothing for a model without one.

    Raises:
        SimulationError: `model` has the box but no terrain was registered for it (e.g. a copy of a scene's
            model): the ball would fall through the green.
    """
    turf.roll_contact(model, data)  # the travel law of the rolling resistance, where the config asks for it
    hit = registry.lookup(_FOLLOWERS, model)
    if hit is None:
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PLANE) >= 0:
            raise SimulationError("this model's analytic green has no terrain registered (build it with build_scene)")
        _remember(model, None)
        return
    if hit[1] is not None:
        hit[1](data)
