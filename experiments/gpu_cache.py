"""Check (or, with casadi, prepare) the cache a GPU machine needs: the paper preset's stand-off and sampler design.

The GPU machines have no casadi, so the stand-off (a direct-shooting problem) and the sampler design must be
solved on the CPU, by the same code, into ``$MJGOLF_CACHE``. Both files are keyed by the config and the code's
fingerprint; a stale file would be solved again, which fails there after the machine has started.

    MJGOLF_CACHE=.gpucache python experiments/gpu_cache.py --prepare   # on the CPU, before carrying .gpucache
    python experiments/gpu_cache.py                                    # on the GPU machine: exit 1 if stale
"""

from __future__ import annotations

import argparse
import sys

from mjgolf.cache import cache_dir
from mjgolf.config import Config
from mjgolf.errors import DatasetError, MjgolfError
from mjgolf.strike.sampler import read_design, sampler_key
from mjgolf.strike.standoff import read_standoff, standoff_key


def stale(cfg: Config) -> str | None:
    """None if the cache holds a fresh stand-off and sampler design for `cfg`, else why not (one line)."""
    folder = cache_dir(cfg)
    try:
        read_standoff(folder / "standoff.json", standoff_key(cfg))
        read_design(folder / "sampler.json", sampler_key(cfg))
    except DatasetError as exc:
        return str(exc)
    return None


def prepare(cfg: Config) -> None:
    """Solve the stand-off and design the sampler into the cache (needs casadi)."""
    from mjgolf import strike

    folder = cache_dir(cfg)
    standoff = strike.nominal_standoff(cfg, folder / "standoff.json")
    setup = strike.make_setup(cfg, standoff.q)
    strike.load_or_design(setup, standoff, strike.CpuBackend(setup).run, folder / "sampler.json")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prepare", action="store_true", help="solve what is missing or stale (needs casadi)")
    args = ap.parse_args(argv)
    cfg = Config()
    try:
        if args.prepare:
            prepare(cfg)
        why = stale(cfg)
    except (MjgolfError, ImportError) as exc:
        print(f"gpu_cache: error: {exc}", file=sys.stderr)
        return 1
    if why is not None:
        print(
            f"gpu_cache: error: {why}; prepare it on the CPU: MJGOLF_CACHE=DIR python experiments/gpu_cache.py "
            "--prepare",
            file=sys.stderr,
        )
        return 1
    print(f"gpu_cache: {cache_dir(cfg)} holds a fresh stand-off and sampler design")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
