"""Per-pixel sample patterns (settings.Pattern, shaders/pattern.glsl, twins.pattern).

The patterns are studied on the reference's 256 x 256 images of the rotation, as the unit
complex number z = e^{iθ} per pixel (so that angles near 0 and 2π count as close), and of the
radius offset. The GPU uses the same integer hashes bit for bit (tests/test_passes.py holds the
band passes of every pattern to the reference), so what holds here holds on screen.

* ``tile`` repeats every 4 pixels: its autocorrelation is 1 at every lag that is a multiple of 4.
* ``hash`` (PCG2D) is white noise: no autocorrelation above 0.05 at any non-zero lag (the
  noise floor on 256² pixels is about 1/256 ≈ 0.004, the largest of 65,535 lags about 0.015),
  its power spread evenly over all frequencies, and its values uniform.
* ``ign`` (Jimenez 2014) is not period-free: it is a lattice by design and nearly repeats at
  small lags (autocorrelation 0.98 at lag (1, -5)). What it is for is spread: every 3 x 3 window
  covers the circle, so a filter of that size averages it out, and it has almost no
  low-frequency power (blue-noise-like).
"""

from __future__ import annotations

import numpy as np
import pytest

from obscurances import SSOSettings, twins
from obscurances.settings import band_constants, pattern_key, pcg2d

N = 256


def _pattern(name: str, seed: int = 0, band: str = "low") -> np.ndarray:
    c = band_constants(SSOSettings(pattern=name, seed=seed), band, 10.0, 300.0, 200)
    py, px = np.mgrid[0:N, 0:N]
    return twins.pattern(px, py, c)


def _rotation(p: np.ndarray) -> np.ndarray:
    return p[..., 0].astype(np.float64) + 1j * p[..., 1]


def _autocorrelation(z: np.ndarray) -> np.ndarray:
    """|circular autocorrelation| of the mean-free image, 1 at lag 0; index [dy, dx]."""
    z = z - z.mean()
    f = np.fft.fft2(z)
    r = np.fft.ifft2(np.abs(f) ** 2) / (np.abs(z) ** 2).sum()
    return np.abs(r)


def _window_spread(z: np.ndarray, k: int) -> float:
    """Mean over all k x k windows of |mean of z in the window|: 0 when every window's
    rotations cancel, about 1/k for white noise."""
    windows = np.lib.stride_tricks.sliding_window_view(z, (k, k))
    return float(np.abs(windows.mean(axis=(-1, -2))).mean())


def _low_power(z: np.ndarray, cutoff: float = 1 / 8) -> float:
    """Fraction of the image's (mean-free) power below ``cutoff`` cycles per pixel."""
    power = np.abs(np.fft.fft2(z - z.mean())) ** 2
    f = np.hypot(*np.meshgrid(np.fft.fftfreq(N), np.fft.fftfreq(N)))
    return float(power[f < cutoff].sum() / power.sum())


def test_pcg2d_matches_the_published_reference_values():
    # pcg2d of Jarzynski & Olano 2020 evaluated by hand in Python integers (mod 2^32).
    def pcg(x: int, y: int) -> tuple[int, int]:
        m, c, mask = 1664525, 1013904223, 0xFFFFFFFF
        x, y = (x * m + c) & mask, (y * m + c) & mask
        x = (x + y * m) & mask
        y = (y + x * m) & mask
        x, y = x ^ (x >> 16), y ^ (y >> 16)
        x = (x + y * m) & mask
        y = (y + x * m) & mask
        return x ^ (x >> 16), y ^ (y >> 16)

    xs = np.array([0, 1, 2, 640, 4095, 0xFFFFFFFF], np.uint32)
    ys = np.array([0, 0, 3, 479, 17, 0xFFFFFFFF], np.uint32)
    hx, hy = pcg2d(xs, ys)
    assert [(int(a), int(b)) for a, b in zip(hx, hy, strict=True)] == [
        pcg(int(a), int(b)) for a, b in zip(xs, ys, strict=True)
    ]


def test_ign_fixed_point_matches_the_float_formula():
    py, px = np.mgrid[0:64, 0:64]
    exact = np.mod(52.9829189 * np.mod(0.06711056 * px + 0.00583715 * py, 1.0), 1.0)
    fixed = twins.ign(px.astype(np.uint32), py.astype(np.uint32)) / 2.0**32
    err = np.abs(fixed - exact)
    assert np.minimum(err, 1 - err).max() < 1e-6


def test_tile_repeats_every_four_pixels():
    r = _autocorrelation(_rotation(_pattern("tile")))
    for dy, dx in [(0, 4), (4, 0), (4, 4), (0, 8), (8, 12)]:
        assert r[dy, dx] > 0.999, (dy, dx, r[dy, dx])
    # ... and not in between: lag (0, 2) pairs different cells of the tile.
    assert r[0, 2] < 0.9


@pytest.mark.parametrize("seed", [0, 1, 12345])
@pytest.mark.parametrize("band", ["low", "mid", "high"])
def test_hash_has_no_period(seed, band):
    p = _pattern("hash", seed, band)
    for image in (_rotation(p), p[..., 2].astype(np.float64)):
        r = _autocorrelation(image)
        r[0, 0] = 0.0
        lag = np.unravel_index(np.argmax(r), r.shape)
        assert r.max() < 0.05, f"autocorrelation {r.max():.3f} at lag {lag}"
    # Rotation and offset are independent: no cross-correlation at any lag.
    a = p[..., 0] - p[..., 0].mean()
    o = p[..., 2] - p[..., 2].mean()
    cross = np.abs(np.fft.ifft2(np.fft.fft2(a) * np.conj(np.fft.fft2(o))))
    assert cross.max() / np.sqrt((a**2).sum() * (o**2).sum()) < 0.05
    # White: the power below 1/8 cycle per pixel is the share of that disk in frequency space.
    assert _low_power(_rotation(p)) == pytest.approx(np.pi / 64, rel=0.2)


def test_hash_values_are_uniform_and_differ_per_seed_and_band():
    p = _pattern("hash")
    angle = np.mod(np.arctan2(p[..., 1], p[..., 0]), 2 * np.pi)
    for values, top in ((angle, 2 * np.pi), (p[..., 2], 1.0)):
        counts, _ = np.histogram(values, bins=16, range=(0, top))
        expected = values.size / 16
        assert np.abs(counts - expected).max() < 5 * np.sqrt(expected)
    assert (p[..., 2] >= 0).all() and (p[..., 2] < 1).all()
    assert np.allclose(np.hypot(p[..., 0], p[..., 1]), 1.0, atol=1e-6)
    others = [_pattern("hash", 1), _pattern("hash", 0, "mid")]
    for q in others:
        assert np.abs(q - p).mean() > 0.1
    keys = {tuple(pattern_key(s, b)) for s in range(4) for b in ("low", "mid", "high")}
    assert len(keys) == 12


def test_tile_pattern_keeps_the_rotation_table():
    from obscurances.settings import rotation_tile

    p = _pattern("tile", 3, "mid")
    table = rotation_tile(3, "mid")
    assert np.array_equal(p[1, 2, :2], table[2 + 4 * 1, :2])
    assert (p[..., 2] == 0).all()  # no radius offset: the tile's sample positions are unchanged


def test_ign_spreads_every_small_window_and_has_little_low_frequency_power():
    ign, white, tile = (_rotation(_pattern(n)) for n in ("ign", "hash", "tile"))
    # Every 3 x 3 window of IGN nearly cancels; white noise leaves about 1/3.
    assert _window_spread(ign, 3) < 0.05 < 0.25 < _window_spread(white, 3)
    # Only the 4 x 4 windows of the tile cancel (one whole tile), not its 3 x 3 windows.
    assert _window_spread(tile, 4) < 0.05 < 0.15 < _window_spread(tile, 3)
    assert _low_power(ign) < 0.005
    # Its offsets (the transposed gradient) are unrelated to its angles.
    p = _pattern("ign")
    a, o = p[..., 0] - p[..., 0].mean(), p[..., 2] - p[..., 2].mean()
    cross = np.abs(np.fft.ifft2(np.fft.fft2(a) * np.conj(np.fft.fft2(o))))
    assert cross.max() / np.sqrt((a**2).sum() * (o**2).sum()) < 0.05


def test_every_pattern_is_selectable_from_the_command_line():
    from obscurances.cli import build_parser, settings_from_args

    for name in ("tile", "hash", "ign"):
        args = build_parser().parse_args(["render", "plane", "--pattern", name])
        assert settings_from_args(args).pattern.name.lower() == name


def test_why_the_angle_takes_pcg2ds_second_word():
    # The first word of PCG2D gets one mixing step fewer, and its top bits keep a lattice that
    # shows in the rotation (pattern.glsl); the second word has none.
    py, px = np.mgrid[0:N, 0:N].astype(np.uint32)
    first, second = pcg2d(px, py)
    peaks = []
    for word in (first, second):
        r = _autocorrelation(np.exp(2j * np.pi * (word >> np.uint32(8)) / 2.0**24))
        r[0, 0] = 0.0
        peaks.append(r.max())
    assert peaks[0] > 0.2 > 0.05 > peaks[1], peaks
