"""Shared by the twins: float32 and a few vector helpers in it."""

from __future__ import annotations

import numpy as np

F32 = np.float32


def _atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.arctan2(y, x).astype(F32)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(axis=-1, dtype=F32)


def _normalize(v: np.ndarray) -> np.ndarray:
    return (v / np.sqrt(_dot(v, v))[:, None]).astype(F32)


def band_pixels(position, normal, albedo, mask):
    """What a band pass starts from, in GL orientation (row index = gl_FragCoord.y): the
    G-buffer flipped, the covered pixels' coordinates and their positions and normals.
    Returns (pos, alb, cover, px, py, p, n)."""
    pos = np.flipud(np.asarray(position, F32))
    nrm = np.flipud(np.asarray(normal, F32))
    alb = np.flipud(np.asarray(albedo, F32))
    cover = np.flipud(np.asarray(mask, bool))
    py, px = np.nonzero(cover)
    return pos, alb, cover, px, py, pos[py, px], nrm[py, px]


def screen_radius(p: np.ndarray, c) -> np.ndarray:
    """d_max projected at each point's depth, clamped: the band's screen reach in pixels
    (``radius`` in obscurance.frag and horizon.frag)."""
    return np.clip(
        F32(c.radius_scale) * F32(c.d_max) * F32(c.focal_px) / (-p[:, 2]),
        F32(c.min_radius_px),
        F32(c.max_radius_px),
    ).astype(F32)
