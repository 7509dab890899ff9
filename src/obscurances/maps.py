"""What one frame reads back: :class:`Maps`, in the layout of ``maps.npz``."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np


@dataclass(eq=False)
class Maps:
    """One frame's maps, top row first, in the layout of ``maps.npz``.

    position : (H, W, 3) float32 camera-space position (x right, y up, −z forward), 0 on background.
    normal : (H, W, 3) float32 unit camera-space normal facing the camera, 0 on background.
    albedo : (H, W, 3) float32 linear diffuse colour, 0 on background.
    mask : (H, W) bool, True where a surface is.
    low, mid, high : (H, W) float32 scalar obscurance per band (after its filter, upsampled to
        full size), 1 = fully open.
    low_rgb, mid_rgb, high_rgb : (H, W, 3) float32 per-band obscurance with colour bleeding.
    obscurance : (H, W) float32 combined scalar obscurance, 1 = fully open.
    obscurance_rgb : (H, W, 3) float32 combined obscurance with colour bleeding.
    final : (H, W, 3) float32 linear RGB lit image.
    view, projection : (4, 4) float32 camera matrices (OpenGL conventions, column vectors).
    settings : JSON string of every setting used, reaches in world units.
    """

    position: np.ndarray
    normal: np.ndarray
    albedo: np.ndarray
    mask: np.ndarray
    low: np.ndarray
    mid: np.ndarray
    high: np.ndarray
    low_rgb: np.ndarray
    mid_rgb: np.ndarray
    high_rgb: np.ndarray
    obscurance: np.ndarray
    obscurance_rgb: np.ndarray
    final: np.ndarray
    view: np.ndarray
    projection: np.ndarray
    settings: str
    timings_ms: dict[str, float] = field(default_factory=dict)

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays of ``maps.npz`` (``settings`` as a 0-d unicode array)."""
        out = {}
        for f in fields(self):
            if f.name == "timings_ms":
                continue
            v = getattr(self, f.name)
            out[f.name] = (
                np.asarray(v) if f.name in ("settings", "mask") else np.asarray(v, np.float32)
            )
        return out
