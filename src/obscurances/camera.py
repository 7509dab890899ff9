"""Perspective camera: look-at view matrix and OpenGL projection.

Conventions (OpenGL): camera space is right-handed, x right, y up, the camera looks down −z, so a
visible point has z < 0 and its depth is −z. Matrices are (4, 4) float64, column vectors
(``clip = projection @ view @ [x, y, z, 1]``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import SettingsError


def check_fov(fov: float) -> None:
    """A vertical field of view in degrees must lie in (0, 180) (the projection divides by
    tan(fov / 2), framing by sin(fov / 2)); NaN fails too."""
    if not 0.0 < fov < 180.0:
        raise SettingsError(
            f"--fov = {fov:g} is outside (0, 180) degrees",
            "give a vertical field of view such as 45",
        )


@dataclass(frozen=True)
class Camera:
    """A perspective camera. ``fov`` is the vertical field of view in degrees, (0, 180)."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 45.0
    near: float = 0.01
    far: float = 1000.0

    def __post_init__(self) -> None:
        for name in ("eye", "target", "up"):
            v = np.asarray(getattr(self, name), np.float64)
            if v.shape != (3,) or not np.isfinite(v).all():
                raise SettingsError(f"--{name} must be three finite numbers", "give it as X,Y,Z")
            object.__setattr__(self, name, tuple(float(x) for x in v))
        check_fov(self.fov)
        if not 0.0 < self.near < self.far:
            raise SettingsError(
                "the camera's near plane must be > 0 and below the far plane",
                "check the camera settings",
            )
        forward = np.subtract(self.target, self.eye)
        if not np.linalg.norm(forward) > 0:
            raise SettingsError(
                "--eye and --target are the same point",
                "put the camera somewhere other than what it looks at",
            )
        if not np.linalg.norm(self.up) > 0:
            raise SettingsError("--up is the zero vector", "give a direction, e.g. 0,1,0")
        if np.linalg.norm(np.cross(forward, self.up)) <= 1e-9 * np.linalg.norm(forward):
            raise SettingsError(
                "--up is parallel to the viewing direction",
                "give an up vector that is not along eye -> target",
            )

    def view(self) -> np.ndarray:
        """(4, 4) world → camera matrix."""
        eye = np.asarray(self.eye)
        f = np.subtract(self.target, eye)
        f /= np.linalg.norm(f)
        s = np.cross(f, self.up)
        s /= np.linalg.norm(s)
        u = np.cross(s, f)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = s, u, -f
        m[:3, 3] = -m[:3, :3] @ eye
        return m

    def projection(self, aspect: float) -> np.ndarray:
        """(4, 4) OpenGL perspective matrix for width / height = ``aspect``."""
        t = 1.0 / math.tan(math.radians(self.fov) / 2.0)
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        m[0, 0] = t / aspect
        m[1, 1] = t
        m[2, 2] = (f + n) / (n - f)
        m[2, 3] = 2.0 * f * n / (n - f)
        m[3, 2] = -1.0
        return m

    def with_clip_planes(self, bounds: np.ndarray) -> Camera:
        """This camera with near/far fitted around a (2, 3) world bounding box."""
        center = bounds.mean(axis=0)
        radius = 0.5 * float(np.linalg.norm(bounds[1] - bounds[0]))
        f = np.subtract(self.target, self.eye)
        f /= np.linalg.norm(f)
        dist = float(np.dot(center - np.asarray(self.eye), f))
        far = max(dist + radius * 1.05, radius * 1e-3)
        # Near as far out as the box allows, floored at 1e-4 of far: keeps 24-bit depth usable.
        near = max(dist - radius * 1.05, far * 1e-4)
        return Camera(self.eye, self.target, self.up, self.fov, near, far)


def auto_camera(
    bounds: np.ndarray,
    fov: float = 45.0,
    aspect: float = 4.0 / 3.0,
    direction: tuple[float, float, float] = (0.45, 0.55, 1.0),
    up: tuple[float, float, float] = (0.0, 1.0, 0.0),
) -> Camera:
    """Frame a (2, 3) bounding box: look at its centre from ``direction``, fitting its sphere.

    The default direction is from the front (+z), a little right and above, the usual
    three-quarter view for +y-up models.
    """
    check_fov(fov)
    bounds = np.asarray(bounds, np.float64)
    center = bounds.mean(axis=0)
    radius = 0.5 * float(np.linalg.norm(bounds[1] - bounds[0]))
    d = np.asarray(direction, np.float64)
    d /= np.linalg.norm(d)
    half = math.radians(fov) / 2.0
    half_min = min(half, math.atan(math.tan(half) * aspect))
    # Distance at which the bounding sphere fits the narrower half-angle, with 5 % margin.
    dist = radius / math.sin(half_min) * 0.95
    eye = center + d * dist
    return Camera(tuple(eye), tuple(center), up, fov).with_clip_planes(bounds)


def focal_px(projection: np.ndarray, height: int) -> float:
    """Pixels per world unit at depth 1: what a length l at depth z spans is l·focal/z pixels."""
    return float(projection[1, 1]) * height / 2.0
