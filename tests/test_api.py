"""The array API: compute_obscurances on a user's own G-buffer gives what render_scene gives."""

from __future__ import annotations

import numpy as np
import pytest

from obscurances import Camera, SSOSettings, compute_obscurances, render_scene
from obscurances.builtin import make
from obscurances.errors import SettingsError


def test_own_gbuffer_reproduces_render_scene(renderer):
    scene = make("redwall")
    camera = Camera((0, 2.2, 5.0), (0, 0.6, 0.8))
    # A G-buffer alone draws the screen's low band (auto); the scene's is render_scene's
    # default, so both are asked for the screen's here (the scene's: tests/test_voxels.py).
    settings = SSOSettings(seed=2, low_source="screen")
    rendered = render_scene(
        scene, size=(96, 72), camera=camera, settings=settings, renderer=renderer
    )
    own = compute_obscurances(
        rendered.position,
        rendered.normal,
        rendered.albedo,
        rendered.projection,
        settings,
        mask=rendered.mask,
        diagonal=scene.diagonal,
        renderer=renderer,
    )
    # Same G-buffer and reaches; the mean albedo comes from the visible pixels instead of the
    # whole scene, so compare the scalar maps exactly and the colour maps loosely.
    for key in ("low", "mid", "high", "obscurance"):
        assert np.allclose(getattr(own, key), getattr(rendered, key), atol=1e-5), key
    assert np.abs(own.obscurance_rgb - rendered.obscurance_rgb).mean() < 0.05
    assert np.array_equal(own.mask, rendered.mask)
    assert np.allclose(own.view, np.eye(4))


def test_default_mask_and_diagonal(renderer):
    rendered = render_scene("crease", size=(64, 48), renderer=renderer)
    pos = np.where(rendered.mask[..., None], rendered.position, np.nan)
    own = compute_obscurances(
        pos, rendered.normal, rendered.albedo, rendered.projection, renderer=renderer
    )
    assert np.array_equal(own.mask, rendered.mask)
    assert (own.obscurance[~own.mask] == 1).all()
    assert own.obscurance[own.mask].min() < 0.9


@pytest.mark.parametrize(
    "bad",
    [
        {"normal": np.zeros((4, 4, 3))},
        {"projection": np.eye(3)},
        {"mask": np.zeros((8, 8), bool)},
        {"normal": np.zeros((8, 8, 3))},
        {"normal": np.full((8, 8, 3), np.nan)},
        {"albedo": np.full((8, 8, 3), np.inf)},
        {"position": np.full((8, 8, 3), np.nan), "mask": np.ones((8, 8), bool)},
    ],
)
def test_bad_arrays_raise_settings_errors(renderer, bad):
    args = {
        "position": np.full((8, 8, 3), [0.0, 0.0, -1.0]),
        "normal": np.tile([0, 0, 1.0], (8, 8, 1)),
        "albedo": np.full((8, 8, 3), 0.5),
        "projection": Camera((0, 0, 1), (0, 0, 0)).projection(1),
    }
    args.update(bad)
    mask = args.pop("mask", None)
    with pytest.raises(SettingsError):
        compute_obscurances(**args, mask=mask, renderer=renderer)


def test_gpu_timer_times_the_same_passes(renderer):
    scene = make("plane")
    camera = Camera((0, 2, 3), (0, 0, 0))
    renderer.set_scene(scene)
    renderer.render(camera, SSOSettings(), (64, 48), timing=True)
    wall = dict(renderer.timings_ms)
    for _ in range(2):  # the query pool is reused from frame to frame
        renderer.render(camera, SSOSettings(), (64, 48), timing=True, timer="gpu")
        assert renderer.timings_ms.keys() == wall.keys()
        assert all(v >= 0 for v in renderer.timings_ms.values())
    with pytest.raises(SettingsError):
        renderer.render(camera, SSOSettings(), (64, 48), timing=True, timer="bogus")
