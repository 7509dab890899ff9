"""NumPy reference of every pass: the readable specification of what the shaders compute.

Each function follows its shader line by line, under the same names and in the same order,
vectorised over pixels in float32, and reads the same constants objects
(:mod:`obscurances.settings`), so tests can compare GPU and reference pixel by pixel on tiny
images. Images are top row first, as everywhere in the public API; where a pass depends on pixel
coordinates (the rotation tile, sample offsets) it works in GL window coordinates, x right and
y up from the bottom-left pixel, exactly like ``gl_FragCoord``.

Simplifications, all irrelevant to the tests that use them:

* :func:`gbuffer` is a small scan-line-free rasteriser (one triangle at a time, pixel centres,
  perspective-correct interpolation, no clipping: triangles must lie in front of the near plane).
  Pixels on a shared triangle edge may pick either triangle (GL's top-left rule is not copied).
  Textures are sampled bilinearly at level 0 (the GPU uses mipmaps).
"""

from __future__ import annotations

import numpy as np

from .camera import Camera
from .color import srgb_to_linear
from .scene import Scene
from .settings import (
    BandConstants,
    Combine,
    CombineConstants,
    CompositeConstants,
    Estimator,
    FilterConstants,
    Pattern,
    TemporalConstants,
    Transfer,
    VoxelConstants,
    ign_fixed_point,
    pcg2d,
)

F32 = np.float32


# ----------------------------------------------------------------------------------------------
# gbuffer.vert / gbuffer.frag
# ----------------------------------------------------------------------------------------------
def encode_albedo(albedo: np.ndarray) -> np.ndarray:
    """(...) float32 code of a linear ``albedo`` (..., 3), as ``albedo.glsl``'s
    ``sso_encode_albedo`` writes it into the position's w: each channel clamped to [0, 1],
    c = floor(255 sqrt(a) + 0.5), and r + 256 g + 65536 b + 1 (an integer, exact in fp32)."""
    a = np.clip(np.asarray(albedo, F32), F32(0), F32(1))
    c = np.floor(np.sqrt(a) * F32(255) + F32(0.5)).astype(np.uint32)
    return (c[..., 0] | (c[..., 1] << 8) | (c[..., 2] << 16)).astype(F32) + F32(1)


def decode_albedo(code: np.ndarray) -> np.ndarray:
    """(..., 3) float32 linear albedo of a covered texel's w (``sso_decode_albedo``): (c / 255)^2
    per channel. Background (w = 0) decodes to garbage: mask it."""
    u = np.maximum(np.asarray(code, F32), F32(1)).astype(np.uint32) - np.uint32(1)
    c = np.stack([u & 255, (u >> 8) & 255, (u >> 16) & 255], -1).astype(F32) / F32(255)
    return c * c


def encode_normal(normal: np.ndarray) -> np.ndarray:
    """(..., 2) float32 octahedral code of unit vectors (..., 3), as ``normal.glsl``'s
    ``sso_encode_normal`` (Cigolle et al., JCGT 2014); the G-buffer stores it in fp16."""
    n = np.asarray(normal, F32)
    p = n[..., :2] / np.abs(n).sum(-1, keepdims=True)
    sign = np.where(p >= 0, F32(1), F32(-1))
    folded = (F32(1) - np.abs(p[..., ::-1])) * sign
    return np.where(n[..., 2:3] >= 0, p, folded).astype(F32)


def decode_normal(code: np.ndarray) -> np.ndarray:
    """(..., 3) float32 unit vectors of octahedral codes (..., 2) (``sso_decode_normal``)."""
    e = np.asarray(code, F32)[..., :2]
    z = F32(1) - np.abs(e[..., 0]) - np.abs(e[..., 1])
    sign = np.where(e >= 0, F32(1), F32(-1))
    xy = np.where((z < 0)[..., None], (F32(1) - np.abs(e[..., ::-1])) * sign, e)
    v = np.concatenate([xy, z[..., None]], -1)
    return (v / np.linalg.norm(v, axis=-1, keepdims=True)).astype(F32)


def gbuffer(
    scene: Scene,
    camera: Camera,
    size: tuple[int, int],
    smooth_normals: bool = False,
    previous: tuple[Scene, Camera] | None = None,
    cull_back_faces: bool = False,
) -> dict[str, np.ndarray]:
    """Rasterise ``scene`` like :class:`~obscurances.passes.GBufferPass`; ``cull_back_faces``
    skips the triangles that are clockwise on screen.

    Returns ``position``, ``normal``, ``albedo`` (H, W, 3) float32 (the albedo at the G-buffer's
    8 bits a channel, :func:`encode_albedo`) and ``mask`` (H, W) bool, top row first, camera
    space, with 0 on background. With ``previous`` = (the previous
    frame's scene, whose parts match ``scene``'s one to one, and its camera) also ``motion``
    (H, W, 4) as ``gbuffer.frag`` writes it with SSO_MOTION: xy = previous window position −
    current pixel centre (GL pixels, y up), z = previous view depth, w = 1 where that is > 0.
    """
    w, h = size
    view = camera.view()
    proj = camera.projection(w / h)
    if previous is not None:
        prev_parts = previous[0].parts
        prev_matrix = previous[1].projection(w / h) @ previous[1].view()
        motion = np.zeros((h, w, 4), F32)
    depth = np.full((h, w), np.inf)
    position = np.zeros((h, w, 3), F32)
    normal = np.zeros((h, w, 3), F32)
    albedo = np.zeros((h, w, 3), F32)
    xs = np.arange(w) + 0.5
    ys = np.arange(h) + 0.5  # GL window y, bottom-up
    for index, part in enumerate(scene.parts):
        cam = (view[:3, :3] @ part.positions.T.astype(np.float64)).T + view[:3, 3]
        clip = (proj @ np.c_[cam, np.ones(len(cam))].T).T
        if previous is not None:
            before = prev_parts[index].positions.astype(np.float64)
            prev_clip = (prev_matrix @ np.c_[before, np.ones(len(before))].T).T
        win = np.c_[
            (clip[:, 0] / clip[:, 3] + 1) * 0.5 * w,
            (clip[:, 1] / clip[:, 3] + 1) * 0.5 * h,
            clip[:, 2] / clip[:, 3],
        ]
        vn = (
            (view[:3, :3] @ part.smooth_normals().T.astype(np.float64)).T
            if smooth_normals
            else None
        )
        for f in part.faces.astype(np.int64):
            if (clip[f, 3] <= 0).any():
                continue
            a, b, c = win[f, :2]
            area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            if area == 0 or (cull_back_faces and area < 0):
                continue
            x0, x1 = np.clip([min(a[0], b[0], c[0]) - 0.5, max(a[0], b[0], c[0]) + 0.5], 0, w)
            y0, y1 = np.clip([min(a[1], b[1], c[1]) - 0.5, max(a[1], b[1], c[1]) + 0.5], 0, h)
            ix = np.arange(int(x0), int(np.ceil(x1)))
            iy = np.arange(int(y0), int(np.ceil(y1)))
            if ix.size == 0 or iy.size == 0:
                continue
            px, py = np.meshgrid(xs[ix], ys[iy])
            l0 = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area
            l1 = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area
            l2 = 1.0 - l0 - l1
            inside = (l0 >= 0) & (l1 >= 0) & (l2 >= 0)
            z = l0 * win[f[0], 2] + l1 * win[f[1], 2] + l2 * win[f[2], 2]
            gy, gx = np.meshgrid(iy, ix, indexing="ij")
            rows = h - 1 - gy  # top-row-first storage
            inside &= (z >= -1) & (z <= 1) & (z < depth[rows, gx])
            if not inside.any():
                continue
            # Perspective-correct weights: screen weights over clip w, renormalised.
            pw = np.stack([l0, l1, l2], -1) / clip[f, 3]
            pw /= pw.sum(-1, keepdims=True)
            r, g = rows[inside], gx[inside]
            wts = pw[inside]
            depth[r, g] = z[inside]
            position[r, g] = wts @ cam[f]
            fn = np.cross(cam[f[1]] - cam[f[0]], cam[f[2]] - cam[f[0]])
            fn /= np.linalg.norm(fn)
            if smooth_normals:
                nn = wts @ vn[f]
                nn /= np.linalg.norm(nn, axis=1, keepdims=True)
                front = area > 0  # counter-clockwise on screen = front facing
                normal[r, g] = nn if front else -nn
            else:
                normal[r, g] = fn if np.dot(fn, cam[f[0]]) <= 0 else -fn
            col = np.broadcast_to(part.base_color, (len(r), 3)).astype(np.float64)
            if part.colors is not None:
                col = col * (wts @ part.colors[f])
            if part.texture is not None and part.uvs is not None:
                col = col * _sample_bilinear(part.texture, wts @ part.uvs[f])
            albedo[r, g] = col
            if previous is not None:
                pc = wts @ prev_clip[f]  # perspective-correct, like every varying
                ahead = pc[:, 3] > 0
                pw = np.where(ahead, pc[:, 3], 1.0)
                prev_x = (pc[:, 0] / pw * 0.5 + 0.5) * w
                prev_y = (pc[:, 1] / pw * 0.5 + 0.5) * h
                m = np.stack(
                    [prev_x - (gx[inside] + 0.5), prev_y - (gy[inside] + 0.5), pc[:, 3], ahead], -1
                )
                motion[r, g] = np.where(ahead[:, None], m, 0.0)
    mask = np.isfinite(depth)
    # The albedo as the G-buffer keeps it: 8 bits a channel, square-root encoded (albedo.glsl).
    albedo = np.where(mask[:, :, None], decode_albedo(encode_albedo(albedo)), F32(0))
    # The normal as the G-buffer keeps it: octahedral, in fp16 (normal.glsl).
    stored = decode_normal(encode_normal(normal[mask]).astype(np.float16))
    normal[mask] = stored
    out = {"position": position, "normal": normal, "albedo": albedo, "mask": mask}
    if previous is not None:
        out["motion"] = motion
    return out


def _sample_bilinear(texture: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Linear RGB of an sRGB (H, W, 4) uint8 texture at GL uvs (repeat, decode before filter)."""
    lin = srgb_to_linear(texture[::-1, :, :3] / 255.0)  # flip: row 0 = v = 0
    th, tw = lin.shape[:2]
    x = uv[:, 0] * tw - 0.5
    y = uv[:, 1] * th - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]

    def at(yy: np.ndarray, xx: np.ndarray) -> np.ndarray:
        return lin[yy % th, xx % tw]

    return (at(y0, x0) * (1 - fx) + at(y0, x0 + 1) * fx) * (1 - fy) + (
        at(y0 + 1, x0) * (1 - fx) + at(y0 + 1, x0 + 1) * fx
    ) * fy


# ----------------------------------------------------------------------------------------------
# transfer.glsl
# ----------------------------------------------------------------------------------------------
def transfer(x: np.ndarray, kind: Transfer) -> np.ndarray:
    """ρ(x) for x = d / d_max in [0, 1)."""
    x = np.asarray(x, F32)
    if kind == Transfer.SQRT:
        return np.sqrt(x)
    if kind == Transfer.LINEAR:
        return x
    if kind == Transfer.EXP:
        return ((1.0 - np.exp(-x)) / (1.0 - np.exp(F32(-1.0)))).astype(F32)
    return np.zeros_like(x)


# ----------------------------------------------------------------------------------------------
# pattern.glsl
# ----------------------------------------------------------------------------------------------
def ign(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Interleaved gradient noise of uint32 pixel coordinates as a uint32 fraction of 2³², in
    0.32 fixed point exactly as ``sso_ign``."""
    ax, ay, whole, fraction = (np.uint32(v) for v in ign_fixed_point())
    f = ax * np.asarray(x, np.uint32) + ay * np.asarray(y, np.uint32)
    high = ((f.astype(np.uint64) * np.uint64(fraction)) >> np.uint64(32)).astype(np.uint32)
    return whole * f + high


def _unit(bits: np.ndarray) -> np.ndarray:
    return (bits >> np.uint32(8)).astype(F32) * F32(1.0 / 16777216.0)


def pattern(px: np.ndarray, py: np.ndarray, c: BandConstants) -> np.ndarray:
    """(..., 3) float32 (cos, sin, radius offset) of ``sso_pattern`` at GL pixel coordinates.

    ``px``, ``py``: integer arrays of the same shape, x right and y up from the bottom-left
    pixel (``gl_FragCoord``). The integer hashes are bit-exact twins of the shader's; cos and sin
    are the only float functions that may differ (by an ulp or so).
    """
    px, py = np.asarray(px), np.asarray(py)
    out = np.zeros((*px.shape, 3), F32)
    if c.pattern == Pattern.TILE:
        tile = c.tile
        out[..., :2] = c.rotation[(px % tile) + tile * (py % tile), :2]
        return out
    vx = px.astype(np.uint32) + np.uint32(c.pattern_key[0])
    vy = py.astype(np.uint32) + np.uint32(c.pattern_key[1])
    if c.pattern == Pattern.HASH:
        rx, ry = pcg2d(vx, vy)
        hx, hy = ry, rx ^ ry  # the better-mixed word for the angle (see pattern.glsl)
    else:
        hx, hy = ign(vx, vy), ign(vy, vx)
    angle = F32(6.2831855) * _unit(hx)
    out[..., 0], out[..., 1], out[..., 2] = np.cos(angle), np.sin(angle), _unit(hy)
    return out


# ----------------------------------------------------------------------------------------------
# obscurance.frag
# ----------------------------------------------------------------------------------------------
def occluder_colour(albedo: np.ndarray, albedo_scale: np.ndarray, bleeding: float) -> np.ndarray:
    """(..., 3) float32 colour an occluder of linear ``albedo`` (..., 3) passes on.

    ``albedo × albedo_scale`` (1 / the scene's mean albedo, or 1), divided by its largest channel
    where that exceeds 1 (an occluder never sends more than an open direction; the hue stays),
    then mixed toward white by 1 − ``bleeding`` — GLSL's mix(x, y, a) = x (1 − a) + y a. The
    ray-traced reference (:mod:`obscurances.trace`) uses this same function.
    """
    col = np.asarray(albedo, F32) * np.asarray(albedo_scale, F32)
    col = col / np.maximum(F32(1.0), col.max(axis=-1, keepdims=True))
    return (F32(1.0 - bleeding) + col * F32(bleeding)).astype(F32)


# ----------------------------------------------------------------------------------------------
# obscurance.frag (main)
# ----------------------------------------------------------------------------------------------
def obscurance(
    position: np.ndarray, normal: np.ndarray, albedo: np.ndarray, mask: np.ndarray, c: BandConstants
) -> np.ndarray:
    """One band of obscurances, as ``obscurance.frag`` computes it.

    Parameters
    ----------
    position, normal, albedo : (H, W, 3) float32, top row first (camera space; unit normals;
        linear colour). mask : (H, W) bool coverage. c : the band's constants.

    Returns
    -------
    (H, W, 4) float32: rgb = obscurance with colour bleeding, a = scalar obscurance, 1 = open.
    """
    # GL orientation: row index = gl_FragCoord.y.
    pos = np.flipud(np.asarray(position, F32))
    nrm = np.flipud(np.asarray(normal, F32))
    alb = np.flipud(np.asarray(albedo, F32))
    cover = np.flipud(np.asarray(mask, bool))
    h, w = cover.shape
    out = np.ones((h, w, 4), F32)
    py, px = np.nonzero(cover)
    p = pos[py, px]
    n = nrm[py, px]

    radius = np.clip(
        F32(c.radius_scale) * F32(c.d_max) * F32(c.focal_px) / (-p[:, 2]),
        F32(c.min_radius_px),
        F32(c.max_radius_px),
    ).astype(F32)
    pat = pattern(px, py, c)
    rot = pat[:, :2]

    total = np.zeros((len(px), 4), F32)
    accepted = np.zeros(len(px), F32)
    for i, row in enumerate(c.kernel.astype(F32)):
        k = np.broadcast_to(row[:2], (len(px), 2))
        if c.pattern != Pattern.TILE:  # the radius jittered within its ring i
            u = row[3] + pat[:, 2]
            t = (F32(i) + (u - np.floor(u))) / F32(c.samples)
            k = k * np.sqrt(t / row[2])[:, None]
        k = k.T
        ox = (rot[:, 0] * k[0] - rot[:, 1] * k[1]) * radius
        oy = (rot[:, 1] * k[0] + rot[:, 0] * k[1]) * radius
        qx = np.floor(px.astype(F32) + F32(0.5) + ox).astype(np.int64)
        qy = np.floor(py.astype(F32) + F32(0.5) + oy).astype(np.int64)
        ok = (qx >= 0) & (qy >= 0) & (qx < w) & (qy < h)  # off screen: skipped
        qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
        ok &= cover[qy, qx]  # background: no occluder
        v = pos[qy, qx] - p
        d = np.sqrt((v * v).sum(axis=1, dtype=F32))
        hgt = (v * n).sum(axis=1, dtype=F32)
        ok &= (d < c.d_max) & (hgt > d * F32(c.cos_limit)) & (hgt > F32(c.bias))
        rho = transfer(np.where(ok, d / F32(c.d_max), 0), c.transfer)
        col = occluder_colour(alb[qy, qx], c.albedo_scale[:3], c.bleeding)
        total += np.where(ok[:, None], np.c_[rho[:, None] * col, rho], 0).astype(F32)
        accepted += ok

    if c.estimator == Estimator.PAPER:
        value = np.where(accepted[:, None] > 0, total / np.maximum(accepted, 1)[:, None], 1)
    else:
        value = (total + (c.samples - accepted)[:, None]) / F32(c.samples)
    out[py, px] = value
    return np.flipud(out)


# ----------------------------------------------------------------------------------------------
# horizon.frag
# ----------------------------------------------------------------------------------------------
SECTORS = 32  # horizon.frag's SSO_SECTORS
_GOLDEN = F32(0.618034)


def _atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.arctan2(y, x).astype(F32)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(axis=-1, dtype=F32)


def _normalize(v: np.ndarray) -> np.ndarray:
    return (v / np.sqrt(_dot(v, v))[:, None]).astype(F32)


def _share_at(t, c, sn, gamma, sin_gamma, cos_gamma, g_lo, g_0, inv_whole, lo, hi):
    """``sso_share_at``: the slice's cumulative cosine weight below angle t (cos t, sin t)."""
    cos2 = (c * c - sn * sn) * cos_gamma + F32(2.0) * sn * c * sin_gamma
    g = F32(0.25) * (F32(2.0) * t * sin_gamma - cos2)
    below = np.where(t <= 0, g_lo - g, g_lo - F32(2.0) * g_0 + g)
    return np.where(t <= lo, F32(0.0), np.where(t >= hi, F32(1.0), below * inv_whole)).astype(F32)


def _share_below(theta, *sl):
    """``sso_share_below``."""
    theta = np.asarray(theta, F32)
    return _share_at(theta, np.cos(theta).astype(F32), np.sin(theta).astype(F32), *sl)


def _acos(x: np.ndarray) -> np.ndarray:
    """``sso_acos``: Abramowitz & Stegun 4.4.45."""
    a = np.abs(x)
    poly = F32(1.5707288) + a * (F32(-0.2121144) + a * (F32(0.0742610) - F32(0.0187293) * a))
    r = (np.sqrt(F32(1.0) - a) * poly).astype(F32)
    return np.where(x >= 0, r, F32(3.14159265) - r).astype(F32)


def _share_of(v, side_axis, view, side: int, *sl):
    """``sso_share_of``: the share below direction ``v`` on its side of the slice."""
    x = _dot(v, view)
    y = np.maximum(F32(side) * _dot(v, side_axis), F32(0.0))
    inv = (F32(1.0) / np.sqrt(np.maximum(x * x + y * y, F32(1e-30)))).astype(F32)
    c = (x * inv).astype(F32)
    t = (F32(side) * _acos(c)).astype(F32)
    return _share_at(t, c, (F32(side) * y * inv).astype(F32), *sl)


def _sectors(a: np.ndarray, b: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """``sso_sectors``: bits of the sectors whose centres (k + zeta) / 32 lie in [a, b]."""
    first = np.maximum(0, np.ceil(a * F32(SECTORS) - zeta)).astype(np.int64)
    last = np.minimum(SECTORS - 1, np.floor(b * F32(SECTORS) - zeta)).astype(np.int64)
    width = np.clip(last - first, 0, SECTORS - 1)
    bits = (np.uint64(0xFFFFFFFF) >> (SECTORS - 1 - width).astype(np.uint64)) << np.clip(
        first, 0, SECTORS - 1
    ).astype(np.uint64)
    return np.where(last < first, 0, bits & np.uint64(0xFFFFFFFF)).astype(np.uint64)


def _bit_count(bits: np.ndarray) -> np.ndarray:
    b = bits.astype(np.uint64)
    count = np.zeros(b.shape, F32)
    for k in range(SECTORS):
        count += ((b >> np.uint64(k)) & np.uint64(1)).astype(F32)
    return count


def horizon(
    position: np.ndarray, normal: np.ndarray, albedo: np.ndarray, mask: np.ndarray, c: BandConstants
) -> np.ndarray:
    """One band of obscurances by the horizon estimator, as ``horizon.frag`` computes it.

    Parameters and result as :func:`obscurance`: (H, W, 3) float32 camera-space positions,
    unit normals and linear albedo, top row first; (H, W) bool coverage; the band's constants.
    Returns (H, W, 4) float32, rgb = obscurance with colour bleeding, a = scalar, 1 = open.
    """
    pos = np.flipud(np.asarray(position, F32))
    nrm = np.flipud(np.asarray(normal, F32))
    alb = np.flipud(np.asarray(albedo, F32))
    cover = np.flipud(np.asarray(mask, bool))
    h, w = cover.shape
    out = np.ones((h, w, 4), F32)
    py, px = np.nonzero(cover)
    p, n = pos[py, px], nrm[py, px]
    view = _normalize(-p)
    radius = np.clip(
        F32(c.radius_scale) * F32(c.d_max) * F32(c.focal_px) / (-p[:, 2]),
        F32(c.min_radius_px),
        F32(c.max_radius_px),
    ).astype(F32)
    pat = pattern(px, py, c)
    turn = (_atan2(pat[:, 1], pat[:, 0]) * F32(0.5 / 3.14159265) + F32(0.5)).astype(F32)
    pi, d_max = F32(3.14159265), F32(c.d_max)

    closed = np.zeros((len(px), 4), F32)
    total = np.zeros(len(px), F32)
    for k in range(c.slices):
        phi = (pi * (F32(k) + turn) / F32(c.slices)).astype(F32)
        dx, dy = np.cos(phi).astype(F32), np.sin(phi).astype(F32)
        omega = np.stack([dx, dy, np.zeros_like(dx)], axis=1)
        side_axis = _normalize(omega - view * _dot(omega, view)[:, None])
        plane_normal = np.cross(side_axis, view).astype(F32)
        np_ = n - plane_normal * _dot(n, plane_normal)[:, None]
        np_len = np.sqrt(_dot(np_, np_))
        gamma = _atan2(_dot(np_, side_axis), _dot(np_, view))
        sin_gamma, cos_gamma = np.sin(gamma).astype(F32), np.cos(gamma).astype(F32)
        lo, hi = gamma - F32(0.5) * pi, gamma + F32(0.5) * pi
        g_lo = F32(0.25) * (F32(2.0) * lo * sin_gamma - np.cos(F32(2.0) * lo - gamma))
        g_0 = F32(-0.25) * cos_gamma
        whole = cos_gamma + gamma * sin_gamma
        inv_whole = (F32(1.0) / np.maximum(whole, F32(1e-6))).astype(F32)
        sl = (gamma, sin_gamma, cos_gamma, g_lo, g_0, inv_whole, lo, hi)
        alpha = np.arccos(np.clip(F32(c.cos_limit) / np.maximum(np_len, F32(1e-6)), -1, 1)).astype(
            F32
        )
        open_lo = _share_below(gamma - alpha, *sl)
        open_hi = _share_below(gamma + alpha, *sl)
        u = pat[:, 2] + F32(k) * _GOLDEN
        jitter = (u - np.floor(u)).astype(F32)
        z = jitter + turn
        zeta = (z - np.floor(z)).astype(F32)

        occupied = np.zeros(len(px), np.uint64)
        slice_closed = np.zeros((len(px), 4), F32)
        for side in (-1, 1):
            tangent = F32(0.0 if side < 0 else 1.0)
            prev_share = np.full(len(px), tangent, F32)
            prev_depth, prev_d = -p[:, 2], np.zeros(len(px), F32)
            prev_t = np.zeros(len(px), F32)
            prev_ok = np.ones(len(px), bool)
            alive = np.ones(len(px), bool)
            for j in range(c.steps):
                x = (F32(j) + jitter) / F32(c.steps)
                t = (F32(1.0) + (radius - F32(1.0)) * x * x).astype(F32)
                qx = np.floor(px.astype(F32) + F32(0.5) + F32(side) * dx * t).astype(np.int64)
                qy = np.floor(py.astype(F32) + F32(0.5) + F32(side) * dy * t).astype(np.int64)
                alive &= (qx >= 0) & (qy >= 0) & (qx < w) & (qy < h)
                qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
                ok = alive & cover[qy, qx]
                sp = pos[qy, qx]
                v = sp - p
                d = np.sqrt(_dot(v, v))
                share = np.where(
                    _dot(v, n) > F32(c.bias), _share_of(v, side_axis, view, side, *sl), tangent
                )
                share = share.astype(F32)
                a, b = share, share
                if c.thick:
                    safe = np.where(ok[:, None], sp, F32(-1.0))  # off-surface: any direction
                    back = v * F32(c.inv_thickness) + _normalize(safe)
                    bs = _share_of(back, side_axis, view, side, *sl)
                    a, b = np.minimum(a, bs), np.maximum(b, bs)
                depth = -sp[:, 2]
                ratio = np.exp(F32(c.log_depth_ratio) * (t - prev_t)).astype(F32)
                linked = (
                    ok
                    & prev_ok
                    & (np.maximum(depth, prev_depth) <= np.minimum(depth, prev_depth) * ratio)
                )
                a = np.where(linked, np.minimum(a, prev_share), a)
                b = np.where(linked, np.maximum(b, prev_share), b)
                dist = np.where(linked, F32(0.5) * (d + prev_d), d).astype(F32)
                mark = _sectors(np.maximum(a, open_lo), np.minimum(b, open_hi), zeta)
                mark = np.where(ok, mark, np.uint64(0))
                fresh = _bit_count(mark & ~occupied & np.uint64(0xFFFFFFFF))
                occupied |= mark
                col = occluder_colour(alb[qy, qx], c.albedo_scale[:3], c.bleeding)
                rho = transfer(np.where(dist < d_max, dist / d_max, 0), c.transfer)
                lit = np.where(
                    (dist < d_max)[:, None], rho[:, None] * np.c_[col, np.ones_like(rho)], 1
                )
                slice_closed += fresh[:, None] * (F32(1.0) - lit).astype(F32)
                prev_ok, prev_share, prev_depth, prev_d, prev_t = ok, share, depth, d, t
        weight = (np_len * whole).astype(F32)
        closed += (weight * F32(1.0 / SECTORS))[:, None] * slice_closed
        total += weight
    value = np.where(total[:, None] > 0, F32(1.0) - closed / np.maximum(total, 1e-30)[:, None], 1)
    out[py, px] = value
    return np.flipud(out)


# ----------------------------------------------------------------------------------------------
# filter.frag
# ----------------------------------------------------------------------------------------------
def filter(  # the shader's stem, like every twin here (shadows the builtin in this module)
    band: np.ndarray,
    position: np.ndarray,
    normal: np.ndarray,
    mask: np.ndarray,
    c: FilterConstants,
) -> np.ndarray:
    """One band map smoothed depth- and normal-aware at its own size, as ``filter.frag``.

    band : (h, w, 4) the band's map; position, normal (h, w, 3) and mask (h, w): the G-buffer
    level it was computed on. All top row first. Two 1-D passes, along x then along y. Each
    weighs the neighbour q at offset o ∈ [−R, R] of texel P by

        w = min(R + 1 − |o|, plateau) · max(0, 1 − (|(p_q − p)·n| / σ)²)² · max(0, n·n_q)^(2^S),
        σ = τ · (−p_z) / focal_px,

    over covered neighbours on the image, fits the weighted least-squares line v = a + b·o and
    returns it at o = 0 with the slope damped by the ridge λ,

        v̂ = m_v − m_o · cov(o, v) / (var(o) + λ), clamped to the range of the weighted values;

    background texels keep their value.
    """
    v = np.flipud(np.asarray(band, F32))
    p = np.flipud(np.asarray(position, F32))
    n = np.flipud(np.asarray(normal, F32))
    cover = np.flipud(np.asarray(mask, bool))
    h, w = cover.shape
    depth = np.where(cover, -p[..., 2], F32(1.0))  # background: any value, masked below
    inv_sigma = F32(c.focal_px) / (F32(c.tau) * depth)
    rows, cols = np.mgrid[0:h, 0:w]
    radius = int(c.radius)
    for axis in (0, 1):
        s0, s1, s2 = (np.zeros((h, w), F32) for _ in range(3))
        sv, sov = np.zeros((h, w, 4), F32), np.zeros((h, w, 4), F32)
        lo, hi = v.copy(), v.copy()
        for o in range(-radius, radius + 1):
            qy, qx = (rows, cols + o) if axis == 0 else (rows + o, cols)
            ok = (qx >= 0) & (qx < w) & (qy >= 0) & (qy < h)
            qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
            ok &= cover[qy, qx]
            plane = np.abs(((p[qy, qx] - p) * n).sum(-1, dtype=F32)) * inv_sigma
            near_plane = np.maximum(F32(1.0) - plane * plane, F32(0.0))
            agree = np.maximum((n * n[qy, qx]).sum(-1, dtype=F32), F32(0.0))
            for _ in range(int(c.normal_squarings)):
                agree = agree * agree
            spatial = F32(min(radius + 1 - abs(o), c.plateau))
            wt = spatial * (near_plane * near_plane) * agree
            wt = np.where(ok, wt, F32(0.0)).astype(F32)
            used = (wt > 0)[..., None]
            value = v[qy, qx]
            fo = F32(o)
            s0 += wt
            s1 += wt * fo
            s2 += wt * fo * fo
            sv += wt[..., None] * value
            sov += (wt * fo)[..., None] * value
            lo = np.where(used, np.minimum(lo, value), lo)
            hi = np.where(used, np.maximum(hi, value), hi)
        some = s0 > 0
        s0 = np.where(some, s0, F32(1.0))
        m_o = s1 / s0
        var_o = s2 / s0 - m_o * m_o
        m_v = sv / s0[..., None]
        cov = sov / s0[..., None] - m_o[..., None] * m_v
        line = m_v - m_o[..., None] * cov / (var_o + F32(c.ridge))[..., None]
        out = np.clip(line, lo, hi)
        v = np.where((cover & some)[..., None], out, v).astype(F32)
    return np.flipud(v)


# ----------------------------------------------------------------------------------------------
# downsample.frag
# ----------------------------------------------------------------------------------------------
def downsample(
    position: np.ndarray,
    normal: np.ndarray,
    albedo: np.ndarray,
    mask: np.ndarray,
    k: int,
    motion: np.ndarray | None = None,
) -> dict[str, np.ndarray]:
    """The G-buffer at 1/k size, as ``downsample.frag``: per k x k block (aligned to the
    bottom-left, like GL's pixels) the covered texel nearest to the camera, first in scan order
    (rows bottom-up, then left to right) on ties; background where the block has none.

    Returns ``position``, ``normal``, ``albedo`` (h, w, 3) and ``mask`` (h, w), top row first,
    with h = ceil(H / k), w = ceil(W / k). With the full-size ``motion`` (H, W, 4) of
    :func:`gbuffer` also ``motion`` (h, w, 4): the chosen texel's, xy its displacement in level
    texels (full-size motion / k), z and w as is (SSO_MOTION).
    """
    gl = [np.flipud(np.asarray(a, F32)) for a in (position, normal, albedo)]
    cover = np.flipud(np.asarray(mask, bool))
    h, w = cover.shape
    lh, lw = -(-h // k), -(-w // k)
    # Pad to whole blocks with background, then list each block's texels in scan order.
    depth = np.where(cover, -gl[0][:, :, 2], np.inf)
    depth = np.pad(depth, ((0, lh * k - h), (0, lw * k - w)), constant_values=np.inf)
    blocks = depth.reshape(lh, k, lw, k).transpose(0, 2, 1, 3).reshape(lh, lw, k * k)
    best = np.argmin(blocks, axis=2)  # first minimum = first in scan order
    found = np.isfinite(np.take_along_axis(blocks, best[..., None], 2)[..., 0])
    by, bx = np.divmod(best, k)
    rows = np.minimum(np.arange(lh)[:, None] * k + by, h - 1)
    cols = np.minimum(np.arange(lw)[None, :] * k + bx, w - 1)
    out = {
        name: np.flipud(np.where(found[..., None], a[rows, cols], 0).astype(F32))
        for name, a in zip(("position", "normal", "albedo"), gl, strict=True)
    }
    out["mask"] = np.flipud(found)
    if motion is not None:
        m = np.flipud(np.asarray(motion, F32))[rows, cols]
        # The point's own displacement, not its previous position less this texel's centre:
        # the level's history holds each texel's value at the texel (downsample.frag says why).
        kk = F32(k)
        level = np.stack([m[..., 0] / kk, m[..., 1] / kk, m[..., 2], m[..., 3]], -1)
        valid = (found & (m[..., 3] != 0))[..., None]
        out["motion"] = np.flipud(np.where(valid, level, 0).astype(F32))
    return out


# ----------------------------------------------------------------------------------------------
# temporal.frag
# ----------------------------------------------------------------------------------------------
def camera_motion(position: np.ndarray, mask: np.ndarray, c: TemporalConstants) -> np.ndarray:
    """(h, w, 4) motion of a still scene's G-buffer level, as ``temporal.frag`` makes it with
    SSO_CAMERA_MOTION: for each covered texel's camera-space point p, with clip positions
    c' = ``reproject`` p (previous frame) and c = ``project`` p (this one), xy = (c'.xy / c'.w −
    c.xy / c.w) / ``ndc_scale`` (this level's texels), z = c'.w (the previous view depth),
    w = 1 where c'.w > 0; 0 elsewhere. The same vector :func:`gbuffer` (``previous``) and
    :func:`downsample` give a point that did not move."""
    pts = np.asarray(position, F32)
    homo = np.concatenate([pts, np.ones((*pts.shape[:-1], 1), F32)], -1)
    prev = homo @ np.asarray(c.reproject, F32).T
    now = homo @ np.asarray(c.project, F32).T
    ahead = np.asarray(mask, bool) & (prev[..., 3] > 0)
    wp = np.where(ahead, prev[..., 3], F32(1))
    wn = np.where(ahead, now[..., 3], F32(1))
    shift = (prev[..., :2] / wp[..., None] - now[..., :2] / wn[..., None]) / c.ndc_scale
    m = np.concatenate([shift, prev[..., 3:], np.ones_like(wp)[..., None]], -1)
    return np.where(ahead[..., None], m, F32(0)).astype(F32)


def temporal(
    band: np.ndarray,
    position: np.ndarray,
    normal: np.ndarray,
    motion: np.ndarray,
    mask: np.ndarray,
    history: np.ndarray,
    history_position: np.ndarray,
    history_normal: np.ndarray,
    c: TemporalConstants,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One band blended with its reprojected history, as ``temporal.frag``.

    band : (h, w, 4) this frame's band; position, normal (h, w, 3), motion (h, w, 4) and mask
    (h, w): the G-buffer level it was computed on; history (h, w, 4), history_position
    (h, w, 4: xyz, history length) and history_normal (h, w, 3): what the previous frame's pass
    wrote. All top row first.

    For a covered texel P with motion (Δ, d, valid): c = P + ½ + Δ is its texel coordinate in
    the previous frame and p' = ((c · ndc_scale − 1) · unproject · d, −d) its previous
    camera-space position. Each history texel q of the 2 × 2 around c with a history weighs

        w_q = bilinear · max(0, 1 − (|(p' − h_q) · n_q| / σ)²)² · max(0, n_q · R n)^(2^S),
        σ = τ · d / focal_px,

    the history is H = clamp(Σ w_q H_q / Σ w_q, lo, hi) with lo, hi the range of ``band``
    over the (2r + 1)² texels around P (background ones hold 1), its length
    n_h = (Σ w_q n_q / Σ w_q) · min(1, Σ w_q / coverage), and with
    n = min(n_h + 1, frames) the result is (1 − 1/n) H + (1/n) band (band alone where n_h = 0).

    Returns the accumulated band (h, w, 4), the next history position (h, w, 4: p, n) and
    normal (h, w, 3: n, which the GPU keeps as the G-buffer's octahedral code); background:
    band, 0, 0.
    """
    v = np.flipud(np.asarray(band, F32))
    p = np.flipud(np.asarray(position, F32))
    nrm = np.flipud(np.asarray(normal, F32))
    mo = np.flipud(np.asarray(motion, F32))
    cover = np.flipud(np.asarray(mask, bool))
    hv = np.flipud(np.asarray(history, F32))
    hp = np.flipud(np.asarray(history_position, F32))
    hn = np.flipud(np.asarray(history_normal, F32))[..., :3]
    h, w = cover.shape
    out = v.copy()
    out_position = np.zeros((h, w, 4), F32)
    out_normal = np.zeros((h, w, 3), F32)
    py, px = np.nonzero(cover)
    current = v[py, px]
    n = nrm[py, px]

    lo, hi = current.copy(), current.copy()
    r = int(c.clamp_radius)
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            qx, qy = px + dx, py + dy
            ok = ((qx >= 0) & (qy >= 0) & (qx < w) & (qy < h))[:, None]  # background too
            qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
            lo = np.where(ok, np.minimum(lo, v[qy, qx]), lo)
            hi = np.where(ok, np.maximum(hi, v[qy, qx]), hi)

    m = mo[py, px]
    valid = m[:, 3] != 0
    cx = px.astype(F32) + F32(0.5) + m[:, 0]
    cy = py.astype(F32) + F32(0.5) + m[:, 1]
    d = np.where(valid, m[:, 2], F32(1.0))  # invalid motion: any depth, no history below
    p_prev = np.stack(
        [
            (cx * F32(c.ndc_scale[0]) - F32(1.0)) * F32(c.unproject[0]) * d,
            (cy * F32(c.ndc_scale[1]) - F32(1.0)) * F32(c.unproject[1]) * d,
            -d,
        ],
        -1,
    ).astype(F32)
    rot = c.rotation[:, :3].astype(F32)
    n_prev = (n @ rot.T).astype(F32)
    inv_sigma = F32(c.focal_px) / (F32(c.tau) * d)
    tx, ty = cx - F32(0.5), cy - F32(0.5)
    ix, iy = np.floor(tx).astype(np.int64), np.floor(ty).astype(np.int64)
    fx, fy = tx - ix, ty - iy
    total = np.zeros(len(px), F32)
    summed = np.zeros((len(px), 4), F32)
    length = np.zeros(len(px), F32)
    for j in (0, 1):
        for i in (0, 1):
            qx, qy = ix + i, iy + j
            ok = valid & (qx >= 0) & (qy >= 0) & (qx < w) & (qy < h)
            qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
            tap = hp[qy, qx]
            ok &= tap[:, 3] != 0
            tn = hn[qy, qx]
            plane = np.abs(((p_prev - tap[:, :3]) * tn).sum(-1, dtype=F32)) * inv_sigma
            on_plane = np.maximum(F32(1.0) - plane * plane, F32(0.0))
            agree = np.maximum((n_prev * tn).sum(-1, dtype=F32), F32(0.0))
            for _ in range(int(c.normal_squarings)):
                agree = agree * agree
            same = (on_plane * on_plane) * agree
            bil = (fx if i else F32(1.0) - fx) * (fy if j else F32(1.0) - fy)
            wt = np.where(ok, bil * same, F32(0.0)).astype(F32)
            summed += wt[:, None] * hv[qy, qx]
            total += wt
            length += wt * tap[:, 3]
    some = total > 0
    safe = np.where(some, total, F32(1.0))
    history_value = np.where(some[:, None], summed / safe[:, None], F32(0.0))
    history_value = np.clip(history_value, lo, hi)
    cov = F32(c.coverage)
    length = np.where(some, length * (np.minimum(safe, cov) / (cov * safe)), F32(0.0)).astype(F32)
    frames = np.minimum(length + F32(1.0), F32(c.frames))
    alpha = (F32(1.0) / frames)[:, None]
    blended = (F32(1.0) - alpha) * history_value + alpha * current
    out[py, px] = np.where((length > 0)[:, None], blended, current)
    out_position[py, px] = np.c_[p[py, px], frames]
    out_normal[py, px] = n
    return np.flipud(out), np.flipud(out_position), np.flipud(out_normal)


# ----------------------------------------------------------------------------------------------
# combine.frag
# ----------------------------------------------------------------------------------------------
def upsample(
    band: np.ndarray,
    band_position: np.ndarray,
    band_mask: np.ndarray,
    k: float,
    position: np.ndarray,
    normal: np.ndarray,
    c: CombineConstants,
) -> np.ndarray:
    """A band map of 1/k size at full size, as ``sso_upsample`` in ``combine.frag``.

    band : (h, w, 4); band_position (h, w, 3) and band_mask (h, w): the level it was computed
    on; position, normal : (H, W, 3) full size. All top row first.
    """
    if k == 1:
        return np.asarray(band, F32)
    b = np.flipud(np.asarray(band, F32))
    bp = np.flipud(np.asarray(band_position, F32))
    bm = np.flipud(np.asarray(band_mask, bool))
    p = np.flipud(np.asarray(position, F32))
    n = np.flipud(np.asarray(normal, F32))
    h, w = p.shape[:2]
    lh, lw = bm.shape
    py, px = np.mgrid[0:h, 0:w].astype(F32)
    tx, ty = (px + F32(0.5)) / F32(k) - F32(0.5), (py + F32(0.5)) / F32(k) - F32(0.5)
    ix, iy = np.floor(tx).astype(np.int64), np.floor(ty).astype(np.int64)
    fx, fy = tx - ix, ty - iy
    sigma = F32(c.tau) * F32(k) * (-p[:, :, 2]) / F32(c.focal_px)
    sigma = np.where(sigma > 0, sigma, F32(1.0))  # background pixels: any value, masked later
    total = np.zeros((h, w, 4), F32)
    weight = np.zeros((h, w), F32)
    for j in (0, 1):
        for i in (0, 1):
            qx, qy = np.clip(ix + i, 0, lw - 1), np.clip(iy + j, 0, lh - 1)
            plane = np.abs(((bp[qy, qx] - p) * n).sum(-1)) / sigma
            bil = (fx if i else 1 - fx) * (fy if j else 1 - fy)
            on_plane = np.maximum(F32(1.0) - plane * plane, 0)  # Tukey's biweight
            wt = np.where(bm[qy, qx], bil * on_plane * on_plane, 0).astype(F32)
            total += wt[..., None] * b[qy, qx]
            weight += wt
    out = total / np.where(weight > 0, weight, 1)[..., None]
    # No 2x2 texel on P's surface: the texel of the surrounding 4x4 nearest P's tangent plane.
    nearest = np.full((h, w), np.inf, F32)
    fallback = np.ones((h, w, 4), F32)
    for j in (-1, 0, 1, 2):
        for i in (-1, 0, 1, 2):
            qx, qy = np.clip(ix + i, 0, lw - 1), np.clip(iy + j, 0, lh - 1)
            plane = np.abs(((bp[qy, qx] - p) * n).sum(-1))
            closer = bm[qy, qx] & (plane < nearest)
            nearest = np.where(closer, plane, nearest)
            fallback = np.where(closer[..., None], b[qy, qx], fallback)
    out = np.where(weight[..., None] > 0, out, fallback)
    return np.flipud(out.astype(F32))


def combine(
    bands: dict[str, np.ndarray],
    c: CombineConstants,
    sources: dict[str, dict[str, np.ndarray]] | None = None,
    position: np.ndarray | None = None,
    normal: np.ndarray | None = None,
    mask: np.ndarray | None = None,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Upsample and combine the band maps (low, mid, high), as ``combine.frag``.

    bands : (h_b, w_b, 4) per band, each at 1/k_b size (``c.scales``). sources : per band below
    full size, the level it was computed on (:func:`downsample`'s dict). position, normal,
    mask : the full-size G-buffer (needed when any band is below full size).

    Returns the combined (H, W, 4) map and the bands at full size; 1 on background.
    """
    full = {}
    for i, b in enumerate(("low", "mid", "high")):
        k = float(c.scales[i])
        if k == 1:
            full[b] = np.asarray(bands[b], F32)
        else:
            s = sources[b]
            full[b] = upsample(bands[b], s["position"], s["mask"], k, position, normal, c)
    stack = [full[b] for b in ("low", "mid", "high")]
    wts = c.weights[:3]
    if c.mode == Combine.PRODUCT:
        out = np.ones_like(stack[0])
        for wt, b in zip(wts, stack, strict=True):
            if wt > 0:
                out = out * b
    elif c.mode == Combine.MIN:
        out = np.ones_like(stack[0])
        for wt, b in zip(wts, stack, strict=True):
            if wt > 0:
                out = np.minimum(out, b)
    else:
        total = sum(F32(wt) * b for wt, b in zip(wts, stack, strict=True))
        out = (total / F32(wts.sum())).astype(F32) if wts.sum() > 0 else np.ones_like(stack[0])
    if mask is not None:
        cover = np.asarray(mask, bool)[..., None]
        out = np.where(cover, out, 1).astype(F32)
        full = {b: np.where(cover, v, 1).astype(F32) for b, v in full.items()}
    return out, full


# ----------------------------------------------------------------------------------------------
# composite.glsl (drawn by combine.frag)
# ----------------------------------------------------------------------------------------------
def composite(
    normal: np.ndarray,
    albedo: np.ndarray,
    mask: np.ndarray,
    obscurance_rgb: np.ndarray,
    c: CompositeConstants,
) -> np.ndarray:
    """(H, W, 3) linear RGB: albedo × (ambient × obscurance_rgb + direct × max(n·l, 0))."""
    ndl = np.maximum((np.asarray(normal, F32) * c.light_dir[:3]).sum(-1, keepdims=True), 0)
    light = c.ambient[:3] * np.asarray(obscurance_rgb, F32) + c.direct[:3] * ndl
    lit = np.asarray(albedo, F32) * light
    return np.where(np.asarray(mask)[:, :, None], lit, c.background[:3]).astype(F32)


# ----------------------------------------------------------------------------------------------
# voxelize.vert / voxelize.geom / voxelize.frag
# ----------------------------------------------------------------------------------------------
def _triangle_box_overlap(v: np.ndarray) -> np.ndarray:
    """(P,) bool: triangles (P, 3, 3), relative to their cell's centre, touch the cell
    [-1/2, 1/2]³ (closed). The separating-axis test of Akenine-Möller, "Fast 3D Triangle-Box
    Overlap Testing" (JGT 2001): the box's 3 axes, the triangle's normal, and the 9 cross
    products of its edges with the axes; ``voxelize.frag``'s ``sso_overlap`` is its twin."""
    h = F32(0.5)
    out = np.ones(len(v), bool)
    for axis in range(3):  # the box's faces
        out &= (v[:, :, axis].min(axis=1) <= h) & (v[:, :, axis].max(axis=1) >= -h)
    edges = (v[:, 1] - v[:, 0], v[:, 2] - v[:, 1], v[:, 0] - v[:, 2])
    normal = np.cross(edges[0], edges[1])
    r = h * np.abs(normal).sum(axis=1)
    out &= np.abs((normal * v[:, 0]).sum(axis=1)) <= r  # the triangle's plane
    unit = np.eye(3, dtype=F32)
    for e in edges:
        for axis in range(3):
            a = np.cross(e, unit[axis])
            p = (v * a[:, None, :]).sum(axis=2)
            r = h * np.abs(a).sum(axis=1)
            out &= (p.min(axis=1) <= r) & (p.max(axis=1) >= -r)
    return out


def scene_triangles(scene: Scene) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every triangle of ``scene`` in world units, (T, 3, 3) float32, with each one's least and
    largest linear albedo per channel, (T, 3) each: base colour × vertex colours (a textured
    part's texture can bring any value in [0, base colour])."""
    tris, lows, highs = [], [], []
    for part in scene.parts:
        t = np.asarray(part.positions, F32)[part.faces]
        base = np.asarray(part.base_color, F32)
        if part.colors is not None:
            c = np.asarray(part.colors, F32)[part.faces] * base
            lo, hi = c.min(axis=1), c.max(axis=1)
        else:
            lo = hi = np.broadcast_to(base, (len(t), 3))
        if part.texture is not None and part.uvs is not None:
            lo = np.zeros_like(lo)
        tris.append(t)
        lows.append(lo)
        highs.append(hi)
    return np.concatenate(tris), np.concatenate(lows), np.concatenate(highs)


def voxelize(
    triangles: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    v: VoxelConstants,
    chunk: int = 1 << 20,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The voxel grid of ``triangles`` (T, 3, 3) world units, as ``voxelize.*`` makes it.

    A cell is occupied when a triangle touches it (closed cell, :func:`_triangle_box_overlap`):
    the exact conservative voxelisation, which the GPU reaches by rasterising each triangle,
    widened by half a cell, on its dominant axis's plane, then testing the cells of each column
    that the triangle's plane crosses. Returns ``occupied`` (nx, ny, nz) bool and, per cell, the
    least and largest albedo (nx, ny, nz, 3) of the triangles touching it: the GPU keeps the
    colour of whichever wrote last, a value between the two.
    """
    dims = np.asarray(v.shape)
    g = (np.asarray(triangles, np.float64) - v.origin[:3]) / v.cell_size
    g = g.astype(F32)
    area = np.cross(g[:, 1] - g[:, 0], g[:, 2] - g[:, 0])
    keep = (area != 0).any(axis=1)  # degenerate triangles make no fragment on the GPU
    g, low, high = g[keep], np.asarray(low, F32)[keep], np.asarray(high, F32)[keep]
    first = np.clip(np.floor(g.min(axis=1)).astype(np.int64), 0, dims - 1)
    last = np.clip(np.floor(g.max(axis=1)).astype(np.int64), 0, dims - 1)
    span = last - first + 1
    counts = span.prod(axis=1)
    occupied = np.zeros(tuple(dims), bool)
    lo_col = np.full((*dims, 3), np.inf, F32)
    hi_col = np.full((*dims, 3), -np.inf, F32)
    starts = np.concatenate([[0], np.cumsum(counts)])
    t0 = 0
    while t0 < len(g):  # candidate (triangle, cell) pairs, about `chunk` at a time
        t1 = int(np.searchsorted(starts, starts[t0] + chunk, side="right"))
        t1 = max(t1 - 1, t0 + 1)
        tri = np.repeat(np.arange(t0, t1), counts[t0:t1])
        local = np.arange(len(tri)) - np.repeat(starts[t0:t1] - starts[t0], counts[t0:t1])
        s = span[tri]
        cell = first[tri] + np.stack(
            [local % s[:, 0], (local // s[:, 0]) % s[:, 1], local // (s[:, 0] * s[:, 1])], axis=1
        )
        rel = g[tri] - (cell.astype(F32) + F32(0.5))[:, None, :]
        hit = _triangle_box_overlap(rel)
        c, tri = cell[hit], tri[hit]
        idx = (c[:, 0], c[:, 1], c[:, 2])
        occupied[idx] = True
        for ch in range(3):
            np.minimum.at(lo_col[..., ch], idx, low[tri, ch])
            np.maximum.at(hi_col[..., ch], idx, high[tri, ch])
        t0 = t1
    return occupied, lo_col, hi_col


# ----------------------------------------------------------------------------------------------
# voxel_obscurance.frag
# ----------------------------------------------------------------------------------------------
def _basis(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing unit ``n`` (..., 3) to an orthonormal basis: Duff, Burgess,
    Christensen, Hery, Kensler, Liani, Villemin, "Building an Orthonormal Basis, Revisited"
    (JCGT 6(1), 2017), branch-free; ``sso_basis`` in the shader."""
    sign = np.where(n[:, 2] >= 0, F32(1.0), F32(-1.0))
    a = F32(-1.0) / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    t = np.stack([1 + sign * n[:, 0] * n[:, 0] * a, sign * b, -sign * n[:, 0]], axis=1)
    s = np.stack([b, sign + n[:, 1] * n[:, 1] * a, -n[:, 1]], axis=1)
    return t.astype(F32), s.astype(F32)


def _march(g0, d, grid, dims, t_max, steps):
    """First occupied cell along rays from ``g0`` (R, 3) in the directions ``d`` (R, 3), grid
    units, up to ``t_max``: (hit (R,) bool, t (R,), cell (R, 3)). A 3-D DDA (Amanatides & Woo,
    "A Fast Voxel Traversal Algorithm for Ray Tracing", Eurographics 1987) from where the ray
    enters the grid; ``sso_march`` in the shader."""
    d = np.where(np.abs(d) < F32(1e-12), F32(1e-12), d).astype(F32)
    inv = (F32(1.0) / d).astype(F32)
    fd = dims.astype(F32)
    ta, tb = -g0 * inv, (fd - g0) * inv
    t0 = np.maximum(np.minimum(ta, tb).max(axis=1), F32(0.0))
    t1 = np.minimum(np.maximum(ta, tb).min(axis=1), F32(t_max))
    pos = g0 + d * t0[:, None]
    cell = np.clip(np.floor(pos).astype(np.int64), 0, dims - 1)
    positive = d > 0
    t_next = ((cell + positive).astype(F32) - g0) * inv
    t_delta = np.abs(inv)
    step = np.where(positive, 1, -1)
    t = t0.copy()
    live = t0 < t1
    hit = np.zeros(len(g0), bool)
    for _ in range(steps):
        occ = grid[cell[:, 0], cell[:, 1], cell[:, 2]]
        hit |= live & occ
        live &= ~occ
        ax = np.where(
            (t_next[:, 0] <= t_next[:, 1]) & (t_next[:, 0] <= t_next[:, 2]),
            0,
            np.where(t_next[:, 1] <= t_next[:, 2], 1, 2),
        )
        r = np.arange(len(g0))
        t = np.where(live, t_next[r, ax], t)
        cell[r, ax] += np.where(live, step[r, ax], 0)
        t_next[r, ax] += np.where(live, t_delta[r, ax], 0)
        inside = ((cell >= 0) & (cell < dims)).all(axis=1)
        live &= inside & (t < t1)
        cell = np.clip(cell, 0, dims - 1)
    return hit, t, cell


def voxel_obscurance(
    position: np.ndarray,
    normal: np.ndarray,
    mask: np.ndarray,
    voxels: np.ndarray,
    c: BandConstants,
    v: VoxelConstants,
) -> np.ndarray:
    """The low band traced through the voxel grid, as ``voxel_obscurance.frag`` computes it.

    ``position``, ``normal`` (H, W, 3) camera space, ``mask`` (H, W), top row first (the low
    band's G-buffer level); ``voxels`` (nx, ny, nz, 4) float32 as the grid's texture holds it:
    rgb = √albedo, a = 1 where occupied. Per pixel, ``c.samples`` cosine-weighted directions
    (the band's disk kernel turned by the sample pattern and lifted to the hemisphere: Malley's
    method), each marched from ``v.start`` cells out along the normal up to d_max: the first
    occupied cell gives ρ(d / d_max) × its colour, d from P to where the ray enters it plus half
    a cell (where a surface lies in its cell is unknown: the middle on average), none gives 1
    (open), a
    direction outside the limit angle gives 1. Returns (H, W, 4): rgb with colour bleeding,
    a scalar, 1 = open.
    """
    pos = np.flipud(np.asarray(position, F32))
    nrm = np.flipud(np.asarray(normal, F32))
    cover = np.flipud(np.asarray(mask, bool))
    out = np.ones((*cover.shape, 4), F32)
    py, px = np.nonzero(cover)
    m = np.asarray(v.to_world, F32)
    pw = pos[py, px] @ m[:, :3].T + m[:, 3]
    nw = nrm[py, px] @ m[:, :3].T
    nw = nw / np.linalg.norm(nw, axis=1, keepdims=True)
    gp = (pw - v.origin[:3]) / F32(v.cell_size)
    g0 = gp + nw * F32(v.start)
    tan, bit = _basis(nw)
    pat = pattern(px, py, c)
    dims = np.asarray(v.shape)
    grid = voxels[..., 3] > 0.5
    t_max = F32(c.d_max / v.cell_size)
    total = np.zeros((len(px), 4), F32)
    for i, row in enumerate(c.kernel.astype(F32)):
        k = np.broadcast_to(row[:2], (len(px), 2))
        if c.pattern != Pattern.TILE:  # the radius jittered within its ring i, as obscurance
            u = row[3] + pat[:, 2]
            t = (F32(i) + (u - np.floor(u))) / F32(c.samples)
            k = k * np.sqrt(t / row[2])[:, None]
        ox = pat[:, 0] * k[:, 0] - pat[:, 1] * k[:, 1]
        oy = pat[:, 1] * k[:, 0] + pat[:, 0] * k[:, 1]
        cz = np.sqrt(np.maximum(F32(0.0), 1 - ox * ox - oy * oy))
        d = tan * ox[:, None] + bit * oy[:, None] + nw * cz[:, None]
        hit, t, cell = _march(g0, d.astype(F32), grid, dims, t_max, v.steps)
        hit &= cz >= F32(c.cos_limit)
        entry = g0 + d * t[:, None] - gp
        dist = np.sqrt((entry * entry).sum(axis=1, dtype=F32)) + F32(0.5)
        rho = transfer(np.where(hit, np.minimum(dist / t_max, 1), 0).astype(F32), c.transfer)
        sq = voxels[cell[:, 0], cell[:, 1], cell[:, 2], :3]
        col = occluder_colour(sq * sq, c.albedo_scale[:3], c.bleeding)
        total += np.where(hit[:, None], np.c_[rho[:, None] * col, rho], 1).astype(F32)
    out[py, px] = total / F32(c.samples)
    return np.flipud(out)
