"""The ball-less rehearsal (mjgolf.robot.rehearse): planted drive gains read from a noisy drive log, and the
corrected stroke meets the ball as the plan does."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from mjgolf.config import get_preset
from mjgolf.robot import rehearse, stroke
from mjgolf.scene.build import build_scene
from mjgolf.trial import play
from mjgolf.world import perturbation as world
from mjgolf.world.apply import apply_model, club_file

HOLE = (8.4, -0.6)
PLANTED = (0.95, 1.04, 1.08, 0.97, 1.02, 0.93, 1.05)  # within 1.6 standard deviations of `realistic`


@pytest.fixture(scope="module")
def st():
    return stroke.stroke_for(get_preset("golf"))


def _world(st, gains, q_noise):
    """A world apart whose arm drives have `gains` and joint sensors of noise `q_noise` (rad), its home pose, and
    the nominal stroke from there."""
    cfg = st.cfg
    scene = build_scene(cfg, HOLE)
    p = dataclasses.replace(
        world.Perturbation.identity(cfg),
        servo_gain_scale=tuple(gains),
        q_noise=q_noise,
        qd_noise=world.qd_from_q_noise(q_noise),
    )
    apply_model(scene.model, p, club=club_file(cfg))
    data = mujoco.MjData(scene.model)
    scene.reset(data)
    q_home = data.qpos[st.limits.qpos_adr].copy()
    return scene, data, p, q_home, st.plan(st.nominal_launch(), q_start=q_home)


@pytest.fixture(scope="module")
def trial(st):
    return _world(st, PLANTED, 1e-4)  # the `realistic` sensors


def _head_at_impact(model, st, q_home, plan):
    """The club face's linear velocity (world) at the planned impact, played with no contact and exact sensors."""
    m = rehearse._dry(model)
    d = mujoco.MjData(m)
    d.qpos[st.limits.qpos_adr] = q_home
    mujoco.mj_forward(m, d)
    for k in range(plan.k_impact):
        d.ctrl[:] = plan.ctrl[k]
        mujoco.mj_step(m, d)
    v = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, m.site("club_face").id, v, 0)
    return v[3:]


def test_the_rehearsal_reads_planted_gains_through_noisy_sensors(st, trial):
    scene, data, p, q_home, plan = trial
    before = (data.qpos.copy(), data.qvel.copy())
    r = rehearse.rehearse(st, plan, scene.model, q_home, p, np.random.default_rng(7))
    np.testing.assert_allclose(r.gains[:6], PLANTED[:6], atol=3e-3)
    assert abs(r.gains[6] - PLANTED[6]) < 0.03  # the last wrist joint, hardly loaded, leans on its prior
    assert r.residual < 3 * p.q_noise  # what is left is about the encoders' noise
    np.testing.assert_array_equal(data.qpos, before[0])  # the trial's own state is untouched
    np.testing.assert_array_equal(data.qvel, before[1])


def test_nominal_drives_read_as_nominal(st):
    scene, _, p, q_home, plan = _world(st, (1.0,) * 7, 0.0)
    r = rehearse.rehearse(st, plan, scene.model, q_home, p, np.random.default_rng(0))
    np.testing.assert_allclose(r.gains, 1.0, atol=1e-3)


def test_the_corrected_stroke_meets_the_ball_as_planned(st, trial):
    """In the planted world the nominal controls miss the head's planned velocity; corrected for the gains read,
    they meet it."""
    scene, _, p, q_home, plan = trial
    v_model = _head_at_impact(st.model, st, q_home, plan)
    v_world = _head_at_impact(scene.model, st, q_home, plan)
    r = rehearse.rehearse(st, plan, scene.model, q_home, p, np.random.default_rng(8))
    v_fixed = _head_at_impact(scene.model, st, q_home, rehearse.corrected_plan(st, plan, r.gains))

    def angle(a, b):
        return float(np.degrees(np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1))))

    assert angle(v_world, v_model) > 0.2  # deg: the planted drives turn the head's path
    assert abs(np.linalg.norm(v_world) / np.linalg.norm(v_model) - 1) > 2e-3
    assert angle(v_fixed, v_model) < 0.03
    assert abs(np.linalg.norm(v_fixed) / np.linalg.norm(v_model) - 1) < 1e-3


@pytest.mark.slow
def test_the_rehearsed_trial_strikes_as_planned_where_the_unrehearsed_misses(st) -> None:
    """A world whose arm drives are off by `PLANTED` (sensors exact, everything else the model's): ``swing+read``'s
    launch misses its plan; ``swing+read+rehearse`` reads the planted gains in its record and launches close to its
    plan. The rehearsal leaves the trial's ball alone: its green read and its planned launch are the same."""
    cfg = st.cfg
    p = dataclasses.replace(world.Perturbation.identity(cfg), servo_gain_scale=PLANTED)
    plain = play.run("swing+read", HOLE, cfg, 0, 1, world_cfg=cfg, perturbation=p)
    rehearsed = play.run("swing+read+rehearse", HOLE, cfg, 0, 1, world_cfg=cfg, perturbation=p)
    assert plain.swing.rehearsal is None
    r = rehearsed.swing.rehearsal
    np.testing.assert_allclose(r.gains[:6], PLANTED[:6], atol=2e-3)
    assert rehearsed.swing.green_read == plain.swing.green_read
    np.testing.assert_array_equal(rehearsed.v0, plain.v0)
    assert plain.swing.launch_err > 0.02  # m/s
    assert rehearsed.swing.launch_err < 0.3 * plain.swing.launch_err
