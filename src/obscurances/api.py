"""The public API: a few explicit functions on scenes and arrays.

* :func:`render_scene` — a scene, a model path or a built-in scene name in, :class:`Maps` out.
* :func:`compute_obscurances` — your own G-buffer (NumPy arrays) in, :class:`Maps` out.
* :func:`frame_camera` — the auto-framed camera that both use by default.

Arrays are top row first. Camera space follows OpenGL: x right, y up, the camera looks down −z.

Every argument is checked first: a wrong one raises :class:`~obscurances.errors.SettingsError`
(a :class:`~obscurances.errors.ObscuranceError`) naming the argument and the fix, never a raw
``TypeError`` from deep inside. Without ``renderer=`` each call makes a renderer on a headless
GL context that the calls of a thread share, and releases every GL object it made before
returning, so a loop of calls holds its memory flat (``benchmarks/api_memory.py`` measures it).
"""

from __future__ import annotations

import contextlib
import json
import math
import numbers
import os
import resource
import threading
from collections.abc import Iterator, Mapping

import numpy as np

from .camera import Camera, auto_camera
from .errors import SettingsError
from .gl import is_software
from .maps import Maps
from .renderer import Renderer
from .scene import Scene
from .settings import BANDS, SSOSettings

__all__ = ["check_memory", "compute_obscurances", "frame_camera", "render_scene"]

# Memory a frame of W x H pixels needs, bytes per pixel. HOST: the read-back Maps (113 B of
# float32 arrays and the mask) and the temporaries of writing its PNGs, maps.npz and maps.exr.
# SOFTWARE: on a software rasteriser (llvmpipe) the GL targets live in the same memory. The software
# figure is measured by benchmarks/api_memory.py (docs/bench/api_memory.json,
# frame_bytes_per_pixel) and kept above it, so the check refuses only what could not fit.
HOST_BYTES_PER_PIXEL = 250
SOFTWARE_BYTES_PER_PIXEL = 400
# A texture's peak cost while it is uploaded and its mipmaps made, bytes per texel of the RGBA
# image the loader keeps: benchmarks/reliability_bounds.py measures the peak resident growth
# per texel (docs/bench/reliability_bounds.json, texture.rows[].extra_per_texel) and this is
# kept above it (issue 23: a 4096x4096 texture took a 2-triangle scene from 0.2 to 1.2 GB).
TEXTURE_BYTES_PER_TEXEL = 72
# Relative reaches (a band's dmax, a fraction of the diagonal) are refused where the diagonal
# given exceeds the visible points' extent by more than this: the bands' means stop falling
# with the reach there and rise to an all-white map (benchmarks/reliability_bounds.py,
# docs/bench/reliability_bounds.json, diagonal).
MAX_DIAGONAL_RATIO = 100.0


def frame_camera(scene: Scene, size: tuple[int, int] = (800, 600), fov: float = 45.0) -> Camera:
    """A camera looking at the scene's bounding-box centre from the front, fitting it in view."""
    size = _check_size(size)
    if not isinstance(scene, Scene):
        raise SettingsError(
            f"scene must be a Scene, not {type(scene).__name__}", "load it with load_scene first"
        )
    return auto_camera(scene.bounds, fov=_real(fov, "fov"), aspect=size[0] / size[1])


def _as_scene(scene: Scene | str | os.PathLike) -> Scene:
    if isinstance(scene, Scene):
        from .loaders import check_geometry

        return check_geometry(scene.validate())
    if not isinstance(scene, (str, os.PathLike)):
        raise SettingsError(
            f"scene must be a Scene, a model file path or a built-in scene name, not "
            f"{type(scene).__name__}",
            "pass e.g. 'default' or 'model.glb'",
        )
    from .loaders import load_scene

    return load_scene(os.fspath(scene))


# ---------------------------------------------------------------------------------- checks
def _real(value: object, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SettingsError(f"{name} = {value!r:.60} is not a number", f"pass {name} as a float")
    return float(value)


def _check_size(size: object) -> tuple[int, int]:
    """(width, height) as two whole numbers >= 1 (NumPy integers too), else a SettingsError."""
    try:
        w, h = size  # type: ignore[misc]
    except (TypeError, ValueError):
        w = h = None
    ok = all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in (w, h))
    if not ok or w < 1 or h < 1:  # type: ignore[operator]
        raise SettingsError(
            f"size = {size!r:.60} is not (width, height) in whole pixels >= 1",
            "pass two integers, e.g. size=(800, 600)",
        )
    return int(w), int(h)  # type: ignore[arg-type]


def _check_settings(settings: object) -> SSOSettings:
    """None (the defaults), an SSOSettings, a dict as :meth:`SSOSettings.to_dict` writes it, or
    its JSON (``Maps.settings``: a frame's settings, reaches in world units, used again)."""
    if settings is None:
        return SSOSettings().validate()
    if isinstance(settings, str):  # Maps.settings, the JSON of the settings a frame used
        try:
            settings = json.loads(settings)
        except ValueError:
            raise SettingsError(
                "settings is a string but not the JSON of settings (Maps.settings)",
                "pass SSOSettings(...), a dict, or a Maps' settings string",
            ) from None
    if isinstance(settings, Mapping):
        return SSOSettings.from_dict(dict(settings)).validate()
    if not isinstance(settings, SSOSettings):
        raise SettingsError(
            f"settings must be an SSOSettings or a dict, not {type(settings).__name__}",
            "pass SSOSettings(...) or a dict like SSOSettings.to_dict() gives",
        )
    return settings.validate()


def _check_type(value: object, name: str, kind: type, fix: str) -> None:
    if value is not None and not isinstance(value, kind):
        raise SettingsError(
            f"{name} must be a {kind.__name__} or None, not {type(value).__name__}", fix
        )


def _available_bytes() -> tuple[int, str]:
    """The least of: free memory (MemAvailable), the cgroup's limit less its use, and the
    address-space limit (ulimit -v) less this process's size. ``(bytes, which)``."""
    found: list[tuple[int, str]] = []
    with contextlib.suppress(OSError, ValueError):
        for line in open("/proc/meminfo"):
            if line.startswith("MemAvailable:"):
                found.append((int(line.split()[1]) * 1024, "free memory"))
    with contextlib.suppress(OSError, ValueError):
        limit = open("/sys/fs/cgroup/memory.max").read().strip()
        if limit != "max":
            used = int(open("/sys/fs/cgroup/memory.current").read())
            found.append((int(limit) - used, "the memory limit of this container"))
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY:
        with contextlib.suppress(OSError, ValueError):
            for line in open("/proc/self/status"):
                if line.startswith("VmSize:"):
                    found.append((soft - int(line.split()[1]) * 1024, "the address-space limit"))
    return min(found, default=(1 << 62, "memory"))


def check_memory(size: tuple[int, int], software: bool = True, scene: Scene | None = None) -> int:
    """Refuse, before any work, a frame size whose memory need exceeds what is available.

    ``software``: the GL targets live in host memory too (llvmpipe). ``scene``: its textures
    count too (:data:`TEXTURE_BYTES_PER_TEXEL`). Returns the estimate in bytes; raises
    :class:`SettingsError` naming the size, the need and what is available.
    """
    w, h = _check_size(size)
    frame = w * h * (SOFTWARE_BYTES_PER_PIXEL if software else HOST_BYTES_PER_PIXEL)
    texels = sum(
        part.texture.shape[0] * part.texture.shape[1]
        for part in (scene.parts if scene is not None else ())
        if part.texture is not None
    )
    need = frame + texels * TEXTURE_BYTES_PER_TEXEL
    available, which = _available_bytes()
    if need > available:
        side = math.isqrt(max(available - need + frame, 0) * w * h // max(frame, 1))
        textures = (
            f" ({texels * TEXTURE_BYTES_PER_TEXEL / 2**30:.1f} GiB of it for its textures)"
            if texels
            else ""
        )
        raise SettingsError(
            f"size {w}x{h} needs about {need / 2**30:.1f} GiB of memory{textures} but "
            f"{max(available, 0) / 2**30:.1f} GiB is left under {which}",
            f"give a smaller size (about {side}x{side} fits) or free some memory",
        )
    return need


_SHARED = threading.local()  # per thread: a GL context is current in one thread at a time


def _shared_context():
    """The headless context that calls without ``renderer=`` share in this thread. Made once:
    creating and releasing an EGL context per call left about 40 KB a call inside the driver
    (Mesa llvmpipe), while a context kept and emptied after each call holds memory flat
    (benchmarks/api_memory.py)."""
    ctx = getattr(_SHARED, "ctx", None)
    if ctx is None:
        from .gl import create_context

        ctx = _SHARED.ctx = create_context()
    return ctx


@contextlib.contextmanager
def _renderer(renderer: Renderer | None) -> Iterator[Renderer]:
    """The caller's renderer, or a fresh one on the thread's shared context whose GL objects
    (targets, scene buffers, programs) are all released on leaving; before, each call kept a
    context with its targets (benchmarks/api_memory.py's leak_baseline)."""
    _check_type(renderer, "renderer", Renderer, "pass a Renderer() or leave renderer out")
    if renderer is not None:
        yield renderer
        return
    own = Renderer(_shared_context())
    try:
        yield own
    finally:
        own.release()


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
    settings : :class:`~obscurances.settings.SSOSettings`, or a dict in the form of
        :meth:`SSOSettings.to_dict` (missing keys keep their defaults), or a frame's
        ``Maps.settings`` (their JSON); relative reaches refer to this scene's bounding-box
        diagonal.
    renderer : reuse GL state across calls (otherwise a headless EGL one is made for this call
        whose GL objects are all released before it returns).
    timing : fill ``Maps.timings_ms`` with wall-clock milliseconds per pass.

    Returns
    -------
    :class:`~obscurances.renderer.Maps` (shapes, dtypes and units in its docstring).
    """
    size = _check_size(size)
    settings = _check_settings(settings)
    _check_type(camera, "camera", Camera, "pass a Camera(eye, target) or leave camera out")
    if not isinstance(timing, bool):
        raise SettingsError(f"timing must be True or False, not {timing!r:.40}", "pass a bool")
    scene = _as_scene(scene)
    camera = (camera or frame_camera(scene, size)).with_clip_planes(scene.bounds)
    with _renderer(renderer) as r:
        r.check_size(size)
        check_memory(size, is_software(r.ctx), scene)  # its textures too
        r.set_scene(scene)
        r.render(camera, settings, size, timing=timing)
        return r.read_maps(settings)


def compute_obscurances(
    position: np.ndarray | None = None,
    normal: np.ndarray | None = None,
    albedo: np.ndarray | None = None,
    projection: np.ndarray | None = None,
    settings: SSOSettings | None = None,
    *,
    mask: np.ndarray | None = None,
    diagonal: float | None = None,
    renderer: Renderer | None = None,
    depth: np.ndarray | None = None,
    depth_kind: str = "window",
) -> Maps:
    """Screen Space Obscurances of your own G-buffer, or of a depth buffer and its projection.

    Parameters
    ----------
    position : (H, W, 3) float camera-space positions, top row first; the camera looks down −z,
        so visible points have z < 0.
    normal : (H, W, 3) float unit camera-space normals facing the camera. Flat (per-face)
        normals give the paper's result; smooth ones make curved surfaces occlude themselves.
    albedo : (H, W, 3) float linear diffuse colour in [0, 1] (clamped there). Like a drawn
        G-buffer's, it is kept at 8 bits a channel (square-root encoded,
        :func:`obscurances.codecs.encode_albedo`) and the normal in two fp16 channels
        (octahedral, :func:`obscurances.codecs.encode_normal`).
    projection : (4, 4) OpenGL projection matrix of the camera; only its [1, 1] entry (the
        vertical focal scale) is used, to turn reaches into pixels.
    settings : an SSOSettings, a dict or a frame's ``Maps.settings`` (as for
        :func:`render_scene`); reaches given as fractions (``dmax``) refer to ``diagonal``.
    mask : (H, W) bool, True where a surface is; default: finite positions with z < 0.
    diagonal : scene scale for relative reaches, world units; default: the diagonal of the
        visible points' bounding box.
    renderer : reuse GL state across calls (otherwise one is made and released per call).
    depth : instead of ``position``, another renderer's (H, W) depth buffer, top row first:
        positions are rebuilt through ``projection`` (all of it is used then), ``normal``
        defaults to flat normals from their screen-space differences, ``albedo`` to mid grey,
        ``mask`` to the covered pixels (:func:`obscurances.gbuffer_from_depth.gbuffer_from_depth`).
    depth_kind : ``"window"`` (a GL depth buffer in [0, 1], background 1) or ``"linear"``
        (view depth −z, background not finite or ≤ 0).

    Returns
    -------
    :class:`~obscurances.renderer.Maps`; its ``view`` is the identity.
    """
    settings = _check_settings(settings)
    with _renderer(renderer) as r:
        _check_size_before_copy(position if depth is None else depth, r)
        if depth is not None:
            position, normal, albedo, mask = _depth_gbuffer(
                depth, depth_kind, projection, position, normal, albedo, mask
            )
        for name, a in (("position", position), ("normal", normal), ("albedo", albedo)):
            if a is None or projection is None:
                missing = name if a is None else "projection"
                raise SettingsError(
                    f"{missing} is missing",
                    "pass position, normal, albedo and projection, or depth= and projection",
                )
        position, normal, albedo, projection, mask = _checked_gbuffer(
            position, normal, albedo, projection, mask
        )
        diagonal = _checked_diagonal(diagonal, position, mask, settings)
        safe = np.where(mask[:, :, None], position, 0.0).astype(np.float32)
        r.scene = None
        r.render_gbuffer_arrays(safe, normal, albedo, mask, projection, settings, diagonal)
        return r.read_maps(settings.resolved(diagonal))


def _checked_gbuffer(position, normal, albedo, projection, mask) -> tuple:
    """compute_obscurances' arrays, converted and checked (shapes, finite surface values,
    coordinates the shaders can square, non-zero normals), each with a SettingsError."""
    position = _array(position, "position", 3)
    h, w = position.shape[:2]
    normal, albedo = _array(normal, "normal", 3), _array(albedo, "albedo", 3)
    for name, a in (("normal", normal), ("albedo", albedo)):
        if a.shape != (h, w, 3):
            raise SettingsError(
                f"{name} has shape {a.shape}, expected ({h}, {w}, 3) like position",
                "pass (H, W, 3) arrays of one size",
            )
    projection = _array(projection, "projection", None, np.float64)
    if projection.shape != (4, 4) or not projection[1, 1] > 0 or not np.isfinite(projection).all():
        raise SettingsError(
            "projection must be a finite (4, 4) OpenGL perspective matrix",
            "pass Camera.projection(aspect) or your renderer's matrix",
        )
    if mask is None:
        mask = np.isfinite(position).all(-1) & (position[:, :, 2] < 0)
    mask = _array(mask, "mask", None, bool)
    if mask.shape != (h, w):
        raise SettingsError(
            f"mask has shape {mask.shape}, expected ({h}, {w})", "pass an (H, W) mask"
        )
    if not mask.any():
        raise SettingsError("the G-buffer has no surface pixels", "check the mask and positions")
    for name, a in (("position", position), ("normal", normal), ("albedo", albedo)):
        if not np.isfinite(a[mask]).all():
            raise SettingsError(
                f"{name} has NaN or infinite values on surface pixels",
                "pass finite values wherever the mask is True",
            )
    from .loaders import MAX_COORDINATE, MIN_DIAGONAL

    if np.abs(position[mask]).max() > MAX_COORDINATE:  # float32 squares would overflow: blank
        raise SettingsError(
            f"position has values up to {np.abs(position[mask]).max():.3g}, beyond "
            f"{MAX_COORDINATE:g}",
            "scale the positions (and diagonal) down: the shaders square distances in float32",
        )
    pts = position[mask].astype(np.float64)
    if 0 < np.linalg.norm(pts.max(0) - pts.min(0)) < MIN_DIAGONAL:  # 0: one point, as tests use
        raise SettingsError(
            f"position spans {np.linalg.norm(pts.max(0) - pts.min(0)):.3g} across the surface "
            f"pixels, below {MIN_DIAGONAL:g}",
            "scale the positions (and diagonal) up: float32 loses depth that small",
        )
    if not (np.abs(normal[mask]).sum(-1) > 0).all():
        raise SettingsError(
            "normal has zero vectors on surface pixels", "pass unit normals facing the camera"
        )
    return position, normal, albedo, projection, mask


def _checked_diagonal(
    diagonal: object, position: np.ndarray, mask: np.ndarray, settings: SSOSettings
) -> float:
    """The scene scale: given, or the diagonal of the visible points' bounding box. A given
    one far beyond what is visible, with reaches relative to it, is refused
    (:data:`MAX_DIAGONAL_RATIO`): those reaches leave the screen and read as open."""
    pts = position[mask]
    extent = float(np.linalg.norm(pts.max(0) - pts.min(0)))
    given = diagonal is not None
    diagonal = _real(diagonal, "diagonal") if given else extent or 1.0
    if not (math.isfinite(diagonal) and diagonal > 0):
        raise SettingsError(
            f"diagonal = {diagonal!r} must be a finite length > 0 (the scene's scale)",
            "pass the scene's bounding-box diagonal in world units, or leave it out",
        )
    relative = [b for b in BANDS if settings.band(b).enabled and settings.band(b).dmax_abs is None]
    if given and relative and extent > 0 and diagonal > MAX_DIAGONAL_RATIO * extent:
        raise SettingsError(
            f"diagonal = {diagonal:.3g} is {diagonal / extent:.3g} times the extent of the "
            f"visible points ({extent:.3g}), beyond {MAX_DIAGONAL_RATIO:g}; the {relative[0]} "
            "band's reach, a fraction of it, leaves the screen and the map reads all open",
            "pass the diagonal in the units of position (or leave it out), or give the bands "
            "absolute reaches (dmax_abs)",
        )
    return diagonal


def _check_size_before_copy(array: object, renderer: Renderer) -> None:
    """An (H, W, ...) G-buffer (or depth) larger than the GL's limit or whose frame would not
    fit in memory is refused from its shape, before it is converted and copied (issue 23: two
    oversize calls took 192 s and 7.4 GB before the check came)."""
    shape = getattr(array, "shape", None)
    if (
        isinstance(shape, tuple)
        and len(shape) >= 2
        and all(isinstance(n, numbers.Integral) and n > 0 for n in shape[:2])
    ):
        size = renderer.check_size((int(shape[1]), int(shape[0])))
        check_memory(size, is_software(renderer.ctx))


def _depth_gbuffer(depth, kind, projection, position, normal, albedo, mask):
    """compute_obscurances(depth=...): the G-buffer of
    :mod:`obscurances.gbuffer_from_depth`."""
    from .gbuffer_from_depth import gbuffer_from_depth

    if position is not None:
        raise SettingsError("both position and depth were given", "pass one of them")
    if projection is None:
        raise SettingsError("depth needs its projection", "pass projection= the (4, 4) matrix")
    if kind == "window":
        _check_window_depth(depth)
    g = gbuffer_from_depth(depth, projection, kind=kind, albedo=albedo)
    mask = g.mask if mask is None else np.asarray(mask, bool) & g.mask
    return g.position, g.normal if normal is None else normal, g.albedo, mask


def _check_window_depth(depth: object) -> None:
    """Window depth (a GL depth buffer) lies in [0, 1]; a linear depth buffer passed as window
    depth gave a map that covered the background too, without a word (issue 23)."""
    try:
        d = np.asarray(depth, np.float64)
    except (TypeError, ValueError):
        return  # gbuffer_from_depth names what is wrong with it
    finite = d[np.isfinite(d)]
    if finite.size and (finite.min() < 0.0 or finite.max() > 1.0):
        raise SettingsError(
            f"depth has values from {finite.min():.3g} to {finite.max():.3g}, but window depth "
            "(the default depth_kind) lies in [0, 1]",
            'pass depth_kind="linear" for view depth (-z), or a GL depth buffer',
        )


def _array(value: object, name: str, channels: int | None, dtype=np.float32) -> np.ndarray:
    """``value`` as an array of ``dtype``; with ``channels``, shaped (H, W, channels)."""
    if value is None:
        raise SettingsError(f"{name} is None", f"pass {name} as a NumPy array")
    try:
        a = np.asarray(value, dtype)
    except (TypeError, ValueError) as exc:
        raise SettingsError(
            f"{name} is not a numeric array ({' '.join(str(exc).split())[:80]})",
            f"pass {name} as a NumPy array of numbers",
        ) from None
    if channels is not None and (a.ndim != 3 or a.shape[2] != channels or 0 in a.shape):
        raise SettingsError(
            f"{name} has shape {a.shape}, expected (H, W, {channels})",
            f"pass {name} as an (H, W, {channels}) array",
        )
    return a
