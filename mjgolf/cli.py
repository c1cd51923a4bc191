"""Shared pieces of the command-line front ends: config options and one-line errors."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from mjgolf.config import Config, get_preset, parse_overrides, preset_names
from mjgolf.errors import MjgolfError


def add_config_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="paper", help=f"config preset: {', '.join(preset_names())}")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="GROUP.FIELD=VALUE",
        help="override a config value, e.g. --set ball.radius=0.05 (repeatable)",
    )


def config_from_args(args: argparse.Namespace) -> Config:
    return get_preset(args.preset, parse_overrides(args.set))


def run_cli(prog: str, body: Callable[[], object]) -> int:
    """Run `body`; turn an `MjgolfError` into a one-line message and exit status 2."""
    try:
        body()
    except MjgolfError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    return 0
