r"""Build the MuJoCo model of one golf trial with `mujoco.MjSpec`.

The golfer is composed from the hand-written MJCF files in ``mjcf/``: the iiwa 14
(``iiwa14.xml``) with the club (``club.xml``) on its flange, riding a mocap-free base on two
slide joints ``base_x`` and ``base_y``. The tee holds the ball (body ``ball``, free joint ``ball``)
at the world origin. The terrain is a height field (`mjgolf.scene.terrain`) and the hole is made of
convex mesh pieces; site ``hole`` marks the centre of the rim.

Physics that every consumer (MuJoCo C, MJX, ``mujoco.rollout``, the viewer) must see is in the
model itself:

* **Stokes drag** through MuJoCo's inertia-box fluid model with zero density: a body whose
  equivalent inertia box has mean side :math:`d` feels :math:`f = -3 \pi \beta d\, v`. A solid
  sphere of radius r has :math:`d = r \sqrt{12/5}`, so :math:`\beta = \alpha m / (3 \pi d)` gives
  the ball exactly :math:`-\alpha m v`. The arm feels the same tiny viscosity (a few 1e-4 N s/m).
* **Timestep** 0.5 ms with semi-implicit Euler. The club-ball contact then lasts
  `mjgolf.scene.calibrate.N_CONTACT` = 10 steps (5 ms) at 5 m/s, 4 ms at the strike's 6.4 m/s: stiff enough that
  the face turns by only a few tenths of a radian while it pushes, long enough to be resolved.
  Free flight gains the Euler error g t h / 2 (3.7 mm after 1.5 s). MJX implements fluid drag
  only with Euler, so every backend uses Euler.
* **Contacts** only with the ball: every other geom has contype 0 and conaffinity 1, the ball
  contype 1, so the terrain, tee, club and arm collide with the ball and never with each other.
  The club head and the terrain carry priority 1, so their contact parameters win.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from mjgolf.cache import write_text
from mjgolf.cli import ArgumentParser, add_config_args, config_from_args, output_file, run_cli
from mjgolf.config import Config, get_preset, override
from mjgolf.robot.modes import robot_mode
from mjgolf.scene import air, contact, ground, turf
from mjgolf.scene.mjspec import compile_spec, quiet_attach
from mjgolf.scene.resources import IN_CHECKOUT, MJCF_DIR, mjcf_path
from mjgolf.scene.robot import BASE_JOINTS
from mjgolf.scene.terrain import LIP_CELLS, Terrain, build_terrain, hole_geometry

BASE_HALF = (0.30, 0.25, 0.075)  # m, the base platform box; the arm stands on its top
DEFAULT_SCENE_RESOLUTION = 0.08  # m, terrain grid of the committed mjcf/scene.xml


def tee_top(cfg: Config) -> float:
    """Height of the ball's lowest point on its tee (the robot mode's: a post, a ring)."""
    return robot_mode(cfg).tee_top(cfg)


def ball_start(cfg: Config) -> np.ndarray:
    """World position of the ball's centre on the tee."""
    return np.array([0.0, 0.0, tee_top(cfg) + cfg.ball.radius])


def drag_viscosity(cfg: Config) -> float:
    """The `<option viscosity>` that gives the ball a drag force of exactly -alpha m v."""
    d_eq = cfg.ball.radius * np.sqrt(12.0 / 5.0)
    return cfg.sim.drag_alpha * cfg.ball.mass / (3.0 * np.pi * d_eq)


def _golfer(spec: mujoco.MjSpec) -> None:
    arm = mujoco.MjSpec.from_file(str(mjcf_path("iiwa14.xml")))
    club = mujoco.MjSpec.from_file(str(mjcf_path("club.xml")))
    bx, by, bz = BASE_HALF
    base = spec.worldbody.add_body(name="base", pos=[0, 0, 0])
    base.add_joint(
        name="base_x", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0], range=[-2.5, 1.0], damping=50.0, armature=1.0
    )
    base.add_joint(
        name="base_y", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0], range=[-1.5, 1.5], damping=50.0, armature=1.0
    )
    base.add_geom(
        name="base",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[bx, by, bz],
        pos=[0, 0, bz],
        mass=40.0,
        contype=0,
        conaffinity=1,
        condim=1,
        rgba=[0.3, 0.32, 0.36, 1],
    )
    with quiet_attach():
        arm.site("attachment_site").attach_body(club.body("club"), "", "")
        frame = base.add_frame(pos=[0, 0, 2 * bz])
        frame.attach_body(arm.body("link0"), "", "")
    # The controller compensates gravity (as KUKA's does): gravcomp on every arm and club body.
    for body in spec.bodies:
        if body.name not in ("world", "base"):
            body.gravcomp = 1.0
    for j in BASE_JOINTS:
        spec.add_actuator(
            name=j,
            target=j,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            gainprm=[20000.0] + [0] * 9,
            biasprm=[0, -20000.0, -2500.0] + [0] * 7,
            ctrllimited=1,
            ctrlrange=spec.joint(j).range,
            forcerange=[-4000, 4000],
            forcelimited=1,
        )


def _ball_and_tee(spec: mujoco.MjSpec, cfg: Config) -> None:
    robot_mode(cfg).add_tee(spec, cfg, ball_start(cfg))
    _ball(spec, cfg, spec.worldbody.add_body(name="ball", pos=ball_start(cfg)))


def _ball(spec: mujoco.MjSpec, cfg: Config, ball: mujoco.MjsBody) -> None:
    b = cfg.ball
    ball.add_freejoint(name="ball")
    geom = ball.add_geom(
        name="ball",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[b.radius, 0, 0],
        mass=b.mass,
        contype=1,
        conaffinity=0,
        condim=1,
        friction=[0, 0, 0],
        rgba=[1, 1, 1, 1],
    )
    if cfg.physics.drag == "quadratic":
        air.apply_air(spec, geom, cfg)
    if turf.is_penner(cfg):
        turf.add_ball_core(ball, cfg)
    ball.add_camera(
        name="follow",
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACK,
        pos=[-2.2, -3.6, 1.2],
        xyaxes=[0.85, -0.52, 0, 0.13, 0.21, 0.97],
    )


def _club_contact(spec: mujoco.MjSpec, cfg: Config) -> None:
    head = spec.geom("club_head")
    sd = contact.club_ball_contact(*contact.club_args(cfg))
    head.solref = [float(v) for v in sd.solref]
    head.solimp = list(sd.solimp)
    mu = cfg.physics.face_friction
    head.condim = 3 if mu > 0 else 1  # a face with friction spins the ball (mjgolf.config.PhysicsParams)
    if mu > 0:
        head.friction = [mu, 0.005, 0.0001]
    head.priority = 1


def _options(spec: mujoco.MjSpec, cfg: Config) -> None:
    spec.modelname = "mjgolf"
    spec.option.timestep = cfg.sim.timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.gravity = [0.0, 0.0, -cfg.sim.gravity]
    spec.option.viscosity = drag_viscosity(cfg)
    spec.option.density = 0.0
    if turf.is_penner(cfg) or cfg.physics.face_friction > 0:
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    if cfg.physics.impratio != 1.0:
        spec.option.impratio = cfg.physics.impratio
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    spec.visual.map.zfar = 200.0
    spec.worldbody.add_light(
        name="sun",
        pos=[4, -2, 8],
        dir=[-0.3, 0.2, -1],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[0.8, 0.8, 0.8],
        castshadow=False,
    )


def _single_ground_contact(cfg: Config) -> dict[str, object]:
    """The paper's ground contact: one spring-damper calibrated to ``terrain.restitution``, rolling friction."""
    t = cfg.terrain
    sd = contact.terrain_contact(*contact.terrain_args(cfg)[0])
    return contact.geom_contact(sd, 6, (t.friction, 0.005, t.rolling_friction))


def _terrain_geoms(spec: mujoco.MjSpec, cfg: Config, terrain: Terrain) -> None:
    t = cfg.terrain
    common = turf.ground_contact(cfg) if turf.is_penner(cfg) else _single_ground_contact(cfg)
    h = terrain.heights
    z0, z1 = float(h.min()), float(h.max())
    xs, ys = terrain.xs, terrain.ys
    spec.add_hfield(
        name="terrain",
        size=[(xs[-1] - xs[0]) / 2, (ys[-1] - ys[0]) / 2, z1 - z0, 0.2],
        nrow=h.shape[0],
        ncol=h.shape[1],
        userdata=((h - z0) / (z1 - z0)).ravel().tolist(),
    )
    spec.add_material(name="grass", rgba=[0.36, 0.62, 0.3, 1])
    spec.add_material(name="cup", rgba=[0.85, 0.85, 0.82, 1])
    analytic = ground.is_analytic(cfg)
    spec.worldbody.add_geom(
        name="terrain",
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname="terrain",
        pos=[(xs[0] + xs[-1]) / 2, (ys[0] + ys[-1]) / 2, z0],
        material="grass",
        **({**common, "contype": 0, "conaffinity": 0} if analytic else common),
    )
    if analytic:  # the ball rolls on the terrain's own surface (mjgolf.scene.ground)
        ground.add_plane(spec, common)
    hx, hy = terrain.hole_xy
    center = (hx, hy, terrain.hole_z)
    wall = turf.liner_contact(cfg) if turf.is_penner(cfg) else common  # the cup's liner (mjgolf.scene.turf)
    for piece in hole_geometry(cfg, center, LIP_CELLS * t.resolution):
        spec.add_mesh(name=piece.name, uservert=(piece.vertices - np.array(center)).ravel().tolist())
        spec.worldbody.add_geom(
            name=piece.name,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=piece.name,
            pos=list(center),
            material="grass" if "lip" in piece.name else "cup",
            **(wall if piece.name.startswith("hole_wall") else common),
        )
    hole = cfg.hole
    half = hole.cup_radius + 0.03
    z_bottom = terrain.hole_z - hole.funnel_height - hole.cup_depth
    spec.worldbody.add_geom(
        name="hole_floor",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[half, half, 0.02],
        pos=[hx, hy, z_bottom - 0.02],
        material="cup",
        **common,
    )
    spec.worldbody.add_site(name="hole", pos=list(center), size=[0.02, 0, 0], rgba=[1, 0.1, 0.1, 1])
    spec.worldbody.add_camera(name="overview", pos=[-3.0, -6.5, 4.2], xyaxes=[0.87, -0.49, 0, 0.2, 0.36, 0.91])


def _home_key(spec: mujoco.MjSpec, cfg: Config) -> None:
    """The `home` key. qpos order: base_x, base_y, joint1..7, ball (free); ctrl: arm, then base."""
    for key in list(spec.keys):
        spec.delete(key)
    mode = robot_mode(cfg)
    arm, base = mode.home_arm, mode.home_base
    qpos = [*base, *arm, *ball_start(cfg), 1.0, 0.0, 0.0, 0.0]
    spec.add_key(name="home", qpos=qpos, ctrl=[*arm, *base])


@dataclass(frozen=True)
class Scene:
    """A compiled trial scene. `model` has a `home` keyframe; `terrain` is None for strike scenes."""

    model: mujoco.MjModel
    spec: mujoco.MjSpec
    cfg: Config
    terrain: Terrain | None
    hole_pos: np.ndarray | None  # (3,) world, centre of the rim

    def __post_init__(self) -> None:
        if self.terrain is not None:
            ground.register(self.model, self.terrain, self.cfg)

    def reset(self, data: mujoco.MjData) -> None:
        """Reset `data` to the `home` keyframe and run forward kinematics."""
        mujoco.mj_resetDataKeyframe(self.model, data, self.model.key("home").id)
        mujoco.mj_forward(self.model, data)


def build_spec(
    cfg: Config, hole_xy: tuple[float, float] | None, with_terrain: bool = True
) -> tuple[mujoco.MjSpec, Terrain | None]:
    spec = mujoco.MjSpec()
    _options(spec, cfg)
    _golfer(spec)
    mode = robot_mode(cfg)
    mode.edit_robot(spec)
    _club_contact(spec, cfg)
    _ball_and_tee(spec, cfg)
    terrain = None
    if with_terrain:
        center = cfg.court.center if hole_xy is None else hole_xy
        terrain = build_terrain(cfg, center)
        _terrain_geoms(spec, cfg, terrain)
    elif mode.strike_ground:  # the strike scene still has the ground the robot must not touch
        spec.worldbody.add_geom(name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[10, 10, 0.1], conaffinity=1)
    mode.finish(spec)
    _home_key(spec, cfg)
    return spec, terrain


def build_scene(cfg: Config | None = None, hole_xy: tuple[float, float] | None = None) -> Scene:
    """Compile the full trial scene for a hole at `hole_xy` (default: the court centre)."""
    cfg = cfg or get_preset("paper")
    spec, terrain = build_spec(cfg, hole_xy)
    model = compile_model(spec, cfg)
    hole_pos = np.array([*terrain.hole_xy, terrain.hole_z])
    return Scene(model, spec, cfg, terrain, hole_pos)


def build_strike_scene(cfg: Config | None = None) -> Scene:
    """The arm, club, ball and tee without terrain or hole: the MJX strike scene."""
    cfg = cfg or get_preset("paper")
    spec, _ = build_spec(cfg, None, with_terrain=False)
    return Scene(compile_model(spec, cfg), spec, cfg, None, None)


def compile_model(spec: mujoco.MjSpec, cfg: Config) -> mujoco.MjModel:
    """Compile a scene spec of `cfg`, with what MJCF cannot say per degree of freedom (the turf's rolling
    resistance on the ball's rotational dofs, `mjgolf.scene.turf`)."""
    if turf.is_penner(cfg):
        turf.mark_travel_law(spec, cfg)
    model = compile_spec(spec)
    if turf.is_penner(cfg):
        turf.apply_rolling_resistance(model, cfg)
    return model


def write_default_scene(
    path: Path = MJCF_DIR / "scene.xml", cfg: Config | None = None, hole_xy: tuple[float, float] | None = None
) -> Path:
    """Write a self-contained scene as MJCF (default: court-centre hole, terrain seed 0).

    The committed ``mjcf/scene.xml`` uses a coarser terrain grid (`DEFAULT_SCENE_RESOLUTION`) than
    `build_scene` so that the file stays small; the physics parameters are the same.
    """
    cfg = cfg or override(get_preset("paper"), {"terrain.resolution": DEFAULT_SCENE_RESOLUTION})
    spec, _ = build_spec(cfg, hole_xy)
    compile_spec(spec)
    header = (
        f"<!-- mjgolf scene: preset '{cfg.name}', terrain seed {cfg.terrain.seed}, grid {cfg.terrain.resolution} m. "
        "Generated by `python -m mjgolf.scene.build`; edit mjcf/iiwa14.xml, mjcf/club.xml or mjgolf/scene/build.py "
        "instead. -->\n"
    )
    with quiet_attach():
        xml = spec.to_xml()
    try:
        write_text(Path(path), header + xml)  # atomic: a full disk keeps the old file whole
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
    return path


def default_scene_out() -> Path:
    """Where ``mjgolf scene`` writes without ``--out``: the checkout's committed ``mjcf/scene.xml``, or
    ``scene.xml`` in the current folder when the package is installed (never into site-packages)."""
    return MJCF_DIR / "scene.xml" if IN_CHECKOUT else Path("scene.xml")


def main(argv: list[str] | None = None) -> int:
    """``python -m mjgolf.scene.build``: write the default scene MJCF (or one for another hole)."""
    parser = ArgumentParser(prog="mjgolf.scene.build", description="Write a self-contained scene MJCF.")
    parser.add_argument(
        "--out",
        default=str(default_scene_out()),
        help="MJCF file (default: mjcf/scene.xml in a checkout; scene.xml in the current folder for an installed "
        "package, whose own files are not written)",
    )
    parser.add_argument(
        "--hole", nargs=2, type=float, metavar=("X", "Y"), help="hole position (m); default court centre"
    )
    add_config_args(parser)
    args = parser.parse_args(argv)

    def run() -> None:
        out = output_file(args.out, suffixes=(".xml",))
        cfg = config_from_args(args)
        if not any(s.startswith("terrain.resolution") for s in args.set):
            cfg = override(cfg, {"terrain.resolution": DEFAULT_SCENE_RESOLUTION})
        path = write_default_scene(out, cfg, tuple(args.hole) if args.hole else None)
        print(f"wrote {path}")

    return run_cli("mjgolf.scene.build", run)


if __name__ == "__main__":
    raise SystemExit(main())
