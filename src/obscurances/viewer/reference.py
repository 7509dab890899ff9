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
        from ..compare import load_maps

        p = Path(path)
        arrays = load_maps(p, "reference")  # compare's reader: headers checked, one line each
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
        self.view, self.projection = _matrix(arrays.get("view")), _matrix(arrays.get("projection"))

    @property
    def size(self) -> tuple[int, int]:
        return self.obscurance.shape[1], self.obscurance.shape[0]

    def camera(self, scene: Scene) -> Camera | None:
        """The camera the reference was traced from (None when it has no matrices); matrices
        with NaN or infinite entries are the file's fault, not the --eye's (issue 23)."""
        if self.view is None or self.projection is None:
            return None
        if not (np.isfinite(self.view).all() and np.isfinite(self.projection).all()):
            raise ObscuranceError(
                f"reference file '{self.path}' has a camera (view, projection) with NaN or "
                "infinite entries",
                "re-render the reference, or give the camera with --eye and --target",
            )
        eye = -self.view[:3, :3].T @ self.view[:3, 3]
        dist = float(np.dot(scene.bounds.mean(axis=0) - eye, -self.view[2, :3]))
        return camera_from_matrices(self.view, self.projection, dist if dist > 0 else 1.0)


def _matrix(value: Any) -> np.ndarray | None:
    """A (4, 4) numeric camera matrix of the reference, or None."""
    if value is None or np.shape(value) != (4, 4) or not np.issubdtype(value.dtype, np.number):
        return None
    return np.asarray(value, np.float64)


def reference_stats(
    renderer: Any, ref: ReferenceMaps, size: tuple[int, int], camera: Camera | None = None
) -> str:
    """Mean |error|, RMSE and bias of the last frame's obscurance against ``ref``, over the
    pixels covered in both; or why there are no numbers: among them a ``camera`` (the frame's)
    that has left the view the reference was traced from (issue 23: after an orbit the error
    view went on comparing two different views without a word)."""
    from ..passes import read_texture

    if camera is not None and ref.view is not None and not _same_view(camera.view(), ref.view):
        return (
            "the camera has left the reference's view: the error compares two different "
            "views, no numbers (restart with --reference and no --eye to compare again)"
        )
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


def _same_view(view: np.ndarray, reference: np.ndarray) -> bool:
    """Two world-to-camera matrices alike to 1e-4 of the larger entry (rotation and the
    translation, which has the scene's units)."""
    scale = max(1.0, float(np.abs(reference).max()))
    return bool(np.allclose(view, reference, rtol=0.0, atol=1e-4 * scale))
