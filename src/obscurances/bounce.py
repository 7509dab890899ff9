"""A one-bounce reference for colour bleeding: what the bleeding of obscurances stands for.

Colour bleeding models one bounce of diffuse light (Méndez, Sbert and Catà 2003, *Real-time
obscurances with color bleeding*; the survey of Méndez-Feliu and Sbert 2009, *From obscurances to
ambient occlusion*: the occluder's reflectivity where the obscurance integral has the open
sky). Its reference here, at every covered pixel P of an SSO G-buffer with the G-buffer's flat
normal n (world space, as :mod:`obscurances.trace`):

    B(P) = (1/π) ∫ L(P, ω) cos θ dω / L_a,     L(P, ω) = R(Q) L_a   if the nearest hit Q of the
                                                                     ray is nearer than d_max,
                                                        = L_a        otherwise (a miss),

estimated with ``spp`` cosine-weighted rays: B = mean over rays of [d < d_max ? R(Q) : 1], an
(H, W, 3) factor of the ambient light L_a. R(Q) is the hit's linear diffuse colour, the rule of
:class:`obscurances.trace.SceneTracer` (material × vertex colour × texture). The hit surface is
taken as lit by the open ambient light (one bounce: its own occlusion is not followed), there is
no distance falloff (no ρ) and no normalisation by the scene's mean albedo. ``d_max`` is one
reach, by default the largest of the enabled bands' (the low band's, 0.25 of the diagonal).

The final image is :func:`obscurances.twins.composite` with B in place of
``obscurance_rgb``: albedo(P) × (ambient × B + direct × max(n·l, 0)), the same lighting as the
SSO frame's, so :func:`final_error` compares like with like.

Sampling as the tracer's: chunks of :data:`obscurances.trace.CHUNK_PIXELS` points, chunk k
draws from ``np.random.default_rng([seed, 0xB0CE, k])`` (a stream of its own), the result
depends on seed and spp only, not on the thread count; origins offset along n by
:func:`obscurances.trace.default_offsets`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import twins
from .errors import SettingsError
from .maps import Maps
from .scene import Scene
from .settings import BANDS, SSOSettings, composite_constants
from .trace import SceneTracer, cast_rays, check_spp, default_offsets, gbuffer_points

_STREAM = 0xB0CE  # the bounce rays' random stream, apart from the obscurance tracer's 0x7ACE


@dataclass(eq=False)
class Bounce:
    """A one-bounce reference at the pixels of an SSO frame (top row first).

    irradiance : (H, W, 3) float32 B, the ambient light's factor with one bounce (1 on
        background). final : (H, W, 3) float32 linear lit image. mask : (H, W) bool.
    dmax : the reach used, world units. spp, seed, rays : how it was sampled.
    """

    irradiance: np.ndarray
    final: np.ndarray
    mask: np.ndarray
    dmax: float
    spp: int
    seed: int
    rays: int


def bounce_points(
    tracer: SceneTracer,
    points: np.ndarray,
    normals: np.ndarray,
    dmax: float,
    spp: int = 256,
    seed: int = 0,
    threads: int = 2,
    offsets: np.ndarray | None = None,
) -> np.ndarray:
    """(N, 3) float32 one-bounce factor B at world ``points`` (N, 3), unit ``normals`` (N, 3):
    the mean over the rays of :func:`~obscurances.trace.cast_rays` of the occluder's colour
    within ``dmax``, 1 for the others."""
    if not dmax > 0:
        raise SettingsError(f"d_max {dmax} must be positive", "give a reach in world units")
    spp = check_spp(spp)
    out = np.ones((np.asarray(points).reshape(-1, 3).shape[0], 3), np.float32)

    def shade(lo: int, hi: int, dist, prim, u, v) -> None:
        hit = (prim >= 0) & (dist < dmax)
        col = tracer.colors(np.where(hit, prim, 0), u, v)
        val = np.where(hit[:, None], col, np.float32(1.0)).reshape(hi - lo, spp, 3)
        out[lo:hi] = val.mean(axis=1, dtype=np.float64)

    cast_rays(
        tracer, points, normals, spp, seed, threads, float(dmax), shade, offsets, stream=_STREAM
    )
    return out


def default_dmax(settings: SSOSettings, diagonal: float) -> float:
    """The largest reach among the enabled bands, world units."""
    s = settings.validate().resolved(diagonal)
    reaches = [s.band(b).dmax_abs for b in BANDS if s.band(b).enabled]
    if not reaches:
        raise SettingsError("every band is disabled", "enable a band or give dmax")
    return float(max(reaches))


def trace_bounce(
    scene: Scene,
    maps: Maps,
    settings: SSOSettings,
    spp: int = 256,
    seed: int = 0,
    dmax: float | None = None,
    threads: int = 2,
    scene_tracer: SceneTracer | None = None,
) -> Bounce:
    """The one-bounce reference at the pixels of ``maps`` (an SSO frame of ``scene``); lighting
    from ``settings``, ``dmax`` in world units (default :func:`default_dmax`)."""
    settings = settings.validate().resolved(scene.diagonal)
    dmax = default_dmax(settings, scene.diagonal) if dmax is None else float(dmax)
    tracer = scene_tracer if scene_tracer is not None else SceneTracer(scene)
    mask = np.asarray(maps.mask, bool)
    h, w = mask.shape
    p_world, n_world, cam_dist, flat = gbuffer_points(maps)
    b = bounce_points(
        tracer,
        p_world,
        n_world,
        dmax,
        spp=spp,
        seed=seed,
        threads=threads,
        offsets=default_offsets(p_world, scene.diagonal, cam_dist),
    )
    irr = np.ones((h * w, 3), np.float32)
    irr[flat] = b
    irr = irr.reshape(h, w, 3)
    final = twins.composite(maps.normal, maps.albedo, mask, irr, composite_constants(settings))
    return Bounce(irr, final, mask, dmax, check_spp(spp), int(seed), int(p_world.shape[0] * spp))


def final_error(final: np.ndarray, bounce: Bounce) -> dict[str, float]:
    """Errors of a lit image against the one-bounce reference's, over covered pixels.

    rmse : root mean square of the linear RGB difference. bias : mean of (image − reference),
    so negative is darker than the reference. hue_rmse : root mean square difference of the
    chromaticities rgb / (r + g + b) (brightness left out: the hues a method invents), over
    pixels whose reference is not black. gain_rmse : the rmse after one least-squares gain on
    the image (a global darkening left out, the pattern and the hues kept).
    """
    m = bounce.mask
    a = np.asarray(final, np.float64)[m]
    r = np.asarray(bounce.final, np.float64)[m]
    d = a - r
    sa, sr = a.sum(axis=1, keepdims=True), r.sum(axis=1, keepdims=True)
    ok = (sr[:, 0] > 1e-4) & (sa[:, 0] > 1e-4)
    hue = a[ok] / sa[ok] - r[ok] / sr[ok]
    gain = float((a * r).sum() / max((a * a).sum(), 1e-30))
    return {
        "rmse": float(np.sqrt(np.mean(d**2))),
        "bias": float(np.mean(d)),
        "gain_rmse": float(np.sqrt(np.mean((gain * a - r) ** 2))),
        "hue_rmse": float(np.sqrt(np.mean(hue**2))) if ok.any() else 0.0,
    }
