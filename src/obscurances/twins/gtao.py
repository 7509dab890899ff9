"""``gtao.frag``: one band by GTAO's analytic cosine-weighted horizon integral (Jimenez, Wu,
Pesce, Jarabo 2016)."""

from __future__ import annotations

import numpy as np

from ..settings import BandConstants
from ..settings.peers import peer_constants
from ._common import (
    F32,
    _atan2,
    _dot,
    _normalize,
    band_pixels,
    pattern_turn,
    screen_radius,
    slice_frame,
)
from .falloff import falloff
from .pattern import pattern


def _fast_acos(x: np.ndarray) -> np.ndarray:
    """``sso_fast_acos``: XeGTAO's polynomial arc cosine."""
    a = np.abs(x).astype(F32)
    r = ((F32(-0.156583) * a + F32(0.5) * F32(3.14159265)) * np.sqrt(F32(1.0) - a)).astype(F32)
    return np.where(x >= 0, r, F32(3.14159265) - r).astype(F32)


def gtao(
    position: np.ndarray, normal: np.ndarray, albedo: np.ndarray, mask: np.ndarray, c: BandConstants
) -> np.ndarray:
    """One band by GTAO, as ``gtao.frag`` computes it.

    Parameters and result as :func:`obscurance`; every channel of the result is the visibility.
    """
    pos, _alb, cover, px, py, p, n = band_pixels(position, normal, albedo, mask)
    h, w = cover.shape
    pc = peer_constants(c)
    out = np.ones((h, w, 4), F32)
    view = _normalize(-p)
    radius = screen_radius(p, c)
    pat = pattern(px, py, c)
    pi = F32(3.14159265)
    turn = pattern_turn(pat)

    visibility = np.zeros(len(px), F32)
    for k in range(c.slices):
        dx, dy, side_axis, np_, np_len = slice_frame(view, n, turn, k, c.slices)
        gamma = _atan2(_dot(np_, side_axis), _dot(np_, view))
        horizons = []
        for sgn in (F32(-1.0), F32(1.0)):
            low = np.cos(gamma + sgn * F32(0.5) * pi).astype(F32)
            hc = low.copy()
            alive = np.ones(len(px), bool)
            for j in range(c.steps):
                x = (F32(j) + pat[:, 2]) / F32(c.steps)
                t = (F32(1.0) + (radius - F32(1.0)) * x * x).astype(F32)
                qx = np.floor(px.astype(F32) + F32(0.5) + sgn * dx * t).astype(np.int64)
                qy = np.floor(py.astype(F32) + F32(0.5) + sgn * dy * t).astype(np.int64)
                alive &= (qx >= 0) & (qy >= 0) & (qx < w) & (qy < h)
                qx, qy = np.clip(qx, 0, w - 1), np.clip(qy, 0, h - 1)
                v = (pos[qy, qx] - p).astype(F32)
                d = np.sqrt(_dot(v, v))
                own = np.clip(d * F32(pc.falloff_mul) + F32(pc.falloff_add), 0, 1).astype(F32)
                wgt = falloff(d, own, c)
                cs = (_dot(v, view) / np.maximum(d, F32(1e-30))).astype(F32)
                cs = (low + (cs - low) * wgt).astype(F32)  # GLSL mix(low, cs, wgt)
                sink = (hc + (cs - hc) * F32(pc.thickness_blend)).astype(F32)
                nxt = np.where(cs > hc, cs, sink)
                hc = np.where(alive & cover[qy, qx], nxt, hc).astype(F32)
            a = (sgn * _fast_acos(np.clip(hc, -1, 1).astype(F32))).astype(F32)
            horizons.append((gamma + np.clip(a - gamma, -0.5 * pi, 0.5 * pi)).astype(F32))
        arc = np.zeros(len(px), F32)
        for hh in horizons:
            arc += F32(0.25) * (
                np.cos(gamma) + F32(2.0) * hh * np.sin(gamma) - np.cos(F32(2.0) * hh - gamma)
            )
        visibility += (np_len * arc).astype(F32)
    out[py, px] = np.clip(visibility / F32(c.slices), 0, 1)[:, None]
    return np.flipud(out)
