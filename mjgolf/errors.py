"""Exception hierarchy. Every error raised on purpose by mjgolf derives from `MjgolfError`.

CLIs catch `MjgolfError`, print its one-line message and exit with status 2.
"""

from __future__ import annotations


class MjgolfError(Exception):
    """Base class of all mjgolf errors."""


class ConfigError(MjgolfError, ValueError):
    """A preset name, parameter value or override is invalid."""


class CourtError(MjgolfError, ValueError):
    """A hole position is off the court or otherwise invalid."""


class HolesFileError(MjgolfError, ValueError):
    """A holes CSV file is missing or malformed."""


class ShootingInfeasible(MjgolfError):
    """The direct-shooting problem has no solution; the message names the constraint."""


class PreHitInfeasible(MjgolfError):
    """The pre-hit pose or trajectory cannot be found; the message gives the reason."""


class DatasetError(MjgolfError, ValueError):
    """A strike dataset or sysid model file is corrupt or does not match the config."""


class SimulationError(MjgolfError):
    """The simulation became unstable (NaN or a MuJoCo warning)."""
