"""A reference frame to compare the live SSO with (``view --reference FILE.npz``)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..camera import Camera
from ..errors import ObscuranceError
from ..scene import Scene
from .controls import camera_from_matrices


class ReferenceMaps:
    """A reference ``maps.npz``: an ``obscurance`` (H, W) array, top row first, and optionally
    ``mask`` (H, W), ``view`` and ``projection`` (4, 4) of the camera it was traced from."""

    def __init__(self, path: str | os.PathLike):
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as data:
                arrays = {k: np.asarray(data[k]) for k in data.files}
        except FileNotFoundError:
            raise ObscuranceError(
                f"reference file '{p}' does not exist", "check the path"
            ) from None
        except (OSError, ValueError) as exc:
            raise ObscuranceError(
                f"reference file '{p}' is not a NumPy .npz file ({exc})",
                "pass a maps.npz written by 'obscurances render'",
            ) from None
        obs = arrays.get("obscurance")
        if obs is None or obs.ndim != 2 or not np.issubdtype(obs.dtype, np.number):
            raise ObscuranceError(
                f"reference file '{p}' has no 'obscurance' (H, W) array",
                "pass a maps.npz with the reference obscurance map",
            )
        self.path = p
        self.obscurance = np.asarray(obs, np.float32)
        mask = arrays.get("mask")
        self.mask = (
            np.asarray(mask, bool)
            if mask is not None and mask.shape == obs.shape
            else np.ones(obs.shape, bool)
        )
        self.view = arrays.get("view")
        self.projection = arrays.get("projection")
        if self.view is not None and self.view.shape != (4, 4):
            self.view = None
        if self.projection is not None and self.projection.shape != (4, 4):
            self.projection = None

    @property
    def size(self) -> tuple[int, int]:
        return self.obscurance.shape[1], self.obscurance.shape[0]

    def camera(self, scene: Scene) -> Camera | None:
        if self.view is None or self.projection is None:
            return None
        eye = -self.view[:3, :3].T @ self.view[:3, 3]
        dist = float(np.dot(scene.bounds.mean(axis=0) - eye, -self.view[2, :3]))
        return camera_from_matrices(self.view, self.projection, dist if dist > 0 else 1.0)


def reference_stats(renderer: Any, ref: ReferenceMaps, size: tuple[int, int]) -> str:
    """Mean |error|, RMSE and bias of the last frame's obscurance against ``ref``, over the
    pixels covered in both; or why there are no numbers."""
    from ..passes import read_texture

    if tuple(size) != ref.size:
        return (
            f"window {size[0]}x{size[1]} != reference {ref.size[0]}x{ref.size[1]}: no error numbers"
        )
    sso = read_texture(renderer.texture("combined"))[:, :, 3]
    cover = read_texture(renderer.texture("position"))[:, :, 3] > 0
    m = cover & ref.mask
    if not m.any():
        return "no surface pixels in common"
    e = sso[m] - ref.obscurance[m]
    return (
        f"mean |error| {np.abs(e).mean():.4f}, RMSE "
        f"{math.sqrt(float((e * e).mean())):.4f}, bias {e.mean():+.4f}"
    )
