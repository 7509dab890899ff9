"""The renderer's GPU constants recomputed here from the settings, the camera and the scene
(issue 14, item 12).

``test_passes`` hands the NumPy twin the very constants objects the renderer made, so a wrong
constant is invisible to it: both sides read the same wrong number. Here each constant of a real
render is checked against its definition written out from first principles: the focal length
from the camera's field of view, reaches from the scene's own vertices, the colour normalisation
from its triangles' areas.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscurances import SSOSettings
from obscurances.builtin import make
from obscurances.camera import auto_camera
from obscurances.settings import BANDS

SIZE = (96, 72)  # not square: width and height must not be confused


@pytest.fixture(scope="module")
def scene():
    return make("cornell")  # parts of one colour each, mean albedo far from 1


def _diagonal(scene) -> float:
    points = np.concatenate([p.positions[np.unique(p.faces)] for p in scene.parts])
    return float(np.linalg.norm(points.max(0) - points.min(0)))


def _mean_albedo(scene) -> np.ndarray:
    total, area = np.zeros(3), 0.0
    for p in scene.parts:
        assert p.colors is None and p.texture is None
        a, b, c = (p.positions[p.faces[:, i]].astype(np.float64) for i in range(3))
        s = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
        total += s * p.base_color
        area += s
    return total / area


def _render(renderer, scene, settings, frames=1):
    camera = auto_camera(scene.bounds, fov=50.0, aspect=SIZE[0] / SIZE[1])
    renderer.set_scene(scene)
    for _ in range(frames):
        renderer.render(camera.with_clip_planes(scene.bounds), settings.validate(), SIZE)
    return camera


@pytest.mark.parametrize("normalize", [True, False])
def test_band_constants_follow_their_definitions(renderer, scene, normalize):
    settings = SSOSettings(bias=0.01, bleeding=0.7, normalize_bleeding=normalize, seed=3)
    settings = settings.replace_band("high", dmax_abs=0.3, angle=55.0, max_radius=0.15)
    camera = _render(renderer, scene, settings)
    diagonal = _diagonal(scene)
    mean = _mean_albedo(scene)
    for b in BANDS:
        band = settings.band(b)
        c = renderer.constants[b]
        k = band.resolution
        height = math.ceil(SIZE[1] / k)  # the band's own image height
        d_max = band.dmax_abs if band.dmax_abs is not None else band.dmax * diagonal
        focal = 0.5 * SIZE[1] / math.tan(math.radians(camera.fov) / 2) / k
        expected = {
            "d_max": d_max,
            "focal_px": focal,
            "radius_scale": band.radius,
            "min_radius_px": band.min_radius_px,
            "max_radius_px": max(band.min_radius_px, band.max_radius * height),
            "cos_limit": math.cos(math.radians(band.angle)),
            "bias": 0.01 * d_max,
            "bleeding": 0.7,
        }
        for name, value in expected.items():
            assert getattr(c, name) == pytest.approx(value, rel=1e-5), (b, name)
        assert c.samples == band.samples
        scale = 1.0 / np.maximum(mean, 0.02) if normalize else np.ones(3)
        np.testing.assert_allclose(c.albedo_scale[:3], scale, rtol=1e-4, err_msg=b)
    assert renderer.constants["high"].d_max == pytest.approx(0.3)


def test_seed_moves_the_tile_pattern(renderer, scene):
    rotations = []
    for seed in (1, 2):
        _render(renderer, scene, SSOSettings(seed=seed, pattern="tile"))
        rotations.append(renderer.constants["high"].rotation.copy())
    assert np.abs(rotations[0] - rotations[1]).max() > 0.1


def test_temporal_constants_follow_their_definitions(renderer, scene):
    settings = SSOSettings(temporal=True, temporal_frames=5)
    camera = _render(renderer, scene, settings, frames=2)
    focal = 0.5 * SIZE[1] / math.tan(math.radians(camera.fov) / 2)
    for b in BANDS:
        k = settings.band(b).resolution
        c = renderer.temporal_constants[b]
        assert c.frames == 5, b
        assert c.focal_px == pytest.approx(focal / k, rel=1e-5), b
        np.testing.assert_allclose(c.ndc_scale, [2 * k / SIZE[0], 2 * k / SIZE[1]], rtol=1e-6)
