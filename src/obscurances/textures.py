"""The one texture sampler: GL's bilinear lookup of an sRGB texture, in NumPy (the tracers' hit
colours and the G-buffer twin, :func:`obscurances.twins.gbuffer`)."""

from __future__ import annotations

import numpy as np

from .color import srgb_to_linear

_SRGB_LUT = srgb_to_linear(np.arange(256, dtype=np.float32) / 255.0)


def sample_texture(texture: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Linear RGB of an sRGB (H, W, 4) uint8 texture at GL uvs: the one texture sampler (the
    tracer's hit colours and the G-buffer twin, ``twins.gbuffer``).

    GL's conventions: row 0 at the top is v = 1, repeat wrap, texel centres at +0.5, decode
    before filtering; only the four taps are decoded (a lookup table), so it costs nothing per
    call for large textures.
    """
    th, tw = texture.shape[:2]
    uv = np.nan_to_num(np.asarray(uv, np.float64), nan=0.0, posinf=0.0, neginf=0.0)
    x = uv[:, 0] * tw - 0.5
    y = uv[:, 1] * th - 0.5
    x0 = np.floor(x)
    y0 = np.floor(y)
    fx = (x - x0).astype(np.float32)[:, None]
    fy = (y - y0).astype(np.float32)[:, None]
    x0 = x0.astype(np.int64)
    y0 = y0.astype(np.int64)

    def at(yy: np.ndarray, xx: np.ndarray) -> np.ndarray:
        return _SRGB_LUT[texture[th - 1 - yy % th, xx % tw, :3]]  # flip: v = 0 is the last row

    return (at(y0, x0) * (1 - fx) + at(y0, x0 + 1) * fx) * (1 - fy) + (
        at(y0 + 1, x0) * (1 - fx) + at(y0 + 1, x0 + 1) * fx
    ) * fy
