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


def pattern_turn(pat: np.ndarray) -> np.ndarray:
    """The slices' rotation in turns, [0, 1), from a pixel's pattern vector (the slice shaders'
    ``atan(pat.y, pat.x) / (2 pi) + 0.5``)."""
    return (_atan2(pat[:, 1], pat[:, 0]) * F32(0.5 / 3.14159265) + F32(0.5)).astype(F32)


def slice_frame(view: np.ndarray, n: np.ndarray, turn: np.ndarray, k: int, slices: int):
    """Slice ``k`` of ``slices`` at each pixel (GTAO's slice form, shared by the horizon and the
    GTAO shaders): its screen direction (dx, dy), the slice plane's side axis, and the normal
    projected into the plane with its length. Returns (dx, dy, side_axis, np_, np_len)."""
    phi = (F32(3.14159265) * (F32(k) + turn) / F32(slices)).astype(F32)
    dx, dy = np.cos(phi).astype(F32), np.sin(phi).astype(F32)
    omega = np.stack([dx, dy, np.zeros_like(dx)], axis=1)
    side_axis = _normalize(omega - view * _dot(omega, view)[:, None])
    plane_normal = np.cross(side_axis, view).astype(F32)
    np_ = n - plane_normal * _dot(n, plane_normal)[:, None]
    return dx, dy, side_axis, np_, np.sqrt(_dot(np_, np_))
