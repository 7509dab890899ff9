"""GPU passes: one class per shader file, each with a NumPy twin in :mod:`obscurances.reference`.

=======================  ===================  ============================
class                    fragment shader      reference function
=======================  ===================  ============================
:class:`GBufferPass`     ``gbuffer.frag``     :func:`reference.gbuffer`
:class:`DownsamplePass`  ``downsample.frag``  :func:`reference.downsample`
:class:`ObscurancePass`  ``obscurance.frag``  :func:`reference.obscurance`
:class:`HorizonPass`     ``horizon.frag``     :func:`reference.horizon`
:class:`TemporalPass`    ``temporal.frag``    :func:`reference.temporal`
:class:`FilterPass`      ``filter.frag``      :func:`reference.filter`
:class:`CombinePass`     ``combine.frag``     :func:`reference.combine`, then
                         (``composite.glsl``) :func:`reference.composite`
=======================  ===================  ============================

Every pass owns its output textures and framebuffer, reads exact texels of its inputs (no
filtering: each output pixel reads exact G-buffer texels) and takes its
constants as :class:`~obscurances.settings.UniformBlock` s (one, or a tuple of them bound to
consecutive binding points). Textures are in GL orientation
(row 0 at the bottom); :func:`read_texture` returns images top row first.

Inputs are read-only images (``layout(rgba32f) readonly uniform image2D``, ``imageLoad``) where a
shader declares them so, samplers (``texelFetch``) otherwise; :meth:`_FullscreenPass._draw` binds
each by its declared type. The values are the same bits; the cost is not: on llvmpipe an
``imageLoad`` costs much less than a ``texelFetch`` of the same texel (why, in llvmpipe's
generated code, was not investigated), and the image passes are bound by their reads (measured:
docs/performance.md, "Measurements behind choices in the code"). A shader keeps at most 8
images (the least GL 4.5 guarantees a fragment shader); the combination reads exactly 8.

The G-buffer is two textures: ``position`` (RGBA32F: camera-space xyz, and in w the albedo's code,
``albedo.glsl``, 0 on background) and ``normal`` (RG16F, octahedral, ``normal.glsl``).
:func:`read_gbuffer` unpacks it.
"""

from __future__ import annotations

from .band import BandPass  # noqa: F401
from .base import (  # noqa: F401
    GL_IMAGE_2D,
    GL_SRGB8_ALPHA8,
    MOTION_DTYPE,
    NORMAL_DTYPE,
    OBSCURANCE_DTYPE,
    POSITION_DTYPE,
    Constants,
    _blocks,
    _FullscreenPass,
    read_texture,
    write_texture,
)
from .combine import (  # noqa: F401
    CombinePass,
)
from .downsample import (  # noqa: F401
    DownsamplePass,
    read_gbuffer,
)
from .filter import (  # noqa: F401
    FilterPass,
)
from .gbuffer import (  # noqa: F401
    GBufferPass,
    _GpuPart,
    _same_array,
    _same_mesh,
)
from .horizon import HorizonPass  # noqa: F401
from .obscurance import ObscurancePass  # noqa: F401
from .temporal import (  # noqa: F401
    TemporalPass,
)
from .voxels import (  # noqa: F401
    VOXEL_IMAGE_UNIT,
    VoxelizePass,
    VoxelObscurancePass,
)
