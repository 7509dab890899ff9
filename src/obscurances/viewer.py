"""``obscurances view``: Screen Space Obscurances live in a window, every setting on a panel.

A GLFW window holds one OpenGL 4.5 core context, wrapped for moderngl by
:func:`obscurances.gl.create_context` (``window=True``); the :class:`~obscurances.renderer.Renderer`
and Dear ImGui (imgui-bundle's GLFW and OpenGL 3 backends) share it. Every frame the renderer
recomputes all passes at the window's framebuffer size and ``view.frag`` draws the chosen view
mode's texture to the window, so what the window shows is exactly what ``render`` writes.

Controls: left drag orbits, middle or shift + left drag pans, the wheel zooms, the right button
held flies (mouse to look, W A S D to move, Q E down and up, shift faster); F frames the scene,
F5 reloads the shaders from disk (``OBSCURANCES_SHADER_DIR`` points at a folder that replaces the
package's), F12 writes the window and the frame's maps, P pauses ``--animate``, H hides the
panel, Esc quits. Dropping a model file on the window loads it.

Headless use (tests, screenshots): ``--frames N --screenshot FILE.png [--hide-ui]`` renders N
frames, writes what the window shows and exits; ``--replay FILE.json`` applies scripted events
(see :func:`load_replay`) at given frames.

Needs the ``viewer`` extra (``pip install 'obscurances[viewer]'``: glfw and imgui-bundle) and a
display; under a headless X server run ``xvfb-run -s '-screen 0 1280x1024x24' obscurances view``.
"""

from __future__ import annotations

import argparse
import ctypes
import dataclasses
import enum
import json
import math
import os
import sys
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .animation import Animation, FixedBoundsScene
from .api import frame_camera
from .camera import Camera, auto_camera
from .errors import GLUnavailableError, ObscuranceError, SettingsError
from .scene import Scene
from .settings import BANDS, BandSettings, SSOSettings, _range_text, flag_name
from .settings_io import load_settings, save_settings

__all__ = ["VIEW_MODES", "ViewCamera", "add_view_parser", "load_replay", "main", "run_view"]

NO_DISPLAY = "no display: set DISPLAY or run under xvfb-run"


# ----------------------------------------------------------------------------------------------
# View modes
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ViewMode:
    """What the window shows: a renderer texture (``source``) through ``view.frag``'s ``kind``."""

    key: str
    label: str
    kind: str  # VIEW_<kind> in view.frag
    source: str  # final | combined | low | mid | high | position | normal
    needs_reference: bool = False


VIEW_MODES: tuple[ViewMode, ...] = (
    ViewMode("final", "final image", "LINEAR_RGB", "final"),
    ViewMode("obscurance", "combined obscurance", "FACTOR_A", "combined"),
    ViewMode("bleeding", "obscurance with colour bleeding", "FACTOR_RGB", "combined"),
    ViewMode("low", "low-frequency band", "FACTOR_A", "low"),
    ViewMode("mid", "mid-frequency band", "FACTOR_A", "mid"),
    ViewMode("high", "high-frequency band", "FACTOR_A", "high"),
    ViewMode("position", "camera-space position (0.5 + p / diagonal)", "POSITION", "position"),
    ViewMode("normal", "camera-space normal (0.5 + n / 2)", "NORMAL", "normal"),
    ViewMode("albedo", "albedo", "ALBEDO", "position"),
    ViewMode("depth", "depth (near white, far black)", "DEPTH", "position"),
    ViewMode("sso", "compare: SSO obscurance", "FACTOR_A", "combined", True),
    ViewMode("reference", "compare: reference", "REFERENCE", "combined", True),
    ViewMode("error", "compare: SSO - reference (red: SSO brighter)", "ERROR", "combined", True),
)
_VIEW_KINDS = (
    "LINEAR_RGB",
    "FACTOR_RGB",
    "FACTOR_A",
    "POSITION",
    "NORMAL",
    "DEPTH",
    "ALBEDO",
    "REFERENCE",
    "ERROR",
)
VIEW_DEFINES = {f"VIEW_{k}": i for i, k in enumerate(_VIEW_KINDS)}


def _mode(key: str) -> ViewMode:
    for m in VIEW_MODES:
        if m.key == key:
            return m
    raise SettingsError(
        f"unknown view mode '{key}'", f"use one of {', '.join(m.key for m in VIEW_MODES)}"
    )


# ----------------------------------------------------------------------------------------------
# Command line
# ----------------------------------------------------------------------------------------------
def _configure_parser(p: argparse.ArgumentParser) -> None:
    from .cli import _add_scene_arguments

    _add_scene_arguments(p)  # SCENE_OR_MODEL, --size (the window), camera and every setting
    v = p.add_argument_group("viewer")
    if not any("--settings" in a.option_strings for a in p._actions):  # cli may add it for all
        v.add_argument(
            "--settings",
            metavar="FILE.toml",
            help="start from a settings file (the panel's Save writes one); flags given "
            "beside it override it",
        )
    v.add_argument(
        "--view",
        default="final",
        choices=[m.key for m in VIEW_MODES],
        help="initial view mode; default final",
    )
    v.add_argument(
        "--reference",
        metavar="FILE.npz",
        help="a reference maps.npz (an 'obscurance' (H, W) array, optionally 'view' "
        "and 'projection') for the compare views",
    )
    v.add_argument(
        "--animate",
        action="store_true",
        help="move objects every frame, as 'obscurances animate' does (obscurances.animation: "
        "the default scene's sphere rolls along the red wall, slide's box slides off its wall; "
        "other scenes get an orbiting sphere); the camera stays yours; P pauses",
    )
    h = p.add_argument_group("headless and scripted runs")
    h.add_argument(
        "--frames",
        type=int,
        metavar="N",
        help="render N frames, write --screenshot and exit 0 (default: run until closed)",
    )
    h.add_argument(
        "--screenshot",
        metavar="FILE.png",
        help="write what the window shows on exit; F12 writes its folders beside it",
    )
    h.add_argument("--hide-ui", action="store_true", help="start without the panel and overlay")
    h.add_argument(
        "--replay",
        metavar="FILE.json",
        help="scripted events applied at given frames (see obscurances.viewer)",
    )


def add_view_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``view`` command to the CLI's subparsers; dispatch it with :func:`run_view`."""
    p = subparsers.add_parser(
        "view",
        help="open a window with live SSO and a panel of every setting",
        description="Live Screen Space Obscurances in a window. Left drag orbits, middle or "
        "shift drag pans, wheel zooms, right button + WASD flies, F frames, F5 "
        "reloads shaders, F12 writes a screenshot and maps.npz, P pauses, H hides "
        "the panel, Esc quits; drop a model file on the window to load it.",
    )
    _configure_parser(p)
    return p


def _settings_from_args(args: argparse.Namespace) -> SSOSettings:
    """cli.settings_from_args, which starts from ``--settings FILE`` when given; a live view is
    a sequence of frames, so temporal accumulation is on unless ``--no-temporal``."""
    from .cli import settings_from_args

    return settings_from_args(args, sequence=True)


def run_view(args: argparse.Namespace) -> int:
    """Run ``obscurances view``; raises :class:`ObscuranceError` for any user error."""
    if args.frames is not None and args.frames < 1:
        raise SettingsError(f"--frames {args.frames} must be at least 1", "give a positive count")
    if args.screenshot and Path(args.screenshot).suffix.lower() != ".png":
        raise ObscuranceError(
            f"--screenshot '{args.screenshot}' is not a .png path",
            "give a file name ending in .png",
        )
    viewer = Viewer(args)
    try:
        return viewer.run()
    finally:
        viewer.close()


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m obscurances.viewer [SCENE] [options]``: ``obscurances view``."""
    from .cli import main as cli_main

    return cli_main(["view", *(sys.argv[1:] if argv is None else argv)])


# ----------------------------------------------------------------------------------------------
# Camera control (pure NumPy: no window needed)
# ----------------------------------------------------------------------------------------------
def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation of ``v`` about unit ``axis`` by ``angle`` radians."""
    c, s = math.cos(angle), math.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * np.dot(axis, v) * (1.0 - c)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


class ViewCamera:
    """Orbit / pan / zoom / fly state around a target, with a fixed world ``up``.

    Mouse amounts are in window pixels (y down, as GLFW reports them). The viewing direction never
    comes closer than :attr:`MIN_POLE_DEG` to ``up`` so that the look-at matrix stays defined.
    """

    RAD_PER_PX = 0.006
    ZOOM_PER_STEP = 0.85
    MIN_POLE_DEG = 2.0

    def __init__(self, camera: Camera):
        self.eye = np.asarray(camera.eye, np.float64)
        self.target = np.asarray(camera.target, np.float64)
        self.up = _unit(np.asarray(camera.up, np.float64))
        self.fov = float(camera.fov)

    @property
    def distance(self) -> float:
        return float(np.linalg.norm(self.eye - self.target))

    @property
    def forward(self) -> np.ndarray:
        return _unit(self.target - self.eye)

    @property
    def right(self) -> np.ndarray:
        return _unit(np.cross(self.forward, self.up))

    def camera(self, bounds: np.ndarray | None = None) -> Camera:
        cam = Camera(tuple(self.eye), tuple(self.target), tuple(self.up), self.fov)
        return cam if bounds is None else cam.with_clip_planes(bounds)

    def orbit(self, dx: float, dy: float) -> None:
        """Turn the eye about the target: the scene follows the mouse (drag down: see the top)."""
        offset = self.eye - self.target
        v = _rotate(offset, self.up, -dx * self.RAD_PER_PX)
        right = _unit(np.cross(-v, self.up))
        pitched = _rotate(v, right, -dy * self.RAD_PER_PX)
        if abs(np.dot(_unit(pitched), self.up)) < math.cos(math.radians(self.MIN_POLE_DEG)):
            v = pitched
        self.eye = self.target + v

    def pan(self, dx: float, dy: float, height_px: float) -> None:
        """Slide eye and target so that the point at the target follows the mouse."""
        per_px = 2.0 * self.distance * math.tan(math.radians(self.fov) / 2.0) / max(height_px, 1.0)
        cam_up = np.cross(self.right, self.forward)
        move = (-dx * self.right + dy * cam_up) * per_px
        self.eye = self.eye + move
        self.target = self.target + move

    def zoom(self, steps: float, min_distance: float = 1e-6) -> None:
        """Move the eye toward the target (steps > 0) or away from it."""
        d = max(self.distance * self.ZOOM_PER_STEP**steps, min_distance)
        self.eye = self.target - self.forward * d

    def look(self, dx: float, dy: float) -> None:
        """Fly mode: turn the viewing direction about the eye."""
        d = self.distance
        f = _rotate(self.forward, self.up, -dx * self.RAD_PER_PX)
        right = _unit(np.cross(f, self.up))
        pitched = _rotate(f, right, -dy * self.RAD_PER_PX)
        if abs(np.dot(pitched, self.up)) < math.cos(math.radians(self.MIN_POLE_DEG)):
            f = pitched
        self.target = self.eye + f * d

    def fly(self, forward: float, right: float, up: float, distance: float) -> None:
        """Fly mode: move eye and target together by ``distance`` along the given mix."""
        v = forward * self.forward + right * self.right + up * self.up
        n = np.linalg.norm(v)
        if n > 0:
            v = v / n * distance
            self.eye = self.eye + v
            self.target = self.target + v

    def frame(self, bounds: np.ndarray, aspect: float) -> None:
        """Frame the bounding box, keeping the current viewing direction."""
        cam = auto_camera(
            bounds, fov=self.fov, aspect=aspect, direction=tuple(-self.forward), up=tuple(self.up)
        )
        self.eye, self.target = np.asarray(cam.eye), np.asarray(cam.target)

    def flags(self) -> str:
        """The render flags that reproduce this camera."""

        def v3(v: np.ndarray) -> str:
            return ",".join(f"{x:.6g}" for x in v)

        return (
            f"--eye {v3(self.eye)} --target {v3(self.target)} --up {v3(self.up)} "
            f"--fov {self.fov:.6g}"
        )


def camera_from_matrices(
    view: np.ndarray,
    projection: np.ndarray,
    target_distance: float,
) -> Camera:
    """The :class:`Camera` of an OpenGL view and projection matrix (as stored in maps.npz)."""
    view = np.asarray(view, np.float64)
    r, t = view[:3, :3], view[:3, 3]
    eye = -r.T @ t
    forward, up = -r[2], r[1]
    for axis in ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):  # a world axis that gives the same view
        if abs(np.dot(axis, r[0])) < 1e-5 and np.dot(axis, up) > 0:
            up = np.asarray(axis)
            break
    fov = math.degrees(2.0 * math.atan(1.0 / float(projection[1, 1])))
    return Camera(tuple(eye), tuple(eye + forward * target_distance), tuple(up), fov)


# ----------------------------------------------------------------------------------------------
# Reference maps
# ----------------------------------------------------------------------------------------------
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


# ----------------------------------------------------------------------------------------------
# Replay files
# ----------------------------------------------------------------------------------------------
REPLAY_ACTIONS = (
    "drag",
    "mouse",
    "key",
    "scroll",
    "set",
    "view",
    "drop",
    "resize",
    "screenshot",
    "wait_for",
    "quit",
)


def load_replay(path: str | os.PathLike) -> dict[int, list[dict[str, Any]]]:
    """Read a replay file: a JSON list of events, each ``{"frame": N, ACTION: VALUE}``.

    Events of frame N (1 = the first frame) are applied in file order before that frame is drawn,
    except ``screenshot``, which writes the image of that frame. Actions:

    - ``"drag": {"button": "left"|"middle"|"right", "from": [x, y], "to": [x, y], "steps": 8,
      "mods": ["shift"]}`` - press, move and release (window pixels, y down), as the mouse would.
    - ``"mouse": {"button": ..., "action": "press"|"release"|"move", "pos": [x, y]}``.
    - ``"key": "F12"`` (a tap) or ``{"key": "W", "action": "press"|"release"|"tap"}`` (GLFW key
      names: A-Z, F1-F12, ESCAPE, ...).
    - ``"scroll": 2`` - wheel steps (positive zooms in).
    - ``"set": {"low.enabled": false, "high.samples": 32, "transfer": "linear"}`` - settings.
    - ``"view": "obscurance"`` - the view mode.
    - ``"drop": "model.obj"`` or a list of paths - as if dropped on the window.
    - ``"resize": [w, h]`` - the window size.
    - ``"screenshot": "file.png"`` - what the window shows at the end of this frame.
    - ``"wait_for": "file"`` or ``{"path": "file", "timeout": 30}`` - block until it exists.
    - ``"quit": true``.
    """
    p = Path(path)
    try:
        events = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ObscuranceError(f"replay file '{p}' does not exist", "check the path") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ObscuranceError(
            f"replay file '{p}' is not readable JSON ({exc})", "write it as a JSON list of events"
        ) from None
    if not isinstance(events, list):
        raise ObscuranceError(f"replay file '{p}' is not a JSON list", "write [{...}, ...]")
    out: dict[int, list[dict[str, Any]]] = {}
    for i, ev in enumerate(events):
        where = f"replay file '{p}': event {i}"
        if not isinstance(ev, dict):
            raise ObscuranceError(f"{where} is not an object", 'write {"frame": N, ACTION: VALUE}')
        frame = ev.get("frame")
        if not isinstance(frame, int) or isinstance(frame, bool) or frame < 1:
            raise ObscuranceError(f"{where} has no whole 'frame' >= 1", "give the frame number")
        actions = [k for k in ev if k != "frame"]
        if len(actions) != 1 or actions[0] not in REPLAY_ACTIONS:
            raise ObscuranceError(
                f"{where} must have exactly one action besides 'frame'",
                f"use one of {', '.join(REPLAY_ACTIONS)}",
            )
        out.setdefault(frame, []).append(
            {"action": actions[0], "value": ev[actions[0]], "where": where}
        )
    return out


# ----------------------------------------------------------------------------------------------
# The viewer
# ----------------------------------------------------------------------------------------------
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


def _short(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 300 else text[:297] + "..."


def _fmt(v: Any) -> str:
    if isinstance(v, enum.Enum):
        return v.name.lower()
    if isinstance(v, tuple):
        return ", ".join(f"{x:g}" for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return "unset" if v is None else str(v)


# Knobs whose slider is linear; every other wide range is logarithmic.
_LINEAR_KNOBS = {"angle", "bleeding", "bias"}


class Viewer:
    """The window, its GL context, the renderer, the panel and the input handling."""

    HISTORY = 120

    def __init__(self, args: argparse.Namespace):
        self.args = args
        self.glfw, self.imgui = None, None
        self.window = None
        self.renderer = None
        self._imgui_ready = False
        self._objects: list[Any] = []

        # Everything that can fail on user input, before a window opens.
        from .loaders import load_scene

        self.settings = _settings_from_args(args)
        self.defaults = SSOSettings(temporal=True)  # a live view accumulates
        self.view_mode = _mode(args.view)
        self.replay = load_replay(args.replay) if args.replay else {}
        self.reference = ReferenceMaps(args.reference) if args.reference else None
        self._check_mode(self.view_mode)
        scene = load_scene(args.scene)
        self._set_scene(scene, reset_camera=False)
        camera = frame_camera(scene, args.size, args.fov)
        ref_cam = self.reference.camera(scene) if self.reference else None
        if args.eye or args.target or args.up:
            camera = Camera(
                args.eye or camera.eye, args.target or camera.target, args.up or camera.up, args.fov
            )
        elif ref_cam is not None:
            camera = ref_cam
        self.cam = ViewCamera(camera)

        self.deterministic = args.frames is not None or bool(args.replay)
        self.show_ui = not args.hide_ui
        self.paused = False
        self.anim_time = 0.0
        self.error = ""
        self.error_source = ""
        self.status = ""
        self.status_until = 0.0
        self.settings_path = args.settings or "obscurances-settings.toml"
        self.keys_down: set[int] = set()
        self.drag: tuple[str, float, float] | None = None
        self.cursor = (0.0, 0.0)
        self.shift = False
        self.pending_drops: list[str] = []
        self.want_f12 = False
        self.want_reload = False
        self.frame_ms: deque[float] = deque(maxlen=self.HISTORY)
        self.wall_ms: deque[float] = deque(maxlen=self.HISTORY)
        self.pass_ms: dict[str, float] = {}
        self.error_gain = 4.0
        self.ref_stats = ""
        self._last_time = None
        self._bleeding_memory = self.settings.bleeding or 1.0
        self._frame_no = 0
        try:
            self._open_window()
        except BaseException:
            self.close()
            raise

    def _check_mode(self, mode: ViewMode) -> ViewMode:
        if mode.needs_reference and self.reference is None:
            raise SettingsError(
                f"view mode '{mode.key}' compares with a reference",
                "give --reference FILE.npz (a maps.npz or reference.npz)",
            )
        return mode

    # -- scene ---------------------------------------------------------------------------------
    def _set_scene(self, scene: Scene, reset_camera: bool = True) -> None:
        self.animation = Animation(scene) if self.args.animate else None
        self.scene = (
            FixedBoundsScene.of(scene) if self.animation is None else self.animation.scene_at(0.0)
        )
        self.scene_name = scene.name
        self.triangles = self.scene.triangle_count
        if reset_camera:
            self.cam = ViewCamera(frame_camera(scene, self.fb_size, self.cam.fov))

    def _load_dropped(self, path: str) -> None:
        from .loaders import load_scene

        try:
            scene = load_scene(path)
        except ObscuranceError as exc:
            self._fail(f"could not load '{path}': {exc}")
            return
        except Exception as exc:  # a loader bug must not close the window
            self._fail(f"could not load '{path}': {_short(exc)}")
            return
        self._set_scene(scene)
        self.glfw.set_window_title(self.window, f"obscurances view - {scene.name}")
        self._note(f"loaded {scene.name}: {scene.triangle_count:,} triangles")
        self.error = ""

    def _fail(self, message: str, source: str = "") -> None:
        """Show ``message`` in the overlay until dismissed (printed once on stderr)."""
        if message != self.error:
            print(f"obscurances view: {message}", file=sys.stderr)
        self.error, self.error_source = message, source

    def _note(self, message: str, seconds: float = 4.0) -> None:
        self.status = message
        self.status_until = time.monotonic() + seconds
        print(f"obscurances view: {message}", file=sys.stderr)

    # -- window and GL -------------------------------------------------------------------------
    def _open_window(self) -> None:
        glfw, imgui = _import_window_libs()
        self.glfw, self.imgui = glfw, imgui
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
                f"{NO_DISPLAY} ({_short(exc)})",
                "check that the X server named by DISPLAY is running",
            ) from None
        try:
            glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, 4)
            glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, 5)
            glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_CORE_PROFILE)
            glfw.window_hint(glfw.OPENGL_FORWARD_COMPAT, True)
            glfw.window_hint(glfw.RESIZABLE, True)
            w, h = self.args.size
            self.window = glfw.create_window(
                w, h, f"obscurances view - {self.scene_name}", None, None
            )
        except glfw.GLFWError as exc:
            raise GLUnavailableError(
                f"no OpenGL 4.5 core window could be created ({_short(exc)})",
                "use a GPU driver or Mesa (llvmpipe) with OpenGL 4.5",
            ) from None
        glfw.make_context_current(self.window)
        glfw.swap_interval(0 if self.deterministic else 1)
        # From here on a GLFW error (say, from ImGui's clipboard or cursor calls) is a warning.
        glfw.ERROR_REPORTING = "warn"

        from .gl import ProgramCache, create_context
        from .renderer import Renderer

        self.ctx = create_context(window=True)
        self.renderer = Renderer(self.ctx)
        self.view_programs = ProgramCache(self.ctx)
        self._view_vao = None
        self._view_program = None
        self._reference_texture = None
        if self.reference is not None:
            ref = np.ascontiguousarray(np.flipud(self.reference.obscurance), np.float32)
            tex = self.ctx.texture(self.reference.size, 1, ref.tobytes(), dtype="f4")
            tex.repeat_x = tex.repeat_y = False
            self._reference_texture = tex
        self._dummy_texture = self.ctx.texture(
            (1, 1), 1, np.ones(1, np.float32).tobytes(), dtype="f4"
        )

        # Dear ImGui on the same context; events are forwarded by our callbacks below.
        self.addr = ctypes.cast(self.window, ctypes.c_void_p).value
        imgui.create_context()
        imgui.get_io().set_ini_filename(None)  # no imgui.ini in the working folder
        imgui.backends.glfw_init_for_opengl(self.addr, False)
        imgui.backends.opengl3_init("#version 450 core")
        self._imgui_ready = True
        glfw.set_cursor_pos_callback(self.window, self._cb_cursor)
        glfw.set_mouse_button_callback(self.window, self._cb_mouse)
        glfw.set_scroll_callback(self.window, self._cb_scroll)
        glfw.set_key_callback(self.window, self._cb_key)
        glfw.set_char_callback(self.window, self._cb_char)
        glfw.set_window_focus_callback(self.window, self._cb_focus)
        glfw.set_cursor_enter_callback(self.window, self._cb_enter)
        glfw.set_drop_callback(self.window, self._cb_drop)
        glfw.set_framebuffer_size_callback(self.window, self._cb_fb_size)

    @property
    def fb_size(self) -> tuple[int, int]:
        if self.window is None:
            return tuple(self.args.size)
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
            self.view_programs.clear()
            for name in ("_view_vao", "_reference_texture", "_dummy_texture"):
                obj = getattr(self, name, None)
                if obj is not None:
                    obj.release()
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

    def _cb_fb_size(self, window, w, h) -> None:
        pass  # the next frame renders at glfw.get_framebuffer_size

    # -- input handling (also what the replay drives) ------------------------------------------
    def on_mouse(self, button: int, action: int, mods: int) -> None:
        glfw = self.glfw
        self.shift = bool(mods & glfw.MOD_SHIFT)
        if action == glfw.PRESS:
            if button == glfw.MOUSE_BUTTON_LEFT:
                mode = "pan" if self.shift else "orbit"
            elif button == glfw.MOUSE_BUTTON_MIDDLE:
                mode = "pan"
            elif button == glfw.MOUSE_BUTTON_RIGHT:
                mode = "fly"
            else:
                return
            self.drag = (mode, *self.cursor)
        elif action == glfw.RELEASE:
            self.drag = None

    def on_cursor(self, x: float, y: float) -> None:
        self.cursor = (float(x), float(y))
        if self.drag is None:
            return
        mode, x0, y0 = self.drag
        dx, dy = x - x0, y - y0
        self.drag = (mode, float(x), float(y))
        if mode == "orbit":
            self.cam.orbit(dx, dy)
        elif mode == "pan":
            self.cam.pan(dx, dy, self.glfw.get_window_size(self.window)[1])
        else:
            self.cam.look(dx, dy)

    def on_scroll(self, steps: float) -> None:
        self.cam.zoom(steps, 1e-4 * self.scene.diagonal)

    def on_key(self, key: int, action: int, mods: int) -> None:
        glfw = self.glfw
        self.shift = bool(mods & glfw.MOD_SHIFT)
        if action == glfw.RELEASE:
            self.keys_down.discard(key)
            return
        if action != glfw.PRESS:
            return
        self.keys_down.add(key)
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
            self._note("animation paused" if self.paused else "animation running", 2.0)
        elif key == glfw.KEY_H:
            self.show_ui = not self.show_ui

    def frame_all(self) -> None:
        w, h = self.fb_size
        self.cam.frame(self.scene.bounds, w / max(h, 1))

    def _fly_step(self, dt: float) -> None:
        if self.drag is None or self.drag[0] != "fly":
            return
        g, k = self.glfw, self.keys_down
        fwd = (g.KEY_W in k) - (g.KEY_S in k)
        right = (g.KEY_D in k) - (g.KEY_A in k)
        up = (g.KEY_E in k) - (g.KEY_Q in k)
        speed = 0.4 * self.scene.diagonal * (4.0 if self.shift else 1.0)
        self.cam.fly(fwd, right, up, speed * dt)

    # -- settings ------------------------------------------------------------------------------
    def _apply(self, settings: SSOSettings) -> bool:
        try:
            self.settings = settings.validate()
        except SettingsError as exc:
            self._fail(str(exc), "settings")
            return False
        if self.error_source == "settings":
            self.error = ""
        return True

    @staticmethod
    def set_setting(settings: SSOSettings, key: str, value: Any) -> SSOSettings:
        """``settings`` with one dotted setting changed: ``low.samples``, ``transfer`` …"""
        band, _, name = key.rpartition(".")
        if band:
            if band not in BANDS or name not in {f.name for f in dataclasses.fields(BandSettings)}:
                raise SettingsError(f"unknown setting '{key}'", "use BAND.FIELD, e.g. low.samples")
            return settings.replace_band(band, **{name: value})
        if name not in {f.name for f in dataclasses.fields(SSOSettings)} or name in BANDS:
            raise SettingsError(f"unknown setting '{key}'", "use e.g. transfer or low.samples")
        return settings.replace(**{name: tuple(value) if isinstance(value, list) else value})

    # -- replay --------------------------------------------------------------------------------
    def _replay(self, frame: int) -> tuple[bool, list[str]]:
        """Apply frame ``frame``'s events; returns (quit, screenshot paths)."""
        glfw = self.glfw
        shots: list[str] = []
        for ev in self.replay.get(frame, []):
            action, value, where = ev["action"], ev["value"], ev["where"]
            try:
                if action == "drag":
                    self._replay_drag(value)
                elif action == "mouse":
                    self._replay_mouse(value)
                elif action == "key":
                    spec = value if isinstance(value, dict) else {"key": value}
                    key = self._key(spec["key"])
                    act = spec.get("action", "tap")
                    if act not in ("tap", "press", "release"):
                        raise ValueError(f"key action '{act}' is not tap, press or release")
                    if act in ("tap", "press"):
                        self.on_key(key, glfw.PRESS, 0)
                    if act in ("tap", "release"):
                        self.on_key(key, glfw.RELEASE, 0)
                elif action == "scroll":
                    self.on_scroll(float(value))
                elif action == "set":
                    s = self.settings
                    for k, v in dict(value).items():
                        s = self.set_setting(s, k, v)
                    self.settings = s.validate()
                elif action == "view":
                    self.view_mode = self._check_mode(_mode(str(value)))
                elif action == "drop":
                    self.pending_drops.extend([value] if isinstance(value, str) else list(value))
                elif action == "resize":
                    w, h = (int(x) for x in value)
                    glfw.set_window_size(self.window, w, h)
                elif action == "screenshot":
                    shots.append(str(value))
                elif action == "wait_for":
                    spec = value if isinstance(value, dict) else {"path": value}
                    self._wait_for(Path(spec["path"]), float(spec.get("timeout", 60.0)))
                elif action == "quit":
                    return True, shots
            except ObscuranceError as exc:
                raise ObscuranceError(f"{where} ({action}): {exc.problem}", exc.fix) from None
            except (KeyError, TypeError, ValueError, AttributeError) as exc:
                raise ObscuranceError(
                    f"{where} ({action}) is malformed ({_short(exc)})",
                    "see obscurances.viewer.load_replay for the format",
                ) from None
        return False, shots

    def _key(self, name: str) -> int:
        key = getattr(self.glfw, f"KEY_{str(name).upper()}", None)
        if not isinstance(key, int):
            raise ValueError(f"unknown key '{name}'")
        return key

    def _button(self, name: str) -> int:
        return {
            "left": self.glfw.MOUSE_BUTTON_LEFT,
            "middle": self.glfw.MOUSE_BUTTON_MIDDLE,
            "right": self.glfw.MOUSE_BUTTON_RIGHT,
        }[name]

    def _mods(self, names: Sequence[str]) -> int:
        table = {
            "shift": self.glfw.MOD_SHIFT,
            "control": self.glfw.MOD_CONTROL,
            "alt": self.glfw.MOD_ALT,
        }
        mods = 0
        for n in names:
            mods |= table[n]
        return mods

    def _replay_drag(self, spec: dict) -> None:
        button = self._button(spec.get("button", "left"))
        mods = self._mods(spec.get("mods", []))
        (x0, y0), (x1, y1) = spec["from"], spec["to"]
        steps = max(1, int(spec.get("steps", 8)))
        self.on_cursor(x0, y0)
        self.on_mouse(button, self.glfw.PRESS, mods)
        for i in range(1, steps + 1):
            t = i / steps
            self.on_cursor(x0 + (x1 - x0) * t, y0 + (y1 - y0) * t)
        self.on_mouse(button, self.glfw.RELEASE, mods)

    def _replay_mouse(self, spec: dict) -> None:
        x, y = spec["pos"]
        self.on_cursor(x, y)
        act = spec.get("action", "move")
        if act in ("press", "release"):
            glfw_act = self.glfw.PRESS if act == "press" else self.glfw.RELEASE
            self.on_mouse(
                self._button(spec.get("button", "left")), glfw_act, self._mods(spec.get("mods", []))
            )
        elif act != "move":
            raise ValueError(f"mouse action '{act}' is not press, release or move")

    def _wait_for(self, path: Path, timeout: float) -> None:
        end = time.monotonic() + timeout
        while not path.exists():
            if time.monotonic() > end:
                raise ObscuranceError(
                    f"'{path}' did not appear within {timeout:g} s",
                    "check the script that should create it",
                )
            self.glfw.poll_events()
            time.sleep(0.02)

    # -- the frame -----------------------------------------------------------------------------
    def run(self) -> int:
        glfw = self.glfw
        last = self.args.frames
        captured = None
        while not glfw.window_should_close(self.window):
            self._frame_no += 1
            glfw.poll_events()
            quit_now, shots = self._replay(self._frame_no)
            if quit_now:
                break
            final = last is not None and self._frame_no >= last
            want_shot = bool(shots) or (final and self.args.screenshot)
            image = self._frame(capture=want_shot)
            for path in shots:
                self._save_png(image, Path(path))
            if final:
                captured = image
                break
        if self.args.screenshot:
            if captured is None:
                captured = self._frame(capture=True)
            self._save_png(captured, Path(self.args.screenshot))
        print(f"camera: {self.cam.flags()}")
        return 0

    def _frame(self, capture: bool = False) -> np.ndarray | None:
        imgui = self.imgui
        now = time.perf_counter()
        wall = 1.0 / 30.0 if self._last_time is None else now - self._last_time
        self._last_time = now
        dt = 1.0 / 30.0 if self.deterministic else min(wall, 0.25)
        self.wall_ms.append(wall * 1e3)
        self._fly_step(dt)
        if self.pending_drops:
            path, self.pending_drops = self.pending_drops[-1], []
            self._load_dropped(path)
        if self.animation is not None:
            if not self.paused:
                self.anim_time += dt
            self.scene = self.animation.scene_at(self.anim_time)

        imgui.backends.opengl3_new_frame()
        imgui.backends.glfw_new_frame()
        imgui.new_frame()
        if self.show_ui:
            self._panel()
            self._overlay()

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
            self._draw_view(size)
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
            self.renderer.render(camera, self.settings, size, timing=True)
        except ObscuranceError as exc:
            self._fail(str(exc), "render")
            return False
        except Exception as exc:  # a GL error must not close the window
            self._fail(f"render failed: {_short(exc)}", "render")
            return False
        if self.error_source == "render":
            self.error = ""
        self.pass_ms = dict(self.renderer.timings_ms)
        self.frame_ms.append(sum(self.pass_ms.values()))
        if self.view_mode.needs_reference and self._frame_no % 15 == 1:
            self._reference_stats(size)
        return True

    def _source_texture(self, mode: ViewMode):
        r = self.renderer
        return {
            "final": lambda: r.combiner.final,
            "combined": lambda: r.combiner.output,
            "position": lambda: r.gbuffer.position,
            "normal": lambda: r.gbuffer.normal,
            **{b: (lambda b=b: r.bands[b].output) for b in BANDS},
        }[mode.source]()

    def _draw_view(self, size: tuple[int, int]) -> None:
        import moderngl

        program = self.view_programs.get("fullscreen.vert", "view.frag", VIEW_DEFINES)
        if program is not self._view_program:
            if self._view_vao is not None:
                self._view_vao.release()
            self._view_vao = self.ctx.vertex_array(program, [])
            self._view_program = program
        mode = self.view_mode
        if mode.needs_reference and self._reference_texture is None:
            mode = _mode("obscurance")
        self._source_texture(mode).use(0)
        self.renderer.gbuffer.position.use(1)
        (self._reference_texture or self._dummy_texture).use(2)
        for name, value in (
            ("u_source", 0),
            ("u_position", 1),
            ("u_reference", 2),
            ("u_mode", VIEW_DEFINES[f"VIEW_{mode.kind}"]),
            ("u_gain", self.error_gain),
        ):
            if name in program:
                program[name].value = value
        if "u_range" in program:
            cam = self.camera_used
            program["u_range"].value = (
                (self.scene.diagonal, 0.0) if mode.kind == "POSITION" else (cam.near, cam.far)
            )
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        self._view_vao.render(moderngl.TRIANGLES, vertices=3)

    def _read_window(self, size: tuple[int, int]) -> np.ndarray:
        w, h = size
        data = self.ctx.screen.read(viewport=(0, 0, w, h), components=3, alignment=1)
        return np.flipud(np.frombuffer(data, np.uint8).reshape(h, w, 3)).copy()

    def _save_png(self, image: np.ndarray | None, path: Path) -> None:
        from PIL import Image

        if image is None:
            raise ObscuranceError(
                f"nothing to write to '{path}': the window has no pixels", "give the window a size"
            )
        try:
            if path.parent != Path(""):
                path.parent.mkdir(parents=True, exist_ok=True)
            Image.fromarray(image).save(path)
        except OSError as exc:
            raise ObscuranceError(
                f"cannot write screenshot '{path}' ({exc.strerror or exc})",
                "choose a writable path",
            ) from None

    def _write_f12(self, image: np.ndarray) -> None:
        from PIL import Image

        from .output import write_outputs

        base = Path(self.args.screenshot).parent if self.args.screenshot else Path.cwd()
        stem = Path(self.args.screenshot).stem if self.args.screenshot else "view"
        folder = base / f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}"
        n = 2
        while folder.exists():
            folder = base / f"{stem}-{time.strftime('%Y%m%d-%H%M%S')}-{n}"
            n += 1
        try:
            maps = self.renderer.read_maps(self.settings)
            write_outputs(maps, folder)
            Image.fromarray(image).save(folder / "window.png")
        except ObscuranceError as exc:
            self._fail(str(exc))
            return
        except OSError as exc:
            self._fail(f"cannot write '{folder}/window.png' ({exc.strerror or exc})")
            return
        self._note(f"wrote {folder}/ (window.png, final.png ... maps.npz)")

    def _reload_shaders(self, size: tuple[int, int]) -> None:
        """F5: a new Renderer compiles every program from disk; the old one stays on failure."""
        from .gl import SHADER_DIR_ENV, ProgramCache
        from .renderer import Renderer

        new = Renderer(self.ctx)
        views = ProgramCache(self.ctx)
        try:
            views.get("fullscreen.vert", "view.frag", VIEW_DEFINES)
            new.set_scene(self.scene)
            new.render(self.cam.camera(self.scene.bounds), self.settings, size)
        except Exception as exc:
            new.release()
            views.clear()
            self._fail(f"shader reload failed, kept the previous shaders: {_short(exc)}")
            return
        self.renderer.release()
        self.view_programs.clear()
        self.renderer, self.view_programs = new, views
        self._view_program = None
        where = os.environ.get(SHADER_DIR_ENV) or "the package"
        self.error = ""
        self._note(f"shaders reloaded from {where}")

    def _reference_stats(self, size: tuple[int, int]) -> None:
        from .passes import read_texture

        ref = self.reference
        if ref is None:
            return
        if tuple(size) != ref.size:
            self.ref_stats = (
                f"window {size[0]}x{size[1]} != reference {ref.size[0]}x"
                f"{ref.size[1]}: no error numbers"
            )
            return
        sso = read_texture(self.renderer.combiner.output)[:, :, 3]
        cover = read_texture(self.renderer.gbuffer.position)[:, :, 3] > 0
        m = cover & ref.mask
        if not m.any():
            self.ref_stats = "no surface pixels in common"
            return
        e = sso[m] - ref.obscurance[m]
        self.ref_stats = (
            f"mean |error| {np.abs(e).mean():.4f}, RMSE "
            f"{math.sqrt(float((e * e).mean())):.4f}, bias {e.mean():+.4f}"
        )

    # -- panel ---------------------------------------------------------------------------------
    def _tooltip(self, meta: dict, default: Any, flag: str) -> None:
        lines = [meta.get("help", "")]
        if meta.get("unit"):
            lines.append(f"unit: {meta['unit']}")
        rng = _range_text(meta) if "lo" in meta else ""
        if rng:
            lines.append(f"range: {rng}")
        lines.append(f"default: {_fmt(default)}")
        lines.append(f"flag: {flag}")
        self.imgui.set_item_tooltip("\n".join(lines))

    def _knob(
        self, label: str, name: str, value: Any, meta: dict, hi_default: float = 1.0
    ) -> tuple[bool, Any]:
        """A slider over the field's documented range (logarithmic for wide ranges)."""
        imgui = self.imgui
        lo, hi = meta.get("lo"), meta.get("hi")
        hi = hi if hi is not None else hi_default
        log = name not in _LINEAR_KNOBS and (lo is None or lo <= 0 or hi / lo >= 100)
        lo_eff = lo if lo is not None else 0.0
        if meta.get("lo_open"):
            lo_eff = hi * 1e-3 if log else lo_eff + hi * 1e-3
        flags = imgui.SliderFlags_.always_clamp.value
        if log:
            flags |= (
                imgui.SliderFlags_.logarithmic.value | imgui.SliderFlags_.no_round_to_format.value
            )
        unit = {"degrees": " deg", "pixels": " px", "samples": ""}.get(meta.get("unit", ""), "")
        if isinstance(value, int) and not isinstance(value, bool):
            return imgui.slider_int(label, int(value), int(lo_eff), int(hi), f"%d{unit}", flags)
        return imgui.slider_float(
            label, float(value), float(lo_eff), float(hi), f"%.4g{unit}", flags
        )

    def _panel(self) -> None:
        imgui = self.imgui
        w, h = self.glfw.get_window_size(self.window)
        imgui.set_next_window_pos((8, 8), imgui.Cond_.first_use_ever.value)
        imgui.set_next_window_size(
            (min(380, max(w - 16, 100)), max(h - 16, 100)), imgui.Cond_.first_use_ever.value
        )
        imgui.set_next_window_bg_alpha(0.88)
        expanded, _ = imgui.begin("SSO settings")
        if expanded:
            self._panel_view()
            self._panel_camera()
            for band in BANDS:
                self._panel_band(band)
            self._panel_method()
            self._panel_file()
            if self.reference is not None:
                self._panel_reference()
        imgui.end()

    def _panel_view(self) -> None:
        imgui = self.imgui
        modes = [m for m in VIEW_MODES if self.reference is not None or not m.needs_reference]
        keys = [m.key for m in modes]
        idx = keys.index(self.view_mode.key) if self.view_mode.key in keys else 0
        changed, idx = imgui.combo("view", idx, [f"{m.key}: {m.label}" for m in modes])
        if changed:
            self.view_mode = modes[idx]
        imgui.set_item_tooltip(
            "what the window shows (obscurances are shown as factors, "
            "final and albedo sRGB-encoded, like render's PNGs)"
        )
        imgui.text_disabled(
            f"{self.scene_name}: {self.triangles:,} triangles; drop a model file here to load it"
        )

    def _panel_camera(self) -> None:
        imgui = self.imgui
        if not imgui.collapsing_header("camera"):
            return
        imgui.text_wrapped(self.cam.flags())
        changed, fov = imgui.slider_float("fov", self.cam.fov, 5.0, 150.0, "%.1f deg")
        imgui.set_item_tooltip("vertical field of view, degrees\nflag: --fov")
        if changed:
            self.cam.fov = fov
        if imgui.button("frame all (F)"):
            self.frame_all()
        imgui.same_line()
        if self.animation is not None:
            if imgui.button("resume (P)" if self.paused else "pause (P)"):
                self.paused = not self.paused
        imgui.text_disabled(
            "left drag orbit, middle/shift drag pan, wheel zoom,\n"
            "right button + WASD/QE fly, F12 screenshot + maps,\n"
            "F5 reload shaders, H hide panel, Esc quit"
        )

    def _panel_band(self, band: str) -> None:
        imgui = self.imgui
        b = self.settings.band(band)
        default = self.defaults.band(band)
        imgui.set_next_item_open(band == "low", imgui.Cond_.first_use_ever.value)
        if not imgui.collapsing_header(f"{band}-frequency band"):
            return
        changes: dict[str, Any] = {}
        for f in dataclasses.fields(BandSettings):
            label = f"{f.name.replace('_', ' ')}##{band}"
            value = getattr(b, f.name)
            if f.name == "enabled":
                changed, v = imgui.checkbox(f"enabled##{band}", value)
                self._tooltip(f.metadata, default.enabled, f"--no-{band}")
            elif f.name == "dmax_abs":
                diag = self.scene.diagonal
                changed, on = imgui.checkbox(f"absolute reach##{band}", value is not None)
                self._tooltip(f.metadata, None, flag_name(band, f.name))
                v = value
                if changed:
                    v = b.reach(diag) if on else None
                if v is not None:
                    meta = {**f.metadata, "lo": diag * 1e-4, "lo_open": False, "hi": diag * 10.0}
                    c2, v = self._knob(label, f.name, float(v), meta)
                    self._tooltip(f.metadata, None, flag_name(band, f.name))
                    changed = changed or c2
            else:
                imgui.begin_disabled(f.name == "dmax" and b.dmax_abs is not None)
                changed, v = self._knob(label, f.name, value, f.metadata)
                imgui.end_disabled()
                self._tooltip(f.metadata, getattr(default, f.name), flag_name(band, f.name))
            if changed:
                changes[f.name] = v
        if changes:
            self._apply(self.settings.replace_band(band, **changes))
        imgui.text_disabled(f"reach {b.reach(self.scene.diagonal):.4g} world units")

    def _panel_method(self) -> None:
        """Every non-band setting, in declaration order, with a widget chosen by its type."""
        imgui = self.imgui
        s, d = self.settings, self.defaults
        imgui.set_next_item_open(True, imgui.Cond_.first_use_ever.value)
        if not imgui.collapsing_header("method and lighting"):
            return
        changes: dict[str, Any] = {}
        for f in dataclasses.fields(SSOSettings):
            if f.name in BANDS:
                continue
            name, meta, value = f.name, f.metadata, getattr(s, f.name)
            label = name.replace("_", " ")
            flag = flag_name("", name)
            if name == "bleeding":  # an on/off switch that remembers the strength
                changed, on = imgui.checkbox("colour bleeding", value > 0)
                imgui.set_item_tooltip("off: grey obscurance (bleeding 0)\nflag: --no-bleeding")
                if changed:
                    if value > 0:
                        self._bleeding_memory = value
                    changes[name] = self._bleeding_memory if on else 0.0
                imgui.begin_disabled(value <= 0)
                changed, v = self._knob("strength", name, value, meta)
                imgui.end_disabled()
            elif "choices" in meta:
                items = [m.name.lower() for m in meta["choices"]]
                changed, idx = imgui.combo(label, items.index(value.name.lower()), items)
                v = meta["choices"][items[idx].upper()]
            elif isinstance(value, bool):
                changed, v = imgui.checkbox(label, value)
            elif "vector" in meta and ("colou" in meta["help"] or "color" in name):
                flags = imgui.ColorEditFlags_.float.value
                changed, col = imgui.color_edit3(label, list(value), flags)
                v = tuple(float(x) for x in col)
            elif "vector" in meta:
                changed, vec = imgui.drag_float3(label, list(value), 0.01, -1.0, 1.0)
                v = tuple(float(x) for x in vec)
                changed = changed and float(np.linalg.norm(v)) > 1e-6
            elif isinstance(value, int):
                changed, v = imgui.input_int(label, value)
                v = max(0, v)
            elif "lo" in meta:
                changed, v = self._knob(label, name, value, meta)
            else:
                continue
            self._tooltip(meta, getattr(d, name), flag)
            if changed:
                changes[name] = v
        if changes:
            self._apply(s.replace(**changes))

    def _panel_file(self) -> None:
        imgui = self.imgui
        imgui.separator_text("settings file")
        _, self.settings_path = imgui.input_text("##path", self.settings_path)
        imgui.set_item_tooltip("a TOML file: 'render --settings FILE' reads it")
        if imgui.button("save"):
            try:
                save_settings(self.settings, self.settings_path)
                self._note(f"saved {self.settings_path}")
            except ObscuranceError as exc:
                self._fail(str(exc))
        imgui.same_line()
        if imgui.button("load"):
            try:
                self.settings = load_settings(self.settings_path)
                self._note(f"loaded {self.settings_path}")
            except ObscuranceError as exc:
                self._fail(str(exc))
        imgui.same_line()
        if imgui.button("reset to defaults"):
            self.settings = SSOSettings()
            self._note("settings reset to defaults", 2.0)

    def _panel_reference(self) -> None:
        imgui = self.imgui
        ref = self.reference
        imgui.separator_text("reference")
        imgui.text_wrapped(
            f"{ref.path.name}: {ref.size[0]}x{ref.size[1]}. Only valid for the "
            "camera and image size it was traced from: use the buttons below, "
            "and do not move the camera while comparing."
        )
        if ref.view is not None and imgui.button("use reference camera"):
            cam = ref.camera(self.scene)
            if cam is not None:
                self.cam = ViewCamera(cam)
        imgui.same_line()
        if imgui.button("match window size"):
            self.glfw.set_window_size(self.window, *ref.size)
        changed, g = imgui.slider_float(
            "error gain", self.error_gain, 1.0, 50.0, "%.1f", imgui.SliderFlags_.logarithmic.value
        )
        imgui.set_item_tooltip("the error view saturates at |SSO - reference| = 1 / gain")
        if changed:
            self.error_gain = g
        if self.view_mode.needs_reference:
            imgui.text_wrapped(self.ref_stats)

    def _overlay(self) -> None:
        imgui = self.imgui
        w, _ = self.glfw.get_window_size(self.window)
        imgui.set_next_window_pos((w - 8, 8), imgui.Cond_.always.value, (1.0, 0.0))
        imgui.set_next_window_bg_alpha(0.6)
        flags = (
            imgui.WindowFlags_.no_decoration.value
            | imgui.WindowFlags_.always_auto_resize.value
            | imgui.WindowFlags_.no_focus_on_appearing.value
            | imgui.WindowFlags_.no_nav.value
            | imgui.WindowFlags_.no_move.value
        )
        imgui.begin("##overlay", None, flags)
        wall = np.mean(self.wall_ms) if self.wall_ms else 0.0
        fps = 1000.0 / wall if wall > 0 else 0.0
        total = self.frame_ms[-1] if self.frame_ms else 0.0
        fw, fh = self.fb_size
        imgui.text(f"{fps:.1f} fps   SSO frame {total:.1f} ms")
        items = [f"{k:<9s}{v:6.1f} ms" for k, v in self.pass_ms.items()]
        for i in range(0, len(items), 2):
            imgui.text("   ".join(items[i : i + 2]))
        if self.frame_ms:
            imgui.plot_lines(
                "##ms",
                np.asarray(self.frame_ms, np.float32),
                0,
                "ms per frame",
                0.0,
                max(self.frame_ms) * 1.2,
                (260, 40),
            )
        imgui.text(f"{self.triangles:,} triangles   {fw}x{fh}")
        imgui.text_disabled(self.ctx.info["GL_RENDERER"][:40])
        if self.animation is not None and self.paused:
            imgui.text("animation paused (P)")
        if self.status and time.monotonic() < self.status_until:
            imgui.text_colored((0.6, 1.0, 0.6, 1.0), self.status)
        if self.error:
            imgui.push_text_wrap_pos(360)
            imgui.text_colored((1.0, 0.45, 0.4, 1.0), self.error)
            imgui.pop_text_wrap_pos()
            if imgui.small_button("dismiss"):
                self.error = ""
        imgui.end()


if __name__ == "__main__":
    sys.exit(main())
