"""Ray-traced reference obscurances at the pixels of an SSO G-buffer (Embree through embreex).

What the reference computes
---------------------------
For every covered pixel of the SSO G-buffer, P is the pixel's camera-space position mapped to
world space by the inverse of ``maps.view``, and n is the G-buffer's **flat** normal (the face
normal, turned toward the camera) mapped the same way. From ``P + ε n`` we trace ``spp``
cosine-weighted directions ω over the hemisphere of n and take the nearest hit distance d(ω).
Per band b, with its reach ``d_max`` (``settings.resolved(diagonal).band(b).dmax_abs``) and the
transfer function ρ (:func:`obscurances.twins.transfer`):

* scalar band map      W_b = mean over rays of  [d < d_max ? ρ(d / d_max) : 1];
* colour band map      C_b = mean over rays of  [d < d_max ? ρ(d / d_max) · c(R(Q)) : 1],

where R(Q) is the linear diffuse colour of the surface hit (material base colour × vertex colour
interpolated at the hit's barycentrics × texture sampled bilinearly at the interpolated uv, level
0, decoded from sRGB before filtering: the G-buffer's albedo rule) times the band constants'
``albedo_scale`` (1 / the scene's mean albedo when ``settings.normalize_bleeding``, else 1; taken
from :func:`obscurances.settings.band_constants` with ``scene.mean_albedo``, so the rule cannot
drift from the shader's), and c is :func:`obscurances.twins.occluder_colour` (scaled to at
most 1 per channel, then mixed toward white by 1 − β, β = ``settings.bleeding``): the same
per-occluder contribution as ``obscurance.frag``. An open direction contributes white; the
composite multiplies the ambient light in afterwards, so C_b never exceeds 1. Under
cosine-weighted sampling (pdf cos θ / π) these means are unbiased
estimates of W(P) = (1/π) ∫ ρ(d(P, ω)/d_max) cos θ dω (algorithm-and-peers 1.1, 1.3, 1.4).

Each ray is traced **once**, with ``tfar`` = the largest ``d_max`` among the enabled bands, and
all three bands are evaluated from the same hit distances (so the bands' noise is correlated; a
band with a shorter reach counts the farther hits as open). A disabled band is 1 everywhere, as
in the renderer. The SSO-only knobs (acceptance angle, screen radius, sample counts, estimator,
bias, the bands' ``resolution``) play no part: the reference is the hemisphere integral they
approximate, at every pixel.

"True" combined map: the three traced band maps combined with the same mode and weights as the
SSO pass (``settings.combine``, :func:`obscurances.twins.combine`), so that a comparison
measures the screen-space estimator and not the choice of combination. ``final`` is
:func:`obscurances.twins.composite` of the traced ``obscurance_rgb`` on the SSO G-buffer.

Self-hits: the origin is moved along n by ε = 1e-4 × scene diagonal + 1e-5 × max(‖P‖∞, ‖P_cam‖)
(the second term is about 80 float32 ulps of the coordinates, covering G-buffer interpolation
noise far from the origin). Occluders nearer than ε are missed; relative to the smallest default
reach (0.02 × diagonal) that is a 0.5 % shift at most.

Sampling and determinism: plain independent cosine-weighted directions (no stratification, so
the error falls as 1/√spp, which the tests check). The covered pixels are cut into fixed chunks of
:data:`CHUNK_PIXELS` pixels, in row-major order; chunk k draws its directions from
``np.random.default_rng([seed, 0x7ACE, k])``. The result depends on ``seed`` and ``spp`` only,
not on the thread count. Chunks run on a thread pool: embreex releases the GIL while tracing
(docs/performance.md, "Measurements behind choices in the code"). Within a chunk, rays are
traced sorted by direction cell for cache coherence and their results put back in place.

Height-field reference (``heightfield=True``): the same rays traced against the G-buffer itself,
what a perfect screen-space method could know. We triangulate the depth buffer: each 2×2 block of
covered neighbouring pixels gives two triangles between their positions (split along the shorter
3-D diagonal), and a triangle is dropped when its corners' depths differ by more than
:data:`HEIGHTFIELD_DEPTH_RATIO` (max depth / min depth), so silhouettes are not bridged: the
visible surfaces are thin shells, nothing is assumed behind them, and nothing outside the frame
exists. Embree traces that mesh; a hit's colour is the G-buffer albedo interpolated between the
hit triangle's three pixels. At a concave crease the triangles joining the last pixels of the two
surfaces cut the corner by up to one pixel footprint, so pixels right at a crease come out a
little darker than in the scene reference. We chose triangles over screen-space marching so that
both references share one intersection code path, one offset rule and the very same rays.

Alpha: textures' alpha is ignored (every triangle is opaque), as in the G-buffer pass.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import twins
from .errors import SettingsError
from .maps import Maps
from .progress import progress_bar
from .scene import Scene
from .settings import BANDS, SSOSettings, band_constants, combine_constants, composite_constants
from .tracers import (  # noqa: F401  (HEIGHTFIELD_DEPTH_RATIO, sample_texture: re-exported)
    HEIGHTFIELD_DEPTH_RATIO,
    HeightfieldTracer,
    SceneTracer,
    heightfield_faces,
    sample_texture,
)

#: Covered pixels per work unit (and per random stream): fixed, so results do not depend on threads.
CHUNK_PIXELS = 256
#: Origin offset along the normal: this fraction of the scene diagonal ...
OFFSET_DIAGONAL = 1e-4
#: ... plus this fraction of the point's largest coordinate magnitude.
OFFSET_RELATIVE = 1e-5

_SORT_BINS = 6  # direction cells per axis for ray ordering within a chunk
_STREAM = 0x7ACE  # apart from the SSO kernels' random streams (settings/patterns.py)


# ----------------------------------------------------------------------------------------------
# The estimator on arbitrary points
# ----------------------------------------------------------------------------------------------
@dataclass(eq=False)
class PointObscurances:
    """Traced obscurances at N points: per band (N,) scalar and (N, 3) colour, 1 = open."""

    bands: dict[str, np.ndarray]
    bands_rgb: dict[str, np.ndarray]
    spp: int
    rays: int
    seconds: float
    build_seconds: float

    @property
    def rays_per_second(self) -> float:
        return self.rays / self.seconds if self.seconds > 0 else float("inf")


#: The most rays per pixel a trace takes, refused up front (issue 23: --spp 1000000000 asked
#: for a 1.86 TiB allocation; 100000 at 200x150 ran 234 s at 4.9 GB). A pixel's error falls as
#: 1/sqrt(spp) of the per-ray spread (at most 0.5 for values in [0, 1]): at 16384 it is 0.0039,
#: one 8-bit step, so more rays change no written PNG; a chunk holds CHUNK_PIXELS x spp rays.
MAX_SPP = 1 << 14


def check_spp(spp: int) -> int:
    if isinstance(spp, bool) or not isinstance(spp, (int, np.integer)) or not 1 <= spp <= MAX_SPP:
        raise SettingsError(
            f"--spp {spp} must be a whole number in 1..{MAX_SPP}",
            f"give the rays per pixel, e.g. 256 (at {MAX_SPP} a pixel's error is already below "
            "one 8-bit step)",
        )
    return int(spp)


def check_threads(threads: int) -> int:
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise SettingsError(f"--threads {threads} must be at least 1", "give a thread count")
    return int(threads)


def default_offsets(points: np.ndarray, diagonal: float, scale: np.ndarray | None = None):
    """ε per point: OFFSET_DIAGONAL × diagonal + OFFSET_RELATIVE × max(‖P‖∞, scale)."""
    mag = np.abs(np.asarray(points, np.float64)).max(axis=1)
    if scale is not None:
        mag = np.maximum(mag, scale)
    return OFFSET_DIAGONAL * float(diagonal) + OFFSET_RELATIVE * mag


def cosine_directions(normals: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """(N, S, 3) float32 cosine-weighted directions around unit ``normals`` (N, 3).

    ``xi`` (N, S, 2) uniform in [0, 1): r = √ξ₀, φ = 2πξ₁, local z = √(1 − ξ₀); the tangent frame
    is the branchless one of Duff et al. (2017).
    """
    n = np.asarray(normals, np.float32)
    sign = np.where(n[:, 2] >= 0, np.float32(1), np.float32(-1))
    a = -1.0 / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    t = np.stack([1.0 + sign * n[:, 0] ** 2 * a, sign * b, -sign * n[:, 0]], axis=-1)
    s = np.stack([b, sign + n[:, 1] ** 2 * a, -n[:, 1]], axis=-1)
    r = np.sqrt(xi[..., 0])
    phi = np.float32(2.0 * math.pi) * xi[..., 1]
    x = (r * np.cos(phi))[..., None]
    y = (r * np.sin(phi))[..., None]
    z = np.sqrt(np.maximum(1.0 - xi[..., 0], 0.0))[..., None]
    return (x * t[:, None] + y * s[:, None] + z * n[:, None]).astype(np.float32)


def cast_rays(
    tracer: SceneTracer | HeightfieldTracer,
    points: np.ndarray,
    normals: np.ndarray,
    spp: int,
    seed: int,
    threads: int,
    tfar: float,
    shade,
    offsets: np.ndarray | None = None,
    progress: bool = False,
    stream: int = _STREAM,
) -> float:
    """The one point tracer: ``spp`` cosine-weighted rays from each world point (N, 3), offset
    along its normal (normalised here) by ``offsets`` (default :func:`default_offsets`), out to
    ``tfar``. Chunk k of :data:`CHUNK_PIXELS` points draws from ``default_rng([seed, stream,
    k])``, is traced sorted by direction and handed to ``shade(lo, hi, dist, prim, u, v)`` (the
    hits of points lo..hi, point-major); returns the seconds taken. Its shades:
    :func:`trace_points` (the bands) and :func:`obscurances.bounce.bounce_points`."""
    spp = check_spp(spp)
    check_threads(threads)
    points = np.ascontiguousarray(points, np.float32).reshape(-1, 3)
    normals = np.asarray(normals, np.float64).reshape(-1, 3)
    if normals.shape != points.shape:
        raise SettingsError(
            f"normals have shape {normals.shape}, points {points.shape}", "pass one normal a point"
        )
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = (normals / np.maximum(length, 1e-30)).astype(np.float32)
    if offsets is None:
        offsets = default_offsets(points, tracer.diagonal)
    offsets = np.broadcast_to(np.asarray(offsets, np.float32), (points.shape[0],))
    origins = (points + offsets[:, None] * normals).astype(np.float32)
    n = points.shape[0]
    seed_word = int(seed) & 0xFFFFFFFF
    chunks = [(k, k * CHUNK_PIXELS, min(n, (k + 1) * CHUNK_PIXELS)) for k in range(_ceil(n))]

    def work(chunk: tuple[int, int, int]) -> int:
        k, lo, hi = chunk
        rng = np.random.default_rng([seed_word, stream, k])
        xi = rng.random((hi - lo, spp, 2), dtype=np.float32)
        dirs = cosine_directions(normals[lo:hi], xi).reshape(-1, 3)
        shade(lo, hi, *_trace_sorted(tracer, origins[lo:hi], dirs, spp, tfar))
        return (hi - lo) * spp

    start = time.perf_counter()
    bar = progress_bar(n * spp, "tracing", "ray", enabled=progress, unit_scale=True)
    try:
        _run_chunks(work, chunks, threads, bar)
        return time.perf_counter() - start
    finally:
        bar.close()


def trace_points(
    tracer: SceneTracer | HeightfieldTracer | Scene,
    points: np.ndarray,
    normals: np.ndarray,
    settings: SSOSettings,
    spp: int = 256,
    seed: int = 0,
    threads: int = 2,
    progress: bool = False,
    offsets: np.ndarray | None = None,
    mean_albedo: np.ndarray | None = None,
) -> PointObscurances:
    """Traced band obscurances at world ``points`` (N, 3) with unit world ``normals`` (N, 3).

    ``tracer`` is a :class:`SceneTracer`, a :class:`HeightfieldTracer` or a :class:`Scene`
    (wrapped in a SceneTracer). Relative reaches refer to ``tracer.diagonal``. ``offsets`` (N,)
    overrides the origin offset along the normal (default :func:`default_offsets`);
    ``mean_albedo`` (3,) the colour-bleeding normalisation (default ``tracer.mean_albedo``).
    The rays are :func:`cast_rays`'.
    """
    spp = check_spp(spp)
    check_threads(threads)
    if isinstance(tracer, Scene):
        tracer = SceneTracer(tracer)
    settings = settings.validate().resolved(tracer.diagonal)
    enabled = [b for b in BANDS if settings.band(b).enabled]
    dmax = {b: float(settings.band(b).dmax_abs) for b in enabled}
    bleed = np.float32(settings.bleeding)
    if mean_albedo is None:
        mean_albedo = tracer.mean_albedo
    scale = band_constants(settings, enabled[0], tracer.diagonal, 1.0, 1, mean_albedo)
    albedo_scale = np.asarray(scale.albedo_scale[:3], np.float32)
    transfer = settings.transfer

    n = np.asarray(points).reshape(-1, 3).shape[0]
    bands = {b: np.ones(n, np.float32) for b in BANDS}
    bands_rgb = {b: np.ones((n, 3), np.float32) for b in BANDS}

    def shade(lo: int, hi: int, dist, prim, u, v) -> None:
        m = hi - lo
        hit = prim >= 0
        # Colours of every ray (misses read triangle 0 and are masked out: cheaper than gathers).
        r = tracer.colors(np.where(hit, prim, 0), u, v)
        mixcol = np.where(hit[:, None], twins.occluder_colour(r, albedo_scale, bleed), 1.0)
        mixcol = mixcol.astype(np.float32, copy=False).reshape(m, spp, 3)
        scalar, rgb = _band_means(dist.reshape(m, spp), mixcol, dmax, transfer, spp)
        for j, b in enumerate(dmax):
            bands[b][lo:hi] = scalar[:, j]
            bands_rgb[b][lo:hi] = rgb[:, j]

    tfar = max(dmax.values())
    seconds = cast_rays(tracer, points, normals, spp, seed, threads, tfar, shade, offsets, progress)
    return PointObscurances(bands, bands_rgb, spp, n * spp, seconds, tracer.build_seconds)


def _ceil(n: int) -> int:
    return (n + CHUNK_PIXELS - 1) // CHUNK_PIXELS


def _trace_sorted(tracer, origins: np.ndarray, dirs: np.ndarray, spp: int, tfar: float):
    """(dist, prim, u, v) of rays ``dirs`` (spp per origin), traced in order of direction cell
    (stable: pixel order within a cell): coherent rays share BVH nodes in cache
    (docs/performance.md). Results are put back in the rays' order."""
    cell = np.clip(((dirs + 1.0) * (0.5 * _SORT_BINS)).astype(np.int16), 0, _SORT_BINS - 1)
    key = (cell[:, 0] * _SORT_BINS + cell[:, 1]) * _SORT_BINS + cell[:, 2]
    order = np.argsort(key, kind="stable")
    # (np.take: several times faster than fancy indexing for row gathers)
    orig = np.take(origins, order // spp, axis=0)
    hits = tracer.hits(orig, np.take(dirs, order, axis=0), tfar)
    dist, prim, u, v = (np.empty_like(a) for a in hits)
    for dst, src in zip((dist, prim, u, v), hits, strict=True):
        dst[order] = src
    return dist, prim, u, v


def _band_means(
    dist: np.ndarray, mixcol: np.ndarray, dmax: dict[str, float], transfer, spp: int
) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel and enabled band (in ``dmax``'s order): the mean of ρ over the rays that hit
    within its reach and 1 for the others (open), scalar (m, bands) and colour (m, bands, 3)."""
    m = dist.shape[0]
    rho = np.zeros((m, len(dmax), spp), np.float32)
    open_count = np.empty((m, len(dmax)), np.float32)
    for j, reach in enumerate(dmax.values()):
        inside = dist < reach
        x = np.where(inside, dist / np.float32(reach), 0.0)
        rho[:, j] = np.where(inside, twins.transfer(x, transfer), 0.0)
        open_count[:, j] = spp - inside.sum(axis=1)
    scalar = (rho.sum(axis=2, dtype=np.float64) + open_count) / spp
    rgb = (np.matmul(rho, mixcol) + open_count[:, :, None]) / spp
    return scalar, rgb


def _run_chunks(work, chunks: list, threads: int, bar) -> None:
    """``work(chunk)`` for every chunk, on a pool of ``threads`` when there are several; the
    bar advances by the rays each returns."""
    if threads == 1 or len(chunks) == 1:
        for c in chunks:
            bar.update(work(c))
        return
    with ThreadPoolExecutor(max_workers=int(threads)) as pool:
        futures = [pool.submit(work, c) for c in chunks]
        try:
            for fut in as_completed(futures):
                bar.update(fut.result())
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise


# ----------------------------------------------------------------------------------------------
# The reference at the pixels of an SSO G-buffer
# ----------------------------------------------------------------------------------------------
@dataclass(eq=False)
class Reference:
    """A traced reference: :class:`Maps` in the SSO layout plus how it was made.

    ``maps`` holds the SSO G-buffer (position, normal, albedo, mask, view, projection) and the
    traced low/mid/high (+ ``_rgb``), obscurance, obscurance_rgb and final. :meth:`arrays` is the
    content of ``reference.npz``: the arrays of ``maps.npz`` plus ``spp``, ``seed`` and
    ``heightfield``.
    """

    maps: Maps
    spp: int
    seed: int
    heightfield: bool
    rays: int
    seconds: float
    build_seconds: float
    triangles: int

    @property
    def rays_per_second(self) -> float:
        return self.rays / self.seconds if self.seconds > 0 else float("inf")

    def arrays(self) -> dict[str, np.ndarray]:
        return {
            **self.maps.arrays(),
            "spp": np.asarray(self.spp, np.int64),
            "seed": np.asarray(self.seed, np.int64),
            "heightfield": np.asarray(self.heightfield),
        }


def gbuffer_points(maps: Maps) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """World positions, world unit normals (facing the camera) and camera-space distances of the
    covered pixels (row-major), and the (K,) flat pixel indices they came from."""
    mask = np.asarray(maps.mask, bool)
    flat = np.flatnonzero(mask)
    p_cam = np.asarray(maps.position, np.float64).reshape(-1, 3)[flat]
    n_cam = np.asarray(maps.normal, np.float64).reshape(-1, 3)[flat]
    flip = (n_cam * p_cam).sum(axis=1) > 0  # face the camera (the G-buffer already does)
    n_cam[flip] *= -1
    inv = np.linalg.inv(np.asarray(maps.view, np.float64))
    p_world = p_cam @ inv[:3, :3].T + inv[:3, 3]
    n_world = n_cam @ inv[:3, :3].T
    n_world /= np.maximum(np.linalg.norm(n_world, axis=1, keepdims=True), 1e-30)
    return p_world, n_world, np.linalg.norm(p_cam, axis=1), flat


def _heightfield_tracer(scene: Scene, maps: Maps) -> HeightfieldTracer:
    """The depth buffer of ``maps`` as a mesh in world space (``heightfield=True``)."""
    mask = np.asarray(maps.mask, bool)
    h, w = mask.shape
    inv = np.linalg.inv(np.asarray(maps.view, np.float64))
    all_cam = np.asarray(maps.position, np.float64).reshape(-1, 3)
    return HeightfieldTracer(
        (all_cam @ inv[:3, :3].T + inv[:3, 3]).reshape(h, w, 3),
        -np.asarray(maps.position, np.float64)[:, :, 2],
        maps.albedo,
        mask,
        scene.diagonal,
        scene.mean_albedo,
    )


def _traced_maps(maps: Maps, traced: PointObscurances, flat: np.ndarray, settings) -> Maps:
    """:class:`Maps` in the SSO layout: the G-buffer of ``maps`` and the traced bands at its
    covered pixels ``flat``, combined and composited as the SSO frame is."""
    mask = np.asarray(maps.mask, bool)
    h, w = mask.shape
    band4 = {}
    for b in BANDS:
        img = np.ones((h * w, 4), np.float32)
        img[flat, :3] = traced.bands_rgb[b]
        img[flat, 3] = traced.bands[b]
        band4[b] = img.reshape(h, w, 4)
    comb = combine_bands(band4, settings)
    comb = np.where(mask[:, :, None], comb, np.float32(1.0)).astype(np.float32)
    final = twins.composite(
        maps.normal, maps.albedo, mask, comb[:, :, :3], composite_constants(settings)
    )
    return Maps(
        position=np.asarray(maps.position, np.float32),
        normal=np.asarray(maps.normal, np.float32),
        albedo=np.asarray(maps.albedo, np.float32),
        mask=mask,
        **{b: band4[b][:, :, 3] for b in BANDS},
        **{f"{b}_rgb": band4[b][:, :, :3] for b in BANDS},
        obscurance=comb[:, :, 3],
        obscurance_rgb=comb[:, :, :3],
        final=final,
        view=np.asarray(maps.view, np.float32),
        projection=np.asarray(maps.projection, np.float32),
        settings=settings.to_json(),
        timings_ms={"trace": traced.seconds * 1e3, "build": traced.build_seconds * 1e3},
    )


def trace_reference(
    scene: Scene,
    maps: Maps,
    settings: SSOSettings,
    spp: int = 256,
    seed: int = 0,
    heightfield: bool = False,
    progress: bool = False,
    threads: int = 2,
    scene_tracer: SceneTracer | None = None,
) -> Reference:
    """Ray-traced obscurances at the pixels of ``maps`` (an SSO frame of ``scene``).

    Parameters
    ----------
    scene : the scene the maps were rendered from, in the world space of ``maps.view``.
    maps : the SSO frame whose G-buffer gives the points, normals and albedo.
    settings : the SSO settings; reaches refer to ``scene.diagonal``. The transfer function,
        band switches and reaches, bleeding, combination and lighting are used.
    spp : rays per pixel (≥ 1). seed : random seed of the ray directions.
    heightfield : trace against the G-buffer's own surfaces instead of the scene.
    progress : draw a progress bar on stderr when it is a terminal.
    threads : worker threads (the result does not depend on it).
    scene_tracer : a :class:`SceneTracer` of ``scene`` built before, reused across views (its
        BVH is built once); by default one is built here.

    Returns
    -------
    :class:`Reference` (see the module docstring for the definitions).
    """
    spp = check_spp(spp)
    settings = settings.validate().resolved(scene.diagonal)
    p_world, n_world, cam_dist, flat = gbuffer_points(maps)
    if heightfield:
        tracer: SceneTracer | HeightfieldTracer = _heightfield_tracer(scene, maps)
    else:
        tracer = scene_tracer if scene_tracer is not None else SceneTracer(scene)
    traced = trace_points(
        tracer,
        p_world,
        n_world,
        settings,
        spp=spp,
        seed=seed,
        threads=threads,
        progress=progress,
        offsets=default_offsets(p_world, scene.diagonal, cam_dist),
    )

    out = _traced_maps(maps, traced, flat, settings)
    return Reference(
        maps=out,
        spp=spp,
        seed=int(seed),
        heightfield=bool(heightfield),
        rays=traced.rays,
        seconds=traced.seconds,
        build_seconds=traced.build_seconds,
        triangles=tracer.triangle_count,
    )


def combine_bands(band4: dict[str, np.ndarray], settings: SSOSettings) -> np.ndarray:
    """(H, W, 4) combination of full-size (H, W, 4) band maps by :func:`reference.combine`,
    with the settings' mode and weights; every band at full size (the traced maps are, whatever
    the SSO bands' resolution)."""
    c = combine_constants(settings)
    if hasattr(c, "scales"):
        c = dataclasses.replace(c, scales=np.ones_like(c.scales))
    out = twins.combine(band4, c)
    return out[0] if isinstance(out, tuple) else out


# ----------------------------------------------------------------------------------------------
# Files
# ----------------------------------------------------------------------------------------------
def write_reference(reference: Reference, out: str | os.PathLike) -> list[Path]:
    """Write the PNGs of :func:`obscurances.output.write_outputs` and ``reference.npz`` into
    ``out``, all or nothing, through the package's one writer
    (:func:`obscurances.output.write_files`)."""
    from .output import png_writers, write_files

    writers = png_writers(reference.maps)
    writers["reference.npz"] = lambda path: np.savez_compressed(path, **reference.arrays())
    return write_files(out, writers)
