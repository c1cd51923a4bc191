"""mjgolf: one-stroke robot golf in MuJoCo, after "Let the Golf Fly"."""

from mjgolf.config import Config, get_preset, preset_names
from mjgolf.errors import MjgolfError

__all__ = ["Config", "MjgolfError", "get_preset", "preset_names"]
__version__ = "0.1.0"
