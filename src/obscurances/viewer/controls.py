"""Camera controls: orbit, pan, zoom and fly about a target (pure NumPy), and the mouse and
keyboard state that drives them. Mouse amounts are window pixels, y down, as GLFW reports them."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..camera import Camera, auto_camera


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


class Controls:
    """Which button drags what (left: orbit, shift + left or middle: pan, right: fly), the keys
    held down, and the flight they steer. ``glfw`` gives the button, key and modifier codes."""

    def __init__(self, glfw: Any):
        self.glfw = glfw
        self.drag: tuple[str, float, float] | None = None
        self.cursor = (0.0, 0.0)
        self.shift = False
        self.keys_down: set[int] = set()

    def mouse(self, button: int, action: int, mods: int) -> None:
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

    def move(self, x: float, y: float, cam: ViewCamera, height_px: float) -> None:
        """The cursor moved to (x, y): turn, slide or look with the drag under way."""
        self.cursor = (float(x), float(y))
        if self.drag is None:
            return
        mode, x0, y0 = self.drag
        dx, dy = x - x0, y - y0
        self.drag = (mode, float(x), float(y))
        if mode == "orbit":
            cam.orbit(dx, dy)
        elif mode == "pan":
            cam.pan(dx, dy, height_px)
        else:
            cam.look(dx, dy)

    def key(self, key: int, action: int, mods: int) -> bool:
        """Track held keys; True for a press (the app acts on those)."""
        glfw = self.glfw
        self.shift = bool(mods & glfw.MOD_SHIFT)
        if action == glfw.RELEASE:
            self.keys_down.discard(key)
            return False
        if action != glfw.PRESS:
            return False
        self.keys_down.add(key)
        return True

    def fly_step(self, cam: ViewCamera, dt: float, diagonal: float) -> None:
        """While the right button is held: W A S D Q E move the eye, shift four times faster."""
        if self.drag is None or self.drag[0] != "fly":
            return
        g, k = self.glfw, self.keys_down
        fwd = (g.KEY_W in k) - (g.KEY_S in k)
        right = (g.KEY_D in k) - (g.KEY_A in k)
        up = (g.KEY_E in k) - (g.KEY_Q in k)
        speed = 0.4 * diagonal * (4.0 if self.shift else 1.0)
        cam.fly(fwd, right, up, speed * dt)
