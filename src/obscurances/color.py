"""sRGB transfer functions (IEC 61966-2-1), on NumPy arrays.

Everything the renderer computes is linear; PNGs are written sRGB-encoded, and 8-bit colours
read from model files (vertex colours, textures) are decoded with :func:`srgb_to_linear`.
"""

from __future__ import annotations

import numpy as np


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """Decode sRGB values in [0, 1] (any shape, float) to linear float32."""
    c = np.asarray(c, dtype=np.float32)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4).astype(np.float32)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    """Encode linear values (clipped to [0, 1]) to sRGB float32 in [0, 1]."""
    c = np.clip(np.asarray(c, dtype=np.float32), 0.0, 1.0)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1.0 / 2.4) - 0.055).astype(np.float32)


def to_srgb8(c: np.ndarray) -> np.ndarray:
    """Linear float image to sRGB-encoded uint8, ready for PNG."""
    return np.round(linear_to_srgb(c) * 255.0).astype(np.uint8)
