"""Animated scenes: parts that move and camera paths, as one Scene and one Camera per instant.

An :class:`Animation` maps a time t in seconds to :meth:`~Animation.scene_at` (a new
:class:`~obscurances.scene.Scene`) and :meth:`~Animation.camera_at` (a
:class:`~obscurances.camera.Camera` for an image size). Nothing is precomputed but the moving
parts' rest poses: every frame is a scene like any other, which the renderer draws from scratch
(the method needs no preprocessing, the paper's point about dynamic scenes).

* A :class:`Motion` moves one part rigidly: :class:`Slide` (there and back along a vector),
  :class:`Roll` (a ball rolling there and back: the translation and the rotation that makes it
  roll without slipping), :class:`Circle` (round a vertical axis). A motion can bring its own
  part (a :class:`~obscurances.scene.MeshPart` instead of a part name): the viewer's orbiting
  sphere for scenes that have nothing to move.
* A :class:`CameraPath` moves the camera: :class:`Still`, :class:`Orbit` (round the target about
  the up axis), :class:`Dolly` (toward the target and back).
* Built-in scenes with an animation of their own (:data:`SCRIPTS`): ``default`` (the sphere rolls
  out of its corner along the red wall and back), ``slide`` (a box slides away from the wall it
  stood against, uncovering it: the disocclusion that tests temporal accumulation for ghosting),
  ``city`` (the camera dollies in and back). Any other scene is static; ``animate`` orbits it.

Every frame's scene is a :class:`FixedBoundsScene`: its bounds are those of the whole animation
(every pose of every moving part) and its mean albedo that at rest, so that reaches relative to
the diagonal, the camera's clip planes and the colour-bleeding scale stay fixed while parts move.
Moving parts get new position (and normal) arrays every frame, never written into: Scene caches
its bounds per array identity, and the renderer tells moved parts by it.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .camera import Camera, auto_camera
from .scene import MeshPart, Scene

__all__ = [
    "SCRIPTS",
    "Animation",
    "CameraPath",
    "Circle",
    "Dolly",
    "FixedBoundsScene",
    "Motion",
    "Orbit",
    "Roll",
    "Script",
    "Slide",
    "Still",
    "orbiting_sphere",
    "own_camera_path",
    "own_motions",
]

# Poses sampled per period to bound a moving part's sweep (the bounds of every frame's scene).
# Motions here are smooth and periodic; 64 samples include both ends of every there-and-back
# path (t = 0 and t = period / 2).
_SWEEP_SAMPLES = 64


def _ease(t: float, period: float) -> float:
    """0 → 1 → 0 over one period, (1 − cos 2πt/T) / 2: at rest at both ends, no jerk at the
    turn, and fastest half-way (π/T per second of the full distance)."""
    return 0.5 * (1.0 - math.cos(2.0 * math.pi * t / period))


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """(3, 3) rotation about unit ``axis`` by ``angle`` radians (Rodrigues' formula)."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


# ----------------------------------------------------------------------------------------------
# Moving parts
# ----------------------------------------------------------------------------------------------
class Motion:
    """A rigid motion of one part: ``world = R (p − pivot) + pivot + translation`` at time t.

    ``part`` names a part of the scene (the first of that name), or is a :class:`MeshPart` that
    the motion adds to the scene. ``period`` (seconds) is the time after which it repeats.
    """

    period: float = 1.0

    def __init__(self, part: str | MeshPart):
        self.part = part

    def pose(self, t: float, pivot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(R (3, 3), translation (3,)) at time ``t``; ``pivot`` is the part's rest centre."""
        raise NotImplementedError


class Slide(Motion):
    """There and back along ``offset`` (world units) once per ``period``: at rest at t = 0,
    at ``offset`` at t = period / 2."""

    def __init__(self, part: str | MeshPart, offset: Sequence[float], period: float):
        super().__init__(part)
        self.offset = np.asarray(offset, np.float64)
        self.period = float(period)

    def pose(self, t: float, pivot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.eye(3), self.offset * _ease(t, self.period)


class Roll(Slide):
    """A ball of ``radius`` rolling on the floor (+Y up) there and back along ``offset``:
    rolling without slipping turns it by distance / radius about up × direction."""

    def __init__(self, part: str | MeshPart, offset: Sequence[float], radius: float, period: float):
        super().__init__(part, offset, period)
        self.radius = float(radius)
        axis = np.cross((0.0, 1.0, 0.0), self.offset)
        self.axis = axis / np.linalg.norm(axis)

    def pose(self, t: float, pivot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = _ease(t, self.period)
        angle = s * float(np.linalg.norm(self.offset)) / self.radius
        return _rotation(self.axis, angle), self.offset * s


class Circle(Motion):
    """Round a vertical circle of ``radius`` about ``center`` once per ``period``, starting on
    +x. The part's rest centre is carried to the circle (a part modelled at the origin)."""

    def __init__(self, part: str | MeshPart, center: Sequence[float], radius: float, period: float):
        super().__init__(part)
        self.center = np.asarray(center, np.float64)
        self.radius = float(radius)
        self.period = float(period)

    def pose(self, t: float, pivot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        phase = 2.0 * math.pi * t / self.period
        point = self.center + self.radius * np.array([math.cos(phase), 0.0, math.sin(phase)])
        return np.eye(3), point - pivot


# ----------------------------------------------------------------------------------------------
# Camera paths
# ----------------------------------------------------------------------------------------------
class CameraPath:
    """How the camera moves: :meth:`camera` turns the base camera into the one at time t."""

    period: float = 1.0

    def camera(self, base: Camera, t: float) -> Camera:
        raise NotImplementedError


class Still(CameraPath):
    """The camera does not move."""

    def camera(self, base: Camera, t: float) -> Camera:
        return base


class Orbit(CameraPath):
    """The eye turns round the target about the camera's up axis by ``degrees`` per ``period``
    (counter-clockwise seen from above), keeping its distance and height."""

    def __init__(self, period: float = 8.0, degrees: float = 360.0):
        self.period = float(period)
        self.degrees = float(degrees)

    def camera(self, base: Camera, t: float) -> Camera:
        up = np.asarray(base.up, np.float64)
        up = up / np.linalg.norm(up)
        angle = math.radians(self.degrees) * t / self.period
        target = np.asarray(base.target, np.float64)
        eye = target + _rotation(up, angle) @ (np.asarray(base.eye) - target)
        return Camera(tuple(eye), base.target, base.up, base.fov)


class Dolly(CameraPath):
    """The eye moves toward the target by ``fraction`` of its distance and back, once per
    ``period`` (a dolly-in: the view's content grows, its perspective changes)."""

    def __init__(self, period: float = 8.0, fraction: float = 0.5):
        self.period = float(period)
        self.fraction = float(fraction)

    def camera(self, base: Camera, t: float) -> Camera:
        target = np.asarray(base.target, np.float64)
        eye = np.asarray(base.eye, np.float64)
        s = self.fraction * _ease(t, self.period)
        return Camera(tuple(eye + (target - eye) * s), base.target, base.up, base.fov)


# ----------------------------------------------------------------------------------------------
# Scenes over time
# ----------------------------------------------------------------------------------------------
class FixedBoundsScene(Scene):
    """A Scene whose bounds and mean albedo are given, not measured: those of a whole animation,
    so that relative reaches and clip planes do not change while parts move (and no frame pays
    for measuring them)."""

    def __init__(
        self, parts: list[MeshPart], name: str, bounds: np.ndarray, mean_albedo: np.ndarray
    ):
        super().__init__(parts, name)
        self._fixed_bounds = np.asarray(bounds, np.float64)
        self._fixed_albedo = np.asarray(mean_albedo, np.float64)

    @property
    def bounds(self) -> np.ndarray:  # type: ignore[override]
        return self._fixed_bounds.copy()

    @property
    def mean_albedo(self) -> np.ndarray:  # type: ignore[override]
        return self._fixed_albedo.copy()

    @classmethod
    def of(cls, scene: Scene) -> FixedBoundsScene:
        """``scene`` with its current bounds and mean albedo frozen."""
        return cls(scene.parts, scene.name, scene.bounds, scene.mean_albedo)


@dataclass(frozen=True)
class Script:
    """A built-in scene's own animation: its motions (made per scene, as they may need its
    measurements) and its camera path."""

    motions: Callable[[Scene], tuple[Motion, ...]]
    camera: Callable[[], CameraPath]


def _default_motions(scene: Scene) -> tuple[Motion, ...]:
    # The sphere (r = 0.9, centre z = -1.4, 0.2 from both walls) rolls 2.8 along +z out of its
    # corner, along the red wall, and back in 6 s: the low band's contact shadows move with it.
    return (Roll("sphere", (0.0, 0.0, 2.8), 0.9, 6.0),)


def _slide_motions(scene: Scene) -> tuple[Motion, ...]:
    # The box slides 2.4 along the wall and 0.9 away from it and back in 4 s: the wall it hid
    # comes into view (a disocclusion), its contact shadow on the wall and floor moves with it.
    return (Slide("box", (2.4, 0.0, 0.9), 4.0),)


SCRIPTS: dict[str, Script] = {
    "default": Script(_default_motions, Still),
    "slide": Script(_slide_motions, Still),
    "city": Script(lambda scene: (), lambda: Dolly(8.0, 0.5)),
}


def own_motions(scene: Scene) -> tuple[Motion, ...]:
    """The moving parts of a built-in animated scene (:data:`SCRIPTS`); () for any other."""
    script = SCRIPTS.get(scene.name)
    if script is None:
        return ()
    motions = script.motions(scene)
    names = {p.name for p in scene.parts}
    # A model file that shares a built-in's name has not got its parts.
    return motions if all(m.part in names for m in motions if isinstance(m.part, str)) else ()


def own_camera_path(scene: Scene) -> CameraPath | None:
    """A built-in scene's own camera path; None for any other scene."""
    script = SCRIPTS.get(scene.name)
    if script is None or (script.motions(scene) and not own_motions(scene)):
        return None
    return script.camera()


CAMERA_PATHS = ("auto", "orbit", "still")


def camera_path_for(scene: Scene, path: str = "auto") -> CameraPath:
    """The camera path ``animate`` gives ``scene``: "still", "orbit" (one turn per loop of the
    moving parts, so that a video loops; 8 s for a static scene) or "auto" (the scene's own
    path; an orbit for a scene with nothing of its own, so every model file moves)."""
    if path not in CAMERA_PATHS:
        raise ValueError(f"camera path {path!r} is not one of {', '.join(CAMERA_PATHS)}")
    motions = own_motions(scene)
    own_path = own_camera_path(scene)
    if path == "still":
        return Still()
    if path == "orbit" or (not motions and own_path is None):
        return Orbit(max((m.period for m in motions), default=8.0))
    return own_path or Still()


def orbiting_sphere(scene: Scene, period: float = 6.0) -> Circle:
    """A grey sphere (radius 6 % of the diagonal) circling the scene's centre at 0.3 of its
    larger horizontal extent, for a scene with nothing of its own to move (the viewer's
    ``--animate``)."""
    from .builtin import _icosphere

    bounds = scene.bounds
    ball = _icosphere((0.0, 0.0, 0.0), 0.06 * scene.diagonal, 3)
    part = MeshPart(
        ball.positions, ball.faces, (0.75, 0.75, 0.75), normals=ball.normals, name="animated sphere"
    )
    extent = max(bounds[1, 0] - bounds[0, 0], bounds[1, 2] - bounds[0, 2])
    return Circle(part, bounds.mean(axis=0), 0.3 * float(extent), period)


class Animation:
    """A scene whose parts move and a camera path, as functions of time in seconds.

    Parameters
    ----------
    scene : the scene at rest (t = 0 is its rest pose for :class:`Slide` and :class:`Roll`).
    motions : the moving parts; by default the scene's own (:func:`own_motions`) or, where it
        has none, :func:`orbiting_sphere` (the viewer's ``--animate``: something always moves).
        Pass ``()`` for a static scene.
    camera_path : by default the scene's own (:data:`SCRIPTS`), else :class:`Still`.
    camera : the base camera the path moves; by default the scene framed for each image size
        (:func:`~obscurances.camera.auto_camera` of the animation's bounds).
    fov : vertical field of view of the default framing, degrees.

    :attr:`period` is the time after which everything repeats (the longest of the motions' and
    the camera path's periods; 6 s when nothing moves), so one loop of a video.
    """

    def __init__(
        self,
        scene: Scene,
        motions: Sequence[Motion] | None = None,
        camera_path: CameraPath | None = None,
        camera: Camera | None = None,
        fov: float = 45.0,
    ):
        if motions is None:
            motions = own_motions(scene) or (orbiting_sphere(scene),)
        if camera_path is None:
            camera_path = own_camera_path(scene) or Still()
        self.base = scene
        self.motions = tuple(motions)
        self.camera_path = camera_path
        self.camera = camera
        self.fov = float(fov)
        self.name = scene.name
        parts = list(scene.parts)
        self._moving: list[tuple[int, Motion, np.ndarray]] = []  # (part index, motion, pivot)
        for m in self.motions:
            if isinstance(m.part, MeshPart):
                parts.append(m.part)
                index = len(parts) - 1
            else:
                index = [p.name for p in parts].index(m.part)
            lo, hi = parts[index].positions.min(axis=0), parts[index].positions.max(axis=0)
            self._moving.append((index, m, 0.5 * (lo.astype(np.float64) + hi)))
        self.parts = parts
        periods = [m.period for m in self.motions]
        if not isinstance(camera_path, Still):
            periods.append(camera_path.period)
        self.period = max(periods) if periods else 6.0
        static = Scene([p for i, p in enumerate(parts) if i not in self._moving_indices()])
        lo, hi = (static.bounds if static.parts else np.full((2, 3), np.nan)).copy()
        for index, motion, pivot in self._moving:
            rest = parts[index].positions.astype(np.float64)
            for k in range(_SWEEP_SAMPLES):
                r, shift = motion.pose(k * motion.period / _SWEEP_SAMPLES, pivot)
                moved = (rest - pivot) @ r.T + pivot + shift
                lo = np.fmin(lo, moved.min(axis=0))
                hi = np.fmax(hi, moved.max(axis=0))
        self.bounds = np.stack([lo, hi])
        # Rigid motions keep every area, so the area-weighted mean albedo is that at rest.
        self.mean_albedo = Scene(parts, scene.name).mean_albedo
        self._still: FixedBoundsScene | None = None

    def _moving_indices(self) -> set[int]:
        return {index for index, _, _ in self._moving}

    @property
    def diagonal(self) -> float:
        return float(np.linalg.norm(self.bounds[1] - self.bounds[0]))

    def scene_at(self, t: float) -> FixedBoundsScene:
        """The scene at time ``t`` (seconds): a new Scene object whose moving parts have new
        position and normal arrays; every other part is the same object as at rest. Without
        moving parts, the same Scene object at every t."""
        if not self._moving:  # one object for every t: the renderer uploads it once
            if self._still is None:
                self._still = FixedBoundsScene(self.parts, self.name, self.bounds, self.mean_albedo)
            return self._still
        parts = list(self.parts)
        for index, motion, pivot in self._moving:
            part = parts[index]
            r, shift = motion.pose(t, pivot)
            rest = part.positions.astype(np.float64)
            positions = ((rest - pivot) @ r.T + pivot + shift).astype(np.float32)
            # A copy that shares every other array object with the part at rest (faces,
            # colours, uvs, texture): the G-buffer pass then rewrites only the positions.
            moved = copy.copy(part)
            moved.positions = positions
            if part.normals is not None:
                moved.normals = (part.normals @ r.T).astype(np.float32)
            parts[index] = moved
        return FixedBoundsScene(parts, self.name, self.bounds, self.mean_albedo)

    def base_camera(self, size: tuple[int, int]) -> Camera:
        """The camera the path starts from, for an image of ``size`` (width, height)."""
        if self.camera is not None:
            return self.camera
        return auto_camera(self.bounds, fov=self.fov, aspect=size[0] / size[1])

    def camera_at(self, t: float, size: tuple[int, int]) -> Camera:
        """The camera at time ``t`` for an image of ``size``, clip planes fitted to the
        animation's bounds (the same at every t, so depth precision does not change)."""
        return self.camera_path.camera(self.base_camera(size), t).with_clip_planes(self.bounds)


def animation_for(
    scene: Scene, path: str = "auto", camera: Camera | None = None, fov: float = 45.0
) -> Animation:
    """The animation ``obscurances animate`` makes of ``scene``: its own moving parts (none for
    a model file) and the camera path ``path`` of :func:`camera_path_for` ("auto", "orbit",
    "still"), moving ``camera`` (default: the scene framed for each image size, ``fov``
    degrees). The library form of the command's flags, for scripts and benchmarks."""
    return Animation(scene, own_motions(scene), camera_path_for(scene, path), camera, fov)
