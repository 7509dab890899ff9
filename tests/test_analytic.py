"""Analytic behaviour of the method on built-in test scenes (obscurances.builtin).

Each test states what the paper's method must do on a scene whose geometry is known exactly;
world positions are recovered from the camera-space G-buffer with the inverse view matrix.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from obscurances import Camera, SSOSettings, render_scene
from obscurances.passes import ESTIMATORS


def world(maps) -> np.ndarray:
    inv = np.linalg.inv(maps.view.astype(np.float64))
    return maps.position.astype(np.float64) @ inv[:3, :3].T + inv[:3, 3]


@pytest.mark.parametrize("estimator", ["paper", "hemisphere", "horizon"])
@pytest.mark.parametrize("eye", [(0, 0, 5), (1.5, 1.0, 4)])
def test_flat_plane_is_unoccluded(renderer, estimator, eye):
    maps = render_scene(
        "plane",
        size=(96, 72),
        camera=Camera(eye, (0, 0, 0)),
        settings=SSOSettings(estimator=estimator),
        renderer=renderer,
    )
    assert maps.mask.mean() > 0.2
    assert maps.obscurance[maps.mask].min() >= 0.99
    assert maps.obscurance_rgb[maps.mask].min() >= 0.99


def _floor_profile(maps, key: str, edges: np.ndarray) -> np.ndarray:
    """Mean of map ``key`` on floor pixels (y = 0) binned by distance z to the wall at z = 0."""
    w = world(maps)
    floor = maps.mask & (np.abs(w[..., 1]) < 1e-3) & (np.abs(w[..., 0]) < 1.5)
    values = getattr(maps, key)
    out = []
    for lo, hi in itertools.pairwise(edges):
        sel = floor & (w[..., 2] >= lo) & (w[..., 2] < hi)
        assert sel.sum() >= 20, f"bin [{lo:.2f}, {hi:.2f}) has only {sel.sum()} pixels"
        out.append(values[sel].mean())
    return np.array(out)


@pytest.mark.parametrize("estimator", list(ESTIMATORS))  # every registered estimator
def test_crease_darkens_toward_the_corner(renderer, estimator):
    settings = SSOSettings(estimator=estimator, seed=1)
    maps = render_scene(
        "crease",
        size=(160, 120),
        camera=Camera((0, 2.2, 5.0), (0, 0.6, 0.8)),
        settings=settings,
        renderer=renderer,
    )
    reach = settings.resolved(5.66).low.dmax_abs  # crease diagonal: |(4, 4, 4)| = 6.93
    edges = np.linspace(0.0, min(reach, 3.0), 9)
    profile = _floor_profile(maps, "obscurance", edges)
    # Monotonic on average: each bin at least as open as the one nearer the wall (noise 0.01).
    assert np.all(np.diff(profile) > -0.01), profile
    # The hemisphere estimator counts every sample that found nothing as open: fainter.
    assert profile[-1] - profile[0] > (0.05 if estimator == "hemisphere" else 0.1), profile


def test_red_wall_bleeds_onto_white_floor(renderer):
    camera = Camera((0, 2.2, 5.0), (0, 0.6, 0.8))
    maps = render_scene("redwall", size=(160, 120), camera=camera, renderer=renderer)
    w = world(maps)
    near = maps.mask & (np.abs(w[..., 1]) < 1e-3) & (w[..., 2] < 0.5) & (np.abs(w[..., 0]) < 1.5)
    r, g, b = (maps.obscurance_rgb[near][:, k].mean() for k in range(3))
    assert r > g + 0.05 and r > b + 0.05, (r, g, b)

    grey = render_scene(
        "redwall",
        size=(160, 120),
        camera=camera,
        settings=SSOSettings(bleeding=0.0),
        renderer=renderer,
    )
    rgb = grey.obscurance_rgb[grey.mask]
    assert np.abs(rgb[:, 0] - rgb[:, 1]).max() < 1e-3 and np.abs(rgb[:, 0] - rgb[:, 2]).max() < 1e-3
    # Without bleeding the colour map is the scalar map.
    assert np.allclose(rgb[:, 0], grey.obscurance[grey.mask], atol=1e-3)


def test_small_bump_shows_in_high_not_low(renderer):
    # The paper's band design: the low band's narrow cone (40 degrees) keeps only what lies
    # above P. (The horizon estimator has no cone by default: its low band is W(P) over its
    # reach, where a near bump occludes too, as in the traced low band.)
    maps = render_scene(
        "bump",
        size=(200, 150),
        camera=Camera((0, 5, 7), (0, 0, 0)),
        settings=SSOSettings.preset("paper").replace(seed=2),
        renderer=renderer,
    )
    w = world(maps)
    cheb = np.maximum(np.abs(w[..., 0]), np.abs(w[..., 2]))
    ring = maps.mask & (np.abs(w[..., 1]) < 1e-3) & (cheb > 0.1) & (cheb < 0.3)
    assert ring.sum() > 30
    high, low = 1.0 - maps.high[ring].mean(), 1.0 - maps.low[ring].mean()
    assert high > 0.03 and low < 0.25 * high, (high, low)


def test_large_object_shows_in_low_where_high_sees_nothing(renderer):
    maps = render_scene(
        "bigbox",
        size=(160, 120),
        camera=Camera((0, 6, 9), (0, 0, 0)),
        settings=SSOSettings(seed=4),
        renderer=renderer,
    )
    w = world(maps)
    cheb = np.maximum(np.abs(w[..., 0]), np.abs(w[..., 2]))
    # 0.3 to 1.0 from the box's faces: beyond high's reach (0.02 x diagonal 14.5 = 0.29).
    ring = maps.mask & (np.abs(w[..., 1]) < 1e-3) & (cheb > 1.8) & (cheb < 2.5)
    assert ring.sum() > 100
    high, low = 1.0 - maps.high[ring].mean(), 1.0 - maps.low[ring].mean()
    assert high < 1e-3 and low > 0.05, (high, low)


def test_same_seed_same_output_other_seed_differs(renderer):
    a = render_scene("default", size=(80, 60), settings=SSOSettings(seed=5), renderer=renderer)
    b = render_scene("default", size=(80, 60), settings=SSOSettings(seed=5), renderer=renderer)
    c = render_scene("default", size=(80, 60), settings=SSOSettings(seed=6), renderer=renderer)
    for key in ("low", "mid", "high", "obscurance_rgb", "final"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    assert not np.array_equal(a.obscurance, c.obscurance)


def test_smooth_normals_make_curved_surfaces_occlude_themselves(renderer):
    # The paper's argument for flat normals: on a coarsely tessellated convex sphere a smooth
    # normal tilts toward the neighbouring facets, so the sphere darkens itself; flat normals
    # see every facet fall away below the tangent plane.
    from obscurances.builtin import _icosphere
    from obscurances.scene import MeshPart, Scene

    ico = _icosphere((0.0, 0.0, 0.0), 1.0, 1)  # 80 triangles
    scene = Scene([MeshPart(ico.positions, ico.faces, normals=ico.normals)], "sphere").validate()
    camera = Camera((0, 0, 4), (0, 0, 0))
    # The paper's estimator in a wide cone, in which a tilted normal finds the neighbouring facets
    # (the horizon estimator darkens the smooth sphere too, by 0.016 on average, and leaves the
    # flat one exactly open).
    wide = SSOSettings(estimator="paper")
    for b in ("low", "mid", "high"):
        wide = wide.replace_band(b, angle=85.0)
    flat = render_scene(scene, size=(96, 72), camera=camera, settings=wide, renderer=renderer)
    smooth = render_scene(
        scene,
        size=(96, 72),
        camera=camera,
        settings=wide.replace(smooth_normals=True),
        renderer=renderer,
    )
    assert flat.obscurance[flat.mask].min() >= 0.99
    assert smooth.obscurance[smooth.mask].mean() < flat.obscurance[flat.mask].mean() - 0.02


def test_normalised_bleeding_of_a_grey_scene_is_plain_obscurance(renderer):
    from obscurances.builtin import make
    from obscurances.scene import MeshPart, Scene

    crease = make("crease")
    grey = Scene(
        [MeshPart(p.positions, p.faces, base_color=(0.3, 0.3, 0.3)) for p in crease.parts], "grey"
    ).validate()
    camera = Camera((0, 2.2, 5.0), (0, 0.6, 0.8))
    bleed = render_scene(grey, size=(96, 72), camera=camera, renderer=renderer)
    plain = render_scene(
        grey, size=(96, 72), camera=camera, settings=SSOSettings(bleeding=0.0), renderer=renderer
    )
    # Equal up to the fp16 rounding of the stored albedo (0.3 -> 0.2998).
    assert np.allclose(bleed.obscurance_rgb, plain.obscurance_rgb, atol=2e-3)
    raw = render_scene(
        grey,
        size=(96, 72),
        camera=camera,
        settings=SSOSettings(normalize_bleeding=False),
        renderer=renderer,
    )
    occluded = plain.obscurance < 0.9
    assert occluded.sum() > 50
    # Unnormalised, a 0.3-albedo occluder passes only 30 % of rho: much darker.
    assert (raw.obscurance_rgb[occluded] < plain.obscurance_rgb[occluded] - 0.02).all()
