"""The NumPy twin of every pass: the readable specification of what the shaders compute.

Each function follows its shader line by line, under the same names and in the same order,
vectorised over pixels in float32, and reads the same constants objects
(:mod:`obscurances.settings`), so tests can compare GPU and reference pixel by pixel on tiny
images. Images are top row first, as everywhere in the public API; where a pass depends on pixel
coordinates (the rotation tile, sample offsets) it works in GL window coordinates, x right and
y up from the bottom-left pixel, exactly like ``gl_FragCoord``.

Simplifications, all irrelevant to the tests that use them:

* :func:`gbuffer` is a small scan-line-free rasteriser (one triangle at a time, pixel centres,
  perspective-correct interpolation, no clipping: triangles must lie in front of the near plane).
  Pixels on a shared triangle edge may pick either triangle (GL's top-left rule is not copied).
  Textures are sampled bilinearly at level 0 (the GPU uses mipmaps).

One module per shader stem, as the passes (:mod:`obscurances.passes`): :mod:`.gbuffer`,
:mod:`.transfer`, :mod:`.pattern`, :mod:`.occluder`, :mod:`.obscurance`, :mod:`.horizon`,
:mod:`.filter`, :mod:`.downsample`, :mod:`.temporal`, :mod:`.combine`, :mod:`.composite`,
:mod:`.voxelize`, :mod:`.voxel_obscurance`; the peer estimators' :mod:`.ssao`, :mod:`.hbao`,
:mod:`.sao`, :mod:`.gtao` and their weight of an occluder, :mod:`.falloff`.
"""

from __future__ import annotations

from ._common import F32
from .combine import combine, upsample
from .composite import composite
from .downsample import downsample
from .filter import filter
from .gbuffer import gbuffer
from .horizon import SECTORS, horizon
from .obscurance import obscurance
from .occluder import occluder_colour
from .pattern import ign, pattern
from .temporal import camera_motion, temporal
from .transfer import transfer
from .voxel_obscurance import voxel_obscurance
from .voxelize import scene_triangles, voxelize

__all__ = [
    "F32",
    "SECTORS",
    "camera_motion",
    "combine",
    "composite",
    "downsample",
    "filter",
    "gbuffer",
    "horizon",
    "ign",
    "obscurance",
    "occluder_colour",
    "pattern",
    "scene_triangles",
    "temporal",
    "transfer",
    "upsample",
    "voxel_obscurance",
    "voxelize",
]
