"""The datasheet mode (issue 15): ring tee, impact pose, whole-arm stroke, swing sysid, limits in the trial."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from mjgolf.config import get_preset
from mjgolf.errors import ConfigError
from mjgolf.methods import get_method
from mjgolf.robot import limits as L
from mjgolf.robot import ringtee, stroke
from mjgolf.scene.build import ball_start, build_strike_scene
from mjgolf.sysid import swingfit
from mjgolf.trial import play as trial
from mjgolf.trial.record import FailureClass, Outcome

DS = {"robot.limits": "datasheet"}


@pytest.fixture(scope="module")
def cfg():
    return get_preset("paper", DS)


@pytest.fixture(scope="module")
def st(cfg):
    return stroke.stroke_for(cfg)


def test_robot_group_keeps_the_paper_keys_and_checks_the_mode():
    assert get_preset("paper").key() == "35b014c9b654"  # the key of every cache and result before issue 15
    assert get_preset("paper", DS).key() != get_preset("paper").key()
    with pytest.raises(ConfigError, match="robot.limits must be one of paper, datasheet"):
        get_preset("paper", {"robot.limits": "kuka"})


def test_methods_per_mode():
    assert get_method("best", get_preset("paper", {"robot.limits": "datasheet"})).name == "swing"
    assert get_method("best", get_preset("paper")).name == "forward+yaw+place"
    with pytest.raises(ConfigError, match="does not run with robot.limits=datasheet"):
        get_method("ransac", get_preset("paper", {"robot.limits": "datasheet"}))
    with pytest.raises(ConfigError, match="needs robot.limits=datasheet"):
        get_method("swing", get_preset("paper"))


def test_ring_tee_holds_the_ball_and_touches_it_at_its_tips(cfg):
    c = ball_start(cfg)
    assert c[2] == pytest.approx(cfg.robot.ring_height + cfg.ball.radius)
    tips = ringtee.tip_positions(cfg.ball.radius, c)
    np.testing.assert_allclose(np.linalg.norm(tips - c, axis=1), cfg.ball.radius + ringtee.TIP_RADIUS, atol=1e-12)
    assert np.all(tips[:, 2] < c[2])  # below the equator: the normals hold the ball up
    scene = build_strike_scene(cfg)
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    assert m.geom("club_head").size[0] > 0 and "tee" not in [m.geom(i).name for i in range(m.ngeom)]
    q = m.jnt_qposadr[m.joint("ball").id]
    d.ctrl[:] = m.key("home").ctrl
    for _ in range(int(1.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    assert np.linalg.norm(d.qpos[q : q + 3] - c) < 2e-3  # still on the tee after 1 s


@pytest.mark.slow
def test_impact_pose_matches_forward_kinematics(st, cfg):
    """The IK pose puts the face centre at the contact point, the normal along n, the shaft across the plane."""
    for elev, az in ((74.0, 0.0), (72.0, 8.0), (76.0, -9.0)):
        e, a = math.radians(elev), math.radians(az)
        n = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
        q = st.impact_pose(n)
        assert q is not None
        p, R, _, _ = st.kinematics(q)
        np.testing.assert_allclose(p, ball_start(cfg) - cfg.ball.radius * n, atol=1e-5)
        np.testing.assert_allclose(R[:, 2], n, atol=1e-5)
        w = np.cross([0, 0, 1.0], n)
        assert abs(R[:, 0] @ w) < 1e-5 and R[:, 0][2] < 0  # toe down the launch plane
        assert st.collisions(q) == 0


def test_planned_stroke_is_within_the_limits(st):
    plan = st.plan(np.array([3.6, 0.0, 12.3]), q_start=np.array([*st.model.key("home").qpos[:9]]))
    lim = st.limits
    assert np.max(np.abs(plan.qd) / lim.velocity) <= 1.0
    assert np.all(plan.q >= lim.lower) and np.all(plan.q <= lim.upper)
    tau = plan.tau_ff  # inverse dynamics without gravity; gravity comes from the actuated compensation
    assert np.all(np.abs(tau[:, 2:]) < lim.torque[2:])
    # the planned head velocity at the impact points along the command
    n = plan.command / np.linalg.norm(plan.command)
    assert plan.v_head @ n / np.linalg.norm(plan.v_head) > 0.99


def test_launch_from_history_inverts_stokes_flight():
    """A ball at rest, a kick, then exact Stokes flight: the launch is the velocity after the kick."""
    g, alpha, dt = 9.81, 0.1, 0.0005
    v_kick = np.array([3.0, 0.2, 12.0])
    v = [np.zeros(3)] * 20
    t = np.arange(200) * dt
    decay = np.exp(-alpha * t)[:, None]
    gv = np.array([0, 0, -g / alpha])
    v += list(gv + (v_kick - gv) * decay)  # v(t) = v_inf + (v0 - v_inf) e^{-alpha t}, exact
    out = swingfit.launch_from_history(np.array(v), dt, g, alpha)
    assert out is not None
    np.testing.assert_allclose(out, v_kick, atol=1e-9)
    assert swingfit.launch_from_history(np.zeros((50, 3)), dt, g, alpha) is None


def test_swing_model_fits_and_inverts_a_quadratic():
    rng = np.random.default_rng(3)
    c = rng.uniform([3, -1, 11], [4, 1, 13], size=(200, 3))
    v = c * 0.97 + 0.01 * (c[:, [0]] - 3.5) ** 2 - 0.02
    model = swingfit.fit(c, v)
    assert model.rms < 1e-9
    target = np.array([3.6, 0.1, 12.2])
    cmd = model.invert(target)
    np.testing.assert_allclose(model.predict(cmd), target, atol=1e-8)


@pytest.mark.slow
def test_swing_collection_gives_launches_near_the_command(cfg):
    c, v, w = swingfit.collect(cfg, n=8, seed=99)
    assert len(c) == 8
    assert np.max(np.linalg.norm(v - c, axis=1)) < 0.1 * np.min(np.linalg.norm(c, axis=1))
    c2, v2, w2 = swingfit.collect(cfg, n=8, seed=99)
    np.testing.assert_array_equal(v, v2)  # deterministic


@pytest.mark.slow
def test_datasheet_trial_holes_within_limits_and_without_contacts(cfg):
    rec = trial.run("swing-nominal", (8.0, 0.0), cfg, 0, 1)
    assert rec.swing is not None
    assert rec.swing.peak_joint_speed_ratio <= 1.0 and rec.swing.peak_joint_torque_ratio <= 1.0
    assert rec.swing.robot_contacts == 0
    assert rec.swing.launch_err < 0.6
    assert rec.result in (Outcome.SUCCESS, Outcome.SHORT, Outcome.LONG, Outcome.LEFT, Outcome.RIGHT)


@pytest.mark.slow
def test_a_planted_command_over_the_limit_is_classified_not_clipped(cfg, monkeypatch):
    """Swing 1.6x faster than planned: the simulation clamps the torques, the record must say so."""
    original = stroke.Stroke.plan

    def fast(self, command, q_start=None):
        plan = original(self, command, q_start)
        k = plan.k_swing
        qd = plan.qd.copy()
        qd[k:] *= 1.6
        ctrl = self.controls(plan.q, qd, plan.tau_ff)
        return dataclasses.replace(plan, qd=qd, ctrl=ctrl)

    monkeypatch.setattr(stroke.Stroke, "plan", fast)
    rec = trial.run("swing-nominal", (8.0, 0.0), cfg, 0, 1)
    assert rec.swing.peak_joint_speed_ratio > 1.0 or rec.swing.peak_joint_torque_ratio > 1.0
    assert rec.result == Outcome.LIMIT_VIOLATION and not rec.success
    assert rec.failure_class == FailureClass.LIMIT_VIOLATION
    assert rec.judge is not None  # the judge's own verdict is kept beside it


def test_monitor_counts_a_club_in_the_ground(cfg):
    scene = build_strike_scene(cfg)
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    lim = L.read_limits(m)
    mon = L.LimitMonitor(m, lim)
    arm = [0.0, 1.9, 0.0, 0.0, 0.0, 0.0, 0.0]  # the arm bent down to the ground
    d.qpos[lim.qpos_adr[2:]] = arm
    d.ctrl[:7] = arm  # the servos hold the pose: no torque beyond gravity
    d.ctrl[7:] = d.qpos[lim.qpos_adr[:2]]
    mujoco.mj_forward(m, d)
    mon.observe(m, d)
    assert mon.contacts == 1 and mon.violation() == "collision" and "ground" in (mon.first_contact or "")


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--set", "robot.limits=datasheet", "--method", "ransac"], "does not run with robot.limits=datasheet"),
        (["--method", "swing"], "needs robot.limits=datasheet"),
        (["--set", "robot.limits=kuka"], "robot.limits must be one of paper, datasheet"),
        (["--set", "robot.limits=datasheet", "--world-set", "ball.mass=0.003"], "not supported with robot.limits"),
    ],
)
@pytest.mark.slow
def test_eval_refuses_a_method_of_the_other_mode_in_one_line(args, message, tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "mjgolf.eval", *args, "--n", "1", "--out", str(tmp_path / "run")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in proc.stderr
    assert not (tmp_path / "run").exists()
