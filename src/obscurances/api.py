"""The public API: a few explicit functions on scenes and arrays.

* :func:`render_scene` — a scene, a model path or a built-in scene name in, :class:`Maps` out.
* :func:`compute_obscurances` — your own G-buffer (NumPy arrays) in, :class:`Maps` out.
* :func:`frame_camera` — the auto-framed camera that both use by default.

Arrays are top row first. Camera space follows OpenGL: x right, y up, the camera looks down −z.
"""

from __future__ import annotations

import os

import numpy as np

from .camera import Camera, auto_camera
from .errors import SettingsError
from .renderer import Maps, Renderer
from .scene import Scene
from .settings import SSOSettings

__all__ = ["compute_obscurances", "frame_camera", "render_scene"]


def frame_camera(scene: Scene, size: tuple[int, int] = (800, 600), fov: float = 45.0) -> Camera:
    """A camera looking at the scene's bounding-box centre from the front, fitting it in view."""
    return auto_camera(scene.bounds, fov=fov, aspect=size[0] / size[1])


def _as_scene(scene: Scene | str | os.PathLike) -> Scene:
    if isinstance(scene, Scene):
        return scene.validate()
    from .loaders import load_scene

    return load_scene(os.fspath(scene))


def render_scene(
    scene: Scene | str | os.PathLike,
    *,
    size: tuple[int, int] = (800, 600),
    camera: Camera | None = None,
    settings: SSOSettings | None = None,
    renderer: Renderer | None = None,
    timing: bool = False,
) -> Maps:
    """Render Screen Space Obscurances of a scene.

    Parameters
    ----------
    scene : a :class:`~obscurances.scene.Scene`, a model file path (OBJ, PLY, glTF/GLB, STL,
        OFF) or a built-in scene name (``obscurances scenes`` lists them).
    size : (width, height) in pixels.
    camera : the view; by default :func:`frame_camera`. Its near/far planes are refitted to the
        scene so that depth precision follows the model's scale.
    settings : :class:`~obscurances.settings.SSOSettings`; relative reaches refer to this
        scene's bounding-box diagonal.
    renderer : reuse GL state across calls (a headless EGL one is made otherwise).
    timing : fill ``Maps.timings_ms`` with wall-clock milliseconds per pass.

    Returns
    -------
    :class:`~obscurances.renderer.Maps` (shapes, dtypes and units in its docstring).
    """
    settings = (settings or SSOSettings()).validate()
    scene = _as_scene(scene)
    camera = (camera or frame_camera(scene, size)).with_clip_planes(scene.bounds)
    renderer = renderer or Renderer()
    renderer.set_scene(scene)
    renderer.render(camera, settings, size, timing=timing)
    return renderer.read_maps(settings)


def compute_obscurances(
    position: np.ndarray,
    normal: np.ndarray,
    albedo: np.ndarray,
    projection: np.ndarray,
    settings: SSOSettings | None = None,
    *,
    mask: np.ndarray | None = None,
    diagonal: float | None = None,
    renderer: Renderer | None = None,
) -> Maps:
    """Screen Space Obscurances of your own G-buffer.

    Parameters
    ----------
    position : (H, W, 3) float camera-space positions, top row first; the camera looks down −z,
        so visible points have z < 0.
    normal : (H, W, 3) float unit camera-space normals facing the camera. Flat (per-face)
        normals give the paper's result; smooth ones make curved surfaces occlude themselves.
    albedo : (H, W, 3) float linear diffuse colour in [0, 1] (clamped there). Like a drawn
        G-buffer's, it is kept at 8 bits a channel (square-root encoded,
        :func:`obscurances.reference.encode_albedo`) and the normal in two fp16 channels
        (octahedral, :func:`obscurances.reference.encode_normal`).
    projection : (4, 4) OpenGL projection matrix of the camera; only its [1, 1] entry (the
        vertical focal scale) is used, to turn reaches into pixels.
    settings : reaches given as fractions (``dmax``) refer to ``diagonal``.
    mask : (H, W) bool, True where a surface is; default: finite positions with z < 0.
    diagonal : scene scale for relative reaches, world units; default: the diagonal of the
        visible points' bounding box.
    renderer : reuse GL state across calls.

    Returns
    -------
    :class:`~obscurances.renderer.Maps`; its ``view`` is the identity.
    """
    settings = (settings or SSOSettings()).validate()
    position = np.asarray(position, np.float32)
    h, w = position.shape[:2]
    for name, a in (("position", position), ("normal", normal), ("albedo", albedo)):
        if np.shape(a) != (h, w, 3):
            raise SettingsError(
                f"{name} has shape {np.shape(a)}, expected ({h}, {w}, 3)",
                "pass (H, W, 3) arrays of one size",
            )
    projection = np.asarray(projection, np.float64)
    if projection.shape != (4, 4) or not projection[1, 1] > 0:
        raise SettingsError(
            "projection must be a (4, 4) OpenGL perspective matrix",
            "pass Camera.projection(aspect) or your renderer's matrix",
        )
    if mask is None:
        mask = np.isfinite(position).all(-1) & (position[:, :, 2] < 0)
    mask = np.asarray(mask, bool)
    if mask.shape != (h, w):
        raise SettingsError(
            f"mask has shape {mask.shape}, expected ({h}, {w})", "pass an (H, W) mask"
        )
    if not mask.any():
        raise SettingsError("the G-buffer has no surface pixels", "check the mask and positions")
    normal = np.asarray(normal, np.float32)
    albedo = np.asarray(albedo, np.float32)
    for name, a in (("position", position), ("normal", normal), ("albedo", albedo)):
        if not np.isfinite(a[mask]).all():
            raise SettingsError(
                f"{name} has NaN or infinite values on surface pixels",
                "pass finite values wherever the mask is True",
            )
    if not (np.abs(normal[mask]).sum(-1) > 0).all():
        raise SettingsError(
            "normal has zero vectors on surface pixels", "pass unit normals facing the camera"
        )
    safe = np.where(mask[:, :, None], position, 0.0).astype(np.float32)
    if diagonal is None:
        pts = safe[mask]
        diagonal = float(np.linalg.norm(pts.max(0) - pts.min(0))) or 1.0
    renderer = renderer or Renderer()
    renderer.scene = None
    renderer.render_gbuffer_arrays(
        safe,
        np.asarray(normal, np.float32),
        np.asarray(albedo, np.float32),
        mask,
        projection,
        settings,
        diagonal,
    )
    maps = renderer.read_maps(settings.resolved(diagonal))
    return maps
