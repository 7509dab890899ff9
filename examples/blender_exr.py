"""Screen Space Obscurances of a Blender render, from its multi-layer OpenEXR passes.

In Blender, enable the view layer's passes Data > Z (``Depth``) or Position, Data > Normal and
Light > Diffuse > Color (``DiffCol``), and save the render as "OpenEXR MultiLayer". In Blender's
Python console, ``print(*[v for r in C.scene.camera.matrix_world.inverted() for v in r])``
prints the 16 numbers of ``--view`` (given as one argument, in quotes). Then::

    python examples/blender_exr.py render.exr --lens-mm 50 --view "M00 M01 ... M33" --out out

writes the package's usual outputs (``final.png``, ``obscurance.png``..., ``maps.npz``) into
``--out``.

Channel naming assumed (Blender's multi-layer EXR: ``<view layer>.<pass>.<channel>``, view layer
``ViewLayer`` by default, ``--layer`` for another):

* ``ViewLayer.Depth.Z``: linear view depth, the distance along the camera's axis (−z in camera
  space), 1e10 where nothing was hit (values ≥ ``--background-depth``, default 1e9, are
  background);
* ``ViewLayer.Position.X/Y/Z``: world-space positions (used when there is no Depth pass; needs
  ``--view``);
* ``ViewLayer.Normal.X/Y/Z``: world-space normals (used with ``--view``; without it, or without
  the pass, flat normals are rebuilt from the depth, :mod:`obscurances.gbuffer_from_depth`);
* ``ViewLayer.DiffCol.R/G/B``: linear diffuse colour (albedo); mid grey without it.

The camera: ``--lens-mm`` and ``--sensor-mm`` (Blender's focal length and sensor width, default
36 mm, sensor fit "Auto": the sensor spans the image's longer side) give the projection;
``--view`` is the world-to-camera matrix, 16 numbers row by row (Blender's camera looks down its
−z with y up, as OpenGL's does, so ``camera.matrix_world.inverted()`` is it as it is).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from obscurances import SSOSettings, compute_obscurances
from obscurances.gbuffer_from_depth import DEFAULT_ALBEDO, flat_normals, positions_from_depth
from obscurances.output import write_outputs

PASSES = {"Depth": "Z", "Position": "XYZ", "Normal": "XYZ", "DiffCol": "RGB"}


def _fail(message: str):
    """A user's mistake: one line on stderr, exit status 2."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(2)


def read_passes(path: str | Path, layer: str = "ViewLayer") -> dict[str, np.ndarray]:
    """The Blender passes in ``path`` by name: Depth (H, W), the others (H, W, 3) float32."""
    import OpenEXR

    channels = OpenEXR.File(str(path), separate_channels=True).channels()
    out = {}
    for name, comps in PASSES.items():
        keys = [f"{layer}.{name}.{c}" for c in comps]
        if all(k in channels for k in keys):
            planes = [np.asarray(channels[k].pixels, np.float32) for k in keys]
            out[name] = planes[0] if len(planes) == 1 else np.stack(planes, axis=-1)
    if "Depth" not in out and "Position" not in out:
        found = sorted({k.rsplit(".", 1)[0] for k in channels})
        _fail(
            f"'{path}' has neither {layer}.Depth.Z nor {layer}.Position.X/Y/Z "
            f"(it has {', '.join(found[:12])}); enable the Z or Position pass, or give --layer"
        )
    return out


def blender_projection(lens_mm: float, sensor_mm: float, size: tuple[int, int]) -> np.ndarray:
    """The OpenGL projection of a Blender perspective camera, sensor fit Auto (near and far do
    not matter for linear depth: 0.1 and 1000)."""
    w, h = size
    scale = 2.0 * lens_mm / sensor_mm  # 1 / tan(half the field of view along the longer side)
    sx, sy = (scale, scale * w / h) if w >= h else (scale * h / w, scale)
    n, f = 0.1, 1000.0
    return np.array(
        [
            [sx, 0, 0, 0],
            [0, sy, 0, 0],
            [0, 0, (f + n) / (n - f), 2 * f * n / (n - f)],
            [0, 0, -1, 0],
        ]
    )


def gbuffer(passes, projection, view=None, background_depth=1e9):
    """(position, normal, albedo, mask) in camera space from the Blender passes."""
    if "Depth" in passes:
        pos, mask = positions_from_depth(passes["Depth"], projection, "linear", background_depth)
    elif view is not None:
        world = passes["Position"].astype(np.float64)
        pos = (world @ view[:3, :3].T + view[:3, 3]).astype(np.float32)
        mask = np.isfinite(pos).all(-1) & (pos[..., 2] < 0) & (np.abs(world).sum(-1) > 0)
        pos = np.where(mask[..., None], pos, 0.0).astype(np.float32)
    else:
        _fail("the Position pass is in world space: give --view (16 numbers)")
    normal = None
    if "Normal" in passes and view is not None:
        n = passes["Normal"].astype(np.float64) @ view[:3, :3].T
        n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-30)
        n = np.where((n * pos).sum(-1, keepdims=True) > 0, -n, n)  # face the camera
        ok = mask & (np.abs(passes["Normal"]).sum(-1) > 0)
        if ok.sum() == mask.sum():
            normal = np.where(mask[..., None], n, 0.0).astype(np.float32)
    if normal is None:
        normal = flat_normals(pos, mask)
    if "DiffCol" in passes:
        albedo = np.clip(np.nan_to_num(passes["DiffCol"]), 0.0, 1.0).astype(np.float32)
    else:
        albedo = np.full(pos.shape, DEFAULT_ALBEDO, np.float32)
    return pos, normal, albedo, mask


def _matrix(text: str) -> np.ndarray:
    """16 numbers, separated by spaces or commas, as a (4, 4) matrix (one argument: argparse
    would take a number like -1e-17 among several for an option)."""
    try:
        values = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        values = []
    if len(values) != 16 or not np.isfinite(values).all():
        raise argparse.ArgumentTypeError(f"{text!r:.60} is not 16 numbers (a 4x4 matrix)")
    return np.asarray(values, np.float64).reshape(4, 4)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("exr", help="Blender's multi-layer OpenEXR render")
    ap.add_argument("--layer", default="ViewLayer", help="view layer name; default ViewLayer")
    ap.add_argument("--lens-mm", type=float, default=50.0, help="focal length; default 50")
    ap.add_argument("--sensor-mm", type=float, default=36.0, help="sensor width; default 36")
    ap.add_argument(
        "--view",
        type=_matrix,
        metavar='"M00 M01 ... M33"',
        help="world-to-camera matrix, 16 numbers row by row in one argument",
    )
    ap.add_argument(
        "--background-depth", type=float, default=1e9, help="depth at or above it is background"
    )
    ap.add_argument("--out", default="blender_sso", help="output folder; default ./blender_sso")
    args = ap.parse_args(argv)
    if not Path(args.exr).is_file():
        _fail(f"'{args.exr}' is not a file; give the path of Blender's EXR render")
    if args.lens_mm <= 0 or args.sensor_mm <= 0:
        _fail("--lens-mm and --sensor-mm must be positive millimetres")
    passes = read_passes(args.exr, args.layer)
    h, w = next(iter(passes.values())).shape[:2]
    projection = blender_projection(args.lens_mm, args.sensor_mm, (w, h))
    view = args.view
    pos, normal, albedo, mask = gbuffer(passes, projection, view, args.background_depth)
    maps = compute_obscurances(pos, normal, albedo, projection, SSOSettings(), mask=mask)
    write_outputs(maps, args.out)
    used = ", ".join(sorted(passes))
    print(f"{w}x{h} from {used}; {mask.mean() * 100:.0f}% covered -> {args.out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
