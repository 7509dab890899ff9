"""``pattern.glsl``: the per-pixel sample patterns."""

from __future__ import annotations

import numpy as np

from ..settings import (
    BandConstants,
    Pattern,
    ign_fixed_point,
    pcg2d,
)
from ._common import F32


def ign(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Interleaved gradient noise of uint32 pixel coordinates as a uint32 fraction of 2³², in
    0.32 fixed point exactly as ``sso_ign``."""
    ax, ay, whole, fraction = (np.uint32(v) for v in ign_fixed_point())
    f = ax * np.asarray(x, np.uint32) + ay * np.asarray(y, np.uint32)
    high = ((f.astype(np.uint64) * np.uint64(fraction)) >> np.uint64(32)).astype(np.uint32)
    return whole * f + high


def _unit(bits: np.ndarray) -> np.ndarray:
    return (bits >> np.uint32(8)).astype(F32) * F32(1.0 / 16777216.0)


def pattern(px: np.ndarray, py: np.ndarray, c: BandConstants) -> np.ndarray:
    """(..., 3) float32 (cos, sin, radius offset) of ``sso_pattern`` at GL pixel coordinates.

    ``px``, ``py``: integer arrays of the same shape, x right and y up from the bottom-left
    pixel (``gl_FragCoord``). The integer hashes are bit-exact twins of the shader's; cos and sin
    are the only float functions that may differ (by an ulp or so).
    """
    px, py = np.asarray(px), np.asarray(py)
    out = np.zeros((*px.shape, 3), F32)
    if c.pattern == Pattern.TILE:
        tile = c.tile
        out[..., :2] = c.rotation[(px % tile) + tile * (py % tile), :2]
        return out
    vx = px.astype(np.uint32) + np.uint32(c.pattern_key[0])
    vy = py.astype(np.uint32) + np.uint32(c.pattern_key[1])
    if c.pattern == Pattern.HASH:
        rx, ry = pcg2d(vx, vy)
        hx, hy = ry, rx ^ ry  # the better-mixed word for the angle (see pattern.glsl)
    else:
        hx, hy = ign(vx, vy), ign(vy, vx)
    angle = F32(6.2831855) * _unit(hx)
    out[..., 0], out[..., 1], out[..., 2] = np.cos(angle), np.sin(angle), _unit(hy)
    return out
