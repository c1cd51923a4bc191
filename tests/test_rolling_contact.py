"""The turf's rolling resistance acts where a rolling resistance does (``physics.rolling_law = "travel"``): on a ball
that touches the green, not on a spin in the air (`mjgolf.scene.turf.roll_contact`)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mjgolf.config import get_preset
from mjgolf.scene import ground, probes
from mjgolf.scene.build import build_scene

TRAVEL = {"physics.rolling_law": "travel"}
BACKSPIN = -80.0  # rad/s about +y: a chip's backspin from a gripping face (docs/golf.md)


def _spin_after(scene, seconds: float) -> float:
    """The y spin of a ball thrown up from 3 m over the green's centre at BACKSPIN, after `seconds` of flight."""
    x, y, z = (float(c) for c in scene.hole_pos)
    data = probes.launch_ball(scene, (x + 0.5, y, z + 3.0), (0.0, 0.0, 2.0), (0.0, BACKSPIN, 0.0))
    dof = int(scene.model.joint("ball").dofadr[0])
    for _ in range(int(seconds / scene.model.opt.timestep)):
        ground.follow(scene.model, data)
        mujoco.mj_step(scene.model, data)
    assert data.ncon == 0  # still in the air
    return float(data.qvel[dof + 4])


def test_a_spin_in_the_air_keeps_when_the_resistance_acts_in_contact_only() -> None:
    scene = build_scene(get_preset("regulation", TRAVEL))
    assert _spin_after(scene, 0.4) == pytest.approx(BACKSPIN, rel=1e-6)


def test_otherwise_the_joint_friction_slows_the_spin_in_the_air_by_its_closed_form() -> None:
    """mu_r m g / (2/5 m r^2) = 87 rad/s^2 on the regulation ball: the artefact the key removes."""
    cfg = get_preset("regulation")
    scene = build_scene(cfg)
    rate = cfg.terrain.rolling_friction * cfg.sim.gravity / (0.4 * cfg.ball.radius**2)
    assert rate == pytest.approx(87.0, rel=0.05)
    assert _spin_after(scene, 0.4) - BACKSPIN == pytest.approx(0.4 * rate, rel=0.02)


def test_the_green_still_rolls_at_its_stimpmeter_speed() -> None:
    """The resistance is on while the ball rolls: a Stimpmeter roll runs as far as with the presets' law."""
    on = build_scene(get_preset("regulation", TRAVEL))
    off = build_scene(get_preset("regulation"))
    d_on = probes.roll(on, 1.83, (1.2, -1.6), 0.0, direction=(0.0, 1.0)).distance
    d_off = probes.roll(off, 1.83, (1.2, -1.6), 0.0, direction=(0.0, 1.0)).distance
    assert d_on == pytest.approx(d_off, rel=0.005) and d_on == pytest.approx(3.048, rel=0.1)
    dof = int(on.model.joint("ball").dofadr[0])
    assert np.all(on.model.dof_frictionloss[dof + 3 : dof + 6] > 0)  # the last step touched: on


def test_a_copy_of_the_model_rolls_alike() -> None:
    """The practice rolls on a copy of its green's model: the copy carries the law (a numeric), so it still rolls."""
    import copy
    import dataclasses

    scene = build_scene(get_preset("regulation", TRAVEL))
    twin = dataclasses.replace(scene, model=copy.copy(scene.model))
    ground.register(twin.model, scene.terrain, scene.cfg)
    d = probes.roll(twin, 1.83, (1.2, -1.6), 0.0, direction=(0.0, 1.0)).distance
    assert d == pytest.approx(probes.roll(scene, 1.83, (1.2, -1.6), 0.0, direction=(0.0, 1.0)).distance, rel=1e-9)


@pytest.mark.parametrize("deg", [13.0, 45.0])
def test_the_travel_law_rolls_alike_on_every_line(deg: float) -> None:
    """The body law's resistance depends on the line (a roll at 45 deg runs 29 % shorter, tests/test_physics.py);
    the travel law turns the ball's frame to its line, so a Stimpmeter roll runs the same in every direction."""
    import math

    from mjgolf.practice.green import practice_green

    level = practice_green(get_preset("golf", TRAVEL))
    a = math.radians(deg)
    along = probes.roll(level, 1.83, (1.0, 0.0), 0.0, direction=(1.0, 0.0)).distance
    off = probes.roll(level, 1.83, (1.0, 0.0), 0.0, direction=(math.cos(a), math.sin(a))).distance
    assert off == pytest.approx(along, rel=0.002) and along == pytest.approx(3.048, rel=0.03)


def _spun_stop(scene, quat) -> np.ndarray:
    """Where a ball landing at 4 m/s, 45 deg, with a tilted backspin, comes to rest, from its orientation `quat`."""
    r = float(scene.model.geom("ball").size[0])
    data = probes.launch_ball(scene, (1.0, 0.0, r + 0.05), (2.8, 0.0, -2.8), (15.0, -70.0, 5.0))
    qa = int(scene.model.joint("ball").qposadr[0])
    w_world = data.qvel[int(scene.model.joint("ball").dofadr[0]) + 3 :][:3].copy()
    data.qpos[qa + 3 : qa + 7] = quat
    body = np.empty(3)
    neg = np.empty(4)
    mujoco.mju_negQuat(neg, np.asarray(quat, float))
    mujoco.mju_rotVecQuat(body, w_world, neg)  # the same spin in the world, written in the turned body frame
    data.qvel[int(scene.model.joint("ball").dofadr[0]) + 3 :][:3] = body
    mujoco.mj_forward(scene.model, data)
    for _ in range(int(12.0 / scene.model.opt.timestep)):
        ground.follow(scene.model, data)
        mujoco.mj_step(scene.model, data)
    return data.qpos[qa : qa + 2].copy()


def test_a_spinning_ball_stops_where_it_would_whatever_its_orientation() -> None:
    from mjgolf.practice.green import practice_green

    turned = np.array([0.8, 0.3, -0.4, 0.33]) / np.linalg.norm([0.8, 0.3, -0.4, 0.33])
    travel = practice_green(get_preset("golf", TRAVEL))
    a, b = _spun_stop(travel, (1.0, 0.0, 0.0, 0.0)), _spun_stop(travel, turned)
    assert float(np.linalg.norm(a - b)) < 1e-3 and a[0] > 2.0
    body = practice_green(get_preset("golf"))
    a, b = _spun_stop(body, (1.0, 0.0, 0.0, 0.0)), _spun_stop(body, turned)
    assert float(np.linalg.norm(a - b)) > 0.02  # the body law's box-shaped resistance turns with the ball


def test_the_slide_ends_in_the_closed_form_roll_with_the_torque_only_in_contact() -> None:
    """A ball set down sliding at v0 skips on the turf: it is in the air for part of the slide. The friction's impulse
    over the slide is still mu m g T (the turf carries the weight on average), but under the travel law the rolling
    torque acts only for the time in contact, f T. The roll then comes at the closed form of tests/test_physics.py
    with mu_r f for mu_r: faster than the body law's, whose torque acts in the air too."""
    cfg = get_preset("regulation", TRAVEL)
    scene = build_scene(cfg)
    m, h = scene.model, scene.model.opt.timestep
    mu, g, r, v0 = cfg.terrain.friction, cfg.sim.gravity, cfg.ball.radius, 3.0
    data = probes.launch_ball(scene, (1.2, -1.6, r), (0.0, 0.0, 0.0))
    for _ in range(int(0.3 / h)):  # settle
        ground.follow(m, data)
        mujoco.mj_step(m, data)
    da, body = int(m.joint("ball").dofadr[0]), int(m.joint("ball").bodyid[0])
    data.qvel[da : da + 6] = (v0, 0.0, 0.0, 0.0, 0.0, 0.0)
    steps = touching = 0
    while abs(data.qvel[da] - data.qvel[da + 4] * r) > 1e-3 * v0 and steps < int(2.0 / h):
        ground.follow(m, data)
        mujoco.mj_step(m, data)
        steps += 1
        n = data.ncon
        pairs = m.geom_bodyid[np.r_[data.contact.geom1[:n], data.contact.geom2[:n]]]
        touching += bool(np.any(pairs == body))
    f = touching / steps
    assert 0.05 < f < 0.95  # it skips
    spin_up = (mu * g * r - cfg.terrain.rolling_friction * g * f) / (0.4 * r * r)
    assert data.qvel[da] == pytest.approx(v0 * r * spin_up / (mu * g + r * spin_up), rel=0.01)
