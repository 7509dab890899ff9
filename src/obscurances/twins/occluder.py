"""``occluder.glsl``: the colour an occluder passes on."""

from __future__ import annotations

import numpy as np

from ._common import F32


def occluder_colour(albedo: np.ndarray, albedo_scale: np.ndarray, bleeding: float) -> np.ndarray:
    """(..., 3) float32 colour an occluder of linear ``albedo`` (..., 3) passes on.

    ``albedo × albedo_scale`` (1 / the scene's mean albedo, or 1), divided by its largest channel
    where that exceeds 1 (an occluder never sends more than an open direction; the hue stays),
    then mixed toward white by 1 − ``bleeding`` — GLSL's mix(x, y, a) = x (1 − a) + y a. The
    ray-traced reference (:mod:`obscurances.trace`) uses this same function.
    """
    col = np.asarray(albedo, F32) * np.asarray(albedo_scale, F32)
    col = col / np.maximum(F32(1.0), col.max(axis=-1, keepdims=True))
    return (F32(1.0 - bleeding) + col * F32(bleeding)).astype(F32)
