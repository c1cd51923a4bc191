"""Offscreen pictures of a scene: ``python -m mjgolf.render --out scene.png``.

Rendering needs no display: it uses EGL or OSMesa (``MUJOCO_GL``). Without ``MUJOCO_GL`` set and
without a display, OSMesa is chosen (Debian: ``apt-get install libosmesa6``).
"""

from __future__ import annotations

import os
import sys

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY") and "mujoco" not in sys.modules:
    os.environ["MUJOCO_GL"] = "osmesa"

import argparse  # noqa: E402
from pathlib import Path  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from mjgolf.cli import add_config_args, config_from_args, run_cli  # noqa: E402
from mjgolf.errors import ConfigError  # noqa: E402


def render_frame(
    model: mujoco.MjModel, data: mujoco.MjData, camera: str = "overview", width: int = 960, height: int = 540
) -> np.ndarray:
    """One RGB frame (height, width, 3) uint8 from a named camera."""
    if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
        names = [model.camera(i).name for i in range(model.ncam)]
        raise ConfigError(f"unknown camera {camera!r}; cameras: {', '.join(names)}")
    with mujoco.Renderer(model, height=height, width=width) as renderer:
        renderer.update_scene(data, camera=camera)
        return renderer.render().copy()


def save_png(path: str | Path, rgb: np.ndarray) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    matplotlib.image.imsave(path, rgb)
    return path


def main(argv: list[str] | None = None) -> int:
    from mjgolf.scene import build_scene

    parser = argparse.ArgumentParser(prog="mjgolf.render", description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="scene.png", help="PNG file to write")
    parser.add_argument(
        "--hole", nargs=2, type=float, metavar=("X", "Y"), help="hole position (m); default court centre"
    )
    parser.add_argument("--camera", default="overview", help="camera name (overview, follow)")
    parser.add_argument("--width", type=int, default=960)
    parser.add_argument("--height", type=int, default=540)
    add_config_args(parser)
    args = parser.parse_args(argv)

    def run() -> None:
        if not (16 <= args.width <= 4096 and 16 <= args.height <= 4096):
            raise ConfigError("--width and --height must lie in [16, 4096]")
        cfg = config_from_args(args)
        scene = build_scene(cfg, tuple(args.hole) if args.hole else None)
        data = mujoco.MjData(scene.model)
        scene.reset(data)
        path = save_png(args.out, render_frame(scene.model, data, args.camera, args.width, args.height))
        print(f"wrote {path}")

    return run_cli("mjgolf.render", run)


if __name__ == "__main__":
    raise SystemExit(main())
