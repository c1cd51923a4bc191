"""The green-read study (experiments/golf/green_read.py): a plan on the world's green speed, replayed in its world."""

from __future__ import annotations

import dataclasses

import pytest

from experiments.golf import green_read as gr
from experiments.golf import speed_bias as sb
from mjgolf.config import get_preset
from mjgolf.trial.play import run
from mjgolf.world import perturbation as world

HOLE = (7.6, 0.4)


@pytest.mark.slow
def test_a_much_slower_green_read_exactly_still_holes():
    """The shot-ceiling study's slow green (40 % slower) leaves the model's plan short; planned on the green read
    exactly it holes, and a read 20 % too fast leaves it short again."""
    cfg = get_preset("golf")
    p = world.trial_perturbation("none", 21, 0, cfg)
    rec = run("oracle", HOLE, cfg, 0, 21, world_cfg=cfg, perturbation=p)
    slow = dataclasses.replace(rec, perturbation=dataclasses.replace(p, rolling_friction=1.4 * p.rolling_friction))
    r = gr._one((cfg, cfg, slow, (0.0, -0.2)))
    assert r.green_factor == pytest.approx(1.4)
    assert r.perfect == (True, False) and r.own == r.perfect  # the oracle has no strike of its own


def test_the_table_counts_each_error_and_strike():
    rows = [
        gr.Read(0, False, 1.00, (True, True), (True, False)),
        gr.Read(1, True, 1.20, (True, False), (False, False)),
        gr.Read(2, False, 0.90, (False, True), (False, True)),
    ]
    text = gr.table(rows, (0.0, 0.025))
    lines = [ln for ln in text.splitlines() if ln.startswith("| +")]
    assert lines[0].startswith("| +0.0 % | perfect | 2/3") and "| 1/1 [" in lines[0]
    assert lines[1].startswith("| +0.0 % | the trial's own | 1/3")
    assert lines[2].startswith("| +2.5 % | perfect | 2/3") and lines[3].startswith("| +2.5 % | the trial's own | 1/3")
    assert "holed 1/3" in text
    assert sb.floats_within("0,0.025", -0.5, 0.5) == (0.0, 0.025)
    assert sb.floats_within("0.7", -0.5, 0.5) is None and sb.floats_within("a", -0.5, 0.5) is None
