"""The trial methods, registered here in one place.

A method is one module with a ``METHOD`` (`mjgolf.methods.base.Method`); adding one means writing
that module and naming it in `METHODS` below. An alias (``best``) names a method, per preset where
`PRESET_ALIASES` says so: on ``regulation`` the paper preset's ``forward+yaw`` cannot follow the
heavier ball's strike response, and ``local+yaw`` (the court-band local model) is the best method
there (docs/regulation.md); the ``paper`` preset keeps ``forward+yaw``, accepted at 100/100. ``best+dr``
(``forward+yaw+dr``, `mjgolf.methods.robust`) is ``forward+yaw`` with a forward model fitted on strikes in
randomised worlds (issue 16).
"""

from __future__ import annotations

from mjgolf.config import Config
from mjgolf.errors import ConfigError
from mjgolf.methods import forward, local, mlp, oracle, place, practice, ransac, robust, swing, yaw
from mjgolf.methods.base import Launch, Method, Plan, TrialContext

__all__ = [
    "ALIASES",
    "DATASHEET_DEFAULT_METHODS",
    "DEFAULT_METHODS",
    "METHODS",
    "PRESET_ALIASES",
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
ALIASES: dict[str, str] = {
    "best": "forward+yaw+place",  # `--method best`: the best method without practice swings (aims from the placement)
    "best+practice": "forward+yaw+place+practice",  # best with up to 3 practice swings on fresh balls
    "best+dr": "forward+yaw+dr",  # best with the forward model fitted under domain randomisation (methods.robust)
}
# preset -> its own aliases; on regulation, best+practice is the practice loop on local+yaw
PRESET_ALIASES: dict[str, dict[str, str]] = {"regulation": {"best": "local+yaw", "best+practice": "local+yaw+practice"}}
# robot.limits=datasheet: only these methods exist (the paper's strikes break the datasheet 21-fold, see
# experiments/datasheet/paper_strike.py), and `best` is the whole-arm swing
DATASHEET_METHODS = ("oracle", "swing", "swing-nominal")
DATASHEET_ALIASES = {"best": "swing"}


# the methods of a run without --method: the paper's robot (best = forward+yaw+place, regulation: local+yaw), and
# robot.limits=datasheet (best = swing)
DEFAULT_METHODS = ("oracle", "ransac", "mlp", "ransac+yaw", "best")
DATASHEET_DEFAULT_METHODS = ("oracle", "swing-nominal", "best")


def default_methods(cfg: Config) -> tuple[str, ...]:
    """The methods a run of `cfg` evaluates without ``--method``."""
    return DATASHEET_DEFAULT_METHODS if cfg.datasheet else DEFAULT_METHODS


def preset_needs_band(cfg: Config) -> bool:
    """Whether a default method of `cfg` plans with the court band's local model (``mjgolf collect`` builds
    it then; otherwise the first such method builds it when it is prepared)."""
    return any(get_method(m, cfg.name, cfg.robot.limits).needs_band for m in default_methods(cfg))


def method_names() -> list[str]:
    """The names `get_method` accepts (methods and aliases), sorted."""
    return sorted([*METHODS, *ALIASES])


def resolve(name: str, preset: str | None = None, limits: str = "paper") -> str:
    """The method name that `name` stands for on `preset` in the limits mode `limits` (an alias
    resolved; other names unchanged)."""
    if limits == "datasheet":
        return DATASHEET_ALIASES.get(name, name)
    return PRESET_ALIASES.get(preset or "", {}).get(name, ALIASES.get(name, name))


def get_method(name: str, preset: str | None = None, limits: str = "paper") -> Method:
    """The method called `name` (or aliased by it on `preset`); `ConfigError` listing the valid names if
    there is none, or if it does not run in the limits mode `limits`."""
    resolved = resolve(name, preset, limits)
    method = METHODS.get(resolved)
    if method is None and resolve(name, preset) not in METHODS:
        raise ConfigError(f"unknown method {name!r}; valid methods: {', '.join(method_names())}")
    datasheet = resolved in DATASHEET_METHODS
    if limits == "datasheet" and not datasheet:
        valid = ", ".join(["best", *DATASHEET_METHODS])
        raise ConfigError(f"method {name!r} does not run with robot.limits=datasheet; valid there: {valid}")
    if limits != "datasheet" and datasheet and resolved != "oracle":
        raise ConfigError(f"method {name!r} needs robot.limits=datasheet (--set robot.limits=datasheet)")
    if method is None:  # not reached: a name known only outside the datasheet mode is refused above
        raise ConfigError(f"unknown method {name!r}; valid methods: {', '.join(method_names())}")
    return method
