"""The GPU machine's cache check: a fresh cache passes, a stale or missing stand-off is named in one line."""

from __future__ import annotations

import json

from experiments import gpu_cache
from mjgolf.cache import cache_dir
from mjgolf.config import Config


def test_prepared_cache_is_fresh_and_a_stale_key_is_named(tmp_path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("MJGOLF_CACHE", str(tmp_path))
    cfg = Config()
    assert gpu_cache.main([]) == 1  # nothing prepared yet
    assert "no stand-off file" in capsys.readouterr().err
    assert gpu_cache.main(["--prepare"]) == 0
    assert gpu_cache.stale(cfg) is None
    path = cache_dir(cfg) / "standoff.json"
    d = json.loads(path.read_text())
    d["key"] = d["key"][:-3] + "000"  # the code changed since it was solved
    path.write_text(json.dumps(d))
    why = gpu_cache.stale(cfg)
    assert why is not None and "another config or code" in why
    assert gpu_cache.main([]) == 1
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "--prepare" in err
