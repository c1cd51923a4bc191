"""The strike-scatter study (experiments/golf/strike_scatter.py): planted launch errors read back."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from experiments.golf import strike_scatter as ss


def _launch(speed: float, elevation: float, azimuth: float) -> np.ndarray:
    el, az = math.radians(elevation), math.radians(azimuth)
    return speed * np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])


def _rec(method: str, ds: float, de: float, da: float, success: bool = True) -> SimpleNamespace:
    plan = _launch(5.0, 40.0, 3.0)
    got = _launch(5.0 * (1 + ds), 40.0 + de, 3.0 + da)
    return SimpleNamespace(method=method, success=success, v0=tuple(plan), swing=SimpleNamespace(v_launch=tuple(got)))


def test_a_planted_launch_error_is_read_back() -> None:
    e = ss.launch_error(_rec("m", 0.012, -0.2, 0.35))
    assert e == pytest.approx((0.012, -0.2, 0.35), abs=1e-9)
    assert ss.launch_error(SimpleNamespace(v0=(1.0, 0, 0), swing=None)) is None
    nan = SimpleNamespace(v0=(1.0, 0, 0), swing=SimpleNamespace(v_launch=(math.nan,) * 3))
    assert ss.launch_error(nan) is None


def test_the_scatter_is_the_planted_spread_per_method() -> None:
    rng = np.random.default_rng(3)
    recs = [_rec("a", *rng.normal([0.0, -0.1, 0.05], [0.012, 0.12, 0.16]), success=bool(k % 2)) for k in range(400)]
    recs += [_rec("b", *rng.normal(0.0, [0.006, 0.06, 0.08])) for _ in range(400)]
    rows = {r.method: r for r in ss.scatter([(Path("run"), {}, recs)])}
    assert rows["a"].n == 400 and rows["a"].holed == 200 and rows["b"].holed == 400
    np.testing.assert_allclose(rows["a"].sd, [0.012, 0.12, 0.16], rtol=0.1)
    np.testing.assert_allclose(rows["b"].sd, [0.006, 0.06, 0.08], rtol=0.1)
    assert rows["a"].mean[1] == pytest.approx(-0.1, abs=0.02)
    assert "| run | a | 400 | 200 |" in ss.table(list(rows.values()))


def test_a_folder_that_is_no_run_is_one_line_and_exit_2(tmp_path, capsys) -> None:
    assert ss.main([str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a run folder" in err[0]
