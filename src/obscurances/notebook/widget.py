"""The live viewer in a notebook cell: an anywidget whose frames are rendered in the kernel,
headless (:class:`~.session.LiveSession`: EGL, no display needed), and shown as PNG in the cell.

The browser side (``widget.js``) turns drags into the window's camera moves (left drag orbits,
middle or shift + left drag pans, the wheel zooms: :class:`~obscurances.viewer.ViewCamera`), draws
a control for every setting from its declaration (:mod:`.form`) and the view modes of the window
(:data:`~obscurances.viewer.VIEW_MODES`: final, bands, G-buffer, reference and error), and shows
a readout of the frame's time per pass. A frame is sent only when the camera, a setting or the
view changed; the kernel renders the newest request only.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..api import frame_camera
from ..camera import Camera
from ..errors import ObscuranceError, SettingsError
from ..extras import require
from ..maps import Maps, Picture, png_bytes
from ..scene import Scene
from ..settings import PRESETS, SSOSettings
from ..viewer.modes import check_mode, view_mode
from . import form
from .session import WAIT_S, Frame, LiveSession, ReferenceFrame, check_reference_size

anywidget = require("anywidget", "notebook", "the notebook viewer")
traitlets = require("traitlets", "notebook", "the notebook viewer")

_HERE = Path(__file__).parent

#: The viewer's size when none is given: small, so a frame on a software rasteriser is quick.
DEFAULT_SIZE = (480, 360)


class Viewer(anywidget.AnyWidget):
    """Screen Space Obscurances of ``scene`` live in a notebook cell, rendered in the kernel.

    Parameters
    ----------
    scene : a :class:`~obscurances.scene.Scene`, a model file path or a built-in scene name.
    size : (W, H) pixels of the frames (default 480x360; a reference's size with ``reference``).
    settings : the starting :class:`~obscurances.settings.SSOSettings` (default: the defaults).
    camera : the starting :class:`~obscurances.camera.Camera` (default: the reference's camera,
        else :func:`~obscurances.api.frame_camera`).
    mode : the view mode shown first (a key of :data:`~obscurances.viewer.VIEW_MODES`).
    reference : a frame for the compare modes (``sso``, ``reference``, ``error``): a
        ``maps.npz``/``reference.npz`` path, :class:`~obscurances.maps.Maps` or a
        :class:`~obscurances.trace.Reference`.

    From Python: :meth:`set` one setting, :attr:`settings`, :attr:`mode`, :meth:`orbit`,
    :meth:`pan`, :meth:`zoom`; :meth:`wait` for the newest frame; :meth:`picture` of it;
    :meth:`close` releases the GL objects.
    """

    _esm = _HERE / "widget.js"
    _css = _HERE / "widget.css"

    frame = traitlets.Bytes(b"").tag(sync=True)  # the newest frame, PNG
    frame_version = traitlets.Int(0).tag(sync=True)
    settings_version = traitlets.Int(0).tag(sync=True)  # the first frame with ``values``
    readout = traitlets.Dict().tag(sync=True)
    controls = traitlets.List().tag(sync=True)
    values = traitlets.Dict().tag(sync=True)
    disabled = traitlets.List().tag(sync=True)
    modes = traitlets.List().tag(sync=True)
    presets = traitlets.List().tag(sync=True)  # named settings, as --preset NAME
    mode = traitlets.Unicode("final").tag(sync=True)
    error = traitlets.Unicode("").tag(sync=True)

    def __init__(
        self,
        scene: Scene | str | os.PathLike = "default",
        size: tuple[int, int] | None = None,
        settings: SSOSettings | None = None,
        camera: Camera | None = None,
        mode: str = "final",
        reference: Any = None,
    ):
        from ..api import _as_scene, _check_settings, _check_size, _check_type

        _check_type(camera, "camera", Camera, "pass a Camera(eye, target) or leave camera out")
        scene = _as_scene(scene)
        ref = ReferenceFrame(reference) if reference is not None else None
        size = _check_size(size if size is not None else (ref.size if ref else DEFAULT_SIZE))
        check_reference_size(ref, size)
        settings = _check_settings(settings) if settings is not None else SSOSettings()
        check_mode(view_mode(mode), ref is not None)
        if camera is None:
            camera = (ref.camera(scene) if ref else None) or frame_camera(scene, size)
        super().__init__()  # checked first: a refused viewer opens no widget in the page
        self._send_lock = threading.RLock()
        self.scene, self._reference = scene, ref
        try:
            self._session = LiveSession(
                scene, camera, settings, size, mode, ref, self._on_frame, self._on_error
            )
        except BaseException:
            super().close()
            raise
        self.modes = [{"key": m.key, "label": f"{m.key}: {m.label}"} for m in self._session.modes]
        self.mode = mode
        self.controls = form.controls(settings, scene.diagonal)
        self.presets = list(PRESETS)
        self._show_settings()
        self.on_msg(self._on_message)
        self.observe(self._on_mode, names="mode")

    # -- from Python --------------------------------------------------------------------------
    @property
    def settings(self) -> SSOSettings:
        return self._session.settings

    @settings.setter
    def settings(self, settings: SSOSettings) -> None:
        """Take ``settings`` (an SSOSettings or a dict as ``render_scene`` takes; checked)."""
        from ..api import _check_settings

        self._session.set_settings(_check_settings(settings))
        self._show_settings()

    def set(self, key: str, value: Any) -> None:
        """Set one setting by its key (``"mid.dmax"``, ``"transfer"``), as its control does."""
        self.settings = form.apply(self.settings, key, value)

    def orbit(self, dx: float, dy: float) -> None:
        """Orbit as a left drag of (dx, dy) image pixels does."""
        self._session.orbit(dx, dy)

    def pan(self, dx: float, dy: float) -> None:
        """Pan as a middle (or shift + left) drag of (dx, dy) image pixels does."""
        self._session.pan(dx, dy)

    def zoom(self, steps: float) -> None:
        """Zoom as ``steps`` notches of the wheel do (> 0: closer)."""
        self._session.zoom(steps)

    @property
    def camera(self) -> Camera:
        """The camera of the newest request (what :func:`~obscurances.render_scene` takes)."""
        return self._session.camera()

    @camera.setter
    def camera(self, camera: Camera) -> None:
        if not isinstance(camera, Camera):
            raise SettingsError(
                f"camera must be a Camera, not {type(camera).__name__}",
                "pass a Camera(eye, target), e.g. the one a Maps' viewer.camera gave",
            )
        self._session.set_camera(camera)

    def wait(self, timeout: float = WAIT_S) -> Frame:
        """Block until the newest request's frame is rendered; return it (:class:`Frame`)."""
        return self._session.wait(timeout)

    def picture(self) -> Picture:
        """The newest frame, as shown, as a :class:`~obscurances.maps.Picture` (PNG in a cell)."""
        return Picture(self.wait().image)

    def maps(self) -> Maps:
        """The maps of the current camera and settings, rendered offscreen by
        :func:`~obscurances.render_scene` (what ``render`` would write)."""
        from ..api import render_scene

        return render_scene(
            self.scene, size=self._session.size, settings=self.settings, camera=self.camera
        )

    def close(self) -> None:
        """Stop the worker, release its GL objects and close the widget (also on deletion)."""
        session = getattr(self, "_session", None)  # None: refused before it was made
        if session is not None:
            session.close()
        super().close()

    # -- from the browser ---------------------------------------------------------------------
    def _on_message(self, widget: Any, content: dict, buffers: Any) -> None:
        if not isinstance(content, dict):
            return
        kind = content.get("kind")
        try:
            if kind in ("orbit", "pan"):
                getattr(self._session, kind)(content["dx"], content["dy"])  # bounded there
            elif kind == "zoom":
                self._session.zoom(content["steps"])
            elif kind == "set":
                self.set(str(content["key"]), content["value"])
                self._say("")
            elif kind == "preset":  # "default" is the reset to defaults
                self.settings = SSOSettings.preset(str(content["name"]))
                self._say("")
            elif kind == "mode":
                self.mode = str(content["key"])
            elif kind == "frame_all":
                self._session.frame_all()
        except (SettingsError, ObscuranceError) as exc:
            self._say(str(exc))
            self._show_settings()  # the controls go back to the values in use
        except (KeyError, TypeError, ValueError) as exc:
            self._say(f"bad message from the browser ({type(exc).__name__}: {exc})")

    def _on_mode(self, change: dict) -> None:
        """``viewer.mode = key`` (or the browser's menu): an unknown mode, or a compare mode
        without a reference, puts the old one back and raises :class:`SettingsError`."""
        try:
            self._session.set_mode(change["new"])
        except SettingsError:
            self.mode = change["old"]
            raise

    # -- to the browser (the worker thread calls these) ---------------------------------------
    def _show_settings(self) -> None:
        s = self.settings
        with self._sending():
            self.values = form.values(s)
            self.disabled = form.unused(s)
            self.settings_version = self._session.version

    def _on_frame(self, frame: Frame) -> None:
        note = frame.reference_stats
        ref = self._reference
        if not note and ref is not None and not ref.same_view(frame.camera):
            note = "the camera moved off the reference's view: the compare views would differ"
        passes = {k: round(v, 2) for k, v in frame.timings_ms.items()}
        h, w = frame.image.shape[:2]
        with self._sending():
            self.frame = png_bytes(frame.image)
            self.frame_version = frame.version
            self.readout = {
                "frame_ms": round(frame.frame_ms, 2),
                "sso_ms": round(sum(frame.timings_ms.values()), 2),
                "passes_ms": passes,
                "size": f"{w}x{h}",
                "mode": frame.mode,
                "camera": "camera: " + _flags(frame.camera),
                "note": note,
            }
            self.error = ""

    def _on_error(self, message: str) -> None:
        self._say(message)

    def _say(self, message: str) -> None:
        with self._sending():
            self.error = message

    @contextlib.contextmanager
    def _sending(self) -> Iterator[None]:
        """Trait changes sent as one message, one thread at a time: the worker thread sends
        frames while the kernel's thread sends settings, and ipywidgets' hold_sync is not made
        for two threads at once."""
        with self._send_lock, self.hold_sync():
            yield


def _flags(camera: Camera) -> str:
    """The render flags of ``camera`` (as the window prints them at exit)."""
    from ..viewer.controls import ViewCamera

    return ViewCamera(camera).flags()
