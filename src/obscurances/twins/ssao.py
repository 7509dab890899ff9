"""``ssao.frag``: one band by Crytek SSAO's points in a sphere (Mittring 2007)."""

from __future__ import annotations

import numpy as np

from ..settings import BandConstants
from ..settings.peers import peer_constants
from ._common import F32, band_pixels
from .pattern import pattern


def ssao(
    position: np.ndarray, normal: np.ndarray, albedo: np.ndarray, mask: np.ndarray, c: BandConstants
) -> np.ndarray:
    """One band by Crytek SSAO, as ``ssao.frag`` computes it.

    Parameters and result as :func:`obscurance`: (H, W, 3) float32 camera-space positions,
    unit normals and linear albedo, top row first; (H, W) bool coverage; the band's constants.
    Returns (H, W, 4) float32, every channel the accessibility, 1 = open.
    """
    pos, _alb, cover, px, py, p, _n = band_pixels(position, normal, albedo, mask)
    h, w = cover.shape
    pc = peer_constants(c)
    out = np.ones((h, w, 4), F32)
    middle = (F32(w) * F32(0.5), F32(h) * F32(0.5))
    focal = F32(c.focal_px)
    reach = np.minimum(
        F32(c.radius_scale) * F32(c.d_max), F32(c.max_radius_px) * (-p[:, 2]) / focal
    ).astype(F32)
    rot = pattern(px, py, c)[:, :2]

    occluded = np.zeros(len(px), F32)
    for k in pc.sphere.astype(F32):
        kx = rot[:, 0] * k[0] - rot[:, 1] * k[1]
        ky = rot[:, 1] * k[0] + rot[:, 0] * k[1]
        s = p + reach[:, None] * np.stack([kx, ky, np.full_like(kx, k[2])], axis=1)
        s = s.astype(F32)
        depth = np.maximum(-s[:, 2], F32(1e-6))
        qx = np.floor(middle[0] + focal * s[:, 0] / depth).astype(np.int64)
        qy = np.floor(middle[1] + focal * s[:, 1] / depth).astype(np.int64)
        ok = (qx >= 0) & (qy >= 0) & (qx < w) & (qy < h) & (-s[:, 2] > F32(1e-6))
        qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
        b = pos[qy, qx]
        dz = (b[:, 2] - s[:, 2]).astype(F32)
        ok &= cover[qy, qx] & (dz > F32(c.bias)) & (dz < reach)
        occluded += ok.astype(F32)
    a = F32(1.0) - occluded / F32(c.samples)
    out[py, px] = np.minimum(F32(1.0), F32(pc.ssao_scale) * a)[:, None]
    return np.flipud(out)
