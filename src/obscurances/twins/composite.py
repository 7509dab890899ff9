"""``composite.glsl`` (drawn by ``combine.frag``): the final image."""

from __future__ import annotations

import numpy as np

from ..settings import (
    CompositeConstants,
)
from ._common import F32


def composite(
    normal: np.ndarray,
    albedo: np.ndarray,
    mask: np.ndarray,
    obscurance_rgb: np.ndarray,
    c: CompositeConstants,
) -> np.ndarray:
    """(H, W, 3) linear RGB: albedo × (ambient × obscurance_rgb + direct × max(n·l, 0))."""
    ndl = np.maximum((np.asarray(normal, F32) * c.light_dir[:3]).sum(-1, keepdims=True), 0)
    light = c.ambient[:3] * np.asarray(obscurance_rgb, F32) + c.direct[:3] * ndl
    lit = np.asarray(albedo, F32) * light
    return np.where(np.asarray(mask)[:, :, None], lit, c.background[:3]).astype(F32)
