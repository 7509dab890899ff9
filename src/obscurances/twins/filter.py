"""``filter.frag``: the band's depth- and normal-aware filter."""

from __future__ import annotations

import numpy as np

from ..settings import (
    FilterConstants,
)
from ._common import F32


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
