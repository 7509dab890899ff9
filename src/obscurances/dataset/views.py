"""Cameras of a manifest's views, as functions of (view spec, the model's bounds, image size).

A view spec is a dict made by :func:`obscurances.dataset.manifest.parse_manifest`: its kind, its
parameters, the manifest entry it came from and its index in that entry. The camera depends on
nothing else, so a view's key can be made before the model is loaded (the bounds come from the
model, whose content is in the key). Random views draw from
``numpy.random.default_rng([seed, 0xD5E7, entry, index])``: the same manifest gives the same
cameras on every machine and in any order.
"""

from __future__ import annotations

import math

import numpy as np

from ..camera import Camera, auto_camera

_STREAM = 0xD5E7  # separates the views' random streams from the tracer's and the kernels'
_UP = (0.0, 1.0, 0.0)


def camera_for(view: dict, bounds: np.ndarray, size: tuple[int, int]) -> Camera:
    """The camera of ``view`` for a model with (2, 3) world ``bounds`` and image ``size``,
    its clip planes fitted to the bounds."""
    bounds = np.asarray(bounds, np.float64)
    kind = view["kind"]
    aspect = size[0] / size[1]
    fov = float(view["fov"])
    if kind == "framed":
        return auto_camera(bounds, fov=fov, aspect=aspect)
    if kind == "camera":
        cam = Camera(tuple(view["eye"]), tuple(view["target"]), tuple(view["up"]), fov)
        return cam.with_clip_planes(bounds)
    center = bounds.mean(axis=0)
    framed = auto_camera(bounds, fov=fov, aspect=aspect)
    distance = float(np.linalg.norm(np.subtract(framed.eye, center)))
    if kind == "orbit":
        azimuth = math.radians(view["start"] + 360.0 * view["index"] / _count(view))
        eye = center + view["distance"] * distance * _direction(azimuth, view["elevation"])
        return Camera(tuple(eye), tuple(center), _UP, fov).with_clip_planes(bounds)
    rng = np.random.default_rng([int(view["seed"]), _STREAM, int(view["entry"]), view["index"]])
    if kind == "inside":
        # Eye uniform in the box less a margin on each side; looking along a random horizontal
        # direction tilted by at most 30 degrees, a quarter of the diagonal ahead.
        lo, hi = bounds
        m = float(view["margin"])
        eye = lo + (hi - lo) * (m + (1.0 - 2.0 * m) * rng.random(3))
        az, el = rng.uniform(0.0, 2.0 * math.pi), rng.uniform(-30.0, 30.0)
        reach = 0.25 * float(np.linalg.norm(hi - lo)) or 1.0
        target = eye + reach * _direction(az, el)
        return Camera(tuple(eye), tuple(target), _UP, fov).with_clip_planes(bounds)
    if kind == "around":
        # Eye on a shell round the box, looking at a point near its centre.
        az = rng.uniform(0.0, 2.0 * math.pi)
        el = rng.uniform(*view["elevation"])
        dist = distance * rng.uniform(*view["distance"])
        eye = center + dist * _direction(az, el)
        target = center + view["jitter"] * (bounds[1] - bounds[0]) * rng.uniform(-0.5, 0.5, 3)
        if abs(el) > 89.0:  # straight above or below: up must not be the view direction
            return Camera(tuple(eye), tuple(target), (0.0, 0.0, -1.0), fov).with_clip_planes(bounds)
        return Camera(tuple(eye), tuple(target), _UP, fov).with_clip_planes(bounds)
    raise ValueError(f"unknown view kind {kind!r}")


def _direction(azimuth: float, elevation_deg: float) -> np.ndarray:
    """Unit vector at ``azimuth`` radians round +y from +z, ``elevation_deg`` above the xz plane."""
    el = math.radians(elevation_deg)
    return np.array(
        [math.cos(el) * math.sin(azimuth), math.sin(el), math.cos(el) * math.cos(azimuth)]
    )


def _count(view: dict) -> int:
    return int(view["of"])


def camera_record(camera: Camera) -> dict:
    """A camera as the index stores it."""
    return {
        "eye": list(camera.eye),
        "target": list(camera.target),
        "up": list(camera.up),
        "fov": camera.fov,
        "near": camera.near,
        "far": camera.far,
    }
