"""The golf mode's parts of the trial record (`mjgolf.trial.record.SwingInfo`): the practice on the practice green
(`mjgolf.methods.greenpractice`) and the shot's choice (`mjgolf.aim.rollin.RollInPlanner.choose`)."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = [
    "GreenPracticeInfo",
    "GreenReadInfo",
    "GreenSwingInfo",
    "RehearsalInfo",
    "ShotCandidateInfo",
    "ShotChoiceInfo",
]

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class GreenSwingInfo:
    """One practice swing on the practice green (`mjgolf.practice.green.GreenReading`)."""

    v_launch: Vec3  # the tracker's launch, m/s
    decel: float  # m/s^2, the world green's rolling deceleration read by the tracker (NaN: none read)
    decel_model: float  # m/s^2, the same read on the model's level green
    ball_offset: Vec3  # m, the practice ball's placement on the peg
    peak_ratio: float  # the limit monitor's largest ratio over the swing
    robot_contacts: int


@dataclass(frozen=True)
class GreenPracticeInfo:
    """The practice before the real stroke: its swings and what was taken from them."""

    swings: tuple[GreenSwingInfo, ...]
    green_factor: float  # the world green's rolling resistance over the model's, the swings' mean
    launch_bias: Vec3  # m/s, the tracker's launch less the swing model's prediction, the swings' mean
    command_before: Vec3  # m/s, the command planned on the model's green without practice
    tracker_scale: float
    tracker_rotation: Vec3
    tracker_latency: float


@dataclass(frozen=True)
class GreenReadInfo:
    """The green-speed meter's test before the shot (`mjgolf.practice.meter`): its rolls and the factor read."""

    meter: str
    lengths: tuple[float, ...]  # m, each roll in the world, the first series then the second
    reading: float  # m, the mean of the two series
    distance_model: float  # m, the model's green from the same release
    green_factor: float  # the world green's rolling resistance over the model's, as read


@dataclass(frozen=True)
class RehearsalInfo:
    """The ball-less rehearsal of the stroke (`mjgolf.robot.rehearse`): the arm's drive gains its encoders read."""

    gains: tuple[float, ...]  # actuator1..7, the gain read over the nominal
    residual: float  # rad, rms of the encoders' log less the fitted model's
    steps: int  # steps logged


@dataclass(frozen=True)
class ShotCandidateInfo:
    elevation: float  # deg
    v0: Vec3  # m/s
    catch_lo: float  # m/s, the launch speeds about v0's that hole in the planner's model: [lo, hi]
    catch_hi: float
    p_hole: float  # the chance that the strike's scatter keeps the launch speed inside the catch
    # the planned peak of its stroke over the drives (`mjgolf.robot.plancheck`), where they were checked
    drive_ratio: float | None = field(default=None, metadata={"omit_none": True})


@dataclass(frozen=True)
class ShotChoiceInfo:
    """The shot chosen among the candidates (`mjgolf.aim.rollin.RollInPlanner.choose`), and why."""

    chosen: int  # index into candidates
    candidates: tuple[ShotCandidateInfo, ...]
    speed_scatter: float  # m/s, the strike's launch-speed std the choice assumed
    reason: str
