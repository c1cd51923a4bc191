"""The green meter's test (`mjgolf.practice.meter`) and ``swing+read``, which plans on its reading.

Checked against closed forms: a Stimpmeter roll's length is inversely proportional to the rolling resistance, so a
planted green factor must be read back; the reading's scatter must be the published uncertainty; the model's own
roll must be the presets' 10 ft green."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import numpy as np
import pytest

from mjgolf.config import GREEN_METERS, get_preset, override
from mjgolf.errors import ConfigError
from mjgolf.practice import meter
from mjgolf.trial import play as trial
from mjgolf.trial.record import Outcome


@pytest.fixture(scope="module")
def cfg():
    return get_preset("golf")


def _exact(name: str = "pelzmeter") -> meter.GreenMeter:
    return dataclasses.replace(meter.METERS[name], reading_sd=0.0)


def _slower(cfg, factor: float):
    return override(cfg, {"terrain.rolling_friction": cfg.terrain.rolling_friction * factor})


def test_meters_are_the_configs_and_a_wrong_one_is_named(cfg) -> None:
    assert tuple(meter.METERS) == GREEN_METERS
    with pytest.raises(ConfigError, match="stimpmeter, pelzmeter"):
        get_preset("golf", {"play.green_meter": "tape"})
    cli = subprocess.run(
        [sys.executable, "-m", "mjgolf.eval", "--preset", "golf", "--set", "play.green_meter=tape", "--n", "1"],
        capture_output=True,
        text=True,
    )
    assert cli.returncode == 2 and cli.stderr.strip().count("\n") == 0 and "pelzmeter" in cli.stderr
    with pytest.raises(ConfigError, match="valid meters: stimpmeter, pelzmeter"):
        meter.get_meter("tape")


def test_the_models_roll_is_the_presets_10_ft_green(cfg) -> None:
    """USGA: 1.83 m/s from the meter; the golf preset's green is 10 ft (3.048 m)."""
    r = meter.read_green(cfg, cfg, _exact(), np.random.default_rng(0))
    assert r.distance_model == pytest.approx(3.048, rel=0.03)
    assert r.factor == pytest.approx(1.0, abs=1e-9)  # the same green, an exact meter


@pytest.mark.parametrize("factor", [0.8, 1.25])
def test_a_planted_green_speed_is_read_back(cfg, factor: float) -> None:
    """The length runs as 1 / rolling resistance: the read factor is the planted one (a meter that read the model,
    or the course's bumps, would fail)."""
    r = meter.read_green(cfg, _slower(cfg, factor), _exact(), np.random.default_rng(0))
    assert r.factor == pytest.approx(factor, rel=0.01)
    assert r.reading == pytest.approx(r.distance_model / factor, rel=0.01)
    assert len(r.lengths) == 2 * meter.ROLLS_EACH_WAY


def test_the_course_green_and_its_bumps_are_never_rolled_on(cfg) -> None:
    bumpy = override(cfg, {"terrain.bump_std": 2.0 * cfg.terrain.bump_std + 1e-3})
    a = meter.read_green(cfg, cfg, meter.METERS["pelzmeter"], np.random.default_rng(3))
    b = meter.read_green(cfg, bumpy, meter.METERS["pelzmeter"], np.random.default_rng(3))
    assert a == b


@pytest.mark.slow
def test_the_readings_scatter_is_the_published_uncertainty(cfg) -> None:
    """16 Stimpmeter readings of the model's own green: their spread is the 12 in of the Pelzmeter paper (sample
    standard deviation within the chi-square band of 15 degrees of freedom), their mean the true length."""
    m = meter.METERS["stimpmeter"]
    rng = np.random.default_rng(7)
    readings = np.array([meter.read_green(cfg, cfg, m, rng).reading for _ in range(16)])
    true = meter.read_green(cfg, cfg, _exact("stimpmeter"), rng).reading
    sd = float(np.std(readings, ddof=1))
    assert 0.6 * m.reading_sd <= sd <= 1.45 * m.reading_sd, sd
    assert abs(float(np.mean(readings)) - true) <= 3.0 * m.reading_sd / 4.0


@pytest.mark.slow
def test_swing_read_plans_on_the_green_it_read(cfg, monkeypatch) -> None:
    """A world whose green runs 15 % slower: an exact meter reads 1.15, the shot planned on it holes, and the record
    carries the test; the green-blind ``swing`` plans on the model's green instead."""
    monkeypatch.setitem(meter.METERS, "pelzmeter", _exact())
    world = _slower(cfg, 1.15)
    rec = trial.run("swing+read", (8.0, 0.0), cfg, 0, 1, world_cfg=world)
    read = rec.swing.green_read
    assert read is not None and read.meter == "pelzmeter" and read.green_factor == pytest.approx(1.15, rel=0.01)
    assert rec.result == Outcome.SUCCESS
    blind = trial.run("swing", (8.0, 0.0), cfg, 0, 1, world_cfg=world)
    assert blind.swing.green_read is None
    assert np.linalg.norm(blind.v0) < np.linalg.norm(rec.v0)  # a slower green needs a firmer launch
