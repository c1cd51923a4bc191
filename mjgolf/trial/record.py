"""The typed record of one evaluation trial, and the one place for outcome and failure-class names.

A `TrialRecord` is a frozen dataclass with nested frozen parts. `TrialRecord.to_json` gives the
JSON object of a ``results.jsonl`` line and `TrialRecord.from_json` reads one back, checking every
field's type and enum value; a bad record raises `RecordError` naming the field.

JSON layout. The scalar fields, ``hole``, ``v0``, ``landing``, ``final_pos``, ``timings``, the
nested ``shot`` (`ShotInfo`) and ``judge`` (`JudgeResult`) objects are top-level keys. The parts
marked *flat* (`PrehitInfo`, `StrikeInfo`, `PlanInfo`) put their fields at the top level too, and
only when the part is present (the robot methods). A new part (joint-limit ratios, collisions,
practice swings, world perturbations) is one frozen dataclass and one optional field of
`TrialRecord`; it is written as a nested object under its field name, and records without it
still load.

Encoding rules (`mjgolf.trial.codec`): tuples become lists, enums their value, non-finite floats
``null``; a ``null`` float inside a part that declares a plain ``float`` reads back as NaN.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mjgolf.errors import RecordError
from mjgolf.trial.codec import _decode, _encode, _vec
from mjgolf.trial.golfrecord import GreenPracticeInfo, GreenReadInfo, RehearsalInfo, ShotChoiceInfo

__all__ = [
    "BAD_STRIKE_SPEED",
    "OUTCOME_COLUMNS",
    "FailureClass",
    "PerturbationInfo",
    "PracticeInfo",
    "PracticeSwingInfo",
    "ProvenanceInfo",
    "JudgeResult",
    "Outcome",
    "PlanInfo",
    "PrehitInfo",
    "RecordError",
    "ShotInfo",
    "StrikeInfo",
    "SwingInfo",
    "TrialRecord",
    "consistency_error",
    "failure_class",
    "trial_seed",
]


class Outcome(enum.StrEnum):
    """The result of a trial: the judge's classes, and ``infeasible`` when the method made no shot."""

    SUCCESS = "success"
    SHORT = "short"
    LONG = "long"
    LEFT = "left"
    RIGHT = "right"
    BOUNCED_OUT = "bounced_out"
    UNSTABLE = "unstable"
    TIMEOUT = "timeout"  # the simulated-time or the wall-clock limit of the trial was reached
    INFEASIBLE = "infeasible"
    # the datasheet mode (`mjgolf.robot.limits`): the robot broke a datasheet limit, or touched something other
    # than the ball with the face; the judge's own verdict stays in ``judge.result``. Never a success.
    LIMIT_VIOLATION = "limit_violation"
    COLLISION = "collision"


class FailureClass(enum.StrEnum):
    """The paper's failure scenarios (Sec. V) beside the terminal classes; see `failure_class`."""

    SUCCESS = "success"
    BAD_STRIKE = "bad_strike"
    INACCURATE_LAUNCH = "inaccurate_launch"
    INFEASIBLE = "infeasible"
    UNSTABLE = "unstable"
    TIMEOUT = "timeout"
    LIMIT_VIOLATION = "limit_violation"
    COLLISION = "collision"


# column order of the outcome tables; the datasheet classes count under "other" there (and in the failure classes)
OUTCOME_COLUMNS: tuple[str, ...] = tuple(
    o.value for o in Outcome if o not in (Outcome.LIMIT_VIOLATION, Outcome.COLLISION)
)
BAD_STRIKE_SPEED = 0.7  # a launch slower than this fraction of |v0| is the paper's "bad strike"

Vec3 = tuple[float, float, float]


def _flat(**kw: Any) -> Any:
    """A part whose fields are top-level keys of the record's JSON (present only with the part)."""
    return field(default=None, metadata={"flat": True}, **kw)


def _omit_none() -> Any:
    """A field left out of the JSON when it is None."""
    return field(default=None, metadata={"omit_none": True})


@dataclass(frozen=True)
class ShotInfo:
    """The direct-shooting solution used (`mjgolf.aim.shoot.ShotSolution`)."""

    iterations: int
    max_violation: float
    solve_time: float  # host seconds
    flight_time: float
    landing_pos: Vec3
    landing_angle: float

    @classmethod
    def from_solution(cls, sol: Any) -> ShotInfo:
        return cls(
            int(sol.iterations),
            float(sol.max_violation),
            float(sol.solve_time),
            float(sol.flight_time),
            _vec(sol.landing_pos),
            float(sol.landing_angle),
        )


@dataclass(frozen=True)
class JudgeResult:
    """Outcome of one judged trial (`mjgolf.trial.judge.judge`). Positions are world-frame metres; times are
    simulated seconds counted from the start of the judge unless named ``wall_time``."""

    result: Outcome
    success: bool
    landing: Vec3 | None  # ball centre at its first terrain/hole contact
    landing_time: float | None
    landing_geom: str | None  # name of the geom first touched, e.g. "terrain" or "hole_funnel_3"
    final_pos: Vec3
    final_speed: float  # m/s, linear speed of the ball at the end
    miss_distance: float  # m, horizontal distance of the final position to the hole axis
    along_track: float  # m, final offset along the launch direction (> 0: beyond the hole)
    cross_track: float  # m, final offset to the left of the launch direction
    entered_cup: bool  # the ball centre was in the cup at some step
    at_rest: bool
    fell_off: bool  # the ball dropped below the lowest terrain (left the height field)
    rest_time: float | None  # time at which the final quiet window began ("time to rest")
    sim_time: float  # simulated time stepped by the judge
    steps: int
    wall_time: float  # s, host time spent in the judge
    warnings: tuple[str, ...]  # MuJoCo warnings raised while judging, e.g. ("mjWARN_BADQACC x1",)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable dict (lists, floats, str, bool, None; non-finite floats become None)."""
        return _encode(self)


@dataclass(frozen=True)
class PrehitInfo:
    """The executed pre-hit motion (`mjgolf.prehit`)."""

    prehit_pos_err_m: float
    prehit_rot_err_deg: float
    prehit_min_clearance_m: float
    ball_disturbance_m: float
    prehit_duration_s: float


@dataclass(frozen=True)
class StrikeInfo:
    """The strike in the trial simulation: the predicted and commanded joint velocities and the launch."""

    qdot_pred: tuple[float, float]
    qdot_cmd: tuple[float, float]
    strike_outcome: str  # a strike outcome of `mjgolf.strike.dataset.OUTCOMES`
    v_launch: Vec3
    p_sep: Vec3
    launch_err: float  # |v_launch - v0|, m/s


@dataclass(frozen=True)
class PlanInfo:
    """Method-specific plan quantities (the yaw methods; the forward model's prediction)."""

    psi: float | None = _omit_none()
    v_pred: Vec3 | None = _omit_none()
    p_sep_pred: Vec3 | None = _omit_none()
    inversion_residual: float | None = _omit_none()
    # the camera's reading of the real ball's offset from the nominal start (m, world), for the methods
    # that aim from it (`mjgolf.methods.place`)
    ball_offset_meas: Vec3 | None = _omit_none()


@dataclass(frozen=True)
class PerturbationInfo:
    """The world the trial ran in (`mjgolf.world.perturbation.Perturbation`, field for field): absolute values of the
    config-valued parameters, factors and noise sizes of the others (the identity for ``--mismatch none``)."""

    level: str
    seed: int | None
    restitution: float
    ball_mass: float
    ball_radius: float
    drag_alpha: float
    tee_height: float
    terrain_restitution: float
    rolling_friction: float
    head_mass_scale: float
    tee_offset: tuple[float, float]
    servo_gain_scale: tuple[float, ...]
    strike_gain_scale: tuple[float, float]
    strike_track_scale: tuple[float, float]
    strike_delay: int
    q_noise: float
    qd_noise: float
    noise_seed: int


@dataclass(frozen=True)
class PracticeSwingInfo:
    """One practice swing (`mjgolf.practice.loop.PracticeSwing`): the command u, the launch the sensor saw
    (empty without a clean launch), the true launch of the practice strike, the local model's prediction
    before the swing, the weighted error |W (v_obs - v0)| and the trust radius after it."""

    u: tuple[float, ...]
    v_obs: tuple[float, ...]
    v_true: tuple[float, ...]
    v_pred: tuple[float, ...]
    error: float
    radius: float
    # the practice ball (`mjgolf.world.placement.BallPlacement`): its offset on the tee (x, y from the post's
    # axis, z its seat relative to the real ball's; m), restitution and mass (kg), and the camera's
    # reading of its offset from the nominal start
    ball_offset: Vec3 | None = _omit_none()
    ball_restitution: float | None = _omit_none()
    ball_mass: float | None = _omit_none()
    ball_offset_meas: Vec3 | None = _omit_none()


@dataclass(frozen=True)
class PracticeInfo:
    """The practice swings before the real stroke (`mjgolf.methods.practice`)."""

    practice_swings: int
    practice_converged: bool
    practice_history: tuple[PracticeSwingInfo, ...]
    practice_qdot_base: tuple[float, float]  # the base method's command, before the practice
    # the tracker's calibration bias of the trial (`mjgolf.world.tracker.TrackerBias`)
    tracker_scale: float | None = _omit_none()
    tracker_rotation: Vec3 | None = _omit_none()
    tracker_latency: float | None = _omit_none()


@dataclass(frozen=True)
class SwingInfo:
    r"""The datasheet mode's whole-arm stroke (`mjgolf.robot.stroke`, `mjgolf.methods.swing`) and its limits.

    The ratios are maxima over every simulated step of the trial and every robot joint of
    :math:`|\dot q_i| / \dot q_{\max,i}` and of the demanded :math:`|\tau_i| / \tau_{\max,i}`
    (`mjgolf.robot.limits.LimitMonitor`); `robot_contacts` counts the steps with a robot contact.
    """

    command: Vec3  # the commanded launch c, m/s
    v_launch: Vec3  # the ball's velocity when it left the face (NaN if it never did)
    launch_err: float  # |v_launch - v0|, m/s
    head_speed: float  # m/s, the planned head speed at the impact
    peak_arm_speed: float  # rad/s, the largest planned joint speed at the impact
    swing_duration: float  # s, from the swing's start (rest) to the impact
    stroke_duration: float  # s, from home to the end of the follow-through
    peak_joint_speed_ratio: float
    peak_joint_torque_ratio: float
    robot_contacts: int
    first_contact: str | None = None  # "geom / geom at t s", the first robot contact
    # the golf mode's drives (mjgolf.robot.limits.LimitMonitor): the applied torque over the torque-speed curve
    # and the base's acceleration over its limit, maxima over the steps; None where not monitored
    peak_applied_torque_ratio: float | None = _omit_none()
    peak_base_accel_ratio: float | None = _omit_none()
    # the golf mode's practice on the practice green (`mjgolf.methods.swing`, ``swing+practice``)
    green_practice: GreenPracticeInfo | None = _omit_none()
    # the shot chosen among the candidates for its chance under the strike's scatter (`mjgolf.aim.choice`)
    shot_choice: ShotChoiceInfo | None = _omit_none()
    # the green-speed meter's test before the shot (``swing+read``, `mjgolf.practice.meter`)
    green_read: GreenReadInfo | None = _omit_none()
    # the ball-less rehearsal that read the arm's drive gains (``+rehearse``, `mjgolf.robot.rehearse`)
    rehearsal: RehearsalInfo | None = _omit_none()


@dataclass(frozen=True)
class ProvenanceInfo:
    """What the trial was planned and simulated with (`mjgolf.run.provenance`): the trial code's fingerprint,
    the sha256 of the contact calibrations, of the strike dataset (None for a method without sysid
    models) and of each model file (path below the cache root)."""

    code: str
    contact: dict[str, str]
    dataset: str | None
    models: dict[str, str]


@dataclass(frozen=True)
class TrialRecord:
    """One trial: what was asked, what the method did, and the judge's verdict.

    `timings` maps stages to host seconds (``build``, the method's own stages, ``simulate``,
    ``total``); it is the only wall-clock part of the record.
    """

    index: int
    method: str
    seed: int
    hole: Vec3
    result: Outcome
    success: bool
    failure_class: FailureClass
    error: str | None
    timings: dict[str, float]
    v0: Vec3 | None = None
    shot: ShotInfo | None = None
    landing: Vec3 | None = None
    miss_distance: float | None = None
    final_pos: Vec3 | None = None
    judge: JudgeResult | None = None
    video: str | None = _omit_none()
    prehit: PrehitInfo | None = _flat()
    strike: StrikeInfo | None = _flat()
    plan: PlanInfo | None = _flat()
    practice: PracticeInfo | None = _flat()
    perturbation: PerturbationInfo | None = _omit_none()
    swing: SwingInfo | None = _omit_none()
    provenance: ProvenanceInfo | None = _omit_none()

    @property
    def key(self) -> tuple[str, int]:
        return self.method, self.index

    def to_json(self) -> dict[str, Any]:
        """The JSON object of the record (see the module docstring)."""
        return _encode(self)

    @classmethod
    def from_json(cls, obj: Any) -> TrialRecord:
        """Read and validate a JSON object; `RecordError` names the first bad field."""
        return _decode(cls, obj, "")


def failure_class(result: Outcome, strike: StrikeInfo | None, v0: Vec3 | None) -> FailureClass:
    """The paper's two failure scenarios (Sec. V) beside the judge's terminal classes.

    ``bad_strike``: the club did not strike the ball as expected (no clean contact, or a launch
    slower than `BAD_STRIKE_SPEED` |v0|); ``inaccurate_launch``: a reasonable launch that missed
    (also every miss of the oracle, which has no strike).
    """
    if result == Outcome.SUCCESS:
        return FailureClass.SUCCESS
    if result in (Outcome.INFEASIBLE, Outcome.UNSTABLE, Outcome.TIMEOUT, Outcome.LIMIT_VIOLATION, Outcome.COLLISION):
        return FailureClass(result.value)
    if strike is not None:
        v0a = np.asarray(v0 if v0 is not None else [np.nan] * 3, float)
        speed_ok = np.linalg.norm(strike.v_launch) >= BAD_STRIKE_SPEED * np.linalg.norm(v0a)
        if strike.strike_outcome != "ok" or not speed_ok:
            return FailureClass.BAD_STRIKE
    return FailureClass.INACCURATE_LAUNCH


def trial_seed(run_seed: int, index: int) -> int:
    """The seed of trial `index` of a run with seed `run_seed` (independent streams per trial)."""
    return int(np.random.SeedSequence([int(run_seed), int(index)]).generate_state(1, dtype=np.uint32)[0])


def consistency_error(rec: TrialRecord) -> str | None:
    """Why the fields of `rec` contradict each other (None: they agree): ``success`` is ``result ==
    success``, ``failure_class`` is `failure_class` of the result, strike and v0, and a miss distance
    is finite and >= 0."""
    if rec.success != (rec.result == Outcome.SUCCESS):
        return f"success {str(rec.success).lower()} contradicts result {rec.result.value!r}"
    if rec.failure_class != failure_class(rec.result, rec.strike, rec.v0):
        return f"failure_class {rec.failure_class.value!r} contradicts its result, strike and v0"
    d = rec.miss_distance
    if d is not None and not (math.isfinite(d) and d >= 0.0):
        return f"miss_distance must be a finite distance >= 0, got {d!r}"
    if rec.judge is not None and rec.judge.miss_distance < 0.0:
        return f"judge.miss_distance must be >= 0, got {rec.judge.miss_distance!r}"
    if rec.judge is not None and rec.judge.success != (rec.judge.result == Outcome.SUCCESS):
        return f"judge.success contradicts judge.result {rec.judge.result.value!r}"
    if rec.success and rec.judge is not None and not rec.judge.success:
        return "success true but the judge's verdict is not a success"
    return None
