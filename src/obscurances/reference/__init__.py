"""NumPy reference of every pass: the readable specification of what the shaders compute.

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
:mod:`.voxelize`, :mod:`.voxel_obscurance`.
"""

from __future__ import annotations

from ._common import (  # noqa: F401
    F32,
    _atan2,
    _dot,
    _normalize,
)
from .combine import (  # noqa: F401
    combine,
    upsample,
)
from .composite import (  # noqa: F401
    composite,
)
from .downsample import (  # noqa: F401
    downsample,
)
from .filter import (  # noqa: F401
    filter,
)
from .gbuffer import (  # noqa: F401
    decode_albedo,
    decode_normal,
    encode_albedo,
    encode_normal,
    gbuffer,
)
from .horizon import (  # noqa: F401
    _GOLDEN,
    SECTORS,
    _acos,
    _bit_count,
    _sectors,
    _share_at,
    _share_below,
    _share_of,
    horizon,
)
from .obscurance import (  # noqa: F401
    obscurance,
)
from .occluder import (  # noqa: F401
    occluder_colour,
)
from .pattern import (  # noqa: F401
    _unit,
    ign,
    pattern,
)
from .temporal import (  # noqa: F401
    camera_motion,
    temporal,
)
from .transfer import (  # noqa: F401
    transfer,
)
from .voxel_obscurance import (  # noqa: F401
    _basis,
    _march,
    voxel_obscurance,
)
from .voxelize import (  # noqa: F401
    _triangle_box_overlap,
    scene_triangles,
    voxelize,
)
