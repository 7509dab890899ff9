"""The viewer's window: a GLFW window with one OpenGL 4.5 core context, wrapped for moderngl by
:func:`obscurances.gl.create_context` (``window=True``), shared by the
:class:`~obscurances.renderer.Renderer`, the display pass (:mod:`.modes`) and Dear ImGui
(imgui-bundle's GLFW and OpenGL 3 backends). Every frame the renderer recomputes all passes at
the framebuffer's size, so what the window shows is exactly what ``render`` writes.
"""

from __future__ import annotations

import ctypes
import os
import sys
import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np

from ..animation import Animation, FixedBoundsScene
from ..api import frame_camera
from ..camera import Camera
from ..errors import GLUnavailableError, ObscuranceError, SettingsError
from ..scene import Scene
from ..settings import SSOSettings
from .capture import save_png, write_f12
from .controls import Controls, ViewCamera
from .modes import ViewPass, check_mode, view_mode
from .panel import Panel, panel_label
from .reference import ReferenceMaps, reference_stats
from .replay import Replay, short

NO_DISPLAY = "no display: set DISPLAY or run under xvfb-run"


def _import_window_libs() -> tuple[Any, Any]:
    try:
        import imgui_bundle  # noqa: F401  (first: points pyGLFW at imgui-bundle's libglfw)
        from imgui_bundle import imgui
    except ImportError:
        raise ObscuranceError(
            "the viewer needs the imgui-bundle package", "pip install 'obscurances[viewer]'"
        ) from None
    try:
        import glfw
    except ImportError:
        raise ObscuranceError(
            "the viewer needs the glfw package", "pip install 'obscurances[viewer]'"
        ) from None
    return glfw, imgui


def _open_window(glfw: Any, size: tuple[int, int], title: str, vsync: bool) -> Any:
    """A GLFW window with a current OpenGL 4.5 core context, or the error that says why not."""
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        raise ObscuranceError(
            NO_DISPLAY, "e.g. xvfb-run -s '-screen 0 1280x1024x24' obscurances view"
        )
    glfw.ERROR_REPORTING = "raise"
    try:
        if sys.platform.startswith("linux") and hasattr(glfw, "PLATFORM_X11"):
            glfw.init_hint(glfw.PLATFORM, glfw.PLATFORM_X11)  # moderngl wraps GLX contexts
        if not glfw.init():
            raise glfw.GLFWError("glfwInit failed")
    except glfw.GLFWError as exc:
        raise ObscuranceError(
            f"{NO_DISPLAY} ({short(exc)})",
            "check that the X server named by DISPLAY is running",
        ) from None
    try:
        glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 4)
        glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 5)
        glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
        glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
        glfw.window_hint(glfw.RESIZABLE, True)
        window = glfw.create_window(size[0], size[1], title, None, None)
        if not window:  # no GLFW error raised, no window either (an X server's size limit)
            raise glfw.GLFWError(f"no window of {size[0]}x{size[1]} was made")
    except glfw.GLFWError as exc:
        raise GLUnavailableError(
            f"no OpenGL 4.5 core window could be created ({short(exc)})",
            "use a GPU driver or Mesa (llvmpipe) with OpenGL 4.5, or a smaller --size",
        ) from None
    glfw.make_context_current(window)
    glfw.swap_interval(1 if vsync else 0)
    # From here on a GLFW error (say, from ImGui's clipboard or cursor calls) is a warning.
    glfw.ERROR_REPORTING = "warn"
    return window


class Viewer:
    """Live SSO of ``scene`` in a window, seen from ``camera``, with a panel of every setting.

    ``size``: the window's; ``view``: the initial view mode; ``reference``: a frame for the
    compare views; ``replay``: events of :func:`~.replay.load_replay`; ``animate``: move parts
    as ``animate`` does; ``frames``: draw that many frames and return (None: until closed);
    ``screenshot``: where :meth:`run` writes what the window shows last (F12 writes beside it);
    ``hide_ui``: start without the panel; ``settings_path``: the panel's Save and Load file.
    """

    HISTORY = 120

    def __init__(
        self,
        scene: Scene,
        camera: Camera,
        settings: SSOSettings,
        *,
        size: tuple[int, int] = (800, 600),
        view: str = "final",
        reference: ReferenceMaps | None = None,
        replay: dict[int, list[dict[str, Any]]] | None = None,
        animate: bool = False,
        frames: int | None = None,
        screenshot: str | os.PathLike | None = None,
        hide_ui: bool = False,
        settings_path: str | os.PathLike | None = None,
    ):
        self.glfw, self.imgui = None, None
        self.window = None
        self.renderer = None
        self._imgui_ready = False
        self.size, self.frames, self.animate = tuple(size), frames, animate
        self.screenshot = Path(screenshot) if screenshot else None
        self.settings = settings.validate()
        self.defaults = SSOSettings(temporal=True)  # a live view accumulates
        self.reference = reference
        self.view_mode = check_mode(view_mode(view), reference is not None)
        self.replay_events = replay or {}
        self._set_scene(scene)
        self.cam = ViewCamera(camera)

        self.deterministic = frames is not None or bool(self.replay_events)
        self.show_ui = not hide_ui
        self.paused = False
        self.anim_time = 0.0
        self.error = ""
        self.error_source = ""
        self.status = ""
        self.status_until = 0.0
        self.settings_path = str(settings_path or "obscurances-settings.toml")
        self.pending_drops: list[str] = []
        self.want_f12 = False
        self.want_reload = False
        self.frame_ms: deque[float] = deque(maxlen=self.HISTORY)
        self.wall_ms: deque[float] = deque(maxlen=self.HISTORY)
        self.pass_ms: dict[str, float] = {}
        self.error_gain = 4.0
        self.ref_stats = ""
        self._last_time = None
        self._frame_no = 0
        self._drawn: tuple | None = None  # the last drawn frame's _still_key
        try:
            self._open()
        except BaseException:
            self.close()
            raise

    # -- scene ---------------------------------------------------------------------------------
    def _set_scene(self, scene: Scene) -> None:
        self.animation = Animation(scene) if self.animate else None
        self.scene = (
            FixedBoundsScene.of(scene) if self.animation is None else self.animation.scene_at(0.0)
        )
        self.scene_name = scene.name
        self.triangles = self.scene.triangle_count

    def _load_dropped(self, path: str) -> None:
        from ..loaders import load_scene

        try:
            scene = load_scene(path)
        except ObscuranceError as exc:
            self.fail(f"could not load '{path}': {exc}")
            return
        except Exception as exc:  # a loader bug must not close the window
            self.fail(f"could not load '{path}': {short(exc)}")
            return
        self._set_scene(scene)
        self.cam = ViewCamera(frame_camera(scene, self.fb_size, self.cam.fov))
        self.glfw.set_window_title(self.window, f"obscurances view - {scene.name}")
        self.note(f"loaded {scene.name}: {scene.triangle_count:,} triangles")
        self.error = ""

    def fail(self, message: str, source: str = "") -> None:
        """Show ``message`` in the overlay until dismissed (printed once on stderr)."""
        if message != self.error:
            print(f"obscurances view: {message}", file=sys.stderr)
        self.error, self.error_source = message, source

    def note(self, message: str, seconds: float = 4.0) -> None:
        self.status = message
        self.status_until = time.monotonic() + seconds
        print(f"obscurances view: {message}", file=sys.stderr)

    # -- window and GL -------------------------------------------------------------------------
    def _open(self) -> None:
        glfw, imgui = _import_window_libs()
        self.glfw, self.imgui = glfw, imgui
        title = f"obscurances view - {self.scene_name}"
        self.window = _open_window(glfw, self.size, title, vsync=not self.deterministic)

        from ..gl import create_context
        from ..renderer import Renderer

        self.ctx = create_context(window=True)
        self.renderer = Renderer(self.ctx)
        self.view_pass = ViewPass(
            self.ctx, self.reference.obscurance if self.reference is not None else None
        )
        self.controls = Controls(glfw)
        self.replay = Replay(self.replay_events, glfw)
        self.panel = Panel(self, imgui)

        # Dear ImGui on the same context; events are forwarded by our callbacks below.
        self.addr = ctypes.cast(self.window, ctypes.c_void_p).value
        imgui.create_context()
        imgui.get_io().set_ini_filename(None)  # no imgui.ini in the working folder
        imgui.backends.glfw_init_for_opengl(self.addr, False)
        imgui.backends.opengl3_init("#version 450 core")
        self._imgui_ready = True
        for setter, callback in (
            (glfw.set_cursor_pos_callback, self._cb_cursor),
            (glfw.set_mouse_button_callback, self._cb_mouse),
            (glfw.set_scroll_callback, self._cb_scroll),
            (glfw.set_key_callback, self._cb_key),
            (glfw.set_char_callback, self._cb_char),
            (glfw.set_window_focus_callback, self._cb_focus),
            (glfw.set_cursor_enter_callback, self._cb_enter),
            (glfw.set_drop_callback, self._cb_drop),
        ):
            setter(self.window, callback)

    @property
    def fb_size(self) -> tuple[int, int]:
        if self.window is None:
            return self.size
        w, h = self.glfw.get_framebuffer_size(self.window)
        return int(w), int(h)

    def close(self) -> None:
        if self._imgui_ready:
            self.imgui.backends.opengl3_shutdown()
            self.imgui.backends.glfw_shutdown()
            self.imgui.destroy_context()
            self._imgui_ready = False
        if self.renderer is not None:
            self.renderer.release()
            self.view_pass.release()
            self.renderer = None
        if self.glfw is not None:
            if self.window is not None:
                self.glfw.destroy_window(self.window)
                self.window = None
            self.glfw.terminate()

    # -- GLFW callbacks: to ImGui first, then to the camera unless ImGui wants the input -------
    def _ui_wants_mouse(self) -> bool:
        return self.show_ui and self.imgui.get_io().want_capture_mouse

    def _ui_wants_keyboard(self) -> bool:
        return self.show_ui and self.imgui.get_io().want_capture_keyboard

    def _cb_cursor(self, window, x, y) -> None:
        self.imgui.backends.glfw_cursor_pos_callback(self.addr, x, y)
        self.on_cursor(x, y)

    def _cb_mouse(self, window, button, action, mods) -> None:
        self.imgui.backends.glfw_mouse_button_callback(self.addr, button, action, mods)
        if action == self.glfw.PRESS and self._ui_wants_mouse():
            return
        self.on_mouse(button, action, mods)

    def _cb_scroll(self, window, dx, dy) -> None:
        self.imgui.backends.glfw_scroll_callback(self.addr, dx, dy)
        if not self._ui_wants_mouse():
            self.on_scroll(dy)

    def _cb_key(self, window, key, scancode, action, mods) -> None:
        self.imgui.backends.glfw_key_callback(self.addr, key, scancode, action, mods)
        if action == self.glfw.PRESS and self._ui_wants_keyboard():
            return
        self.on_key(key, action, mods)

    def _cb_char(self, window, codepoint) -> None:
        self.imgui.backends.glfw_char_callback(self.addr, codepoint)

    def _cb_focus(self, window, focused) -> None:
        self.imgui.backends.glfw_window_focus_callback(self.addr, int(focused))

    def _cb_enter(self, window, entered) -> None:
        self.imgui.backends.glfw_cursor_enter_callback(self.addr, int(entered))

    def _cb_drop(self, window, paths) -> None:
        self.pending_drops.extend(paths)

    # -- input (also what the replay drives) ---------------------------------------------------
    def on_mouse(self, button: int, action: int, mods: int) -> None:
        self.controls.mouse(button, action, mods)

    def on_cursor(self, x: float, y: float) -> None:
        height = self.glfw.get_window_size(self.window)[1]
        self.controls.move(x, y, self.cam, height)

    def on_scroll(self, steps: float) -> None:
        self.cam.zoom(steps, 1e-4 * self.scene.diagonal)

    def on_key(self, key: int, action: int, mods: int) -> None:
        if not self.controls.key(key, action, mods):
            return
        glfw = self.glfw
        if key == glfw.KEY_ESCAPE:
            glfw.set_window_should_close(self.window, True)
        elif key == glfw.KEY_F:
            self.frame_all()
        elif key == glfw.KEY_F5:
            self.want_reload = True
        elif key == glfw.KEY_F12:
            self.want_f12 = True
        elif key == glfw.KEY_P and self.animation is not None:
            self.paused = not self.paused
            self.note("animation paused" if self.paused else "animation running", 2.0)
        elif key == glfw.KEY_H:
            self.show_ui = not self.show_ui

    def frame_all(self) -> None:
        w, h = self.fb_size
        self.cam.frame(self.scene.bounds, w / max(h, 1))

    def apply(self, settings: SSOSettings) -> bool:
        """Take ``settings`` if they validate; otherwise show why and keep the old ones."""
        try:
            self.settings = settings.validate()
        except SettingsError as exc:
            self.fail(str(exc.worded(panel_label)), "settings")
            return False
        if self.error_source == "settings":
            self.error = ""
        return True

    # -- the frame -----------------------------------------------------------------------------
    def run(self) -> int:
        glfw = self.glfw
        captured = None
        while not glfw.window_should_close(self.window):
            self._frame_no += 1
            glfw.poll_events()
            quit_now, shots = self.replay.apply(self, self._frame_no)
            if quit_now:
                break
            final = self.frames is not None and self._frame_no >= self.frames
            image = self._frame(capture=bool(shots) or (final and self.screenshot is not None))
            for path in shots:
                self._save_png(image, Path(path))
            if final:
                captured = image
                break
        # Scripted: no black or stale screenshot with exit 0. A failed F5 is the one error that
        # leaves the window right (it keeps the previous shaders, as documented), so it is not one.
        if self.frames is not None and self.error and self.error_source != "reload":
            raise ObscuranceError(f"view {self.error}", "nothing was written; fix what it names")
        if self.screenshot is not None:
            if captured is None:
                captured = self._frame(capture=True)
            self._save_png(captured, self.screenshot)
        print(f"camera: {self.cam.flags()}")
        return 0

    def _advance(self) -> None:
        """Time, flight, a dropped file and the animation, before the frame is drawn."""
        now = time.perf_counter()
        wall = 1.0 / 30.0 if self._last_time is None else now - self._last_time
        self._last_time = now
        dt = 1.0 / 30.0 if self.deterministic else min(wall, 0.25)
        self.wall_ms.append(wall * 1e3)
        self.controls.fly_step(self.cam, dt, self.scene.diagonal)
        if self.pending_drops:
            path, self.pending_drops = self.pending_drops[-1], []
            self._load_dropped(path)
        if self.animation is not None:
            if not self.paused:
                self.anim_time += dt
            self.scene = self.animation.scene_at(self.anim_time)

    def _frame(self, capture: bool = False) -> np.ndarray | None:
        imgui = self.imgui
        self._advance()
        imgui.backends.opengl3_new_frame()
        imgui.backends.glfw_new_frame()
        imgui.new_frame()
        if self.show_ui:
            self.panel.draw()
            self.panel.overlay()

        size = self.fb_size
        ok = size[0] > 0 and size[1] > 0
        if ok and self.want_reload:
            self.want_reload = False
            self._reload_shaders(size)
        if ok:
            ok = self._render(size)
        self.ctx.screen.viewport = (0, 0, *size) if size[0] > 0 else (0, 0, 1, 1)
        self.ctx.screen.use()
        if ok:
            self.view_pass.draw(
                self.renderer, self.view_mode, self.camera_used, self.scene.diagonal,
                self.error_gain,
            )  # fmt: skip
        else:
            self.ctx.clear(0.0, 0.0, 0.0)
        imgui.render()
        imgui.backends.opengl3_render_draw_data(imgui.get_draw_data())

        image = self._read_window(size) if (capture or self.want_f12) and size[0] > 0 else None
        if self.want_f12:
            self.want_f12 = False
            if ok and image is not None:
                self._write_f12(image)
        self.glfw.swap_buffers(self.window)
        return image

    def _render(self, size: tuple[int, int]) -> bool:
        try:
            self.renderer.set_scene(self.scene)
            camera = self.cam.camera(self.scene.bounds)
            self.camera_used = camera
            if self._still_key(camera, size) == self._drawn and self._converged():
                return True  # a still view: the last frame's maps are this one's
            self._drawn = None  # until this frame is drawn
            self.renderer.render(camera, self.settings, size, timing=True)
        except ObscuranceError as exc:
            self.fail(str(exc), "render")
            return False
        except Exception as exc:  # a GL error must not close the window
            self.fail(f"render failed: {short(exc)}", "render")
            return False
        if self.error_source == "render":
            self.error = ""
        self._drawn = self._still_key(camera, size)  # the G-buffer's generation as drawn
        self.pass_ms = dict(self.renderer.timings_ms)
        self.frame_ms.append(sum(self.pass_ms.values()))
        if self.view_mode.needs_reference and self._frame_no % 15 == 1:
            self.ref_stats = reference_stats(self.renderer, self.reference, size, camera)
        return True

    def _still_key(self, camera, size: tuple[int, int]) -> tuple:
        """What a frame is drawn from: renderer (F5 makes another), scene and its generation,
        camera matrices, settings, size. Equal keys, equal maps: a still view is not redrawn
        (the window is, every frame, panel and all)."""
        matrices = (camera.view().tobytes(), camera.projection(size[0] / size[1]).tobytes())
        generation = self.renderer.gbuffer.generation
        return (self.renderer, self.scene, generation, matrices, self.settings, tuple(size))

    def _converged(self) -> bool:
        """Final without temporal accumulation, or once its history is temporal_frames long."""
        s = self.settings
        return not s.temporal or self.renderer.frame >= s.temporal_frames - 1

    def _read_window(self, size: tuple[int, int]) -> np.ndarray:
        w, h = size
        data = self.ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        return np.flipud(np.frombuffer(data, np.uint8).reshape(h, w, 3)).copy()

    def _save_png(self, image: np.ndarray | None, path: Path) -> None:
        save_png(image, path)

    def _write_f12(self, image: np.ndarray) -> None:
        try:
            folder = write_f12(self.renderer.read_maps(self.settings), image, self.screenshot)
        except ObscuranceError as exc:
            self.fail(str(exc))
            return
        self.note(f"wrote {folder}/ (window.png, final.png ... maps.npz)")

    def _reload_shaders(self, size: tuple[int, int]) -> None:
        """F5: a new Renderer compiles every program from disk; the old one stays on failure."""
        from ..gl import SHADER_DIR_ENV
        from ..renderer import Renderer

        new = Renderer(self.ctx)
        try:
            views = self.view_pass.reloaded()
        except Exception as exc:
            new.release()
            self.fail(f"shader reload failed, kept the previous shaders: {short(exc)}", "reload")
            return
        try:
            new.set_scene(self.scene)
            new.render(self.cam.camera(self.scene.bounds), self.settings, size)
        except Exception as exc:
            new.release()
            views.clear()
            self.fail(f"shader reload failed, kept the previous shaders: {short(exc)}", "reload")
            return
        self.renderer.release()
        self.renderer = new
        self.view_pass.use_programs(views)
        where = os.environ.get(SHADER_DIR_ENV) or "the package"
        self.error = ""
        self.note(f"shaders reloaded from {where}")
