"""A stroke's planned demand on the drives (mjgolf.robot.plancheck) and the shot choice that refuses it."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from mjgolf.aim.planner import planner_for
from mjgolf.config import get_preset, override
from mjgolf.errors import PreHitInfeasible
from mjgolf.robot import plancheck, stroke
from mjgolf.scene.build import ball_start, build_scene
from mjgolf.trial import play as trial

HOLE = (8.4, -0.6)


@pytest.fixture(scope="module")
def st():
    """The golf preset's stroke (its config: ``st.cfg``)."""
    return stroke.stroke_for(get_preset("golf"))


@pytest.fixture(scope="module")
def cfg(st):
    return st.cfg


def _home(cfg, st):
    scene = build_scene(cfg, HOLE)
    data = mujoco.MjData(scene.model)
    scene.reset(data)
    return data.qpos[st.limits.qpos_adr].copy()


def test_gravity_compensation_is_the_bias_of_the_arm_at_rest(st):
    """Every arm body and the club are compensated, so at rest the actuators carry the whole gravity bias."""
    q = st.plan(st.nominal_launch()).q[::400]
    g = plancheck.gravity_torque(st, q)
    m, lim = st.model, st.limits
    d = mujoco.MjData(m)
    arm = np.isfinite(lim.torque)
    for k in range(len(q)):
        d.qpos[lim.qpos_adr] = q[k]
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        np.testing.assert_allclose(g[k, arm], d.qfrc_bias[lim.dof_adr][arm], rtol=1e-9, atol=1e-9)
    assert np.all(g[:, ~arm] == 0.0)  # the base slides carry no compensation
    assert np.max(np.abs(g[:, arm])) > 10.0  # N m: the arm's weight is felt


def test_a_planted_over_speed_and_over_torque_plan_is_read_over_the_drives(st):
    """The plan the monitor's planted fault plays (test_golf.py: the swing 1.5 times too fast), and a feed-forward
    over the curve: read from the plan, before any step is played."""
    plan = st.plan(st.nominal_launch())
    nominal = plancheck.planned_peak(st, plan)
    assert nominal.ratio < 1.0
    assert nominal.speed == pytest.approx(float(np.max(np.abs(plan.qd) / st.limits.velocity)), rel=1e-12)
    qd = plan.qd.copy()
    qd[plan.k_swing :] *= 1.5
    fast = plancheck.planned_peak(st, dataclasses.replace(plan, qd=qd))
    assert fast.speed == pytest.approx(1.5 * nominal.speed, rel=1e-9) and fast.ratio > 1.0
    k = int(np.argmax(np.abs(plan.tau_ff[:, 7])))  # joint 6's hardest row
    tau = plan.tau_ff.copy()
    tau[k, 7] = 1.2 * st.limits.torque_limit(plan.qd[k])[7] - plancheck.gravity_torque(st, plan.q[k : k + 1])[0, 7]
    heavy = plancheck.planned_peak(st, dataclasses.replace(plan, tau_ff=tau))
    assert heavy.applied == pytest.approx(1.2, rel=1e-9)


def test_the_drive_law_is_off_at_margin_0_and_inf_where_no_stroke_plans(st, monkeypatch):
    assert get_preset("golf").play.drive_margin == 0.95  # the preset checks its candidates' strokes
    off = override(get_preset("golf"), {"play.drive_margin": 0.0})
    assert plancheck.drive_law(SimpleNamespace(cfg=off), lambda v: v, np.zeros(9)) is None

    def refuse(command, q_start=None):
        raise PreHitInfeasible("no impact pose")

    law = plancheck.drive_law(st, lambda v: v, np.zeros(9))
    monkeypatch.setattr(st, "plan", refuse)
    assert law(np.array([4.0, 0.0, 3.0])) == math.inf


@pytest.mark.slow
def test_the_planned_peak_foretells_the_played_one_in_the_models_world(cfg, st):
    rec = trial.run("swing", (8.0, 0.0), cfg, 0, 1)
    pk = plancheck.planned_peak(st, st.plan(np.asarray(rec.swing.command), q_start=_home(cfg, st)))
    assert pk.speed == pytest.approx(rec.swing.peak_joint_speed_ratio, abs=0.02)
    assert pk.applied == pytest.approx(rec.swing.peak_applied_torque_ratio, abs=0.06)
    assert pk.base_accel <= rec.swing.peak_base_accel_ratio + 1e-9  # the servos' transients come on top
    choice = rec.swing.shot_choice
    assert choice.candidates[choice.chosen].drive_ratio == pytest.approx(pk.ratio, rel=1e-9)


def _elevation(v: np.ndarray) -> float:
    return math.degrees(math.atan2(v[2], math.hypot(v[0], v[1])))


@pytest.mark.slow
def test_the_choice_refuses_a_candidate_beyond_the_drives(cfg):
    """A planted drive law: the preset's first elevation (40 deg) plans over the drives, the others within."""
    planner = planner_for(cfg)
    hole = build_scene(cfg, HOLE).hole_pos

    def drives(v):
        return 1.3 if abs(_elevation(v) - 40.0) < 0.5 else 0.6

    sol, choice = planner.choose(ball_start(cfg), hole, 0.02, drives=drives)
    assert choice.candidates[0].elevation == 40.0 and choice.candidates[0].drive_ratio == 1.3
    assert choice.chosen != 0 and abs(_elevation(sol.v0) - 40.0) > 1.0
    assert "refused for the drives: 40 deg (planned peak 1.30 > 0.95)" in choice.reason

    def all_over(v):
        return {40: 1.4, 44: 1.2, 38: 1.3}[round(_elevation(v))]

    sol, choice = planner.choose(ball_start(cfg), hole, 0.02, drives=all_over)
    assert len(choice.candidates) == 3 and choice.candidates[choice.chosen].elevation == 44.0
    assert choice.reason.startswith("every candidate's stroke plans beyond the drives; the least demanding")
