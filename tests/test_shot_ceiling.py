"""The shot-ceiling study (experiments/golf/shot_ceiling.py): a green-blind plan at each elevation, struck perfectly."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from experiments.golf import shot_ceiling as sc
from mjgolf.config import get_preset
from mjgolf.trial.play import run
from mjgolf.world import perturbation as world

HOLE = (7.6, 0.4)


def _trial(level: str):
    cfg = get_preset("golf")
    p = world.trial_perturbation(level, 21, 0, cfg)
    return cfg, run("oracle", HOLE, cfg, 0, 21, world_cfg=cfg, perturbation=p)


def test_at_elevation_plans_that_elevation_alone():
    cfg = sc.at_elevation(get_preset("golf"), 48.0)
    assert cfg.play.roll_elevation == 48.0 and cfg.play.roll_retries == ()
    assert get_preset("golf").play.roll_retries  # the preset itself keeps its alternatives


@pytest.mark.slow
def test_in_the_models_own_world_every_elevation_holes():
    """With no world apart, the plan is the world's own launch: a perfect strike of it must hole at each
    elevation, and the pitch must carry further than the chip (it rolls less)."""
    cfg, rec = _trial("none")
    c = sc._one((cfg, cfg, rec, (40.0, 56.0)))
    assert c.holed == (True, True)
    assert c.green_factor == pytest.approx(1.0)
    assert c.carry[1] > c.carry[0] + 0.5
    assert c.speed[1] > c.speed[0]
    assert c.distance == pytest.approx(math.hypot(*(np.asarray(HOLE) - sc.ball_start(cfg)[:2])), abs=1e-9)


@pytest.mark.slow
def test_a_much_slower_green_leaves_the_chip_short():
    """A world whose green is 40 % slower than the model's: the model's chip plan no longer holes."""
    cfg, rec = _trial("none")
    slow = dataclasses.replace(
        rec,
        perturbation=dataclasses.replace(rec.perturbation, rolling_friction=1.4 * rec.perturbation.rolling_friction),
    )
    assert sc._one((cfg, cfg, slow, (40.0,))).holed == (False,)


def test_the_table_counts_by_elevation_and_green():
    rows = [
        sc.Ceiling(0, 1.00, (True, True), (5.0, 6.0), (2.5, 4.0), 8.0),
        sc.Ceiling(1, 1.20, (False, True), (5.2, 6.2), (2.6, 4.1), 8.0),
        sc.Ceiling(2, 0.90, (True, False), (5.1, 6.1), (2.7, 4.2), 8.0),
    ]
    text = sc.table(rows, (40.0, 56.0))
    r40 = next(r for r in text.splitlines() if r.startswith("| 40 deg"))
    r56 = next(r for r in text.splitlines() if r.startswith("| 56 deg"))
    assert "| 2/3 [" in r40 and r40.endswith("| 1/1 | 0/1 |")
    assert "| 2/3 [" in r56 and r56.endswith("| 1/1 | 1/1 |")
    assert "5.10 m/s" in r40 and "2.60 m" in r40 and "5.40 m" in r40  # medians: speed, carry, roll 8 - 2.6


def test_bad_elevations_are_one_line_and_exit_2(tmp_path, capsys):
    for bad in ("40,high", "95", ""):
        assert sc.main([str(tmp_path), "--elevations", bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--elevations must be degrees in (0, 90)" in err[0]


def test_a_folder_that_is_no_run_is_one_line_and_exit_2(tmp_path, capsys):
    assert sc.main([str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a run folder" in err[0]
