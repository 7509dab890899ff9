"""``combine.frag``: the bands upsampled and combined."""

from __future__ import annotations

import numpy as np

from ..settings import (
    Combine,
    CombineConstants,
)
from ._common import F32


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
