"""Cameras a user need not work out by hand: a model's up axis, and a view from inside.

* :func:`with_up_axis` turns a scene whose up axis is not +Y (Lucy, CAD and 3-D printing files
  are Z-up) so that it is; every camera and framing in the package takes +Y as up.
* ``--up-axis auto`` is the up axis the file format declares: glTF/GLB declare +Y (the glTF 2.0
  specification's coordinate system: "+Y is up"); OBJ, PLY, STL and OFF declare none, so +Y is
  assumed there too and ``--up-axis z`` (or x, -y...) says otherwise.
* :func:`interior_camera` frames a closed interior (an atrium, a room) from inside: the
  outside framing of :func:`obscurances.camera.auto_camera` shows only its outer walls.
"""

from __future__ import annotations

import numpy as np

from .camera import Camera, check_fov
from .errors import SettingsError
from .scene import MeshPart, Scene

UP_AXES = ("auto", "x", "y", "z", "-x", "-y", "-z")
_AXIS = {"x": 0, "y": 1, "z": 2}


def up_rotation(axis: str) -> np.ndarray:
    """(3, 3) rotation taking the unit vector ``axis`` ("z", "-x", ...) to +Y, turning about the
    axis perpendicular to both (for "z": +Z up becomes +Y up and +Y becomes −Z, the usual
    Z-up to Y-up conversion of Blender's exporters)."""
    if axis not in UP_AXES or axis == "auto":
        raise SettingsError(
            f"up axis {axis!r} is not one of {', '.join(UP_AXES[1:])}", "e.g. --up-axis z"
        )
    v = np.zeros(3)
    v[_AXIS[axis[-1]]] = -1.0 if axis.startswith("-") else 1.0
    y = np.array([0.0, 1.0, 0.0])
    if v @ y > 0.5:
        return np.eye(3)
    if v @ y < -0.5:  # upside down: half a turn about x
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross(v, y)  # unit: v and y are perpendicular
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + kx + kx @ kx  # Rodrigues for a quarter turn: sin = 1, cos = 0


def with_up_axis(scene: Scene, axis: str) -> Scene:
    """``scene`` turned so that ``axis`` points up (+Y); the same scene for "y" and "auto"."""
    if axis in ("auto", "y"):
        return scene
    r = up_rotation(axis).astype(np.float32)
    parts = []
    for p in scene.parts:
        parts.append(
            MeshPart(
                positions=np.asarray(p.positions, np.float32) @ r.T,
                faces=p.faces,
                base_color=p.base_color,
                colors=p.colors,
                uvs=p.uvs,
                texture=p.texture,
                normals=None if p.normals is None else np.asarray(p.normals, np.float32) @ r.T,
                name=p.name,
            )
        )
    return Scene(parts, name=scene.name).validate()


def interior_camera(bounds: np.ndarray, fov: float = 60.0) -> Camera:
    """A camera inside the box ``bounds`` (+Y up): at a quarter of its height near one end of
    its longer horizontal side, looking along that side to the other end and a little up."""
    check_fov(fov)
    lo, hi = (np.asarray(b, np.float64) for b in bounds)
    ext = hi - lo
    long_axis = 0 if ext[0] >= ext[2] else 2
    eye = (lo + hi) / 2
    target = eye.copy()
    eye[long_axis] = lo[long_axis] + 0.85 * ext[long_axis]
    target[long_axis] = lo[long_axis] + 0.15 * ext[long_axis]
    eye[1] = lo[1] + 0.25 * ext[1]
    target[1] = lo[1] + 0.35 * ext[1]
    return Camera(tuple(eye), tuple(target), (0.0, 1.0, 0.0), fov).with_clip_planes(bounds)
