"""The speed-bias study (experiments/golf/speed_bias.py): a trial's launch, scaled, replayed in its world."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from experiments.golf import speed_bias as sb
from mjgolf.config import get_preset
from mjgolf.trial.play import run
from mjgolf.world import perturbation as world

HOLE = (7.6, 0.4)


@pytest.fixture(scope="module")
def oracle_trial():
    """A golf oracle trial, played in a drawn `realistic` world (the world's own exact launch)."""
    cfg = get_preset("golf")
    p = world.trial_perturbation("realistic", 21, 0, cfg)
    return cfg, run("oracle", HOLE, cfg, 0, 21, world_cfg=cfg, perturbation=p)


@pytest.mark.slow
def test_the_replay_at_its_own_launch_reproduces_the_trial(oracle_trial):
    cfg, rec = oracle_trial
    holed, final = sb.replay(cfg, rec, np.asarray(rec.v0, float))
    assert holed == rec.success
    np.testing.assert_array_equal(final, np.asarray(rec.final_pos, float))


@pytest.mark.slow
def test_a_much_softer_replay_stops_short_in_the_same_world(oracle_trial):
    cfg, rec = oracle_trial
    holed, final = sb.replay(cfg, rec, 0.8 * np.asarray(rec.v0, float))
    assert not holed
    to_hole = np.asarray(rec.hole[:2]) - final[:2]
    assert float(np.linalg.norm(to_hole)) > 0.5  # a fifth slower leaves it well short, not in or past
    assert float(to_hole @ np.asarray(rec.hole[:2])) > 0  # short: the hole still lies ahead


def test_the_table_counts_each_bias_and_the_agreement():
    reps = [
        sb.Replay(0, True, 1.0, (False, True, True)),
        sb.Replay(1, False, 1.2, (False, False, True)),
        sb.Replay(2, False, 0.9, (True, True, False)),
    ]
    text = sb.table(reps, (-0.01, 0.0, 0.01))
    rows = [r for r in text.splitlines() if r.startswith("| 0.99") or r.startswith("| 1.0")]
    assert [r.split(" | ")[1].split(" ")[0] for r in rows] == ["1/3", "2/3", "2/3"]
    assert "holed 1/3" in text
    assert "agrees with the trial's verdict in 2/3" in text  # 0 holed and 1 missed both times; 2 differs


def test_the_strikes_speed_and_direction_are_replayed_apart():
    plan, strike = np.array([4.0, 0.0, 3.0]), np.array([3.9, 0.1, 3.1])
    rec = SimpleNamespace(v0=tuple(plan), swing=SimpleNamespace(v_launch=tuple(strike)))
    speed, direction = sb.launch_of(rec, "strike-speed"), sb.launch_of(rec, "strike-direction")
    assert np.linalg.norm(speed) == pytest.approx(np.linalg.norm(strike))
    np.testing.assert_allclose(speed / np.linalg.norm(speed), plan / np.linalg.norm(plan))
    assert np.linalg.norm(direction) == pytest.approx(np.linalg.norm(plan))
    np.testing.assert_allclose(direction / np.linalg.norm(direction), strike / np.linalg.norm(strike))
    np.testing.assert_array_equal(sb.launch_of(rec, "strike"), strike)
    np.testing.assert_array_equal(sb.launch_of(rec, "plan"), plan)


def test_a_folder_that_is_no_run_is_one_line_and_exit_2(tmp_path, capsys):
    assert sb.main([str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a run folder" in err[0]


def test_a_bad_launch_is_one_line_and_exit_2(tmp_path, capsys):
    assert sb.main([str(tmp_path), "--launch", "dream"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--launch must be one of strike, plan" in err[0]


def test_another_studys_folder_is_refused(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "replays.jsonl").write_text(json.dumps({"index": 0, "success": True, "green_factor": 1.0, "holed": []}))
    (out / "study.json").write_text(json.dumps({"run": "elsewhere"}))
    run_ = (tmp_path, {}, [])
    (tmp_path / "config.json").write_text(json.dumps({"run": {"preset": "golf"}}))
    with pytest.raises(sb.StudyFolderError, match="another study"):
        sb.study(run_, "best", "strike", out)
