"""The gripping-face study (experiments/golf/spin_face.py): runs compared on the holes they share."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from experiments.golf import spin_face as sf


def _recs(method: str, indices: list[int]) -> list[SimpleNamespace]:
    return [SimpleNamespace(method=method, index=i) for i in indices]


def test_the_runs_keep_only_the_holes_they_share():
    a = (Path("a"), {}, _recs("best", [0, 1, 2, 3]) + _recs("best+practice", [0, 1]))
    b = (Path("b"), {}, _recs("best", [1, 2, 5]))
    out = sf.shared([a, b], "best")
    assert [sorted(r.index for r in recs) for _, _, recs in out] == [[1, 2], [1, 2]]
    assert all(r.method == "best" for _, _, recs in out for r in recs)


def test_a_folder_that_is_no_run_is_one_line_and_exit_2(tmp_path, capsys):
    assert sf.main([str(tmp_path / "nothing"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not a run folder" in err[0]
