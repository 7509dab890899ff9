"""The measurements behind issue 23's bounds, each in a fresh process, as one JSON object.

    python benchmarks/reliability_bounds.py [--out docs/bench/reliability_bounds.json]

* ``diagonal``: ``compute_obscurances`` on a built-in scene's own G-buffer (80x60) with
  ``diagonal`` at 1x .. 10000x the visible points' extent; each band's mean over the covered
  pixels. Larger reaches can only obscure more (the paper's rho(d) = d / dmax falls), so a mean
  that rises again marks where the screen-space reach breaks down (white maps): the figure
  behind ``obscurances.api.MAX_DIAGONAL_RATIO``.
* ``scale``: a built-in scene scaled by 1e-6 .. 1e-18 (camera too) against itself at scale 1,
  96x72: the mean |error| of the obscurance map, the figure behind
  ``obscurances.loaders.MIN_DIAGONAL``.
* ``texture``: peak resident memory of one 64x48 ``render_scene`` of a two-triangle scene with
  an NxN RGB texture, less the same scene without one, per texel: the figure behind
  ``obscurances.api.TEXTURE_BYTES_PER_TEXEL`` (the estimate must not be below it).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

from toolkit import provenance, write_json

ROOT = Path(__file__).resolve().parents[1]
RATIOS = [1, 3, 10, 30, 100, 300, 1000, 3000, 10000]

DIAGONAL = """
import json, sys
import numpy as np
import obscurances.api
from obscurances import compute_obscurances, render_scene
obscurances.api.MAX_DIAGONAL_RATIO = float("inf")  # what the bound is measured for
m = render_scene(sys.argv[1], size=(80, 60))
pts = m.position[m.mask]
extent = float(np.linalg.norm(pts.max(0) - pts.min(0)))
rows = []
for ratio in json.loads(sys.argv[2]):
    r = compute_obscurances(m.position, m.normal, m.albedo, m.projection, mask=m.mask,
                            diagonal=extent * ratio)
    rows.append({"ratio": ratio, **{k: float(getattr(r, k)[m.mask].mean())
                                    for k in ("low", "mid", "high", "obscurance")}})
print(json.dumps({"extent": extent, "rows": rows}))
"""

TEXTURE = """
import resource, sys
from obscurances import render_scene
from obscurances.loaders import load_scene
scene = load_scene(sys.argv[1])
render_scene(scene, size=(64, 48))
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)
"""


SCALE = """
import dataclasses, json, sys
import numpy as np
import obscurances.loaders
from obscurances import Camera, render_scene
from obscurances.api import frame_camera
from obscurances.scene import Scene
obscurances.loaders.MIN_DIAGONAL = 0.0  # what the bound is measured for
base = obscurances.loaders.load_scene(sys.argv[1])
cam = frame_camera(base, (96, 72))

def at(s):
    parts = [dataclasses.replace(p, positions=p.positions.astype(np.float64) * s)
             for p in base.parts]
    scene = Scene(parts, name="scaled")
    c = Camera(tuple(np.multiply(cam.eye, s)), tuple(np.multiply(cam.target, s)), cam.up, cam.fov)
    maps = render_scene(scene, size=(96, 72), camera=c.with_clip_planes(scene.bounds))
    return scene.diagonal, maps

_, ref = at(1.0)
rows = []
for e in json.loads(sys.argv[2]):
    diagonal, m = at(10.0 ** e)
    both = ref.mask & m.mask
    rows.append({"scale": 10.0 ** e, "diagonal": diagonal,
                 "mae": float(np.abs(m.obscurance - ref.obscurance)[both].mean()),
                 "coverage_changed": int((ref.mask != m.mask).sum())})
print(json.dumps(rows))
"""
EXPONENTS = [-6, -9, -12, -13, -13.5, -14, -14.5, -15, -16, -18]


def _run(code: str, *args: str) -> str:
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code), *args],
        capture_output=True, text=True, check=True, timeout=600,
    )  # fmt: skip
    return out.stdout.strip().splitlines()[-1]


def diagonal(scenes: list[str]) -> dict:
    return {s: json.loads(_run(DIAGONAL, s, json.dumps(RATIOS))) for s in scenes}


def texture(sides: list[int]) -> dict:
    from PIL import Image

    quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    quad += "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / "plain.obj").write_text(quad)
        base = int(_run(TEXTURE, str(folder / "plain.obj")))
        for side in sides:
            Image.effect_noise((side, side), 64).convert("RGB").save(folder / f"t{side}.png")
            (folder / f"t{side}.mtl").write_text(f"newmtl t\nmap_Kd t{side}.png\n")
            model = folder / f"t{side}.obj"
            model.write_text(f"mtllib t{side}.mtl\nusemtl t\n" + quad)
            peak = int(_run(TEXTURE, str(model)))
            rows.append(
                {"side": side, "peak_bytes": peak, "extra_per_texel": (peak - base) / side**2}
            )
    return {"untextured_peak_bytes": base, "rows": rows}


def scale(scenes: list[str]) -> dict:
    return {s: json.loads(_run(SCALE, s, json.dumps(EXPONENTS))) for s in scenes}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=ROOT / "docs" / "bench" / "reliability_bounds.json"
    )
    args = parser.parse_args()
    record = provenance(
        diagonal=diagonal(["default", "cornell", "city"]),
        texture=texture([1024, 2048, 4096]),
        scale=scale(["default", "cornell"]),
    )
    write_json(args.out, record)
    print(json.dumps(record, indent=1)[:3000])


if __name__ == "__main__":
    main()
