"""The analytic green (`mjgolf.scene.ground`): the ball rolls on the terrain's surface, not on the height field's
prisms."""

from __future__ import annotations

import copy
import gc
import math

import mujoco
import numpy as np
import pytest

from mjgolf.aim.rollin import lidded_scene, simulate_stop
from mjgolf.config import get_preset
from mjgolf.errors import SimulationError
from mjgolf.scene import ground
from mjgolf.scene.build import ball_start, build_scene
from mjgolf.scene.probes import launch_ball

LEVEL = {"terrain.bump_std": 0.0}


def _stops(ground_law: str, speeds: np.ndarray) -> list:
    cfg = get_preset("regulation", {**LEVEL, "physics.ground": ground_law})
    sc = lidded_scene(cfg, (8.0, 0.0))
    el = math.radians(8.0)
    return [
        simulate_stop(sc, ball_start(cfg), s * np.array([math.cos(el), 0.0, math.sin(el)]), np.array([1.0, 0.0]))
        for s in speeds
    ]


@pytest.mark.slow
def test_a_level_green_keeps_the_ball_on_its_line_and_in_order_of_speed() -> None:
    """Straight along +x on a level green: the analytic green stops every ball on the line, further for a faster
    one; the height field's prisms turn it by decimetres and scramble the order (the artefact it replaces)."""
    speeds = 4.3 * (1.0 + np.linspace(-1e-3, 1e-3, 4))
    smooth = _stops("analytic", speeds)
    assert max(abs(s.cross) for s in smooth) < 1e-3
    assert np.all(np.diff([s.along for s in smooth]) > 0)
    prisms = _stops("hfield", speeds)
    assert max(abs(s.cross) for s in prisms) > 0.05


def test_the_box_is_the_tangent_plane_under_the_ball() -> None:
    cfg = get_preset("regulation")
    sc = build_scene(cfg, (8.2, 0.4))
    model, t = sc.model, sc.terrain
    xy = np.array([5.3, -0.7])
    data = launch_ball(sc, [*xy, 0.3], [0.0, 0.0, 0.0])
    ground.follow(model, data)
    mujoco.mj_kinematics(model, data)
    body = model.body(ground.PLANE)
    top = data.xpos[body.id]
    normal = data.xmat[body.id].reshape(3, 3)[:, 2]
    assert top[2] == pytest.approx(float(t.surface_height(np.array(xy[0]), np.array(xy[1]))), abs=1e-12)
    e = 1e-5
    gx = (t.surface_height(xy[0] + e, xy[1]) - t.surface_height(xy[0] - e, xy[1])) / (2 * e)
    gy = (t.surface_height(xy[0], xy[1] + e) - t.surface_height(xy[0], xy[1] - e)) / (2 * e)
    want = np.array([-gx, -gy, 1.0]) / math.sqrt(gx * gx + gy * gy + 1.0)
    assert abs(gx) + abs(gy) > 0.01  # a sloped spot, so that the check can fail
    np.testing.assert_allclose(normal, want, atol=1e-6)
    # over the hole's own pieces the box waits below
    data.qpos[int(model.joint("ball").qposadr[0]) : int(model.joint("ball").qposadr[0]) + 2] = sc.hole_pos[:2] + 0.05
    ground.follow(model, data)
    assert data.mocap_pos[int(body.mocapid[0])][2] == ground.PARK_Z


def test_an_unregistered_green_refuses_to_step() -> None:
    sc = build_scene(get_preset("regulation"))
    other = copy.copy(sc.model)
    with pytest.raises(SimulationError, match="analytic green"):
        ground.follow(other, mujoco.MjData(other))
    paper = build_scene(get_preset("paper")).model
    assert mujoco.mj_name2id(paper, mujoco.mjtObj.mjOBJ_BODY, ground.PLANE) < 0
    ground.follow(paper, mujoco.MjData(paper))  # no box: nothing to do


def test_a_kept_scene_stays_registered_however_many_models_follow() -> None:
    """A cached scene (the practice green, the planner's lidded hole) outlives many trials' scenes in a worker:
    its green must stay registered while the model lives, and a dropped model must leave the registry."""
    sc = build_scene(get_preset("regulation"))
    data = launch_ball(sc, [5.0, 0.0, 0.3], [0.0, 0.0, 0.0])
    empty = mujoco.MjModel.from_xml_string("<mujoco/>")
    before = len(ground._FOLLOWERS)
    for _ in range(600):  # models without the box, as a long worker registers them
        ground.follow(copy.copy(empty), mujoco.MjData(empty))
    gc.collect()
    assert len(ground._FOLLOWERS) <= before + 1  # the dropped copies are gone
    ground.follow(sc.model, data)  # still registered: no SimulationError
    mujoco.mj_kinematics(sc.model, data)
    assert data.xpos[sc.model.body(ground.PLANE).id][2] > -1.0
