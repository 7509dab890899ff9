"""obscurances.timing.interleaved_laps, the quality benchmarks' interleaved timing, on a real
renderer: every configuration gets rounds x frames timed frames of its own passes."""

from __future__ import annotations

from obscurances import Camera, SSOSettings
from obscurances.builtin import make
from obscurances.timing import interleaved_laps


def test_interleaved_laps_time_each_configuration_rounds_times_frames(renderer):
    renderer.set_scene(make("plane"))
    camera = Camera((0, 2, 3), (0, 0, 0))
    base = SSOSettings()
    filtered = base.replace_band("low", filter_radius=2).validate()
    unfiltered = base.replace_band("low", filter_radius=0).validate()
    laps = interleaved_laps(renderer, camera, [filtered, unfiltered], (64, 48), rounds=2, frames=3)
    assert [len(frames) for frames in laps] == [6, 6]
    # Each configuration's own passes: the low band's filter pass only where it filters.
    assert all("low_filter" in t for t in laps[0])
    assert not any("low_filter" in t for t in laps[1])
    assert all(v >= 0 for frames in laps for t in frames for v in t.values())
