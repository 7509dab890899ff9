"""``hbao.frag``: one band by horizon-based AO (Bavoil, Sainz, Dimitrov 2008)."""

from __future__ import annotations

import numpy as np

from ..settings import BandConstants
from ..settings.peers import peer_constants
from ._common import F32, _atan2, band_pixels, screen_radius
from .falloff import falloff
from .pattern import pattern


def hbao(
    position: np.ndarray, normal: np.ndarray, albedo: np.ndarray, mask: np.ndarray, c: BandConstants
) -> np.ndarray:
    """One band by HBAO, as ``hbao.frag`` computes it.

    Parameters and result as :func:`obscurance`; every channel of the result is 1 − AO.
    """
    pos, _alb, cover, px, py, p, n = band_pixels(position, normal, albedo, mask)
    h, w = cover.shape
    pc = peer_constants(c)
    out = np.ones((h, w, 4), F32)
    radius = screen_radius(p, c)
    pat = pattern(px, py, c)
    pi, d_max = F32(3.14159265), F32(c.d_max)
    turn = (_atan2(pat[:, 1], pat[:, 0]) * F32(0.5 / 3.14159265) + F32(0.5)).astype(F32)

    ao = np.zeros(len(px), F32)
    for k in range(c.slices):
        phi = (pi * (F32(k) + turn) / F32(c.slices)).astype(F32)
        for side in (-1, 1):
            dx = (F32(side) * np.cos(phi)).astype(F32)
            dy = (F32(side) * np.sin(phi)).astype(F32)
            slope = -(n[:, 0] * dx + n[:, 1] * dy)
            tangent = (_atan2(slope, np.maximum(n[:, 2], F32(1e-4))) + F32(pc.angle_bias)).astype(
                F32
            )
            horizon, sin_horizon = tangent, np.sin(tangent).astype(F32)
            alive = np.ones(len(px), bool)
            for j in range(c.steps):
                t = (F32(1.0) + (radius - F32(1.0)) * (F32(j) + pat[:, 2]) / F32(c.steps)).astype(
                    F32
                )
                qx = np.floor(px.astype(F32) + F32(0.5) + dx * t).astype(np.int64)
                qy = np.floor(py.astype(F32) + F32(0.5) + dy * t).astype(np.int64)
                alive &= (qx >= 0) & (qy >= 0) & (qx < w) & (qy < h)
                qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
                v = (pos[qy, qx] - p).astype(F32)
                r = np.sqrt((v * v).sum(axis=1, dtype=F32))
                flat = np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1]).astype(F32)
                elevation = _atan2(v[:, 2], flat)
                ok = alive & cover[qy, qx] & (r < d_max) & (elevation > horizon)
                sin_elevation = np.sin(elevation).astype(F32)
                wgt = falloff(r, F32(1.0) - r * r / (d_max * d_max), c)
                ao += np.where(ok, wgt * (sin_elevation - sin_horizon), F32(0.0)).astype(F32)
                horizon = np.where(ok, elevation, horizon)
                sin_horizon = np.where(ok, sin_elevation, sin_horizon)
    out[py, px] = np.clip(F32(1.0) - ao / F32(2 * c.slices), 0, 1)[:, None]
    return np.flipud(out)
