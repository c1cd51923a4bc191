"""The trial methods, registered here in one place.

A method is one module with a ``METHOD`` (`mjgolf.methods.base.Method`); adding one means writing
that module and naming it in `METHODS` below. Each method says which robot modes it runs in
(`Method.modes`, `mjgolf.robot.modes`). An alias names a method: ``best`` and ``best+practice`` are the
preset's (``play.best``, ``play.best_practice``: on ``regulation`` the court-band local model
``local+yaw``, since the paper preset's ``forward+yaw`` cannot follow the heavier ball's strike
response, docs/regulation.md), a robot mode may replace them (``datasheet``: ``best`` is ``swing``; ``golf``:
``swing+read+rehearse`` and ``swing+practice``), and
``best+dr`` (``forward+yaw+dr``, `mjgolf.methods.robust`) is ``forward+yaw`` with a forward model fitted
on strikes in randomised worlds.
"""

from __future__ import annotations

from mjgolf.config import Config
from mjgolf.errors import ConfigError
from mjgolf.methods import forward, local, mlp, oracle, place, practice, ransac, robust, swing, yaw
from mjgolf.methods.base import Launch, Method, Plan, TrialContext
from mjgolf.robot.modes import robot_mode

__all__ = [
    "ALIASES",
    "METHODS",
    "PLAY_ALIASES",
    "Launch",
    "Method",
    "Plan",
    "TrialContext",
    "get_method",
    "default_methods",
    "method_names",
    "preset_needs_band",
    "resolve",
]

METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        oracle.METHOD,
        ransac.METHOD,
        mlp.METHOD,
        yaw.METHOD,
        forward.METHOD,
        place.METHOD,
        robust.METHOD,
        local.METHOD,
        *practice.METHODS,
        *swing.METHODS,
    )
}
# aliases every preset and mode shares; `best` and `best+practice` are the preset's (``play.best``,
# ``play.best_practice``), and a robot mode may replace them (`mjgolf.robot.modes.RobotMode.aliases`)
ALIASES: dict[str, str] = {
    "best+dr": "forward+yaw+dr",  # best with the forward model fitted under domain randomisation (methods.robust)
}
PLAY_ALIASES = ("best", "best+practice")


def default_methods(cfg: Config) -> tuple[str, ...]:
    """The methods a run of `cfg` evaluates without ``--method`` (its robot mode's)."""
    return robot_mode(cfg).default_methods


def preset_needs_band(cfg: Config) -> bool:
    """Whether a default method of `cfg` plans with the court band's local model (``mjgolf collect`` builds
    it then; otherwise the first such method builds it when it is prepared)."""
    return any(get_method(m, cfg).needs_band for m in default_methods(cfg))


def method_names() -> list[str]:
    """The names `get_method` accepts (methods and aliases), sorted."""
    return sorted([*METHODS, *ALIASES, *PLAY_ALIASES])


def resolve(name: str, cfg: Config | None = None) -> str:
    """The method name that `name` stands for in `cfg` (default: the paper preset): the robot mode's alias,
    else the preset's (``play.best``, ``play.best_practice``), else a shared one; other names unchanged."""
    cfg = cfg or Config()
    mode = robot_mode(cfg)
    if name in mode.aliases:
        return mode.aliases[name]
    play = {"best": cfg.play.best, "best+practice": cfg.play.best_practice}
    return play.get(name, ALIASES.get(name, name))


def get_method(name: str, cfg: Config | None = None) -> Method:
    """The method called `name` (or aliased by it in `cfg`); `ConfigError` listing the valid names if there is
    none, or if it does not run in the robot mode of `cfg`."""
    cfg = cfg or Config()
    resolved = resolve(name, cfg)
    method = METHODS.get(resolved)
    if method is None:
        if name not in method_names():
            raise ConfigError(f"unknown method {name!r}; valid methods: {', '.join(method_names())}")
        raise ConfigError(f"{name!r} stands for {resolved!r} in this config, which is not a method")
    mode = cfg.robot.limits
    if mode not in method.modes:
        valid = sorted(n for n, m in METHODS.items() if mode in m.modes)
        valid += sorted(a for a in robot_mode(cfg).aliases)
        need = ", ".join(f"robot.limits={m}" for m in method.modes)
        raise ConfigError(
            f"method {name!r} does not run with robot.limits={mode} (it needs {need}); valid there: {', '.join(valid)}"
        )
    return method
