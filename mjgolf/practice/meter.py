r"""The green's speed of the day, as a greenkeeper measures it: a Stimpmeter test in the trial's world.

A golfer who has not hit a ball yet still knows how fast the greens run: the course measures it each morning with
a Stimpmeter and posts it. `read_green` does that test in the trial's world and nowhere else:

* **Where.** On the trial's level practice green (`mjgolf.practice.green.practice_green` of the world's config: its
  turf, its rolling resistance and bounce, no bumps and no open cup), as the USGA asks for a level area. The course's
  green and its hole are never rolled on.
* **How (USGA procedure).** Three balls from one spot along a line, the mean of where they stop marked, then three
  back along the same line from that mark; the reading is the mean of the two series' lengths. Each ball leaves the
  meter's tapered end rolling on the turf at the meter's exit speed (1.83 m/s, the release of a 20 deg V-groove
  from its notch 30 in up).
* **Its error.** A real reading is uncertain by about 12 in for the Stimpmeter and 3 in for the Pelzmeter (the
  Pelzmeter paper, Science and Golf IV, Taylor & Francis, doi:10.4324/9780203715000-70: the cradle's grip of the
  dimples, double tracking and the bounce off the ramp). The simulated turf has none of those, so each roll's exit
  speed is scattered so that the reading's standard deviation is that uncertainty (`GreenMeter.speed_sd`): the
  published figure is taken as one standard deviation, which is the cautious reading of it.
* **What it gives.** The model's green, rolled from the same release, runs `distance_model`. The constant rolling
  deceleration of a Stimpmeter roll (`mjgolf.scene.turf`) makes the length inversely proportional to the rolling
  resistance, so the world's resistance over the model's is ``distance_model / reading`` (`MeterReading.factor`).

The test needs no robot and no swing: the ball never meets the club, and the real ball, its placement and its
world's launch are never seen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mjgolf.config import GREEN_METERS, Config
from mjgolf.errors import ConfigError
from mjgolf.practice.green import practice_green
from mjgolf.scene import probes
from mjgolf.scene.build import Scene

__all__ = ["METERS", "GreenMeter", "MeterReading", "get_meter", "read_green"]

EXIT_SPEED = 1.83  # m/s, the Stimpmeter's release (USGA; the presets' 10 ft green is this roll, presets.py)
INCH = 0.0254  # m
ROLLS_EACH_WAY = 3  # USGA: three balls, then three back
ROLL_EDGES = (1.0, 0.1)  # m/s, the speeds `mjgolf.scene.probes.roll` times the roll between (unused here)
START_SIDE = 2.0  # m, the test's line runs this far to the side of the court's centre, clear of the lidded cup


@dataclass(frozen=True)
class GreenMeter:
    """A green-speed meter: its release and the published uncertainty of one reading."""

    name: str
    exit_speed: float  # m/s
    reading_sd: float  # m, one standard deviation of a reading (the mean of both series)
    source: str

    def speed_sd(self, length: float) -> float:
        """The relative exit-speed scatter per roll that gives a reading of nominal `length` its `reading_sd`:
        a roll runs as the square of its speed, and the reading is the mean of 2 x `ROLLS_EACH_WAY` rolls."""
        per_roll = self.reading_sd * math.sqrt(2 * ROLLS_EACH_WAY)
        return per_roll / (2.0 * length)


METERS: dict[str, GreenMeter] = {
    m.name: m
    for m in (
        GreenMeter("stimpmeter", EXIT_SPEED, 12 * INCH, "USGA; 12 in uncertainty (doi:10.4324/9780203715000-70)"),
        # designed to give the Stimpmeter's readings (one-to-one on the same turf: Richards et al., ASA-CSSA 2009)
        GreenMeter("pelzmeter", EXIT_SPEED, 3 * INCH, "Pelzmeter; 3 in accuracy (doi:10.4324/9780203715000-70)"),
    )
}
assert tuple(METERS) == GREEN_METERS  # the config validates play.green_meter against the same names


def get_meter(name: str) -> GreenMeter:
    if name not in METERS:
        raise ConfigError(f"unknown green meter {name!r}; valid meters: {', '.join(METERS)}")
    return METERS[name]


@dataclass(frozen=True)
class MeterReading:
    """One test: the six rolls' lengths in the world, the reading and the model's roll from the same release."""

    meter: str
    lengths: tuple[float, ...]  # m, each roll, the first series then the second
    reading: float  # m, the mean of the two series' lengths
    distance_model: float  # m, the model's green from the nominal release

    @property
    def factor(self) -> float:
        """The world's rolling resistance over the model's read from the test (> 1: a slower green)."""
        return self.distance_model / self.reading


def _series(scene: Scene, start: np.ndarray, u: np.ndarray, speeds: np.ndarray) -> list[float]:
    """The lengths (m) of balls released rolling at `speeds` from `start` along the unit vector `u` on `scene`."""
    return [probes.roll(scene, float(v), (start[0], start[1]), 0.0, (u[0], u[1]), ROLL_EDGES).distance for v in speeds]


def _start(cfg: Config) -> np.ndarray:
    c = np.asarray(cfg.court.center, float)
    return np.array([c[0] - 1.5, c[1] + START_SIDE])


def read_green(cfg: Config, world_cfg: Config, meter: GreenMeter, rng: np.random.Generator) -> MeterReading:
    """The meter's test on `world_cfg`'s level practice green; `cfg` (the planner's) gives the model's roll.

    `rng` draws each roll's exit-speed scatter. The world's green is the world config's; a perturbed model
    (club head, servos) does not touch a rolling ball, so none is applied."""
    start = _start(cfg)
    u = np.array([1.0, 0.0])
    distance_model = _series(practice_green(cfg), start, u, np.array([meter.exit_speed]))[0]
    scene = practice_green(world_cfg)
    sd = meter.speed_sd(distance_model)
    speeds = meter.exit_speed * (1.0 + sd * rng.standard_normal(2 * ROLLS_EACH_WAY))
    first = _series(scene, start, u, speeds[:ROLLS_EACH_WAY])
    mark = start + np.mean(first) * u  # the second series starts at the first's mean stop and rolls back
    second = _series(scene, mark, -u, speeds[ROLLS_EACH_WAY:])
    reading = 0.5 * (float(np.mean(first)) + float(np.mean(second)))
    return MeterReading(meter.name, tuple(first + second), reading, distance_model)
