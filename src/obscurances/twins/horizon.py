"""``horizon.frag``: one band by slices of the depth buffer with sector bitmasks."""

from __future__ import annotations

import numpy as np

from ..settings import (
    BandConstants,
)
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
from .occluder import occluder_colour
from .pattern import pattern
from .transfer import transfer

SECTORS = 32  # horizon.frag's SSO_SECTORS
_GOLDEN = F32(0.618034)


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


# Over 80 lines on purpose: a twin follows its shader's main() step by step, in one piece,
# so that the two read side by side (twins/__init__.py).
def horizon(
    position: np.ndarray, normal: np.ndarray, albedo: np.ndarray, mask: np.ndarray, c: BandConstants
) -> np.ndarray:
    """One band of obscurances by the horizon estimator, as ``horizon.frag`` computes it.

    Parameters and result as :func:`obscurance`: (H, W, 3) float32 camera-space positions,
    unit normals and linear albedo, top row first; (H, W) bool coverage; the band's constants.
    Returns (H, W, 4) float32, rgb = obscurance with colour bleeding, a = scalar, 1 = open.
    """
    pos, alb, cover, px, py, p, n = band_pixels(position, normal, albedo, mask)
    h, w = cover.shape
    out = np.ones((h, w, 4), F32)
    view = _normalize(-p)
    radius = screen_radius(p, c)
    pat = pattern(px, py, c)
    turn = pattern_turn(pat)
    pi, d_max = F32(3.14159265), F32(c.d_max)

    closed = np.zeros((len(px), 4), F32)
    total = np.zeros(len(px), F32)
    for k in range(c.slices):
        dx, dy, side_axis, np_, np_len = slice_frame(view, n, turn, k, c.slices)
        nx, ny = _dot(np_, view), _dot(np_, side_axis)
        gamma = _atan2(ny, nx)
        inv_len = (F32(1.0) / np.maximum(np_len, F32(1e-6))).astype(F32)
        sin_gamma, cos_gamma = (ny * inv_len).astype(F32), (nx * inv_len).astype(F32)
        lo, hi = gamma - F32(0.5) * pi, gamma + F32(0.5) * pi
        g_lo = F32(0.25) * (F32(2.0) * lo * sin_gamma + cos_gamma)
        g_0 = F32(-0.25) * cos_gamma
        whole = cos_gamma + gamma * sin_gamma
        inv_whole = (F32(1.0) / np.maximum(whole, F32(1e-6))).astype(F32)
        sl = (gamma, sin_gamma, cos_gamma, g_lo, g_0, inv_whole, lo, hi)
        open_lo, open_hi = np.zeros_like(gamma), np.ones_like(gamma)
        if c.cos_limit > 1e-6:  # the limit cone: |theta - gamma| <= alpha in the slice
            alpha = np.arccos(np.clip(F32(c.cos_limit) * inv_len, -1, 1)).astype(F32)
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
