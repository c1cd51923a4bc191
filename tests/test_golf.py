"""The golf game: the wedge, the tee peg, the drives (armature, accelerations, torque-speed curve), the golfer's level
stroke within the limits, planted faults classified, the practice green's readings, the chosen shot."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from mjgolf.config import get_preset
from mjgolf.methods import get_method
from mjgolf.methods import swing as swing_method
from mjgolf.practice import green
from mjgolf.practice.tracking import TRACK_RATE, TrackFrames
from mjgolf.robot import limits as L
from mjgolf.robot import stroke
from mjgolf.robot.impact import level_head
from mjgolf.robot.swing import check_plan
from mjgolf.scene.build import ball_start, build_scene, build_strike_scene
from mjgolf.scene.flight import ball_state_at
from mjgolf.sysid.swingfit import swing_model
from mjgolf.trial import play as trial
from mjgolf.trial.record import FailureClass, Outcome


@pytest.fixture(scope="module")
def cfg():
    return get_preset("golf")


@pytest.fixture(scope="module")
def st(cfg):
    return stroke.stroke_for(cfg)


@pytest.fixture(scope="module")
def strike_scene(cfg):
    return build_strike_scene(cfg)


# ---------------------------------------------------------------------------------------------- the preset


def test_golf_preset_composes_the_pieces(cfg):
    reg = get_preset("regulation")
    assert (cfg.ball, cfg.hole, cfg.terrain, cfg.physics) == (reg.ball, reg.hole, reg.terrain, reg.physics)
    assert cfg.robot.limits == "golf" and cfg.play.mismatch == "realistic" and cfg.play.oracle_world
    assert get_method("best", cfg).name == "swing+read+rehearse"
    assert get_method("best+practice", cfg).name == "swing+practice"
    # the new fields leave the other presets' keys (and caches) as they were
    assert get_preset("paper").key() == "35b014c9b654"
    assert get_preset("regulation").key() == "dd5c2c4fbb11"


def test_wedge_in_the_compiled_scene_matches_its_specification(strike_scene):
    """Head 296 g, loft 56 deg to the square face (-y of the flange), 35.25 in from the grip's butt to the heel."""
    m = strike_scene.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert strike_scene.spec.geom("club_head").mass == pytest.approx(0.296)
    assert m.body_mass[m.body("club").id] == pytest.approx(0.296 + 0.120 + 0.050)  # head, shaft, grip
    club = m.body("club").id
    R_club = d.xmat[club].reshape(3, 3)
    n = d.site_xmat[m.site("club_face").id].reshape(3, 3)[:, 2]
    n_club = R_club.T @ n  # the face normal in the club frame
    # the loft: the normal's angle from the square face's normal (-y) in the plane of the soled club's vertical
    assert math.degrees(math.acos(-n_club[1])) == pytest.approx(56.0, abs=1e-3)
    face = R_club.T @ (d.site_xpos[m.site("club_face").id] - d.xpos[club])
    assert face[2] == pytest.approx(0.895, abs=0.005)  # 35.25 in along the shaft


def test_armature_and_accelerations_are_the_sourced_values(strike_scene):
    m = strike_scene.model
    arm = [m.dof_armature[m.joint(f"joint{i}").dofadr[0]] for i in range(1, 8)]
    # rotor inertia x gear ratio^2 (RobotLocomotion/models iiwa14 estimates)
    np.testing.assert_allclose(arm, [1.321e-4 * 160**2] * 4 + [1.321e-4 * 100**2] + [4.54e-5 * 160**2] * 2, rtol=2e-3)
    lim = L.read_limits(m)
    np.testing.assert_allclose(lim.acceleration[2:], [8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72])  # Larsen 2019


def test_torque_speed_curve_against_its_closed_form(strike_scene):
    lim = L.read_limits(strike_scene.model)
    top = lim.velocity
    for frac, expect in ((0.0, 1.0), (0.6, 1.0), (0.8, 0.75), (1.0, 0.5), (1.2, 0.25)):
        got = lim.torque_limit(frac * top)[2:] / lim.torque[2:]
        np.testing.assert_allclose(got, expect, atol=1e-12)
    assert np.all(np.isinf(lim.torque_limit(top)[:2]))  # the base slides have no torque limit
    flat = L.read_limits(build_strike_scene(get_preset("paper", {"robot.limits": "datasheet"})).model)
    np.testing.assert_array_equal(flat.torque_limit(flat.velocity), flat.torque)  # no curve: the flat datasheet


def test_ball_rests_on_the_peg_at_its_height_and_the_peg_lets_the_club_through(cfg):
    scene = build_scene(cfg)
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    c0 = ball_start(cfg)
    assert c0[2] - cfg.ball.radius == pytest.approx(cfg.robot.peg_height) and cfg.robot.peg_height <= 0.05
    for _ in range(1000):
        mujoco.mj_step(m, d)
    adr = m.jnt_qposadr[m.joint("ball").id]
    assert np.linalg.norm(d.qpos[adr : adr + 3] - c0) < 2e-3  # it sits on the peg (sinks into its contact only)
    head, tee = m.geom("club_head"), m.geom("tee")
    assert not (head.contype & tee.conaffinity or tee.contype & head.conaffinity)  # a knocked peg is no contact
    ground = m.geom("robot_ground")
    assert head.contype & ground.conaffinity and not (ground.contype & m.geom("ball").conaffinity)


# ---------------------------------------------------------------------------------------------- the stroke


def test_level_impact_pose_against_forward_kinematics(st, cfg):
    c = st.nominal_launch()
    n = c / np.linalg.norm(c)
    q = st.impact_pose(n)
    p, R, _, _ = st.kinematics(q)
    np.testing.assert_allclose(p, ball_start(cfg) - cfg.ball.radius * n, atol=1e-5)
    np.testing.assert_allclose(R[:, 2], n, atol=1e-5)  # the face square to the launch: its loft, less the lean
    v_head = level_head(c, st.k)
    assert abs(v_head[2]) < 1e-12  # the head travels level through the ball
    assert np.linalg.norm(c) == pytest.approx(st.k * v_head @ n)  # the impulse law gives the launch speed


def test_planned_golf_stroke_is_within_the_limits_and_clear_of_the_turf(st):
    plan = st.plan(st.nominal_launch())
    chk = check_plan(st.model, st.limits, plan.swing)
    assert chk.ok  # speeds, accelerations, and torques under the torque-speed curve (mj_inverse with armature)
    assert min(st.head_clearance(q) for q in plan.swing.q[::4]) >= 0.015 - 1e-9
    assert st.collisions(plan.q_star) == 0


def test_monitor_classifies_torque_over_the_curve_and_a_base_jerk(strike_scene):
    m = strike_scene.model
    d = mujoco.MjData(m)
    strike_scene.reset(d)
    lim = L.read_limits(m)
    mon = L.LimitMonitor(m, lim, drives=True)
    mujoco.mj_forward(m, d)
    mon.observe(m, d)
    assert mon.violation() is None
    # joint 6 at its top speed, applying 0.8 of its peak: under the flat datasheet, over the curve (0.5 there)
    d.qvel[lim.dof_adr[7]] = lim.velocity[7]
    d.qfrc_actuator[lim.dof_adr[7]] = 0.8 * lim.torque[7]
    mon._observe_drives(d)
    assert mon.applied_ratio == pytest.approx(1.6) and mon.violation() == L.LIMIT_VIOLATION
    mon2 = L.LimitMonitor(m, lim, drives=True)
    for k in range(40):  # the base speeds up at 3 m/s^2, three times its limit
        d.qvel[:] = 0.0
        d.qvel[lim.dof_adr[0]] = 3.0 * k * m.opt.timestep
        d.qfrc_actuator[:] = 0.0
        mon2._observe_drives(d)
    assert mon2.base_accel_ratio == pytest.approx(3.0) and mon2.violation() == L.LIMIT_VIOLATION


@pytest.mark.slow
def test_golf_trial_holes_within_limits(cfg):
    rec = trial.run("swing", (8.0, 0.0), cfg, 0, 1)
    assert rec.swing.peak_joint_speed_ratio <= 1.0 and rec.swing.peak_applied_torque_ratio <= 1.0
    assert rec.swing.peak_base_accel_ratio <= 1.0 and rec.swing.robot_contacts == 0
    assert rec.result == Outcome.SUCCESS


@pytest.mark.slow
def test_planted_over_speed_swing_is_classified_not_clipped(cfg, monkeypatch):
    """The monitor's test: the planner's own check of the drives (tests/test_plancheck.py) is taken out, else it
    refuses the planted stroke and plays the least demanding one; the swing model is fitted on the true strokes."""
    swing_model(cfg)
    monkeypatch.setattr(swing_method, "drive_law", lambda *args: None)
    original = stroke.Stroke.plan

    def fast(self, command, q_start=None):
        plan = original(self, command, q_start)
        qd = plan.qd.copy()
        qd[plan.k_swing :] *= 1.5
        return dataclasses.replace(plan, qd=qd, ctrl=self.controls(plan.q, qd, plan.tau_ff))

    monkeypatch.setattr(stroke.Stroke, "plan", fast)
    rec = trial.run("swing", (8.0, 0.0), cfg, 0, 1)
    assert rec.result == Outcome.LIMIT_VIOLATION and rec.failure_class == FailureClass.LIMIT_VIOLATION
    assert rec.judge is not None


@pytest.mark.slow
def test_planted_turf_strike_is_a_collision(cfg, monkeypatch):
    """The stroke aimed 25 mm lower (the ball's contact point under the ball): the head meets the turf."""
    original = stroke.Stroke.impact_pose

    def low(self, n, q0=None):
        saved = self.ball
        self.ball = saved - np.array([0.0, 0.0, 0.025])
        try:
            return original(self, n, q0)
        finally:
            self.ball = saved

    monkeypatch.setattr(stroke.Stroke, "impact_pose", low)
    rec = trial.run("swing", (8.0, 0.0), cfg, 0, 1)
    assert rec.result == Outcome.COLLISION and "robot_ground" in (rec.swing.first_contact or "")


# ---------------------------------------------------------------------------------------------- practice


def _track(t: np.ndarray, p: np.ndarray, rng: np.random.Generator, sigma: float = 1e-3) -> TrackFrames:
    return TrackFrames(t, p + sigma * rng.standard_normal(p.shape), sigma)


def test_roll_deceleration_read_through_noise_and_a_tilted_tracker():
    rng = np.random.default_rng(7)
    t = np.arange(0.0, 6.0, 1.0 / TRACK_RATE)
    a, v0 = 0.55, 3.0
    t_stop = v0 / a
    s = np.where(t < t_stop, v0 * t - 0.5 * a * t**2, 0.5 * v0 * t_stop)
    p = np.column_stack([s, 0.2 * s, 0.0213 + 0.0009 * s])  # a tracker tilted by 0.05 deg
    p[t < 0.3, 2] += 0.05 * np.sin(np.pi * t[t < 0.3] / 0.3)  # a hop at the start
    got = green.estimate_roll_decel(_track(t, p, rng))
    assert got == pytest.approx(a * math.sqrt(1.04), rel=3e-3)  # the run along the line is sqrt(1.04) s


def test_bounce_threshold_scales_with_the_trackers_noise():
    """At 3 mm of noise a fixed 5 mm threshold calls frames all along the roll airborne, so no roll is left to fit
    (NaN); five of the frames' own sigmas keep the roll and read its deceleration."""
    rng = np.random.default_rng(11)
    t = np.arange(0.0, 6.0, 1.0 / TRACK_RATE)
    a, v0 = 0.55, 3.0
    s = np.where(t < v0 / a, v0 * t - 0.5 * a * t**2, 0.5 * v0**2 / a)
    p = np.column_stack([s, 0.0 * s, np.full_like(s, 0.0213)])
    hop = (t > 0.2) & (t < 0.5)
    p[hop, 2] += 0.04 * np.sin(np.pi * (t[hop] - 0.2) / 0.3)
    assert green.estimate_roll_decel(_track(t, p, rng, sigma=3e-3)) == pytest.approx(a, rel=0.01)


def test_tracker_noise_is_the_configs(cfg, st):
    """The practice green's frames carry ``play.tracker_sigma`` of white noise; the default is the tracker's 1 mm."""
    from mjgolf.config import override
    from mjgolf.practice.tracking import TRACK_SIGMA

    assert cfg.play.tracker_sigma == TRACK_SIGMA
    noisy = override(cfg, {"play.tracker_sigma": 0.004})
    rig = green.GreenRig(
        noisy, noisy, None, st.limits, np.random.default_rng(1), np.random.default_rng(2), green.TrackerBias()
    )
    ts = np.arange(0.0, 3.0, 0.001)
    frames = rig._frames(ts, np.column_stack([ts, 0.0 * ts, np.full_like(ts, 0.02)]), 0.0)
    assert frames.sigma == 0.004 and np.std(frames.pos[:, 1]) == pytest.approx(0.004, rel=0.1)


def test_launch_read_with_the_quadratic_drag(cfg):
    rng = np.random.default_rng(3)
    v0, p0 = np.array([4.0, 0.4, 3.4]), np.array([0.0, 0.0, 0.07])
    t = 0.001 + np.arange(60) / TRACK_RATE
    pos = ball_state_at(cfg, p0, v0, t).pos
    p_hat, v_hat = green.estimate_launch_drag(_track(t, pos, rng), 0.0, cfg)
    assert np.linalg.norm(v_hat - v0) < 0.01 and np.linalg.norm(p_hat - p0) < 0.002


@pytest.mark.slow
def test_practice_green_reads_a_slower_green(cfg):
    """The practice green of a world whose rolling resistance is 0.85 of the model's reads that ratio."""
    world = dataclasses.replace(
        cfg, terrain=dataclasses.replace(cfg.terrain, rolling_friction=0.85 * cfg.terrain.rolling_friction)
    )
    scene = green.practice_green(world)
    assert scene.terrain is not None and green.practice_green_cfg(world).terrain.bump_std == 0.0
    st = stroke.stroke_for(cfg)
    plan = st.plan(st.nominal_launch())
    rig = green.GreenRig(
        cfg, world, None, st.limits, np.random.default_rng(1), np.random.default_rng(2), green.TrackerBias()
    )
    ball = green.BallPlacement((0.0, 0.0, 0.0), cfg.ball.restitution, cfg.ball.mass)
    r = rig.swing(plan.ctrl, plan.q[0], st.nominal_launch(), ball)
    assert r.factor == pytest.approx(0.85, rel=0.01) and r.peak_ratio <= 1.0 and r.contacts == 0


@pytest.mark.slow
def test_chosen_shot_holes_in_the_planners_own_model(cfg):
    from mjgolf.aim.planner import planner_for
    from mjgolf.aim.rollin import _open_scene, simulate_holed

    planner = planner_for(cfg)
    hole = build_scene(cfg, (8.4, -0.6)).hole_pos
    sol, choice = planner.choose(ball_start(cfg), hole, 0.02)
    assert 0 <= choice.chosen < len(choice.candidates) and choice.candidates[choice.chosen].p_hole > 0.5
    assert max(c.p_hole for c in choice.candidates) == choice.candidates[choice.chosen].p_hole
    scene = _open_scene(cfg, (round(float(hole[0]), 9), round(float(hole[1]), 9)))
    assert simulate_holed(scene, ball_start(cfg), sol.v0)
