"""GTAO (``gtao.frag``, ``twins.gtao``): GPU against its NumPy twin; a plane's visibility
averages to 1 over slices (one slice alone is |n_p| (cos g + g sin g), 1 only on average)."""

from __future__ import annotations

import pytest

from obscurances import Camera, SSOSettings, render_scene
from obscurances.builtin import make
from obscurances.passes import ESTIMATORS

from .peer_checks import check_against_twin, every_band

BASE = ESTIMATORS["gtao"].published_settings(SSOSettings(low_source="screen"))


@pytest.mark.parametrize(
    "label, settings",
    [
        ("sqrt_ign", BASE),
        ("ao_hash", BASE.replace(transfer="ao", pattern="hash", seed=9)),
        (
            "linear_tile_more",
            every_band(BASE.replace(transfer="linear", pattern="tile"), slices=4, steps=10),
        ),
    ],
)
def test_gtao_matches_its_twin(renderer, label, settings):
    check_against_twin(renderer, make("default"), settings, label)


@pytest.mark.parametrize("eye", [(0, 0, 5), (1.5, 1.0, 4)])
def test_plane_averages_to_open_over_slices(renderer, eye):
    settings = every_band(BASE, slices=16, filter_radius=0)
    maps = render_scene(
        "plane",
        size=(96, 72),
        camera=Camera(eye, (0, 0, 0)),
        settings=settings,
        renderer=renderer,
    )
    assert maps.mask.mean() > 0.2
    # 0.02: sixteen stratified slices of a smooth weight, each pixel's clamped at 1.
    assert maps.obscurance[maps.mask].mean() > 0.98
