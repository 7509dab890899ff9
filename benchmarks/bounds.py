"""Bounds of what more information could give a screen-space method (issue 12, item 1).

    python benchmarks/bounds.py [--scenes default,cornell,sponza] [--size 200x150] [--spp 128]
                                [--cache DIR] [--report-only]

For every scene of the quality report (benchmarks/common.py: its scenes, cameras and settings,
``common.paper_centre()``) the SSO G-buffer is rendered once and its covered pixels are traced
(:func:`obscurances.trace.trace_points`, the same cosine-weighted rays, seed 1, as the scene
reference) against each *source of information* alone, every one an exact Embree mesh:

* ``scene``: the scene's triangles (the reference every other row is compared with);
* ``heightfield``: the one-layer height field, ``trace_reference(..., heightfield=True)``;
* ``guard F``: the height field of a G-buffer rendered with the same eye, target and up and a
  frustum widened by F of the view's width and height on every side (vertical fov from
  tan(fov'/2) = tan(fov/2)·H'/H, so its pixels are the view's and the view is its centre);
  the idea of filament's ``GuardBandOptions``;
* ``layers D``: two depth layers, the second the nearest surface at least D (× scene diagonal)
  beyond the first hit along each pixel's ray (a second ray from first hit + D through the scene
  tracer), each layer a height-field mesh (:func:`obscurances.trace.heightfield_faces`), traced
  together: Mara, McGuire, Nowrouzezahrai and Luebke, "Deep G-Buffers for Stable Global
  Illumination Approximation", HPG 2016 (their minimum separation);
* ``voxels N``: the scene's surfaces voxelised in cubic cells of the bounding box's longest side
  / N (triangles sampled at half a cell's spacing; a cell's colour is its samples' mean), the
  occupied cells' boundary faces as a box mesh. A G-buffer point lies inside its own cell, so
  its rays start one cell diagonal out along the normal, as a cone tracer starts its cone
  (Crassin, Neyret, Sainz, Green, Eisemann, "Interactive Indirect Illumination Using Voxel Cone
  Tracing", 2011; Unreal's distance-field AO has the same self-occlusion offset).

Per source: MAE, SSIM and bias (source − scene, :func:`obscurances.compare.map_metrics`) of the
low, mid and high bands and the combined ``obscurance``, its size (triangles, voxels, mesh bytes,
and the bytes of its natural GPU form: float32 depth per pixel and layer, one byte per voxel),
the seconds to make it (G-buffer, second ray, voxelisation) and to trace it. ``hybrids``
recombine traced bands of different sources (no new rays): a world-space low band with the
height field's mid and high bands. Every trace is cached under ``--cache``.

Writes ``docs/bench/bounds.json`` and ``docs/bounds.md``; ``--report-only`` rewrites the report.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import common
import numpy as np
from toolkit import ROOT, fmt, loadavg, md_table, read_json, write_json

from obscurances import Camera, Renderer
from obscurances.compare import map_metrics
from obscurances.settings import BANDS
from obscurances.trace import (
    _heightfield_tracer,
    _traced_maps,
    combine_bands,
    default_offsets,
    gbuffer_points,
    heightfield_faces,
    trace_points,
    trace_reference,
)
from obscurances.tracers import SceneTracer, _EmbreeMesh, _Tracer

GUARDS = (0.1, 0.25, 0.5, 1.0)  # per side, fraction of the view's width and height
SEPARATIONS = (0.005, 0.02, 0.05)  # second layer's minimum separation, fraction of the diagonal
VOXELS = (64, 128, 256)  # cells along the bounding box's longest side
METRICS = ("low", "mid", "high", "obscurance")
ARRAYS = (*BANDS, *(f"{b}_rgb" for b in BANDS), "obscurance", "obscurance_rgb")
CACHE_VERSION = 1  # bump when a source's definition changes


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    words = common.words
    p.add_argument("--scenes", type=words, default=None, help="comma list; default all nine")
    p.add_argument("--models", type=Path, default=common.MODELS_DIR)
    p.add_argument("--size", type=common.size, default=(200, 150), help="WxH; default 200x150")
    p.add_argument("--spp", type=int, default=128, help="rays per pixel; default 128")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--guards", type=common.floats, default=GUARDS)
    p.add_argument("--separations", type=common.floats, default=SEPARATIONS)
    p.add_argument("--voxels", type=common.ints, default=VOXELS)
    p.add_argument("--cache", type=Path, default=Path(tempfile.gettempdir()) / "obscurances-bounds")
    p.add_argument("--out", type=Path, default=ROOT / "docs")
    p.add_argument("--report-only", action="store_true", help="rewrite the report from JSON")
    a = p.parse_args(argv)
    if a.scenes is None:
        a.scenes = common.found_scenes(a.models)
    return a


# ----------------------------------------------------------------------------------------------
# Tracers over meshes the package does not build
# ----------------------------------------------------------------------------------------------
class MeshTracer(_Tracer):
    """Any triangle mesh, coloured per vertex (interpolated) or per triangle."""

    def __init__(self, vertices, faces, diagonal, mean_albedo, vertex_rgb=None, face_rgb=None):
        faces = np.asarray(faces, np.int64).reshape(-1, 3)
        if faces.shape[0] == 0:  # nothing to hit: a degenerate triangle keeps Embree happy
            faces = np.zeros((1, 3), np.int64)
        self.faces, self.vertex_rgb, self.face_rgb = faces, vertex_rgb, face_rgb
        self.diagonal, self.mean_albedo = float(diagonal), np.asarray(mean_albedo, np.float64)
        self.mesh = _EmbreeMesh(vertices, faces)
        self.triangle_count = int(faces.shape[0])

    def colors(self, prim, u, v):
        if self.face_rgb is not None:
            return np.take(self.face_rgb, prim, axis=0)
        w = np.stack([1.0 - u - v, u, v], axis=-1).astype(np.float32)
        return np.einsum("nk,nkc->nc", w, np.take(self.vertex_rgb, self.faces[prim], axis=0))


def mesh_bytes(tracer) -> int:
    return int(tracer.mesh.vertices.nbytes + tracer.mesh.faces.nbytes)


class View:
    """One scene's camera, G-buffer and the points every source is traced from; ``args``
    gives ``size``, ``spp`` and ``threads``."""

    def __init__(self, name: str, scene, camera: Camera, renderer: Renderer, args):
        self.name, self.args, self.renderer = name, args, renderer
        self.scene, self.camera = scene, camera
        self.settings = common.paper_centre().validate().resolved(self.scene.diagonal)
        renderer.set_scene(self.scene)
        renderer.render(self.camera, self.settings, args.size)
        self.gmaps = renderer.read_maps(self.settings)
        self.p_world, self.n_world, self.cam_dist, self.flat = gbuffer_points(self.gmaps)
        self._scene_tracer = None

    @property
    def scene_tracer(self) -> SceneTracer:
        if self._scene_tracer is None:
            self._scene_tracer = SceneTracer(self.scene)
        return self._scene_tracer

    def trace(self, tracer, extra_offset: float = 0.0) -> tuple[dict, float]:
        """The source's maps traced with the scene reference's rays, and the tracing seconds."""
        offsets = default_offsets(self.p_world, self.scene.diagonal, self.cam_dist) + extra_offset
        a = self.args
        traced = trace_points(
            tracer, self.p_world, self.n_world, self.settings, a.spp, 1, a.threads, offsets=offsets
        )
        maps = _traced_maps(self.gmaps, traced, self.flat, self.settings)
        return {k: getattr(maps, k) for k in ARRAYS}, traced.seconds


# ----------------------------------------------------------------------------------------------
# Sources
# ----------------------------------------------------------------------------------------------
def source_scene(view: View) -> tuple[dict, dict]:
    a = view.args
    ref = trace_reference(
        view.scene,
        view.gmaps,
        view.settings,
        a.spp,
        1,
        threads=a.threads,
        scene_tracer=view.scene_tracer,
    )
    size = {"triangles": ref.triangles, "mesh_bytes": mesh_bytes(view.scene_tracer)}
    return _arrays(ref), {**size, "prepare_s": ref.build_seconds, "trace_s": ref.seconds}


def source_heightfield(view: View) -> tuple[dict, dict]:
    a = view.args
    hf = trace_reference(
        view.scene, view.gmaps, view.settings, a.spp, 1, heightfield=True, threads=a.threads
    )
    w, h = view.args.size
    info = {"triangles": hf.triangles, "gpu_bytes": 4 * w * h}
    return _arrays(hf), {**info, "prepare_s": hf.build_seconds, "trace_s": hf.seconds}


def _arrays(reference) -> dict:
    return {k: getattr(reference.maps, k) for k in ARRAYS}


def guard_camera(camera: Camera, size: tuple[int, int], fraction: float):
    """The same eye, target and up with the frustum widened by ``fraction`` of the view on
    every side: (camera, size, (gx, gy) pixels per side)."""
    w, h = size
    gx, gy = round(fraction * w), round(fraction * h)
    half = math.atan(math.tan(math.radians(camera.fov) / 2.0) * (h + 2 * gy) / h)
    wide = Camera(
        camera.eye, camera.target, camera.up, math.degrees(2 * half), camera.near, camera.far
    )
    return wide, (w + 2 * gx, h + 2 * gy), (gx, gy)


def source_guard(view: View, fraction: float) -> tuple[dict, dict]:
    start = time.perf_counter()
    wide, size, _ = guard_camera(view.camera, view.args.size, fraction)
    view.renderer.render(wide, view.settings, size)
    tracer = _heightfield_tracer(view.scene, view.renderer.read_maps(view.settings))
    return _traced(view, tracer, start, gpu_bytes=4 * size[0] * size[1], pixels=list(size))


def _traced(view: View, tracer, start: float, extra_offset: float = 0.0, **info):
    """A made source's maps traced, and its record: size, ``info``, the seconds since ``start``
    it took to make and the seconds to trace."""
    prepare = time.perf_counter() - start
    maps, seconds = view.trace(tracer, extra_offset)
    size = {"triangles": tracer.triangle_count, "mesh_bytes": mesh_bytes(tracer)}
    return maps, {**size, **info, "prepare_s": prepare, "trace_s": seconds}


def second_layer(view: View, separation: float):
    """World positions, camera depths, albedo and mask of the nearest surfaces at least
    ``separation`` (world units) beyond each covered pixel's first hit along its ray."""
    g = view.gmaps
    mask = np.asarray(g.mask, bool)
    inv = np.linalg.inv(np.asarray(g.view, np.float64))
    p_cam = np.asarray(g.position, np.float64).reshape(-1, 3)[view.flat]
    t1 = np.linalg.norm(p_cam, axis=1)
    d_cam = p_cam / t1[:, None]
    d_world = d_cam @ inv[:3, :3].T
    origin = inv[:3, 3] + d_world * (t1 + separation)[:, None]
    far = 4.0 * view.scene.diagonal + float(np.linalg.norm(inv[:3, 3]))
    dist, prim, u, v = view.scene_tracer.hits(origin, d_world.astype(np.float32), far)
    hit = prim >= 0
    n = mask.size
    world = np.zeros((n, 3))
    depth = np.zeros(n)
    albedo = np.zeros((n, 3), np.float32)
    sel = view.flat[hit]
    world[sel] = origin[hit] + d_world[hit] * dist[hit, None]
    depth[sel] = -(d_cam[hit, 2] * (t1[hit] + separation + dist[hit]))
    albedo[sel] = view.scene_tracer.colors(prim[hit], u[hit], v[hit])
    mask2 = np.zeros(n, bool)
    mask2[sel] = True
    return world, depth, albedo, mask2.reshape(mask.shape)


def source_layers(view: View, fraction: float) -> tuple[dict, dict]:
    start = time.perf_counter()
    g = view.gmaps
    mask = np.asarray(g.mask, bool)
    inv = np.linalg.inv(np.asarray(g.view, np.float64))
    pos = np.asarray(g.position, np.float64).reshape(-1, 3)
    world1 = pos @ inv[:3, :3].T + inv[:3, 3]
    world2, depth2, albedo2, mask2 = second_layer(view, fraction * view.scene.diagonal)
    f1 = heightfield_faces(world1, -pos[:, 2], mask)
    f2 = heightfield_faces(world2, depth2, mask2) + mask.size
    rgb = np.concatenate([np.asarray(g.albedo, np.float32).reshape(-1, 3), albedo2])
    tracer = MeshTracer(
        np.concatenate([world1, world2]),
        np.concatenate([f1, f2]),
        view.scene.diagonal,
        view.scene.mean_albedo,
        vertex_rgb=rgb,
    )
    return _traced(
        view, tracer, start, gpu_bytes=2 * 4 * mask.size, second_layer=float(mask2.mean())
    )


def voxelize(tracer: SceneTracer, bounds: np.ndarray, n: int, chunk: int = 1 << 22):
    """Occupied cells of a grid of cubic cells (the longest side / ``n``) over ``bounds``:
    (dims, cell size, sorted flat indices of the occupied cells, their mean linear colours).
    Each triangle is sampled on a barycentric lattice of spacing ≤ half a cell."""
    lo = np.asarray(bounds[0], np.float64)
    cell = float((bounds[1] - bounds[0]).max()) / n
    dims = np.maximum(np.ceil((bounds[1] - bounds[0]) / cell - 1e-9).astype(np.int64), 1)
    v = tracer.mesh.vertices.astype(np.float64)
    f = tracer.mesh.faces.astype(np.int64)
    p0, e1, e2 = v[f[:, 0]], v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]
    longest = np.max([np.linalg.norm(e, axis=1) for e in (e1, e2, e2 - e1)], axis=0)
    steps = np.maximum(np.ceil(longest / (0.5 * cell)), 1).astype(np.int64)
    keys, colours = [], []
    for m in np.unique(steps):
        i, j = np.meshgrid(np.arange(m + 1), np.arange(m + 1), indexing="ij")
        keep = i + j <= m
        bu, bv = (i[keep] / m).astype(np.float32), (j[keep] / m).astype(np.float32)
        tris = np.flatnonzero(steps == m)
        for lo_t in range(0, tris.size, max(1, chunk // bu.size)):
            t = tris[lo_t : lo_t + max(1, chunk // bu.size)]
            pts = p0[t, None] + bu[None, :, None] * e1[t, None] + bv[None, :, None] * e2[t, None]
            ijk = np.clip(((pts - lo) / cell).astype(np.int64), 0, dims - 1).reshape(-1, 3)
            key = (ijk[:, 0] * dims[1] + ijk[:, 1]) * dims[2] + ijk[:, 2]
            prim = np.repeat(t, bu.size).astype(np.int32)
            rgb = tracer.colors(prim, np.tile(bu, t.size), np.tile(bv, t.size))
            key, inverse = np.unique(key, return_inverse=True)
            keys.append(key)
            colours.append(
                np.stack([np.bincount(inverse, rgb[:, c]) for c in range(3)], 1)
                / np.bincount(inverse)[:, None]
            )
    key, inverse = np.unique(np.concatenate(keys), return_inverse=True)
    col = np.concatenate(colours)
    mean = np.stack([np.bincount(inverse, col[:, c]) for c in range(3)], 1)
    return dims, cell, key, (mean / np.bincount(inverse)[:, None]).astype(np.float32)


def box_mesh(dims, key: np.ndarray, lo: np.ndarray, cell: float, colour: np.ndarray):
    """The faces between occupied and empty cells (or outside) as triangles: (vertices,
    faces, per-triangle colour of the occupied cell)."""
    occ = np.zeros(dims, bool).ravel()
    occ[key] = True
    pad = np.pad(occ.reshape(dims), 1)
    corner = dims + 1
    quads, owners = [], []
    for axis in range(3):
        a = np.moveaxis(pad, axis, 0)
        face = a[1:] != a[:-1]  # face at plane index i between padded cells i and i + 1
        i, j, k = np.nonzero(face)
        owner_first = a[1:][i, j, k]  # the occupied one is the upper cell
        back = np.argsort([axis, *(ax for ax in range(3) if ax != axis)])  # moved -> x, y, z
        cells = np.stack([i - 1 + owner_first, j - 1, k - 1], 1)
        quad = np.stack(
            [
                np.stack([i, j - 1 + dj, k - 1 + dk], 1)
                for dj, dk in ((0, 0), (1, 0), (1, 1), (0, 1))
            ],
            1,
        )
        quads.append(quad[:, :, back])
        owners.append(cells[:, back])
    quad = np.concatenate(quads)
    owner = np.concatenate(owners)
    ids = (quad[..., 0] * corner[1] + quad[..., 1]) * corner[2] + quad[..., 2]
    uniq, inverse = np.unique(ids.ravel(), return_inverse=True)
    inverse = inverse.reshape(-1, 4)
    grid = np.stack(
        [uniq // (corner[1] * corner[2]), uniq // corner[2] % corner[1], uniq % corner[2]], 1
    )
    vertices = (lo + grid * cell).astype(np.float32)
    faces = np.concatenate([inverse[:, [0, 1, 2]], inverse[:, [0, 2, 3]]])
    okey = (owner[:, 0] * dims[1] + owner[:, 1]) * dims[2] + owner[:, 2]
    rgb = colour[np.searchsorted(key, okey)]
    return vertices, faces, np.concatenate([rgb, rgb])


def source_voxels(view: View, n: int) -> tuple[dict, dict]:
    start = time.perf_counter()
    bounds = view.scene.bounds
    dims, cell, key, colour = voxelize(view.scene_tracer, bounds, n)
    vertices, faces, rgb = box_mesh(dims, key, bounds[0], cell, colour)
    tracer = MeshTracer(vertices, faces, view.scene.diagonal, view.scene.mean_albedo, face_rgb=rgb)
    grid = {
        "voxels": int(key.size),
        "grid": [int(d) for d in dims],
        "gpu_bytes": int(np.prod(dims)),
    }
    return _traced(view, tracer, start, math.sqrt(3.0) * cell, **grid, cell=cell)


def sources(args) -> list[tuple[str, object]]:
    """(label, maker(view)) of every source, the scene first."""
    out = [("scene", source_scene), ("heightfield", source_heightfield)]
    out += [(f"guard {f:g}", lambda v, f=f: source_guard(v, f)) for f in args.guards]
    out += [(f"layers {d:g}", lambda v, d=d: source_layers(v, d)) for d in args.separations]
    out += [(f"voxels {n}", lambda v, n=n: source_voxels(v, n)) for n in args.voxels]
    return out


# ----------------------------------------------------------------------------------------------
# Measuring (every trace cached)
# ----------------------------------------------------------------------------------------------
def cached(view: View, label: str, make) -> tuple[dict, dict]:
    """Source ``label``'s maps and record, from the cache where it was traced with the same
    inputs, else made by ``make(view)`` and kept there."""
    a, s = view.args, view.settings.to_json()
    key = [CACHE_VERSION, view.name, label, list(a.size), a.spp, view.camera.__dict__, s]
    digest = hashlib.sha1(json.dumps(key, default=str).encode()).hexdigest()[:12]
    path = a.cache / view.name / f"{label.replace(' ', '_')}-{digest}.npz"
    if path.is_file():
        with np.load(path) as z:
            info = json.loads(str(z["info"]))
            maps = {k: z[k] for k in ARRAYS}
        # When it was traced: the seconds are that run's (the file's time for older entries).
        stamp = datetime.datetime.fromtimestamp(path.stat().st_mtime).isoformat(timespec="minutes")
        info.setdefault("traced", {"date": stamp})
        return maps, {**info, "cached": True}
    maps, info = make(view)
    now = datetime.datetime.now().isoformat(timespec="minutes")
    info["traced"] = {"date": now, "loadavg": loadavg()}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez_compressed(tmp, info=json.dumps(info), **maps)
    tmp.replace(path)
    return maps, info


def metrics(maps: dict, ref: dict, mask: np.ndarray) -> dict:
    out = {}
    for k in METRICS:
        m = map_metrics(maps[k], ref[k], mask)
        out[k] = {"mae": m["mae"], "ssim": m["ssim"], "bias": m["bias"]}
    return out


def recombine(view: View, per_band: dict[str, dict]) -> dict:
    """The combined maps of bands taken from different sources' traces."""
    band4 = {b: np.concatenate([m[f"{b}_rgb"], m[b][:, :, None]], 2) for b, m in per_band.items()}
    comb = combine_bands(band4, view.settings)
    mask = np.asarray(view.gmaps.mask, bool)
    return {**{b: per_band[b][b] for b in BANDS}, "obscurance": np.where(mask, comb[:, :, 3], 1.0)}


def hybrid_sets(args) -> list[tuple[str, str, str]]:
    """(low, mid, high) sources recombined: the issue's probe (the scene's own low band), each
    voxel grid's low band, and the middle grid with the widest guard band's or the nearest
    second layer's mid band; the height field for the rest."""
    hf = "heightfield"
    out = [("scene", hf, hf), *((f"voxels {n}", hf, hf) for n in args.voxels)]
    if args.voxels:
        mid = f"voxels {args.voxels[len(args.voxels) // 2]}"
        out += [(mid, f"guard {g:g}", hf) for g in args.guards[-1:]]
        out += [(mid, f"layers {d:g}", hf) for d in args.separations[:1]]
    return out


def run_scene(name: str, args, renderer: Renderer) -> dict:
    t0 = time.perf_counter()
    view = View(name, *common.load(name, args.models, args.size), renderer, args)
    mask = np.asarray(view.gmaps.mask, bool)
    traced = {}
    rows = []
    for label, make in sources(args):
        maps, info = cached(view, label, make)
        traced[label] = maps
        ref = traced["scene"]
        rows.append({"source": label, **info, "metrics": metrics(maps, ref, mask)})
        m = rows[-1]["metrics"]["obscurance"]
        print(
            f"[{name}] {label:>12}: MAE {m['mae']:.4f} SSIM {m['ssim']:.3f} "
            f"bias {m['bias']:+.4f}  {info['trace_s']:.1f} s",
            flush=True,
        )
    ref = traced["scene"]
    hybrids = []
    for low, mid, high in hybrid_sets(args):
        maps = recombine(view, {"low": traced[low], "mid": traced[mid], "high": traced[high]})
        m = metrics(maps, ref, mask)
        hybrids.append({"low": low, "mid": mid, "high": high, "metrics": m})
    return {
        "scene": name,
        "triangles": view.scene.triangle_count,
        "diagonal": view.scene.diagonal,
        "coverage": float(mask.mean()),
        "camera": {"eye": view.camera.eye, "target": view.camera.target, "fov": view.camera.fov},
        "occlusion": {k: float(1.0 - np.asarray(ref[k], np.float64)[mask].mean()) for k in METRICS},
        "sources": rows,
        "hybrids": hybrids,
        "seconds": time.perf_counter() - t0,
    }


# ----------------------------------------------------------------------------------------------
# Report (every number read from the JSON)
# ----------------------------------------------------------------------------------------------
IDEAS = """\
Sources of the ideas: the guard band is filament's `GuardBandOptions` (SSAO over a frame
rendered larger than the screen); two layers with a minimum separation are Mara, McGuire,
Nowrouzezahrai and Luebke, "Deep G-Buffers for Stable Global Illumination Approximation",
HPG 2016 (also HBAO+'s dual-layer AO); the voxel grid is the world-space representation of
voxel cone tracing (Crassin, Neyret, Sainz, Green, Eisemann, 2011) and, as a distance field,
of Unreal's distance-field AO. Each is traced here exactly (Embree, the scene reference's rays),
so a row is what that information alone could reach, not what an estimator on it does."""


CAVEATS = """\
What the rows leave out. A voxel grid's rays start one cell diagonal above the surface (a
point lies inside its own cell) and its cells are thicker than the surfaces, so it misses the
nearest occluders and thickens the others: it is a low-band source, and its mid and high
columns say how far from that it is. The voxelisation samples each triangle at half a cell's
spacing, so a cell that a triangle only clips at a corner may stay empty. The guard band sees
nothing behind the eye, however wide; the second layer is the exact nearest surface past the
separation (a real deep G-buffer finds it by a second rasterisation with a depth test against
the first)."""


def _bytes(n) -> str:
    if n is None:
        return "–"
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024


def _row(scene: dict, label: str) -> dict:
    return next(r for r in scene["sources"] if r["source"] == label)


def _mae(scene: dict, label: str, band: str = "obscurance") -> float:
    return _row(scene, label)["metrics"][band]["mae"]


def _closed(scenes: list[dict], label: str, band: str = "obscurance") -> float | None:
    """The share of the height field's MAE that a source removes, pooled over ``scenes``
    (1 − Σ MAE / Σ MAE of the height field): scenes weigh by the error there is to remove."""
    hf = sum(_mae(s, "heightfield", band) for s in scenes)
    return None if hf <= 0 else 1.0 - sum(_mae(s, label, band) for s in scenes) / hf


def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.0f} %"


def summary_lines(result: dict) -> list[str]:
    scenes = result["scenes"]
    names = [s["scene"] for s in scenes]
    labels = [r["source"] for r in scenes[0]["sources"] if r["source"] != "scene"]

    def cell(m: dict) -> str:
        return f"{fmt(m['mae'], 3)} / {fmt(m['ssim'], 2)}"

    rows = [
        [label, *(cell(_row(s, label)["metrics"]["obscurance"]) for s in scenes), gap]
        for label, gap in ((lb, _pct(_closed(scenes, lb))) for lb in labels)
    ]
    lines = ["### Combined MAE / SSIM against the scene reference", ""]
    lines += md_table(["source", *names, "gap closed"], rows, "l" * (len(names) + 2))
    lines += ["", "### Share of the height field's MAE each source removes, per band", ""]
    lines += ["Pooled over the scenes: 1 − Σ MAE / Σ MAE of the height field.", ""]
    rows = [[label, *(_pct(_closed(scenes, label, b)) for b in METRICS)] for label in labels]
    lines += md_table("source | low | mid | high | combined", rows, "lllll")
    lines += ["", "### Hybrids: bands from different sources, recombined (no new rays)", ""]
    lines += ["Combined MAE / SSIM against the scene reference.", ""]
    rows = [
        [
            h["low"],
            h["mid"],
            h["high"],
            *(cell(s["hybrids"][k]["metrics"]["obscurance"]) for s in scenes),
        ]
        for k, h in enumerate(scenes[0]["hybrids"])
    ]
    return lines + md_table(["low", "mid", "high", *names], rows, "l" * (len(names) + 3))


def verdict_lines(result: dict) -> list[str]:
    """Which source is best where, in sentences built from the numbers."""
    scenes = result["scenes"]
    out = []
    for group in ("guard", "layers", "voxels"):
        labels = [r["source"] for r in scenes[0]["sources"] if r["source"].startswith(group)]
        best = max(labels, key=lambda lb: _closed(scenes, lb) or -math.inf)
        wins = sum(_mae(s, best) < _mae(s, "heightfield") for s in scenes)
        out.append(
            f"- Best {group} source: **{best}**: it removes {_pct(_closed(scenes, best))} "
            f"of the height field's combined MAE ({_pct(_closed(scenes, best, 'low'))} of "
            f"the low band's, {_pct(_closed(scenes, best, 'mid'))} of the mid band's), "
            f"lower than the height field on {wins} of {len(scenes)} scenes."
        )
    for k, h in enumerate(scenes[0]["hybrids"]):
        mae = [s["hybrids"][k]["metrics"]["obscurance"]["mae"] for s in scenes]
        hf = [_mae(s, "heightfield") for s in scenes]
        better = sum(m < x for m, x in zip(mae, hf, strict=True))
        out.append(
            f"- Low band from {h['low']}, mid from {h['mid']}, high from {h['high']}: "
            f"removes {_pct(1 - sum(mae) / sum(hf))} of the height field's combined MAE, "
            f"better on {better} of {len(scenes)} scenes."
        )
    return out


SCENE_HEADER = (
    "source | low MAE | mid MAE | high MAE | MAE | SSIM | bias | low SSIM | triangles | voxels | "
    "GPU bytes | make s | trace s"
)


def scene_lines(scene: dict) -> list[str]:
    rows = []
    for r in scene["sources"]:
        m = r["metrics"]
        if r["source"] == "scene":
            cells = ["(reference)"] * 7
        else:
            comb = m["obscurance"]
            cells = [fmt(m[b]["mae"], 3) for b in METRICS]
            cells += [fmt(comb["ssim"], 3), f"{comb['bias']:+.3f}", fmt(m["low"]["ssim"], 3)]
        cells += [
            f"{r['triangles']:,}",
            f"{r['voxels']:,}" if "voxels" in r else "–",
            _bytes(r.get("gpu_bytes")),
            fmt(r["prepare_s"], 1),
            fmt(r["trace_s"], 1),
        ]
        rows.append([r["source"], *cells])
    return [
        f"### {scene['scene']}",
        "",
        f"{scene['triangles']:,} triangles, coverage {100 * scene['coverage']:.0f} %, "
        f"reference occlusion (mean 1 − W) low {fmt(scene['occlusion']['low'], 3)}, combined "
        f"{fmt(scene['occlusion']['obscurance'], 3)}.",
        "",
        *md_table(SCENE_HEADER, rows, "l" * 13),
        "",
    ]


def _provenance_line(result: dict) -> str:
    rows = [r for s in result["scenes"] for r in s["sources"]]
    dates = sorted(r["traced"]["date"] for r in rows if "traced" in r)
    cached = sum(bool(r.get("cached")) for r in rows)
    span = f"traced {dates[0]} to {dates[-1]}" if dates else "traced before"
    return (
        f"{cached} of {len(rows)} traces read from the cache of an earlier run ({span}); the "
        "seconds are those of the run that traced them, on 2 cores shared with other work: "
        "indicative only."
    )


def write_report(result: dict, path: Path) -> Path:
    meta = result["meta"]
    w, h = meta["size"]
    lines = [
        "# Bounds: what each source of information alone could reach",
        "",
        "Generated by `benchmarks/bounds.py` from `docs/bench/bounds.json` (issue 12, item 1); "
        "nothing here is typed by hand.",
        f"Command: `{meta['command']}`, {meta['date']}, git {meta['git'].get('head', '?')[:10]}, "
        f"{w}×{h} pixels, {meta['spp']} rays per pixel, seed {meta['seed']} for every source. "
        f"{_provenance_line(result)}",
        "",
        "Every row traces the same cosine-weighted rays from the view's G-buffer points as the "
        "scene reference (`trace.trace_points`), against a different mesh: the differences are "
        "the information, not the noise. MAE, SSIM and bias (source − scene) per band and of "
        "the combined `obscurance`, over the covered pixels (`compare.map_metrics`). *guard F*: "
        "the height field of a frame widened by F of the view on every side; *layers D*: two "
        "depth layers, the second at least D × diagonal behind the first; *voxels N*: the "
        "surfaces voxelised in cubic cells of the box's longest side / N, traced as a box mesh "
        "from one cell diagonal out along the normal. GPU bytes: float32 depth per pixel and "
        "layer, one byte per voxel of the dense grid; make s: G-buffer, second ray or "
        "voxelisation and BVH build.",
        "",
        IDEAS,
        "",
        CAVEATS,
        "",
        "## Summary",
        "",
        *verdict_lines(result),
        "",
        *summary_lines(result),
        "",
        "## Per scene",
        "",
    ]
    for scene in result["scenes"]:
        lines += scene_lines(scene)
    path.write_text("\n".join(lines))
    return path


def main(argv=None) -> int:
    args = parse_args(argv)
    json_path = args.out / "bench" / "bounds.json"
    if args.report_only:
        report = write_report(read_json(json_path), args.out / "bounds.md")
        print(f"bounds: wrote {report} from {json_path}")
        return 0
    renderer = Renderer()
    meta = {**common.record_head(renderer), "size": list(args.size), "spp": args.spp, "seed": 1}
    result = {"meta": meta, "scenes": []}
    for name in args.scenes:
        result["scenes"].append(run_scene(name, args, renderer))
        meta["loadavg_end"] = loadavg()
        write_json(json_path, result, indent=2)
    report = write_report(result, args.out / "bounds.md")
    print(f"bounds: wrote {json_path} and {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
