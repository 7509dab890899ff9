"""Light a PyVista off-screen screenshot with Screen Space Obscurances from its depth buffer.

PyVista (VTK) draws the scene; we read back its colour image, its depth buffer and its camera's
projection matrix, rebuild a G-buffer from the depth (:mod:`obscurances.gbuffer_from_depth`)
and multiply the screenshot by the obscurance with colour bleeding. Needs ``pip install
pyvista``; it runs headless (VTK's wheels fall back to EGL or OSMesa when there is no display)::

    python examples/pyvista_ssao.py --out pyvista_sso --size 640x480

writes ``screenshot.png`` (PyVista's own image), ``sso.png`` (the same lit by SSO),
``obscurance.png`` and ``depth.npz`` (the linear depth and the projection it came with).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from obscurances import SSOSettings, compute_obscurances
from obscurances.color import srgb_to_linear, to_srgb8
from obscurances.gbuffer_from_depth import gbuffer_from_depth


def build_plotter(size: tuple[int, int]):
    """A small scene with creases and contacts: a box, a sphere and a torus on a floor."""
    import pyvista as pv

    p = pv.Plotter(off_screen=True, window_size=list(size))
    p.set_background("white")
    p.add_mesh(pv.Plane(center=(0, 0, 0), direction=(0, 0, 1), i_size=6, j_size=6), color="w")
    p.add_mesh(pv.Cube(center=(-1.0, 0.0, 0.5)), color="tomato")
    p.add_mesh(pv.Sphere(radius=0.6, center=(0.8, 0.6, 0.6), theta_resolution=48), color="w")
    torus = pv.ParametricTorus(ringradius=0.5, crosssectionradius=0.2).translate((0.5, -1.2, 0.2))
    p.add_mesh(torus, color="steelblue")
    p.camera_position = [(4.0, -5.5, 4.0), (0.0, 0.0, 0.4), (0.0, 0.0, 1.0)]
    return p


def _matrix(m) -> np.ndarray:
    return np.array([[m.GetElement(i, j) for j in range(4)] for i in range(4)])


def capture(size: tuple[int, int]):
    """PyVista's screenshot (uint8 sRGB), linear view depth (−z, NaN on background), OpenGL
    projection and view matrices of the scene, all top row first."""
    plotter = build_plotter(size)
    try:
        shot = plotter.screenshot(return_img=True)[:, :, :3]
        # The depth is drawn again without anti-aliasing: VTK's multisampled depth is one
        # sample's (a third of a pixel off the centre), which tilts every slanted surface.
        plotter.disable_anti_aliasing()
        plotter.render()
        # camera-space z (negative in front of the camera), NaN on background
        z = plotter.get_image_depth(fill_value=np.nan)
        # VTK's projection maps to z in [-1, 1] as OpenGL's does, column vectors
        proj = _matrix(plotter.camera.GetProjectionTransformMatrix(size[0] / size[1], -1, 1))
        view = _matrix(plotter.camera.GetViewTransformMatrix())
    finally:
        plotter.close()
    return shot, -np.asarray(z, np.float64), proj, view


def sso_of_screenshot(size: tuple[int, int], settings: SSOSettings | None = None):
    """(screenshot uint8, SSO-lit uint8, Maps, linear depth, projection) of the scene."""
    shot, depth, proj, _ = capture(size)
    g = gbuffer_from_depth(depth, proj, kind="linear", albedo=shot)
    maps = compute_obscurances(
        g.position, g.normal, g.albedo, proj, settings or SSOSettings(), mask=g.mask
    )
    lit = srgb_to_linear(shot / 255.0) * maps.obscurance_rgb
    sso = np.where(g.mask[:, :, None], to_srgb8(lit), shot)
    return shot, sso, maps, depth, proj


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"size {text!r} is not WIDTHxHEIGHT, e.g. 640x480"
        ) from None
    if w < 8 or h < 8:
        raise argparse.ArgumentTypeError(f"size {text!r} must be at least 8x8")
    return w, h


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="pyvista_sso", help="output folder; default ./pyvista_sso")
    ap.add_argument("--size", type=_size, default=(640, 480), help="WIDTHxHEIGHT; default 640x480")
    args = ap.parse_args(argv)
    try:
        import pyvista  # noqa: F401
    except ImportError:
        print(
            "error: this example needs PyVista; install it with: pip install pyvista",
            file=sys.stderr,
        )
        return 2
    shot, sso, maps, depth, proj = sso_of_screenshot(args.size)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    Image.fromarray(shot).save(out / "screenshot.png")
    Image.fromarray(sso).save(out / "sso.png")
    Image.fromarray(np.round(np.clip(maps.obscurance, 0, 1) * 255).astype(np.uint8)).save(
        out / "obscurance.png"
    )
    np.savez_compressed(out / "depth.npz", depth=depth, projection=proj)
    covered = maps.mask.mean() * 100
    print(f"{args.size[0]}x{args.size[1]}, {covered:.0f}% covered -> {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
