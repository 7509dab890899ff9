"""The sample patterns' mathematics: the kernel, the rotation tile, PCG2D, interleaved gradient
noise and the per-frame turn (``pattern.glsl``, ``reference.pattern``).
"""

from __future__ import annotations

import math

import numpy as np

from .fields import BANDS

# Size of the tiled per-pixel rotation pattern. The paper reads its random numbers from a texture;
# a 4x4 tile is the interleaved-sampling size Crytek SSAO and HBAO use (docs/algorithm.md).
ROTATION_TILE = 4


def sample_kernel(samples: int, seed: int, band: str) -> np.ndarray:
    """(samples, 4) float32 rows (x, y, t, u): offsets in the unit disk, stratified in area and
    angle, t = r² and u the jitter within the ring.

    Sample i sits at radius √t_i, t_i = (i + u_i) / N (equal-area rings, so image-space neighbours
    are covered uniformly) and angle 2π(i·φ⁻¹ + v_i/N) (golden-ratio spacing). u, v come from a
    generator seeded by (seed, band), so each band has its own, reproducible pattern. The ``hash``
    and ``ign`` patterns replace u_i per pixel by fract(u_i + offset) (a Cranley-Patterson
    rotation of the jitter: every sample stays in its ring), so they need t and u.
    """
    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, BANDS.index(band), 1])
    i = np.arange(samples, dtype=np.float64)
    u, v = rng.random(samples), rng.random(samples)
    r = np.sqrt((i + u) / samples)
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    a = 2.0 * math.pi * (i * golden + v / samples)
    out = np.zeros((samples, 4), np.float32)
    out[:, 0], out[:, 1] = r * np.cos(a), r * np.sin(a)
    out[:, 2], out[:, 3] = (i + u) / samples, u
    return out


def rotation_tile(seed: int, band: str, tile: int = ROTATION_TILE, frame: int = 0) -> np.ndarray:
    """(tile², 4) float32 (cos, sin) of per-pixel rotations, stratified over the full turn, all
    turned by :func:`frame_angle` at ``frame`` of temporal accumulation."""
    rng = np.random.default_rng([int(seed) & 0xFFFFFFFF, BANDS.index(band), 2])
    n = tile * tile
    angles = 2.0 * math.pi * (rng.permutation(n) + rng.random(n)) / n
    if frame:
        angles = angles + frame_angle(frame)
    out = np.zeros((n, 4), np.float32)
    out[:, 0], out[:, 1] = np.cos(angles), np.sin(angles)
    return out


# PCG2D (Jarzynski & Olano, "Hash Functions for GPU Rendering", JCGT 9(3), 2020), their PCG hash
# for two 32-bit inputs: the LCG step of Numerical Recipes (Press et al., multiplier 1664525,
# increment 1013904223) on both words, then two rounds of cross-multiplication and a 16-bit
# xorshift. Handed to pattern.glsl as #defines (pattern_defines), so this is the only copy.
PCG_MULTIPLIER = 1664525
PCG_INCREMENT = 1013904223

# Interleaved gradient noise (Jimenez, "Next Generation Post Processing in Call of Duty: Advanced
# Warfare", SIGGRAPH 2014): ign(x, y) = fract(IGN_SCALE * fract(IGN_X * x + IGN_Y * y)). We
# evaluate it in 0.32 fixed point (pattern_defines), so that the GPU and the NumPy twin agree bit
# for bit; in float, a fused multiply-add on one side moves the inner fract by an ulp, which the
# factor 52.98 turns into a visibly different rotation.
IGN_X = 0.06711056
IGN_Y = 0.00583715
IGN_SCALE = 52.9829189


def pcg2d(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """PCG2D of uint32 arrays (wrapping arithmetic), bit for bit ``sso_pcg2d`` in pattern.glsl."""
    m, c = np.uint32(PCG_MULTIPLIER), np.uint32(PCG_INCREMENT)
    x = np.asarray(x, np.uint32) * m + c
    y = np.asarray(y, np.uint32) * m + c
    x = x + y * m
    y = y + x * m
    x, y = x ^ (x >> np.uint32(16)), y ^ (y >> np.uint32(16))
    x = x + y * m
    y = y + x * m
    x, y = x ^ (x >> np.uint32(16)), y ^ (y >> np.uint32(16))
    return x, y


def ign_fixed_point() -> tuple[int, int, int, int]:
    """IGN's constants in 0.32 fixed point: (x step, y step, whole part of the scale, fraction
    of the scale), for ``fract(s·f) = (whole·F + ⌊fraction·F / 2³²⌋) mod 2³²`` with F = f·2³²."""
    whole = int(IGN_SCALE)
    return (
        round(IGN_X * 2**32),
        round(IGN_Y * 2**32),
        whole,
        round((IGN_SCALE - whole) * 2**32),
    )


def pattern_key(seed: int, band: str, frame: int = 0) -> np.ndarray:
    """(2,) uint32: the per-(seed, band, frame) shift of the ``hash`` and ``ign`` pattern, itself
    PCG2D of (seed, band index + 3 · frame), so that bands, seeds and the frames of temporal
    accumulation see unrelated parts of the pattern (frame 0: the still image's key)."""
    y = BANDS.index(band) + len(BANDS) * int(frame)
    x, y = pcg2d(np.array([int(seed) & 0xFFFFFFFF]), np.array([y & 0xFFFFFFFF]))
    return np.array([x[0], y[0]], np.uint32)


# Golden-ratio sequence (Weyl's equidistribution; the golden ratio is the "most irrational"
# number, so any N consecutive terms of fract(f / phi) split the unit interval into gaps of at
# most three lengths, the most even of all 1-D sequences): the tile pattern's turn per frame.
GOLDEN_FRACTION = (math.sqrt(5.0) - 1.0) / 2.0


def frame_angle(frame: int) -> float:
    """Radians by which the ``tile`` pattern turns at ``frame`` of temporal accumulation:
    2π · fract(frame · φ⁻¹), so that the rotations of consecutive frames interleave evenly."""
    return 2.0 * math.pi * ((int(frame) * GOLDEN_FRACTION) % 1.0)


def filter_plateau(radius: int, tile: int = ROTATION_TILE) -> int:
    """Height of the filter's trapezoid of spatial weights min(R + 1 − |o|, plateau).

    The trapezoid is a box of width a convolved with a box of width b, a + b − 1 = 2R + 1 taps,
    a = min(tile, 2R + 2 − tile): a box as wide as the rotation tile, whose spectrum is zero at
    the tile's period and its harmonics, so from R = tile / 2 on the tile is cancelled exactly on
    a plane, and the other box tapers the weights to the window's edge (R = 3: the tent 1 2 3 4
    3 2 1; R = 2: 1 2 2 2 1). Below that the window cannot hold the tile: a plain tent.
    """
    a = min(tile, 2 * radius + 2 - tile)
    return a if a >= 1 else radius + 1
