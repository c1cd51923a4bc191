r"""The roll-in shot: a low launch that lands short, bounces low and rolls into the hole.

On a green that bounces like turf (`mjgolf.scene.turf`: e = 0.19 at 12 m/s, 0.45 below 2.5 m/s) a ball
flown straight into a 108 mm cup bounces out of it: a 12 m/s landing on the cup floor comes back up at
2.3 m/s, 0.26 m high, against a cup 0.10 m deep. A real short shot runs along the ground and drops in at
walking pace; a high pitch over bumpy ground lands on a slope with a bounce that scatters its roll by metres.
So this planner launches low (``play.roll_elevation`` above the horizontal, in the direction of the hole
turned by an azimuth) and solves for the launch speed and the azimuth so that the ball, bouncing and rolling
over the known green, passes the cup's centre and would stop ``play.roll_past`` beyond it: it then crosses
the rim at :math:`\sqrt{2 a\, d}`, about 0.7 m/s on a 10 ft green, well under the cup's capture speed.

Its model of the bounce and the roll is the planner's own scene of the hole (`build_scene` of the model's
config, the terrain the paper assumes known, with the cup covered by a lid of turf so that the stopping point
is a smooth function of the launch): it flies the launch there and simulates the bounces and the roll. It
never reads the trial's world. The solve is a Broyden iteration on (speed, azimuth) from a flat-green
estimate, about 6-10 simulated shots.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from mjgolf.aim.choice import CHANCE_ENOUGH, Candidate, admitted, pick
from mjgolf.aim.shoot import ShotSolution
from mjgolf.config import Config
from mjgolf.scene import ground as green
from mjgolf.scene import turf
from mjgolf.scene.build import Scene, _single_ground_contact, build_scene, build_spec, compile_model
from mjgolf.scene.probes import launch_ball
from mjgolf.trial.golfrecord import ShotCandidateInfo, ShotChoiceInfo
from mjgolf.trial.judge import ground_mask

__all__ = ["DriveLaw", "RollInPlanner", "Stop", "flat_green_speed", "lidded_scene", "simulate_stop"]

T_MAX = 15.0  # s of simulated shot
REST_SPEED = 0.01  # m/s
MAX_ITERS = 10
TOL_ALONG = 0.04  # m, on the stopping point past the hole
TOL_CROSS = 0.004  # m, on the line through the cup's centre
SPEED_SCAN = np.linspace(-0.06, 0.06, 13)  # relative speeds scanned about the solution in the open cup


@dataclass(frozen=True)
class Stop:
    """A simulated shot in the lidded scene, in the frame of the line from the ball to the hole."""

    along: float  # m, where the ball stopped, along the line past the hole's centre (negative: short)
    cross: float  # m, across the line where it passed the hole's centre (where it stopped, if short)
    landing: np.ndarray  # (3,) m, the first touch of the ground
    landing_time: float  # s
    landing_vel: np.ndarray  # (3,) m/s, just before it


@functools.lru_cache(maxsize=8)
def lidded_scene(cfg: Config, hole_xy: tuple[float, float]) -> Scene:
    """The planner's scene of the hole with the cup covered flush by a disc of the green's turf."""
    spec, terrain = build_spec(cfg, hole_xy)
    contact = turf.ground_contact(cfg) if turf.is_penner(cfg) else _single_ground_contact(cfg)
    r = cfg.hole.funnel_top_radius + 0.02
    hx, hy = terrain.hole_xy
    spec.worldbody.add_geom(
        name="lid",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[r, 0.01, 0],
        pos=[hx, hy, terrain.hole_z - 0.01],
        **contact,
    )
    return Scene(compile_model(spec, cfg), spec, cfg, terrain, np.array([hx, hy, terrain.hole_z]))


def _spin(spin: np.ndarray | None) -> np.ndarray:
    """The free joint's angular velocity for a world-frame `spin`: the ball starts unrotated, so they agree."""
    return np.zeros(3) if spin is None else np.asarray(spin, float).reshape(3)


SpinLaw = Callable[[np.ndarray], np.ndarray]  # launch velocity (world m/s) -> its spin (world rad/s)
# launch velocity (world m/s) -> the planned peak of its stroke over the drives (`mjgolf.robot.plancheck.drive_law`)
DriveLaw = Callable[[np.ndarray], float]


def _spin_law(spin: np.ndarray | SpinLaw | None) -> SpinLaw:
    """`spin` as a law of the launch: a strike model's prediction for each launch, or one spin for all (none: 0)."""
    if callable(spin):
        return lambda v: _spin(spin(v))
    w = _spin(spin)
    return lambda v: w


def _ball_addresses(model: mujoco.MjModel) -> tuple[int, int]:
    j = model.joint("ball")
    return int(j.qposadr[0]), int(j.dofadr[0])


def simulate_stop(
    scene: Scene, p_ball: np.ndarray, v0: np.ndarray, u: np.ndarray, spin: np.ndarray | None = None
) -> Stop:
    """Fly `v0` (spinning at `spin`, world rad/s) from `p_ball` in `scene` until the ball rests (or `T_MAX`)."""
    model = scene.model
    data, (qa, da) = launch_ball(scene, p_ball, v0, _spin(spin)), _ball_addresses(model)
    hole = np.asarray(scene.hole_pos, float)
    n = np.array([-u[1], u[0]])
    h = model.opt.timestep
    cross, quiet, landing = math.nan, 0, None
    ground = ground_mask(model).copy()  # the judge's ground, and the lid
    ground[model.geom("lid").id] = True
    for k in range(int(T_MAX / h)):
        vel = data.qvel[da : da + 3].copy()
        green.follow(model, data)
        mujoco.mj_step(model, data)
        if landing is None and data.ncon:
            g1, g2 = data.contact.geom1[: data.ncon], data.contact.geom2[: data.ncon]
            if np.any(ground[g1] | ground[g2]):
                landing = (data.qpos[qa : qa + 3].copy(), (k + 1) * h, vel)
        d = data.qpos[qa : qa + 2] - hole[:2]
        if math.isnan(cross) and d @ u >= 0.0:
            cross = float(d @ n)
        quiet = quiet + 1 if float(np.linalg.norm(data.qvel[da : da + 3])) < REST_SPEED else 0
        if quiet * h > 0.2:
            break
    d = data.qpos[qa : qa + 2] - hole[:2]
    if landing is None:
        landing = (data.qpos[qa : qa + 3].copy(), T_MAX, data.qvel[da : da + 3].copy())
    return Stop(float(d @ u), float(d @ n) if math.isnan(cross) else cross, *landing)


@functools.lru_cache(maxsize=8)
def _open_scene(cfg: Config, hole_xy: tuple[float, float]) -> Scene:
    return build_scene(cfg, hole_xy)


def simulate_holed(scene: Scene, p_ball: np.ndarray, v0: np.ndarray, spin: np.ndarray | None = None) -> bool:
    """Whether `v0` (spinning at `spin`) from `p_ball` drops into the (open) cup of `scene` (within `T_MAX`)."""
    model, cfg = scene.model, scene.cfg
    data, (qa, da) = launch_ball(scene, p_ball, v0, _spin(spin)), _ball_addresses(model)
    hole = np.asarray(scene.hole_pos, float)
    r2, h, quiet = cfg.hole.cup_radius**2, model.opt.timestep, 0
    for _ in range(int(T_MAX / h)):
        green.follow(model, data)
        mujoco.mj_step(model, data)
        d = data.qpos[qa : qa + 2] - hole[:2]
        if data.qpos[qa + 2] < hole[2] - cfg.ball.radius - 0.02 and d @ d < r2:
            return True
        quiet = quiet + 1 if float(np.linalg.norm(data.qvel[da : da + 3])) < REST_SPEED else 0
        if quiet * h > 0.2:
            return False
    return False


def flat_green_speed(cfg: Config, distance: float, elevation: float, drop: float) -> float:
    """A first guess of the launch speed: fly `elevation` over a level green `drop` m below the ball, keep
    5/7 of the horizontal speed (slide to roll), roll the rest at the Stimpmeter's deceleration."""
    a = (5.0 / 7.0) * cfg.terrain.rolling_friction / cfg.ball.radius * cfg.sim.gravity
    g, ce, se = cfg.sim.gravity, math.cos(elevation), math.sin(elevation)
    drop = max(drop, 0.0)
    lo, hi = 0.1, 30.0
    for _ in range(60):
        s = 0.5 * (lo + hi)
        t = (s * se + math.sqrt((s * se) ** 2 + 2 * g * drop)) / g
        x_fly = s * ce * t
        roll = (5.0 / 7.0 * s * ce) ** 2 / (2 * a)
        lo, hi = (s, hi) if x_fly + roll < distance else (lo, s)
    return 0.5 * (lo + hi)


class RollInPlanner:
    """`solve(p_ball, p_hole)` like `Shooter.solve`: a low launch that rolls into the hole."""

    replans = 1  # solves of a robot plan from its predicted launch point (`mjgolf.methods.local`)

    def __init__(self, cfg: Config) -> None:
        self.cfg = cfg

    def first_guess(self, p_ball: np.ndarray, p_hole: np.ndarray) -> np.ndarray:
        """The launch a robot plan starts from, for its launch point: the flat-green `estimate`."""
        return self.estimate(p_ball, p_hole)

    def _holed_speeds(
        self, p_ball: np.ndarray, p_hole: np.ndarray, u: np.ndarray, x: np.ndarray, elevation: float, spin: SpinLaw
    ) -> tuple[np.ndarray, int]:
        """Scan the speed about `x` in the scene with the open cup (`SPEED_SCAN`) and take the middle of the
        longest run of speeds that hole, with the run's length; `x` itself and 0 where none does."""
        x, run, _ = self._holed_run(p_ball, p_hole, u, x, elevation, spin)
        return x, len(run)

    def _holed_run(
        self, p_ball: np.ndarray, p_hole: np.ndarray, u: np.ndarray, x: np.ndarray, elevation: float, spin: SpinLaw
    ) -> tuple[np.ndarray, list[int], np.ndarray]:
        """`_holed_speeds` with the run's scan indices and the speeds scanned."""
        scene = _open_scene(self.cfg, (round(float(p_hole[0]), 9), round(float(p_hole[1]), 9)))
        speeds = x[0] * (1.0 + SPEED_SCAN)
        vs = [self._v0(u, s, x[1], elevation) for s in speeds]
        holed = [simulate_holed(scene, p_ball, v, spin(v)) for v in vs]
        runs, run = [], []
        for k, h in enumerate(holed):
            if h:
                run.append(k)
            elif run:
                runs.append(run)
                run = []
        if run:
            runs.append(run)
        if not runs:
            return x, [], speeds
        best = max(runs, key=len)
        return np.array([0.5 * (speeds[best[0]] + speeds[best[-1]]), x[1]]), best, speeds

    def estimate(self, p_ball: np.ndarray, p_hole: np.ndarray, elevation: float | None = None) -> np.ndarray:
        """The flat-green estimate of the launch (no simulation): straight at the hole, `flat_green_speed`, at
        `elevation` degrees (default ``play.roll_elevation``)."""
        p_ball = np.asarray(p_ball, float).reshape(3)
        p_hole = np.asarray(p_hole, float).reshape(3)
        d_xy = p_hole[:2] - p_ball[:2]
        dist = float(np.linalg.norm(d_xy))
        drop = float(p_ball[2] - self.cfg.ball.radius - p_hole[2])
        el = self.cfg.play.roll_elevation if elevation is None else float(elevation)
        speed = flat_green_speed(self.cfg, dist + self.cfg.play.roll_past, math.radians(el), drop)
        return self._v0(d_xy / dist, speed, 0.0, el)

    @staticmethod
    def _v0(u: np.ndarray, speed: float, azimuth: float, elevation: float) -> np.ndarray:
        el = math.radians(elevation)
        c, s = math.cos(azimuth), math.sin(azimuth)
        d = np.array([c * u[0] - s * u[1], s * u[0] + c * u[1]])
        return speed * np.array([math.cos(el) * d[0], math.cos(el) * d[1], math.sin(el)])

    def _broyden(
        self,
        scene: Scene,
        p_ball: np.ndarray,
        u: np.ndarray,
        dist: float,
        drop: float,
        elevation: float,
        spin: SpinLaw,
    ) -> tuple[np.ndarray, Stop, int]:
        """Solve (speed, azimuth) at `elevation` in the lidded `scene`: the best launch found, its stop, the shots."""
        past = self.cfg.play.roll_past
        x = np.array([flat_green_speed(self.cfg, dist + past, math.radians(elevation), drop), 0.0])

        def residual(x: np.ndarray) -> tuple[np.ndarray, Stop]:
            v = self._v0(u, x[0], x[1], elevation)
            stop = simulate_stop(scene, p_ball, v, u, spin(v))
            return np.array([stop.along - past, stop.cross]), stop

        r, stop = residual(x)
        # the Jacobian's first guess: d(along)/d(speed) from the flat-green roll, d(cross)/d(azimuth) = distance
        jac = np.array([[2.0 * (dist + past) / x[0], 0.0], [0.0, dist]])
        sims = 1
        best = (float(abs(r[0]) / TOL_ALONG + abs(r[1]) / TOL_CROSS), tuple(x), stop)
        for _ in range(MAX_ITERS):
            if abs(r[0]) < TOL_ALONG and abs(r[1]) < TOL_CROSS:
                break
            dx = -np.linalg.solve(jac, r)
            dx[0] = float(np.clip(dx[0], -0.3 * x[0], 0.3 * x[0]))
            dx[1] = float(np.clip(dx[1], -0.05, 0.05))
            r_new, stop_new = residual(x + dx)
            sims += 1
            jac += np.outer(r_new - r - jac @ dx, dx) / float(dx @ dx)  # Broyden
            x, r, stop = x + dx, r_new, stop_new
            best = min(best, (float(abs(r[0]) / TOL_ALONG + abs(r[1]) / TOL_CROSS), tuple(x), stop))
        return np.array(best[1]), best[2], sims

    def solve(self, p_ball: np.ndarray, p_hole: np.ndarray, spin: np.ndarray | SpinLaw | None = None) -> ShotSolution:
        """Solve at ``play.roll_elevation``, then at each of ``play.roll_retries`` in turn until a speed about
        the solution holes in the open cup (the last elevation's solution if none does). `spin`: the ball's
        spin at the launch (world rad/s, e.g. the strike model's prediction), which the bounce and the roll feel, or
        a law giving it for each launch tried (`SpinLaw`, e.g. a swing model's); none by default."""
        t0 = time.perf_counter()
        cfg = self.cfg
        p_ball, p_hole, scene, u, dist, drop = self._setup(p_ball, p_hole)
        sims, w = 0, _spin_law(spin)
        for elevation in (cfg.play.roll_elevation, *cfg.play.roll_retries):
            x, stop, n = self._broyden(scene, p_ball, u, dist, drop, elevation, w)
            x, run = self._holed_speeds(p_ball, p_hole, u, x, elevation, w)
            sims += n + len(SPEED_SCAN)
            if run:
                break
        return self._solution(scene, p_ball, u, x, elevation, stop, bool(run), w, sims, t0)

    def _setup(
        self, p_ball: np.ndarray, p_hole: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, Scene, np.ndarray, float, float]:
        """(p_ball, p_hole, the lidded scene, the unit line to the hole, its distance, the drop to the green)."""
        cfg = self.cfg
        p_ball = np.asarray(p_ball, float).reshape(3)
        p_hole = np.asarray(p_hole, float).reshape(3)
        scene = lidded_scene(cfg, (round(float(p_hole[0]), 9), round(float(p_hole[1]), 9)))
        hole = np.asarray(scene.hole_pos, float)
        d_xy = hole[:2] - p_ball[:2]
        dist = float(np.linalg.norm(d_xy))
        drop = float(p_ball[2] - cfg.ball.radius - scene.terrain.surface_height(np.array(0.0), np.array(0.0)))
        return p_ball, p_hole, scene, d_xy / dist, dist, drop

    def _solution(
        self,
        scene: Scene,
        p_ball: np.ndarray,
        u: np.ndarray,
        x: np.ndarray,
        elevation: float,
        stop: Stop,
        holed: bool,
        w: SpinLaw,
        sims: int,
        t0: float,
    ) -> ShotSolution:
        v0 = self._v0(u, x[0], x[1], elevation)
        if holed:  # the stop and the landing of the launch chosen
            stop = simulate_stop(scene, p_ball, v0, u, w(v0))
            sims += 1
        vel = stop.landing_vel
        angle = float(math.atan2(math.hypot(vel[0], vel[1]), -vel[2])) if vel[2] < 0 else math.pi / 2
        return ShotSolution(
            v0=v0,
            flight_time=float(stop.landing_time),
            dt=float(scene.model.opt.timestep),
            n_steps=int(round(stop.landing_time / scene.model.opt.timestep)),
            iterations=sims,
            max_violation=0.0,
            solve_time=time.perf_counter() - t0,
            landing_pos=np.asarray(stop.landing, float),
            landing_vel=np.asarray(vel, float),
            landing_angle=angle,
        )

    def choose(
        self,
        p_ball: np.ndarray,
        p_hole: np.ndarray,
        speed_scatter: float,
        spin: np.ndarray | SpinLaw | None = None,
        drives: DriveLaw | None = None,
    ) -> tuple[ShotSolution, ShotChoiceInfo]:
        """The shot most likely to hole under a launch-speed scatter (std `speed_scatter`, m/s), among the
        elevations ``play.roll_elevation`` and ``play.roll_retries``.

        Each candidate is solved as in `solve` and its catch is the run of scanned speeds (`SPEED_SCAN`) that hole
        in the open cup, widened by half a scan step at each end. Its chance is that of a normal launch speed
        about the run's middle falling inside it. `drives` (`DriveLaw`) gives the planned peak of the stroke of a
        launch over the drives; a candidate whose peak is above ``play.drive_margin`` is refused. The candidates are
        tried in order and the first one not refused whose chance is at least `CHANCE_ENOUGH` is taken (the rest
        are not solved); where none is, the largest chance not refused wins (a tie, the earlier elevation), and
        where every candidate is refused, the one whose stroke demands least."""
        t0 = time.perf_counter()
        p_ball, p_hole, scene, u, dist, drop = self._setup(p_ball, p_hole)
        w, sims, sigma = _spin_law(spin), 0, max(float(speed_scatter), 1e-6)
        step = float(SPEED_SCAN[1] - SPEED_SCAN[0])
        found: list[Candidate] = []
        for elevation in (self.cfg.play.roll_elevation, *self.cfg.play.roll_retries):
            x, stop, n = self._broyden(scene, p_ball, u, dist, drop, elevation, w)
            x, run, speeds = self._holed_run(p_ball, p_hole, u, x, elevation, w)
            sims += n + len(SPEED_SCAN)
            lo = hi = p = 0.0
            if run:
                lo = float(speeds[run[0]] - 0.5 * step * x[0])
                hi = float(speeds[run[-1]] + 0.5 * step * x[0])
                z = sigma * math.sqrt(2.0)
                p = 0.5 * (math.erf((hi - x[0]) / z) - math.erf((lo - x[0]) / z))
            ratio = None if drives is None else float(drives(self._v0(u, x[0], x[1], elevation)))
            found.append(Candidate(elevation, x, stop, bool(run), lo, hi, p, ratio))
            if p >= CHANCE_ENOUGH and admitted(found[-1], self.cfg.play.drive_margin):
                break
        k, reason = pick(found, sigma, self.cfg.play.drive_margin)
        c = found[k]
        sol = self._solution(scene, p_ball, u, c.x, c.elevation, c.stop, c.holed, w, sims, t0)
        cands = tuple(
            ShotCandidateInfo(
                elevation=float(f.elevation),
                v0=tuple(self._v0(u, f.x[0], f.x[1], f.elevation).tolist()),
                catch_lo=f.lo,
                catch_hi=f.hi,
                p_hole=f.p,
                drive_ratio=f.drive_ratio,
            )
            for f in found
        )
        return sol, ShotChoiceInfo(chosen=k, candidates=cands, speed_scatter=sigma, reason=reason)
