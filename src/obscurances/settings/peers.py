"""The peer estimators' own constants (ssao, hbao, sao, gtao), each from its source, and the pure
function from a band's constants to their :class:`~obscurances.settings.uniforms.PeerConstants`.

Where a paper leaves a constant open, the value chosen and why is said here and in
docs/algorithm.md ("The screen-space AO family"). Lengths are in units of the band's reach
d_max (SAO's and HBAO's defaults are stated for a 1 m radius, so a length of L metres there is
L x d_max here): the peers then see every scene at the scale they were tuned at.
"""

from __future__ import annotations

import math

import numpy as np

from .constants import enum_defines, pattern_defines
from .fields import Falloff, Transfer
from .uniforms import BandConstants, PeerConstants

# Crytek SSAO (Mittring 2007, "Finding Next Gen: CryEngine 2", SIGGRAPH course, section 8.5.4):
# points in a sphere around P, each occluded when the depth buffer is in front of it within the
# range. A plane hides half of any sphere, so the raw accessibility is 1/2 on a flat floor; the
# course shows no remap. SSAO_SCALE 2: accessibility x 2, clamped to 1, so that a plane is open
# (as the references have it) and a corner darker; our choice, the usual one in its ports.
SSAO_SCALE = 2.0
# The sphere kernel's radii grow as lerp(0.1, 1, ((i + 1) / N)^2): more points near P, where
# occluders matter most (Mittring gives no distribution; this one is the common port's).
SSAO_INNER = 0.1

# HBAO (Bavoil, Sainz, Dimitrov 2008, "Image-Space Horizon-Based Ambient Occlusion", SIGGRAPH
# talk): per direction the horizon above the tangent plane; the tangent angle is biased by an
# angle against the false occlusion of coarse facets. The talk leaves the bias to the user;
# 30 degrees is the value of NVIDIA's sample as we recall it (not re-read here: say so).
HBAO_ANGLE_BIAS = math.radians(30.0)

# Alchemy AO (McGuire, Osman, Bukowski, Hennessy 2011) on SAO's taps (McGuire, Mara, Luebke
# 2012): A = max(0, 1 - sigma (5 / s) sum f^3 max(v.n - beta, 0) / (v.v + eps)),
# f = max(R^2 - v.v, 0) / R^2, as the SAO reference code writes it, with its defaults:
# intensity sigma 1, bias beta 0.012 m, eps 0.01 m^2 for a radius of 1 m (in d_max units here).
SAO_INTENSITY = 1.0
SAO_BIAS = 0.012
SAO_EPSILON = 0.01
# SAO's spiral: NUM_SPIRAL_TURNS 7 (a prime: taps of neighbouring radii do not line up); its
# depth mips: a tap at a screen offset of 2^(m + LOG_MAX_OFFSET) pixels reads mip m, up to
# MAX_MIP_LEVEL 5 (the reference code's values).
SAO_SPIRAL_TURNS = 7
SAO_LOG_MAX_OFFSET = 3
SAO_MAX_MIP = 5

# GTAO (Jimenez, Wu, Pesce, Jarabo 2016, "Practical Realtime Strategies for Accurate Indirect
# Occlusion", ATVI-TR-16-01): the horizon falls off linearly toward the low horizon over the
# last GTAO_FALLOFF_RANGE of the radius (XeGTAO's tuned 0.615, Intel 2021: the report gives the
# form, XeGTAO the constant tuned against its 512-ray reference), and its thickness heuristic
# lets a horizon sink toward a lower sample by GTAO_THICKNESS_BLEND per step (a thin occluder
# does not hide all behind it). The report gives the heuristic's form, not a constant we could
# read: 0.1 is our choice, small, so that one lower sample moves the horizon by a tenth.
GTAO_FALLOFF_RANGE = 0.615
GTAO_THICKNESS_BLEND = 0.1


def sphere_kernel(n: int) -> np.ndarray:
    """(n, 4) float32 points (x, y, z, 0) in the unit ball for Crytek SSAO: directions on a
    Fibonacci sphere (even spread without a seed), radii lerp(SSAO_INNER, 1, ((i + 1) / n)^2)."""
    i = np.arange(n, dtype=np.float64)
    z = 1.0 - 2.0 * (i + 0.5) / n
    ring = np.sqrt(np.maximum(1.0 - z * z, 0.0))
    phi = i * math.pi * (3.0 - math.sqrt(5.0))  # the golden angle
    r = SSAO_INNER + (1.0 - SSAO_INNER) * ((i + 1.0) / n) ** 2
    out = np.zeros((n, 4), np.float32)
    out[:, 0], out[:, 1], out[:, 2] = ring * np.cos(phi) * r, ring * np.sin(phi) * r, z * r
    return out


def peer_constants(c: BandConstants) -> PeerConstants:
    """The peers' constants for a band of constants ``c`` (its reach and sample count)."""
    d = float(c.d_max)
    # GTAO's falloff: weight = clamp(dist * mul + add, 0, 1), 1 up to (1 - range) R, 0 at R.
    falloff = GTAO_FALLOFF_RANGE * d
    return PeerConstants(
        sphere=sphere_kernel(c.samples),
        ssao_scale=SSAO_SCALE,
        angle_bias=HBAO_ANGLE_BIAS,
        sao_intensity=SAO_INTENSITY,
        sao_bias=SAO_BIAS * d,
        sao_epsilon=SAO_EPSILON * d * d,
        falloff_mul=-1.0 / falloff,
        falloff_add=(d - falloff) / falloff + 1.0,
        thickness_blend=GTAO_THICKNESS_BLEND,
    )


def peer_defines(c: BandConstants) -> dict[str, object]:
    """The peers' loop counts and switches (shared by ssao, hbao, sao and gtao .frag)."""
    return {
        **enum_defines(Transfer, Falloff),
        **pattern_defines(c),
        "SSO_TRANSFER": int(c.transfer),
        "SSO_FALLOFF": int(c.falloff),
        "SSO_SAMPLES": c.samples,
        "SSO_SLICES": c.slices,
        "SSO_STEPS": c.steps,
        "SSO_SPIRAL_TURNS": SAO_SPIRAL_TURNS,
        "SSO_LOG_MAX_OFFSET": SAO_LOG_MAX_OFFSET,
        "SSO_MAX_MIP": SAO_MAX_MIP,
    }
