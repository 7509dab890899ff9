"""The notebook viewer's server side: a scene seen through the viewer's camera, rendered headless
(EGL, no display) on a thread of its own, the latest request only.

A :class:`LiveSession` holds what the user steers — the camera (:class:`~obscurances.viewer.
ViewCamera`: orbit, pan, zoom as in the window), the settings, the view mode — and a worker
thread that owns the GL context, a :class:`~obscurances.renderer.Renderer` and the viewer's
display pass (:class:`~obscurances.viewer.modes.ViewPass`, ``view.frag``: the same images the
window shows). Every change asks for a frame; a change that leaves the state as it was asks
for none. The worker renders the newest state it finds and skips the ones it never got to, so a
slow frame never queues others behind it: while one frame renders, any number of requests
coalesce into the next one.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..camera import Camera
from ..compare import load_maps
from ..errors import ObscuranceError, SettingsError
from ..scene import Scene
from ..settings import SSOSettings
from ..viewer.controls import ViewCamera, camera_from_matrices
from ..viewer.modes import VIEW_MODES, ViewMode, check_mode, view_mode
from ..viewer.reference import _same_view, reference_stats

#: How long :meth:`LiveSession.wait` waits for a frame by default, seconds.
WAIT_S = 120.0
#: Bounds of one move: a drag of at most this many image widths, a zoom of at most this many
#: wheel notches (0.85^-100 is 1e7: further than any scene; beyond, the power overflows).
MAX_DRAG_IMAGES = 100
MAX_ZOOM_STEPS = 100.0


def _bounded(value: Any, name: str, limit: float) -> float:
    """``value`` as a finite float within ±``limit``, else a :class:`SettingsError`."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not math.isfinite(v) or abs(v) > limit:
        raise SettingsError(
            f"{name} = {value!r:.40} is not a number within ±{limit:g}", "move by less at a time"
        )
    return v


@dataclass(frozen=True, eq=False)
class Frame:
    """One rendered frame as the browser gets it.

    image : (H, W, 3) uint8 RGB, top row first, what ``mode`` shows (as the window draws it).
    version : the request it answers (:attr:`LiveSession.version` when it was asked for).
    camera, settings, mode : what it was rendered with.
    timings_ms : milliseconds per pass of the renderer (``Renderer.timings_ms``, wall clock).
    frame_ms : wall time of the whole frame: render, display pass and read-back.
    reference_stats : in a compare mode, the frame's obscurance against the reference as the
        window states it (``viewer.reference.reference_stats``), or why there are no numbers.
    """

    image: np.ndarray
    version: int
    camera: Camera
    settings: SSOSettings
    mode: str
    timings_ms: dict[str, float]
    frame_ms: float
    reference_stats: str = ""


@dataclass(frozen=True)
class _Request:
    version: int
    camera: Camera
    settings: SSOSettings
    mode: ViewMode
    size: tuple[int, int]
    gain: float


class ReferenceFrame:
    """A reference to compare with (``view --reference``'s, from any source ``compare`` reads:
    a ``maps.npz`` or ``reference.npz`` path, :class:`~obscurances.maps.Maps`, a
    :class:`~obscurances.trace.Reference`): its (H, W) obscurance and mask, and the view and
    projection it was traced from when it has them."""

    def __init__(self, source: Any):
        arrays = load_maps(source, "reference")
        obs = np.asarray(arrays.get("obscurance", np.zeros(0)))
        if obs.ndim != 2 or obs.dtype.kind not in "biuf":
            raise ObscuranceError(
                "the reference has no 'obscurance' (H, W) array",
                "pass a maps.npz or reference.npz written by obscurances, or a Reference",
            )
        self.obscurance = obs.astype(np.float32)
        mask = np.asarray(arrays.get("mask", np.zeros(0)))
        self.mask = mask.astype(bool) if mask.shape == obs.shape else np.ones(obs.shape, bool)
        self.view = _matrix(arrays.get("view"))
        self.projection = _matrix(arrays.get("projection"))

    @property
    def size(self) -> tuple[int, int]:
        return self.obscurance.shape[1], self.obscurance.shape[0]

    def camera(self, scene: Scene) -> Camera | None:
        """The camera it was traced from, aimed at the scene's centre's depth (None: unknown)."""
        if self.view is None or self.projection is None:
            return None
        eye = -self.view[:3, :3].T @ self.view[:3, 3]
        dist = float(np.dot(scene.bounds.mean(axis=0) - eye, -self.view[2, :3]))
        return camera_from_matrices(self.view, self.projection, dist if dist > 0 else 1.0)

    def same_view(self, camera: Camera) -> bool:
        """Whether ``camera`` sees what the reference was traced from (True when unknown)."""
        return self.view is None or _same_view(camera.view(), self.view)


def _matrix(value: Any) -> np.ndarray | None:
    m = None if value is None else np.asarray(value, np.float64)
    return m if m is not None and m.shape == (4, 4) and np.isfinite(m).all() else None


class LiveSession:
    """Frames of ``scene`` rendered headless as the camera, the settings or the view change.

    ``camera``: the starting camera; ``size``: (W, H) pixels; ``mode``: a key of
    :data:`~obscurances.viewer.VIEW_MODES`; ``reference``: a :class:`ReferenceFrame` for the
    compare modes (``sso``, ``reference``, ``error``); ``on_frame(frame)`` is called on the
    worker thread with each :class:`Frame` (``on_error(message)`` with a failed frame's reason).
    Raises :class:`~obscurances.errors.GLUnavailableError` when no EGL context can be made.
    """

    def __init__(
        self,
        scene: Scene,
        camera: Camera,
        settings: SSOSettings,
        size: tuple[int, int],
        mode: str = "final",
        reference: ReferenceFrame | None = None,
        on_frame: Callable[[Frame], None] | None = None,
        on_error: Callable[[str], None] | None = None,
    ):
        self.scene, self.size, self.reference = scene, (int(size[0]), int(size[1])), reference
        self.cam = ViewCamera(camera)
        self.settings = settings.validate()
        self.mode = check_mode(view_mode(mode), reference is not None)
        self.gain = 4.0
        self.on_frame, self.on_error = on_frame, on_error
        self.version = 0  # the newest request
        self.rendered = 0  # how many frames the worker rendered
        self.latest: Frame | None = None
        self.error = ""
        self._key: tuple | None = None
        self._pending: _Request | None = None
        self._lock = threading.Condition()
        self._closed = False
        self._ready = threading.Event()
        self._startup_error: BaseException | None = None
        self._thread = threading.Thread(target=self._work, name="obscurances-notebook", daemon=True)
        self._thread.start()
        self._ready.wait()
        if self._startup_error is not None:
            raise self._startup_error
        self.request()

    # -- what the user steers (any thread) ------------------------------------------------------
    @property
    def modes(self) -> tuple[ViewMode, ...]:
        """The view modes this session can show (the compare ones need a reference)."""
        return tuple(m for m in VIEW_MODES if self.reference is not None or not m.needs_reference)

    def orbit(self, dx: float, dy: float) -> None:
        """Turn about the target by a drag of (dx, dy) image pixels (y down)."""
        dx, dy = self._drag(dx, "dx"), self._drag(dy, "dy")
        with self._lock:
            self.cam.orbit(dx, dy)
        self.request()

    def pan(self, dx: float, dy: float) -> None:
        """Slide the view so that the target follows a drag of (dx, dy) image pixels."""
        dx, dy = self._drag(dx, "dx"), self._drag(dy, "dy")
        with self._lock:
            self.cam.pan(dx, dy, self.size[1])
        self.request()

    def zoom(self, steps: float) -> None:
        """Move toward the target (steps > 0, one wheel notch each) or away from it."""
        steps = _bounded(steps, "zoom steps", MAX_ZOOM_STEPS)
        with self._lock:
            self.cam.zoom(steps, 1e-4 * self.scene.diagonal)
        self.request()

    def _drag(self, value: float, name: str) -> float:
        return _bounded(value, f"drag {name}", MAX_DRAG_IMAGES * max(self.size))

    def frame_all(self) -> None:
        """Frame the whole scene, keeping the viewing direction (the window's F)."""
        with self._lock:
            self.cam.frame(self.scene.bounds, self.size[0] / self.size[1])
        self.request()

    def set_camera(self, camera: Camera) -> None:
        with self._lock:
            self.cam = ViewCamera(camera)
        self.request()

    def set_settings(self, settings: SSOSettings) -> None:
        """Take ``settings`` (validated first: a :class:`SettingsError` keeps the old ones)."""
        settings = settings.validate()
        with self._lock:
            self.settings = settings
        self.request()

    def set_mode(self, key: str) -> None:
        mode = check_mode(view_mode(key), self.reference is not None)
        with self._lock:
            self.mode = mode
        self.request()

    def camera(self) -> Camera:
        """The camera the next frame is rendered with (clip planes from the scene's bounds)."""
        with self._lock:
            return self.cam.camera(self.scene.bounds)

    def request(self) -> int:
        """Ask for a frame of the current state, unless the last request had the same state;
        returns the version the next frame will carry."""
        with self._lock:
            camera = self.cam.camera(self.scene.bounds)
            key = (camera, self.settings, self.mode.key, self.size, self.gain)
            if key != self._key:
                self._key = key
                self.version += 1
                self._pending = _Request(
                    self.version, camera, self.settings, self.mode, self.size, self.gain
                )
                self._lock.notify_all()
            return self.version

    def wait(self, timeout: float = WAIT_S) -> Frame:
        """Block until the frame of the newest request is rendered, and return it; raises
        :class:`ObscuranceError` if that frame failed or did not come within ``timeout`` s."""
        deadline = time.monotonic() + timeout
        with self._lock:
            while not self._answered():
                left = deadline - time.monotonic()
                if left <= 0 or self._closed:
                    raise ObscuranceError(
                        f"no frame within {timeout:g} s" if left <= 0 else "the viewer is closed",
                        "render a smaller size, or make a new viewer",
                    )
                self._lock.wait(left)
            if self.error:
                raise ObscuranceError(self.error, "change the setting back, or the scene")
            return self.latest

    def _answered(self) -> bool:
        done = self.latest.version if self.latest is not None else 0
        return self._pending is None and (done >= self.version or bool(self.error))

    def close(self) -> None:
        """Stop the worker and release its GL objects (the widget's close calls this)."""
        with self._lock:
            self._closed = True
            self._lock.notify_all()
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout=30)

    # -- the worker thread: the GL context, the renderer and the display pass live here --------
    def _work(self) -> None:
        try:
            gl = _GLState(self.scene, self.size)
        except BaseException as exc:
            self._startup_error = exc
            self._ready.set()
            return
        self._ready.set()
        try:
            while True:
                with self._lock:
                    while self._pending is None and not self._closed:
                        self._lock.wait()
                    if self._closed:
                        return
                    req, self._pending = self._pending, None  # the newest: older ones are gone
                self._serve(gl, req)
        finally:
            gl.release()

    def _serve(self, gl: _GLState, req: _Request) -> None:
        try:
            frame = self._render_frame(gl, req)
            error = ""
        except ObscuranceError as exc:
            frame, error = None, str(exc)
        except Exception as exc:  # a GL error must not end the worker
            frame, error = None, f"render failed: {type(exc).__name__}: {exc}"
        callback = self.on_frame if frame is not None else self.on_error
        if callback is not None:  # first: wait() returns once the browser has been sent it
            try:
                callback(frame if frame is not None else error)
            except Exception as exc:  # a failing receiver must not end the worker
                frame, error = None, f"the frame could not be sent: {type(exc).__name__}: {exc}"
        with self._lock:
            self.rendered += 1
            if frame is not None:
                self.latest = frame
            self.error = error
            self._lock.notify_all()

    def _render_frame(self, gl: _GLState, req: _Request) -> Frame:
        t0 = time.perf_counter()
        reference = self.reference.obscurance if self.reference is not None else None
        image, timings = gl.draw(req, reference)
        stats = ""
        if req.mode.needs_reference and self.reference is not None:
            if self.reference.same_view(req.camera):
                stats = "SSO - reference: " + reference_stats(gl.renderer, self.reference, req.size)
            else:
                stats = "the camera moved off the reference's view: no error numbers"
        return Frame(
            image=image,
            version=req.version,
            camera=req.camera,
            settings=req.settings,
            mode=req.mode.key,
            timings_ms=timings,
            frame_ms=(time.perf_counter() - t0) * 1e3,
            reference_stats=stats,
        )


class _GLState:
    """The worker's GL objects: a headless EGL context, a renderer, the display pass and an
    offscreen framebuffer of the session's size (made on the worker thread, used only there)."""

    def __init__(self, scene: Scene, size: tuple[int, int]):
        from ..api import check_memory
        from ..gl import create_context, is_software
        from ..renderer import Renderer

        self.view_pass = self.fbo = self._reference = None
        self.ctx = create_context()
        self.renderer = Renderer(self.ctx)
        try:  # as render_scene checks: within the GL's limits and the memory there is
            self.renderer.check_size(size)
            check_memory(size, is_software(self.ctx), scene)
        except BaseException:
            self.release()
            raise
        self.renderer.set_scene(scene)
        self.diagonal = scene.diagonal

    def draw(self, req: _Request, reference: np.ndarray | None) -> tuple[np.ndarray, dict]:
        """Render ``req`` and draw its view mode offscreen; the image top row first."""
        from ..gl import make_current
        from ..viewer.modes import ViewPass

        self.renderer.render(req.camera, req.settings, req.size, timing=True)
        timings = dict(self.renderer.timings_ms)
        make_current(self.ctx)
        if self.view_pass is None or reference is not self._reference:
            if self.view_pass is not None:
                self.view_pass.release()
            self.view_pass, self._reference = ViewPass(self.ctx, reference), reference
        if self.fbo is None or self.fbo.size != req.size:
            if self.fbo is not None:
                self.fbo.release()
            self.fbo = self.ctx.simple_framebuffer(req.size, components=4)
        self.fbo.use()
        self.ctx.viewport = (0, 0, *req.size)
        self.view_pass.draw(self.renderer, req.mode, req.camera, self.diagonal, req.gain)
        w, h = req.size
        data = self.fbo.read(components=3, alignment=1)
        image = np.flipud(np.frombuffer(data, np.uint8).reshape(h, w, 3)).copy()
        return image, timings

    def release(self) -> None:
        from ..passes.base import release_objects

        release_objects(self.view_pass, self.fbo)
        self.renderer.release()
        self.ctx.release()


def check_reference_size(reference: ReferenceFrame | None, size: tuple[int, int]) -> None:
    """The compare modes draw the reference over the frame pixel for pixel: sizes must agree."""
    if reference is not None and tuple(size) != reference.size:
        w, h = reference.size
        raise SettingsError(
            f"the reference is {w}x{h} but the viewer is {size[0]}x{size[1]}",
            f"give size=({w}, {h}) or leave size out",
        )
