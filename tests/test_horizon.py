"""The horizon estimator (``horizon.frag``, ``twins.horizon``): GPU against its NumPy twin,
convergence to the height-field reference, and analytic cases.

The convergence bound (MAE 0.02 per band against ``reference --heightfield``) and the closed
form of a floor beside an infinite wall (open fraction 0.8045 for ambient occlusion with d_max
twice the distance to the wall) are the ones issue 11 states; the tolerances below each say
where they come from.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscurances import twins
from obscurances.api import compute_obscurances
from obscurances.builtin import make
from obscurances.camera import Camera, auto_camera
from obscurances.settings import BANDS, SSOSettings, band_constants

from .conftest import assert_images_close
from .test_passes import ATOL, FRACTION, _render, _sources


def _horizon(**changes) -> SSOSettings:
    # Every band from the screen, the low one too (the scene's low band: tests/test_voxels.py).
    changes.setdefault("low_source", "screen")
    return SSOSettings(estimator="horizon", **changes)


def _all_bands(s: SSOSettings, **changes) -> SSOSettings:
    for b in BANDS:
        s = s.replace_band(b, **changes)
    return s


@pytest.fixture(scope="module")
def default_scene():
    return make("default")


@pytest.mark.parametrize(
    "name, settings",
    [
        ("sqrt_thin", _horizon(thickness=0.0, pattern="hash", seed=3)),
        ("sqrt_thick", _horizon(thickness=1.0, pattern="ign")),
        ("linear_solid", _horizon(thickness=1000.0, transfer="linear", pattern="tile")),
        ("exp_limit", _all_bands(_horizon(transfer="exp", pattern="hash"), angle=50.0)),
        ("ao_more", _all_bands(_horizon(transfer="ao", seed=7), slices=3, steps=6)),
    ],
)
def test_horizon_bands_match_reference(renderer, default_scene, name, settings):
    settings = settings.validate()
    maps, _ = _render(renderer, default_scene, settings)
    for b, (g, gpu) in _sources(renderer, maps, settings, raw=True).items():
        ref = twins.horizon(
            g["position"], g["normal"], g["albedo"], g["mask"], renderer.constants[b]
        )
        assert (gpu[g["mask"]] < 0.999).any(), f"{b} band sees no occlusion at all"
        assert_images_close(f"horizon_{b}_{name}", gpu, ref, ATOL, FRACTION)


def _converged(s: SSOSettings) -> SSOSettings:
    """Every band at full size, unfiltered, no limit cone, 16 slices x 32 steps, the whole
    reach on screen."""
    # radius 1.5 and no cap: occluders nearer the camera than P project beyond d_max's radius.
    full = dict(resolution=1, filter_radius=0, angle=90.0, radius=1.5, max_radius=4.0)
    return _all_bands(s, slices=16, steps=32, **full)


@pytest.mark.parametrize("scene_name", ["default", "cornell", "bigbox"])
def test_horizon_converges_to_the_heightfield_reference(renderer, scene_name):
    pytest.importorskip("embreex", reason="the height-field reference needs embreex")
    from obscurances.trace import trace_reference

    scene = make(scene_name)
    size = (128, 96)
    camera = auto_camera(scene.bounds, aspect=size[0] / size[1])
    settings = _converged(_horizon(thickness=0.0, pattern="hash")).validate()
    maps, _ = _render(renderer, scene, settings, camera, size)
    hf = trace_reference(scene, maps, settings, spp=256, heightfield=True).maps
    for b in BANDS:
        err = float(np.abs(getattr(maps, b) - getattr(hf, b))[maps.mask].mean())
        # 0.02: issue 11's bound for many slices and steps.
        assert err < 0.02, f"{scene_name} {b}: MAE {err:.4f} against the height field"
    # and more slices and steps bring it closer than the real-time default does
    cheap = _all_bands(settings, slices=1, steps=2)
    rough, _ = _render(renderer, scene, cheap, camera, size)
    for b in ("low", "mid"):
        far = float(np.abs(getattr(rough, b) - getattr(hf, b))[maps.mask].mean())
        near = float(np.abs(getattr(maps, b) - getattr(hf, b))[maps.mask].mean())
        assert near < far, f"{scene_name} {b}: {near:.4f} (16x32) is not below {far:.4f} (1x2)"


def _wall_gbuffer(size: int = 192, a: float = 1.0):
    """An analytic G-buffer: the floor y = 0 beside the wall x = a (both unbounded), seen from
    a pinhole camera behind and above the floor point (0, 0, 0), looking at the wall.

    Returns camera-space position, normal, mask, the projection and the pixels on the floor
    line x = 0 (the points a from the wall)."""
    camera = Camera(eye=(-3.0 * a, 2.2 * a, 0.0), target=(0.6 * a, 0.5 * a, 0.0), fov=100.0)
    view = camera.view()
    proj = camera.projection(1.0)
    inv = np.linalg.inv(view)
    ys, xs = np.mgrid[0:size, 0:size]
    ndc_x = (xs + 0.5) / size * 2 - 1
    ndc_y = 1 - (ys + 0.5) / size * 2  # top row first
    tan = math.tan(math.radians(camera.fov) / 2)
    d_cam = np.stack([ndc_x * tan, ndc_y * tan, -np.ones_like(ndc_x)], axis=-1)
    d_world = d_cam @ inv[:3, :3].T
    eye = np.asarray(camera.eye)
    t_floor = np.where(d_world[..., 1] < 0, -eye[1] / np.minimum(d_world[..., 1], -1e-12), np.inf)
    dx = np.maximum(d_world[..., 0], 1e-12)
    t_wall = np.where(d_world[..., 0] > 0, (a - eye[0]) / dx, np.inf)
    t = np.minimum(t_floor, t_wall)
    world = eye + d_world * t[..., None]
    n_world = np.where((t_floor < t_wall)[..., None], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0])
    position = (world @ view[:3, :3].T + view[:3, 3]).astype(np.float32)
    normal = (n_world @ view[:3, :3].T).astype(np.float32)
    mask = np.isfinite(t)
    line = mask & (t_floor < t_wall) & (np.abs(world[..., 0]) < 0.02 * a)
    line &= np.abs(world[..., 2]) < 0.5 * a  # the middle of the line, well inside the frame
    return position, normal, mask, proj, line


def test_floor_beside_an_infinite_wall_matches_the_closed_form(renderer):
    """Ambient occlusion (transfer ao) with d_max = 2a at a distance a from the wall: the open
    fraction is 1 - (1/pi) * the cosine-weighted solid angle of the wall within 2a, 0.8045
    (Monte Carlo with 4M rays: 0.80451)."""
    position, normal, mask, proj, line = _wall_gbuffer()
    assert line.sum() > 20
    s = _all_bands(_horizon(transfer="ao", thickness=0.0, pattern="hash"), radius=1.5)
    s = _converged(s).replace_band("high", enabled=False).replace_band("low", enabled=False)
    s = s.replace_band("mid", dmax_abs=2.0, max_radius=4.0)
    albedo = np.full(position.shape, 0.5, np.float32)
    maps = compute_obscurances(
        position, normal, albedo, proj, s, mask=mask, diagonal=10.0, renderer=renderer
    )
    got = float(maps.mid[line].mean())
    # 0.01: the height field of 192^2 pixels cuts the crease by a pixel footprint, and 16
    # slices x 32 sectors quantise the angles.
    assert abs(got - 0.8045) < 0.01, got


def test_open_plane_is_exactly_open(renderer):
    s = _horizon(pattern="hash").validate()
    maps, _ = _render(renderer, make("plane"), s, size=(64, 48))
    assert maps.mask.mean() > 0.2
    for b in (*BANDS, "obscurance"):
        assert np.all(getattr(maps, b)[maps.mask] == 1.0), b


def test_concave_corner_is_darker_than_its_faces(renderer):
    s = _all_bands(_horizon(pattern="hash"), resolution=1, filter_radius=0).validate()
    scene = make("crease")
    camera = Camera(eye=(0.0, 2.5, 2.5), target=(0.0, 0.5, 0.5), fov=60.0)
    maps, _ = _render(renderer, scene, s, camera, (96, 96))
    inv = np.linalg.inv(maps.view)
    world = maps.position @ inv[:3, :3].T + inv[:3, 3]
    near = maps.mask & (np.maximum(world[..., 1], world[..., 2]) < 0.05)  # by the crease
    far = maps.mask & (np.maximum(world[..., 1], world[..., 2]) > 0.6)
    assert near.sum() > 10 and far.sum() > 10
    assert maps.high[near].mean() < maps.high[far].mean() - 0.05
    assert maps.obscurance[near].mean() < maps.obscurance[far].mean() - 0.1


def test_red_wall_bleeds_red_onto_the_floor(renderer):
    s = _horizon(pattern="hash").validate()
    scene = make("redwall")
    camera = Camera(eye=(0.0, 2.5, 3.0), target=(0.0, 0.4, 0.5), fov=60.0)
    maps, _ = _render(renderer, scene, s, camera, (96, 96))
    inv = np.linalg.inv(maps.view)
    world = maps.position @ inv[:3, :3].T + inv[:3, 3]
    floor = maps.mask & (world[..., 1] < 1e-3) & (world[..., 2] < 0.4) & (world[..., 2] > 0.02)
    assert floor.sum() > 20
    rgb = maps.obscurance_rgb[floor]
    # red light from the wall: more red than green or blue where the wall occludes
    assert (rgb[:, 0] - rgb[:, 1]).mean() > 0.02
    assert np.allclose(rgb[:, 1], rgb[:, 2], atol=1e-3)


def test_thickness_is_in_the_constants():
    s = _horizon(thickness=0.5).validate()
    c = band_constants(s, "mid", 10.0, 100.0, 100)
    assert c.thick and math.isclose(c.inv_thickness, 1.0 / (0.5 * 0.08 * 10.0), rel_tol=1e-6)
    thin = band_constants(s.replace(thickness=0.0), "mid", 10.0, 100.0, 100)
    assert not thin.thick and thin.inv_thickness == 0.0
