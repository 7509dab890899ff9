"""Alchemy AO / SAO (``sao.frag``, ``twins.sao``): GPU against its NumPy twin (taps on every
mip level of the point chain), and a plane is exactly open (v . n = 0 for every tap)."""

from __future__ import annotations

import numpy as np
import pytest

from obscurances import Camera, SSOSettings, render_scene
from obscurances.builtin import make
from obscurances.passes import ESTIMATORS
from obscurances.settings.peers import SAO_LOG_MAX_OFFSET

from .peer_checks import check_against_twin, every_band

BASE = ESTIMATORS["sao"].published_settings(SSOSettings(low_source="screen"))


@pytest.mark.parametrize(
    "label, settings",
    [
        ("sqrt_ign", BASE),
        ("ao_hash_more", every_band(BASE.replace(transfer="ao", pattern="hash"), samples=24)),
        # Screen radii of 100+ pixels: taps read mips 1 to 4 of the point chain.
        ("wide_tile", every_band(BASE.replace(pattern="tile"), radius=4.0, max_radius=2.0)),
    ],
)
def test_sao_matches_its_twin(renderer, label, settings):
    check_against_twin(renderer, make("default"), settings, label)


def test_wide_taps_reach_the_mip_chain(renderer):
    """The wide case above is one whose taps go past 2^LOG_MAX_OFFSET pixels (mip 1 and up)."""
    from .test_passes import _render

    s = every_band(BASE.replace(pattern="tile"), radius=4.0, max_radius=2.0).validate()
    _render(renderer, make("default"), s)
    c = renderer.constants["mid"]
    assert c.max_radius_px > 2 ** (SAO_LOG_MAX_OFFSET + 2)


@pytest.mark.parametrize("eye", [(0, 0, 5), (1.5, 1.0, 4)])
def test_plane_is_exactly_open(renderer, eye):
    maps = render_scene(
        "plane", size=(96, 72), camera=Camera(eye, (0, 0, 0)), settings=BASE, renderer=renderer
    )
    assert maps.mask.mean() > 0.2
    assert np.all(maps.obscurance[maps.mask] == 1.0)
