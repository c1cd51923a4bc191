"""The golf studies' tools: replaying a run's trial (experiments/golf/replay_trial.py) and the planned-against-played
peaks of the strokes (experiments/golf/drive_check.py)."""

from __future__ import annotations

import pytest

from experiments.golf import drive_check as dc
from experiments.golf import replay_trial as rt
from mjgolf.run.eval import main as eval_main


def test_the_volatile_keys_are_dropped_at_every_depth():
    rec = {"a": 1, "timings": {"x": 1}, "judge": {"wall_time": 2.0, "b": [{"solve_time": 3, "c": 4}]}}
    assert rt.stable(rec) == {"a": 1, "judge": {"b": [{"c": 4}]}}


@pytest.fixture(scope="module")
def oracle_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "golf-oracle"
    args = ["--preset", "golf", "--method", "oracle", "--n", "2", "--seed", "5", "--jobs", "1", "--out", str(out)]
    assert eval_main(args) == 0
    return out


@pytest.mark.slow
def test_a_replayed_trial_is_its_record_and_a_change_shows(oracle_run, capsys):
    assert rt.main([str(oracle_run), "--method", "oracle", "--index", "1"]) == 0
    assert "record identical apart from timings" in capsys.readouterr().out
    assert rt.main([str(oracle_run), "--method", "oracle", "--index", "1", "--set", "play.roll_past=0.2"]) == 0
    assert "record changed apart from timings" in capsys.readouterr().out


@pytest.mark.slow
def test_a_trial_the_run_lacks_or_a_bad_override_is_one_line_and_exit_2(oracle_run, capsys):
    assert rt.main([str(oracle_run), "--method", "oracle", "--index", "7"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no 'oracle' record of index 7" in err[0]
    assert rt.main([str(oracle_run), "--method", "oracle", "--index", "0", "--set", "play.roll_past=-1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "play.roll_past" in err[0]


@pytest.mark.slow
def test_the_drive_check_refuses_an_oracle_run_without_robot_trials(oracle_run, tmp_path, capsys):
    assert dc.main([str(oracle_run), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "has no robot trial" in err[0]


def test_a_folder_that_is_no_run_is_one_line_and_exit_2(tmp_path, capsys):
    for main in (rt.main, dc.main):
        argv = [str(tmp_path / "nothing")] + (["--index", "0"] if main is rt.main else [])
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "is not a run folder" in err[0]


def test_the_table_counts_the_gap_and_the_refusals():
    rows = [
        dc.Peaks("best/0", True, (0.80, 0.85, 0.5), (0.81, 0.90, 0.6)),
        dc.Peaks("best/1", False, (0.97, 0.90, 0.5), (0.98, 0.99, 0.6)),
        dc.Peaks("best+practice/0", False, (0.90, 1.14, 0.5), (0.90, 1.19, 0.6)),
    ]
    lines = dc.table("run", rows)
    assert len(lines) == 2
    best, practice = lines
    assert "| `best` | 2 | 0.970 | 0.990 |" in best and best.endswith("| 1 / 1 / 0 |")
    assert "+0.070 / " in best and "/ +0.090 |" in best  # median and largest of the gaps 0.05 and 0.09
    assert practice.endswith("| 1 / 1 / 1 |")
