"""``obscurance.frag``: one band by the paper's image-space samples (estimators paper and
hemisphere)."""

from __future__ import annotations

import numpy as np

from ..settings import (
    BandConstants,
    Estimator,
    Pattern,
)
from ._common import F32, band_pixels, screen_radius
from .occluder import occluder_colour
from .pattern import pattern
from .transfer import transfer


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
    pos, alb, cover, px, py, p, n = band_pixels(position, normal, albedo, mask)
    h, w = cover.shape
    out = np.ones((h, w, 4), F32)
    radius = screen_radius(p, c)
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
