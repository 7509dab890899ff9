"""A G-buffer from another renderer's depth buffer and projection matrix (PyVista, pyrender,
Open3D, Blender...): camera-space positions, flat normals and an albedo for
:func:`obscurances.compute_obscurances`.

Conventions
-----------
* ``depth`` is (H, W), **top row first** (as images are; a buffer read with ``glReadPixels``
  is bottom row first: flip it with ``depth[::-1]``).
* ``kind="window"``: window depth in [0, 1], what a GL depth buffer holds with the default
  ``glDepthRange(0, 1)``; background is depth ≥ 1 (the cleared value).
  ``kind="linear"``: linear view depth, the positive distance along the view axis, −z in camera
  space (Blender's ``Depth.Z`` pass, PyVista's ``get_image_depth()`` negated); background is
  a value that is not finite, ≤ 0, or ≥ ``background_depth`` (default: none; Blender writes
  1e10 where no surface is).
* ``projection`` is the (4, 4) OpenGL projection matrix (column vectors, clip = P · camera),
  perspective or orthographic, off-centre allowed. Pixel (row i, column j) is at normalized
  device coordinates x = (2j + 1)/W − 1, y = 1 − (2i + 1)/H: samples at pixel centres, as GL
  rasterises.

Positions: window depth is unprojected through P⁻¹ (NDC z = 2d − 1); linear depth is placed on
the pixel's ray (through P⁻¹ at NDC z = −1 and 1) where z = −depth, which needs no near/far.

Normals: flat, from screen-space differences of the positions. On each axis the forward or the
backward difference is taken, from the side whose two neighbours extrapolate the pixel's inverse
depth best (on a plane 1/z is affine in screen space), so a pixel at a silhouette or a crease
uses the surface it lies on and never bridges the gap to what is behind. This refines the
"choose the neighbour of the smaller depth difference" rule (J. Turánszki, *Improved normal
reconstruction from depth*, Wicked Engine blog, 2019), which mixes two faces at convex edges
seen at a slant. A pixel with no covered neighbour on an axis faces the camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .color import srgb_to_linear
from .errors import SettingsError

__all__ = ["DepthGBuffer", "flat_normals", "gbuffer_from_depth", "positions_from_depth"]

#: Linear albedo of every pixel when none is given (mid grey).
DEFAULT_ALBEDO = 0.5
KINDS = ("window", "linear")


@dataclass(eq=False)
class DepthGBuffer:
    """(H, W, 3) float32 camera-space ``position``, unit ``normal`` facing the camera, linear
    ``albedo``, and (H, W) bool ``mask``; 0 on background. Top row first."""

    position: np.ndarray
    normal: np.ndarray
    albedo: np.ndarray
    mask: np.ndarray


def _check(depth: np.ndarray, projection: np.ndarray, kind: str) -> tuple[np.ndarray, np.ndarray]:
    depth = np.asarray(depth)
    if depth.ndim == 3 and depth.shape[2] == 1:
        depth = depth[:, :, 0]
    if depth.ndim != 2 or min(depth.shape) < 1:
        raise SettingsError(
            f"depth has shape {depth.shape}, expected (H, W)", "pass a 2-D depth buffer"
        )
    projection = np.asarray(projection, np.float64)
    if projection.shape != (4, 4) or not np.isfinite(projection).all():
        raise SettingsError(
            "projection must be a finite (4, 4) OpenGL projection matrix",
            "pass the renderer's projection matrix (column vectors, clip = P @ camera)",
        )
    if abs(np.linalg.det(projection)) < 1e-300:
        raise SettingsError("projection is singular", "pass an invertible projection matrix")
    if kind not in KINDS:
        raise SettingsError(
            f"depth kind {kind!r} is not one of {', '.join(KINDS)}",
            "say 'window' for a [0, 1] depth buffer or 'linear' for view depth (-z)",
        )
    return depth.astype(np.float64), projection


def _unproject(inv: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    ndc = np.stack([x, y, z, np.ones_like(x)], axis=-1)
    p = ndc @ inv.T
    return p[..., :3] / p[..., 3:4]


def positions_from_depth(
    depth: np.ndarray,
    projection: np.ndarray,
    kind: str = "window",
    background_depth: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) float32 camera-space positions (0 on background) and the (H, W) bool mask of
    a depth buffer; conventions in the module docstring."""
    depth, projection = _check(depth, projection, kind)
    h, w = depth.shape
    inv = np.linalg.inv(projection)
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    x = (2.0 * x + 1.0) / w - 1.0
    y = 1.0 - (2.0 * y + 1.0) / h
    finite = np.isfinite(depth)
    d = np.where(finite, depth, 0.0)
    if kind == "window":
        limit = 1.0 if background_depth is None else float(background_depth)
        mask = finite & (d >= 0.0) & (d < limit)
        pos = _unproject(inv, x, y, 2.0 * d - 1.0)
    else:
        limit = np.inf if background_depth is None else float(background_depth)
        mask = finite & (d > 0.0) & (d < limit)
        near = _unproject(inv, x, y, -np.ones_like(x))
        far = _unproject(inv, x, y, np.ones_like(x))
        dz = far[..., 2] - near[..., 2]
        mask &= np.abs(dz) > 0
        t = (-d - near[..., 2]) / np.where(mask, dz, 1.0)
        pos = near + t[..., None] * (far - near)
    mask &= np.isfinite(pos).all(axis=-1) & (pos[..., 2] < 0)
    pos = np.where(mask[..., None], pos, 0.0)
    return pos.astype(np.float32), mask


def _difference(p: np.ndarray, mask: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """Per pixel, the forward or the backward difference of ``p`` along ``axis`` (image rows or
    columns), from the side that continues the pixel's own surface; and where one exists.

    The side is the one whose two neighbours extrapolate the pixel's inverse depth 1/(−z) best:
    on a plane 1/z is affine in screen space, so a side on the pixel's own plane predicts it
    exactly, while a side across a silhouette or a crease does not. A side with one neighbour
    only is judged by its first difference."""
    pad = [(0, 0)] * 3
    pad[axis] = (2, 2)
    pp = np.pad(p, pad)
    mm = np.pad(mask, pad[:2])
    q = np.where(mm, -1.0 / np.where(mm, pp[..., 2], -1.0), 0.0)
    n = p.shape[axis]

    def at(a: np.ndarray, k: int) -> np.ndarray:
        return np.take(a, range(2 + k, n + 2 + k), axis=axis)

    q0 = at(q, 0)
    sides = []
    for s in (1, -1):
        m1, m2 = at(mm, s) & mask, at(mm, 2 * s) & at(mm, s) & mask
        first = np.abs(at(q, s) - q0)
        second = np.abs(2.0 * at(q, s) - at(q, 2 * s) - q0)
        err = np.where(m2, second, np.where(m1, first, np.inf))
        sides.append((s * (at(pp, s) - p), m1, err))
    (fwd, m_fwd, e_fwd), (bwd, m_bwd, e_bwd) = sides
    use_fwd = m_fwd & (e_fwd <= e_bwd)
    return np.where(use_fwd[..., None], fwd, bwd), m_fwd | m_bwd


def flat_normals(position: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(H, W, 3) float32 unit camera-space normals facing the camera from screen-space
    differences of ``position`` (top row first); 0 on background."""
    p = np.asarray(position, np.float64)
    mask = np.asarray(mask, bool)
    dx, ok_x = _difference(p, mask, axis=1)  # toward the next column: +x on screen
    dy, ok_y = _difference(p, mask, axis=0)  # toward the next row: down on screen
    n = np.cross(dy, dx)  # (down) x (right) = toward the camera for a surface facing it
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    ok = ok_x & ok_y & (length[..., 0] > 0)
    n = n / np.where(length > 0, length, 1.0)
    n = np.where((n * p).sum(-1, keepdims=True) > 0, -n, n)  # face the camera
    toward = -p / np.maximum(np.linalg.norm(p, axis=-1, keepdims=True), 1e-30)
    n = np.where(ok[..., None], n, toward)
    return np.where(mask[..., None], n, 0.0).astype(np.float32)


def _albedo(albedo: np.ndarray | None, shape: tuple[int, int], mask: np.ndarray) -> np.ndarray:
    if albedo is None:
        a = np.full((*shape, 3), DEFAULT_ALBEDO, np.float32)
    else:
        a = np.asarray(albedo)
        if a.ndim != 3 or a.shape[:2] != shape or a.shape[2] not in (3, 4):
            raise SettingsError(
                f"albedo has shape {a.shape}, expected ({shape[0]}, {shape[1]}, 3)",
                "pass an (H, W, 3) colour image of the depth buffer's size",
            )
        a = a[:, :, :3]
        if a.dtype == np.uint8:  # an sRGB screenshot or texture
            a = srgb_to_linear(a.astype(np.float32) / 255.0)
        a = np.clip(np.nan_to_num(a.astype(np.float32)), 0.0, 1.0)
    return np.where(mask[..., None], a, 0.0).astype(np.float32)


def gbuffer_from_depth(
    depth: np.ndarray,
    projection: np.ndarray,
    *,
    kind: str = "window",
    albedo: np.ndarray | None = None,
    background_depth: float | None = None,
) -> DepthGBuffer:
    """The G-buffer of a depth buffer: positions, flat normals and ``albedo`` ((H, W, 3) linear
    float in [0, 1], or uint8 sRGB, decoded; default mid grey). Conventions: module docstring."""
    position, mask = positions_from_depth(depth, projection, kind, background_depth)
    if not mask.any():
        raise SettingsError(
            "the depth buffer has no surface pixels",
            "check depth's kind ('window' in [0, 1] or 'linear' -z) and background_depth",
        )
    return DepthGBuffer(
        position=position,
        normal=flat_normals(position, mask),
        albedo=_albedo(albedo, mask.shape, mask),
        mask=mask,
    )
