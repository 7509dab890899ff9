"""Each lighting and combination setting changes the frame as its formula says (issue 14, item 12).

``--direct``, ``--ambient``, ``--ambient-color``, ``--light-dir`` and ``--background`` against
``twins.composite`` fed constants that this file computes from the settings itself (not
``settings.composite_constants``, the code under test); the twins of the composite and of the
occluder colour against their formulas written out here; ``--bleeding``; and each ``--combine``
mode against its formula on the bands the combination read (``Maps.low/mid/high``).
"""

from __future__ import annotations

import numpy as np
import pytest

from obscurances import SSOSettings, render_scene, twins
from obscurances.builtin import make
from obscurances.camera import auto_camera
from obscurances.settings import CompositeConstants

from .conftest import assert_images_close

SIZE = (96, 72)
BASE = SSOSettings(seed=2)

COMPOSITE_CHANGES = {
    "direct-0": {"direct": 0.0},
    "direct-2": {"direct": 2.0},
    "ambient": {"ambient": 0.3},
    "ambient-color": {"ambient_color": (1.0, 0.5, 0.25)},
    "light-dir": {"light_dir": (1.0, 0.0, 0.0)},
    "light-dir-long": {"light_dir": (0.0, 3.0, 0.0)},  # not unit: only its direction counts
    "background": {"background": (0.3, 0.6, 0.9)},
}


def _composite_constants(settings: SSOSettings) -> CompositeConstants:
    """The composite's constants as its documentation states them, written out here."""
    light = np.array(settings.light_dir, np.float64)
    light /= np.sqrt((light * light).sum())
    ambient = [settings.ambient * c for c in settings.ambient_color]
    return CompositeConstants(
        ambient=np.float32([*ambient, 0.0]),
        direct=np.float32([settings.direct] * 3 + [0.0]),
        light_dir=np.float32([*light, 0.0]),
        background=np.float32([*settings.background, 1.0]),
    )


@pytest.fixture(scope="module")
def scene():
    return make("default")


def _render(renderer, scene, settings):
    camera = auto_camera(scene.bounds, aspect=SIZE[0] / SIZE[1])
    return render_scene(scene, size=SIZE, camera=camera, settings=settings, renderer=renderer)


def _expected(maps, settings):
    return twins.composite(
        maps.normal, maps.albedo, maps.mask, maps.obscurance_rgb, _composite_constants(settings)
    )


@pytest.mark.parametrize("change", sorted(COMPOSITE_CHANGES))
def test_composite_setting_changes_final_as_its_formula_says(renderer, scene, change):
    settings = BASE.replace(**COMPOSITE_CHANGES[change]).validate()
    maps = _render(renderer, scene, settings)
    assert 0.2 < maps.mask.mean() < 0.95  # surfaces and background both in view
    expected = _expected(maps, settings)
    # The test can fail: the same maps composited with the default constants differ.
    default = _expected(maps, BASE)
    moved = np.abs(expected - default).max(-1) > 0.01
    assert moved.mean() > 0.05, f"{change} changes too few pixels to be seen"
    assert_images_close(f"effects_{change}", maps.final, expected, atol=1e-3)


def test_composite_twin_follows_its_formula():
    # Normals toward the light, away from it and across it; one background pixel.
    light = np.float32([0.0, 0.6, 0.8])
    normal = np.float32([[light, -light, [1.0, 0.0, 0.0], [0, 0, 1]]])
    albedo = np.float32([[[0.5, 0.25, 1.0]] * 4])
    obscurance = np.float32([[[0.5, 0.8, 1.0]] * 4])
    mask = np.array([[True, True, True, False]])
    c = CompositeConstants(
        ambient=np.float32([0.2, 0.4, 0.6, 0]),
        direct=np.float32([2.0, 2.0, 2.0, 0]),
        light_dir=np.float32([*light, 0]),
        background=np.float32([0.1, 0.2, 0.3, 1]),
    )
    got = twins.composite(normal, albedo, mask, obscurance, c)
    ambient_only = albedo[0, 0] * (c.ambient[:3] * obscurance[0, 0])
    np.testing.assert_allclose(got[0, 0], albedo[0, 0] * 2.0 + ambient_only, rtol=1e-6)
    np.testing.assert_allclose(got[0, 1], ambient_only, err_msg="lit from behind")
    np.testing.assert_allclose(got[0, 2], ambient_only, err_msg="lit from the side")
    np.testing.assert_allclose(got[0, 3], c.background[:3])


def test_occluder_colour_twin_follows_its_formula():
    albedo = np.float32([[0.9, 0.3, 0.0], [0.2, 0.2, 0.2]])
    scale = np.float32([2.0, 2.0, 2.0])
    for bleeding in (0.0, 0.25, 1.0):
        col = albedo * scale
        col = col / np.maximum(1.0, col.max(-1, keepdims=True))
        expected = (1.0 - bleeding) * 1.0 + bleeding * col
        got = twins.occluder_colour(albedo, scale, bleeding)
        np.testing.assert_allclose(got, expected, atol=1e-6, err_msg=f"bleeding {bleeding}")


def test_bleeding_zero_is_grey_and_one_shows_the_walls_colour(renderer):
    cornell = make("cornell")
    grey = _render(renderer, cornell, BASE.replace(bleeding=0.0).validate())
    spread = np.abs(grey.obscurance_rgb - grey.obscurance[..., None]).max()
    assert spread < 1e-5, f"--bleeding 0 leaves colour in the map ({spread:.3g})"
    full = _render(renderer, cornell, BASE.replace(bleeding=1.0).validate())
    rgb = full.obscurance_rgb[full.mask]
    assert np.abs(rgb[:, 0] - rgb[:, 1]).max() > 0.05, "--bleeding 1 gives no colour"


def _bands(maps) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    full = lambda b: np.concatenate(  # noqa: E731
        [getattr(maps, f"{b}_rgb"), getattr(maps, b)[..., None]], -1
    ).astype(np.float64)
    return full("low"), full("mid"), full("high")


@pytest.mark.parametrize("mode", ["product", "min", "mean"])
def test_combination_follows_its_mode(renderer, scene, mode):
    weights = {"low": 1.0, "mid": 2.0, "high": 5.0}
    settings = BASE.replace(combine=mode)
    for b, w in weights.items():
        settings = settings.replace_band(b, weight=w)
    maps = _render(renderer, scene, settings.validate())
    low, mid, high = _bands(maps)
    if mode == "product":
        expected = low * mid * high
    elif mode == "min":
        expected = np.minimum(np.minimum(low, mid), high)
    else:
        expected = (1.0 * low + 2.0 * mid + 5.0 * high) / 8.0
    combined = np.concatenate([maps.obscurance_rgb, maps.obscurance[..., None]], -1)
    # The modes differ where the bands do: the test can tell them apart.
    assert np.abs(low * mid * high - np.minimum(np.minimum(low, mid), high)).max() > 0.05
    assert_images_close(f"combine_{mode}", combined, expected, atol=1e-5)
