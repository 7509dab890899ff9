"""What every estimator's test checks against its NumPy twin (tests/test_STEM.py use it): the
GPU pass of ``passes.ESTIMATORS[name]`` against ``entry.twin`` on the G-buffer (or downsampled
level) it read, for each band, with each falloff, at the tolerance of tests/test_passes.py."""

from __future__ import annotations

import dataclasses

from obscurances.passes import estimator_entry, read_texture
from obscurances.settings import BANDS, Falloff

from .conftest import assert_images_close
from .test_passes import ATOL, FRACTION, _render, _sources


def check_against_twin(
    renderer, scene, settings, label: str, atol: float = ATOL, falloffs=tuple(Falloff)
) -> None:
    """Render ``scene`` with ``settings`` (whose estimator is under test), then per band and
    per falloff (of ``falloffs``: the ones the estimator reads) redraw the band with the same
    pass and compare it with the twin."""
    # Every band from the screen, the low one too (the scene's low band: tests/test_voxels.py).
    settings = settings.replace(low_source="screen").validate()
    e = estimator_entry(settings.estimator)
    maps, _ = _render(renderer, scene, settings)
    for b, (g, _gpu) in _sources(renderer, maps, settings, raw=True).items():
        k = settings.band(b).resolution
        source = renderer.gbuffer if k == 1 else renderer.levels[k]
        for falloff in falloffs:
            c = dataclasses.replace(renderer.constants[b], falloff=falloff)
            gpu = read_texture(renderer.bands[b].render(source, c))
            ref = e.twin(g["position"], g["normal"], g["albedo"], g["mask"], c)
            assert (gpu[g["mask"]] < 0.999).any(), f"{b} band sees no occlusion at all"
            name = f"{e.name}_{b}_{falloff.name.lower()}_{label}"
            assert_images_close(name, gpu, ref, atol, FRACTION)


def every_band(settings, **changes):
    for b in BANDS:
        settings = settings.replace_band(b, **changes)
    return settings
