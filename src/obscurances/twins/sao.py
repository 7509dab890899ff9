"""``sao.frag``: one band by the Alchemy AO estimator on SAO's spiral and point mip chain
(McGuire et al. 2011, 2012)."""

from __future__ import annotations

import numpy as np

from ..settings import BandConstants
from ..settings.peers import SAO_LOG_MAX_OFFSET, SAO_MAX_MIP, SAO_SPIRAL_TURNS, peer_constants
from ._common import F32, _atan2, band_pixels, screen_radius
from .falloff import falloff
from .pattern import pattern


def _find_msb(x: np.ndarray) -> np.ndarray:
    """GLSL ``findMSB`` of non-negative ints: the highest set bit, -1 for 0."""
    x = np.asarray(x, np.int64)
    return np.where(x > 0, np.floor(np.log2(np.maximum(x, 1))).astype(np.int64), -1)


def sao(
    position: np.ndarray, normal: np.ndarray, albedo: np.ndarray, mask: np.ndarray, c: BandConstants
) -> np.ndarray:
    """One band by Alchemy AO / SAO, as ``sao.frag`` computes it.

    Parameters and result as :func:`obscurance`; every channel of the result is A.
    """
    pos, _alb, cover, px, py, p, n = band_pixels(position, normal, albedo, mask)
    h, w = cover.shape
    pc = peer_constants(c)
    out = np.ones((h, w, 4), F32)
    radius = screen_radius(p, c)
    pat = pattern(px, py, c)
    spin = _atan2(pat[:, 1], pat[:, 0])
    d_max = F32(c.d_max)
    r2 = d_max * d_max

    total = np.zeros(len(px), F32)
    for i in range(c.samples):
        alpha = (F32(i) + F32(0.5)) / F32(c.samples)
        angle = (alpha * (F32(SAO_SPIRAL_TURNS) * F32(6.2831853)) + spin).astype(F32)
        offset = (alpha * radius).astype(F32)
        qx = np.floor(px.astype(F32) + F32(0.5) + offset * np.cos(angle)).astype(np.int64)
        qy = np.floor(py.astype(F32) + F32(0.5) + offset * np.sin(angle)).astype(np.int64)
        level = np.clip(_find_msb(offset.astype(np.int64)) - SAO_LOG_MAX_OFFSET, 0, SAO_MAX_MIP)
        mx, my = qx >> level, qy >> level  # arithmetic shifts, as GLSL's on ivec2
        for lv in range(SAO_MAX_MIP):
            deeper = lv < level
            mx, my = (
                np.where(deeper, 2 * mx + (my & 1), mx),
                np.where(deeper, 2 * my + (mx & 1), my),
            )
        inside = (qx >= 0) & (qy >= 0) & (mx < w) & (my < h)
        mx, my = np.clip(mx, 0, w - 1), np.clip(my, 0, h - 1)
        v = (pos[my, mx] - p).astype(F32)
        vv = (v * v).sum(axis=1, dtype=F32)
        vn = (v * n).sum(axis=1, dtype=F32)
        f = (np.maximum(r2 - vv, F32(0.0)) / r2).astype(F32)
        wgt = falloff(np.sqrt(vv), f * f * f, c)
        term = wgt * np.maximum(vn - F32(pc.sao_bias), F32(0.0)) / (vv + F32(pc.sao_epsilon))
        total += np.where(inside & cover[my, mx], term * d_max, F32(0.0)).astype(F32)
    a = F32(1.0) - total * F32(pc.sao_intensity) * F32(5.0 / c.samples)
    out[py, px] = np.maximum(F32(0.0), a)[:, None]
    return np.flipud(out)
