"""The golf stroke with a gripping face (``physics.face_friction``, off in the presets): the swing model predicts the
launch spin, and the roll-in planner flies and bounces it (docs/golf.md, "Spin")."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from mjgolf.aim import rollin
from mjgolf.config import get_preset, parse_overrides
from mjgolf.scene.build import ball_start, build_scene
from mjgolf.sysid import swingfit
from mjgolf.trial.judge import judge

# the face grips (impratio 10, tests/test_spin.py), the spin keeps in the air, and the chip is launched lower: the
# face launches the ball some 7 deg below its normal
SPIN_SET = [
    "physics.face_friction=0.4",
    "physics.impratio=10",
    "physics.rolling_law=travel",
    "play.roll_elevation=32",
    "play.roll_retries=36,30",
]
HOLE = (7.8, 0.3)


@pytest.fixture(scope="module")
def spin_cfg():
    return get_preset("golf", parse_overrides(SPIN_SET))


def _quadratic(c: np.ndarray) -> np.ndarray:
    z = c - np.array([3.6, 0.0, 3.0])
    return np.column_stack([2.0 * z[:, 1], -60.0 - 9.0 * z[:, 0] + 4.0 * z[:, 2] ** 2, 0.5 * z[:, 0] * z[:, 1]])


def test_the_fit_recovers_a_planted_spin_law_and_its_inverse() -> None:
    rng = np.random.default_rng(4)
    c = rng.uniform([3.0, -0.6, 2.5], [4.2, 0.6, 3.5], size=(300, 3))
    v = 1.1 * c + 0.01
    m = swingfit.fit(c, v, _quadratic(c))
    assert m.spin_rms < 1e-9
    c0 = np.array([3.7, 0.2, 3.1])
    np.testing.assert_allclose(m.spin(c0), _quadratic(c0[None])[0], atol=1e-8)
    bias = np.array([0.02, -0.01, 0.0])
    law = m.spin_law(bias)
    np.testing.assert_allclose(law(m.predict(c0) + bias), _quadratic(c0[None])[0], atol=1e-6)
    back = swingfit.SwingModel.from_json(m.to_json())
    np.testing.assert_array_equal(back.spin_coef, m.spin_coef)


def test_a_frictionless_face_has_no_spin_model() -> None:
    rng = np.random.default_rng(5)
    c = rng.uniform([3.0, -0.6, 2.5], [4.2, 0.6, 3.5], size=(100, 3))
    m = swingfit.fit(c, 1.1 * c, np.full((100, 3), 1e-14))
    assert m.spin_coef is None and m.spin_law() is None and "spin_coef" not in m.to_json()
    np.testing.assert_array_equal(m.spin(c[0]), np.zeros(3))


@pytest.mark.slow
def test_the_gripping_face_backspins_and_the_box_is_aimed_at_the_design_launches(spin_cfg) -> None:
    c, v, w = swingfit.collect(spin_cfg, n=24, seed=8)
    assert len(c) == 24
    along = v[:, :2] / np.linalg.norm(v[:, :2], axis=1, keepdims=True)
    backspin = w[:, 0] * along[:, 1] - w[:, 1] * along[:, 0]  # -(w . (z x along)): positive for backspin
    assert np.all(backspin > 40.0)
    el = np.degrees(np.arcsin(v[:, 2] / np.linalg.norm(v, axis=1)))
    assert el.min() < 31.0 and el.max() > 35.0  # the launches span the design elevations 30-36 deg
    assert np.all(np.degrees(np.arcsin(c[:, 2] / np.linalg.norm(c, axis=1))) > el + 4.0)  # launched below the face


def _backspin(v: np.ndarray) -> np.ndarray:
    """80 rad/s of backspin about the horizontal axis across the launch `v`."""
    return -80.0 * np.cross([0.0, 0.0, 1.0], np.array([v[0], v[1], 0.0]) / math.hypot(v[0], v[1]))


def test_backspin_checks_the_chip_on_a_level_green(spin_cfg) -> None:
    """Through the bounce the turf's friction keeps the ball's angular momentum about the contact point, so a
    backspun ball leaves it slower, (v - (2/5) r w) / (7/5), and rolls out shorter."""
    from mjgolf.practice.green import practice_green

    level = practice_green(spin_cfg)
    v = 4.76 * np.array([math.cos(math.radians(32.0)), 0.0, math.sin(math.radians(32.0))])
    u = np.array([1.0, 0.0])
    bare = rollin.simulate_stop(level, ball_start(spin_cfg), v, u)
    spun = rollin.simulate_stop(level, ball_start(spin_cfg), v, u, _backspin(v))
    x_bare, x_spun = bare.along - level.hole_pos[0], spun.along - level.hole_pos[0]
    assert x_bare - x_spun > 0.8  # of a roll of about 5 m after the landing
    assert spun.landing[0] == pytest.approx(bare.landing[0], abs=1e-4)  # the flight is the same


@pytest.mark.slow
def test_the_spin_aware_shot_holes_in_the_planners_model(spin_cfg) -> None:
    planner = rollin.RollInPlanner(spin_cfg)
    p_ball, p_hole = ball_start(spin_cfg), np.array([*HOLE, 0.0])
    spun = planner.solve(p_ball, p_hole, _backspin)
    sc = build_scene(spin_cfg, HOLE)
    data = mujoco.MjData(sc.model)
    sc.reset(data)
    dof = int(sc.model.joint("ball").dofadr[0])
    data.qvel[dof : dof + 3] = spun.v0
    data.qvel[dof + 3 : dof + 6] = _backspin(spun.v0)  # the ball starts unrotated: its frame is the world's
    mujoco.mj_forward(sc.model, data)
    assert judge(sc.model, data, sc.hole_pos, spin_cfg).success
