"""GPU passes: one class per shader file, each with a NumPy twin in :mod:`obscurances.twins`.

A module per pass, named by its shader's stem (:mod:`.gbuffer`, :mod:`.downsample`,
:mod:`.obscurance`, :mod:`.horizon`, :mod:`.temporal`, :mod:`.filter`, :mod:`.combine`,
:mod:`.voxelize`, :mod:`.voxel_obscurance`, and the peers' :mod:`.ssao`, :mod:`.hbao`, :mod:`.sao`,
:mod:`.gtao`); what they share in :mod:`.base` (formats, read-back, :class:`FullscreenPass`),
:mod:`.band` (:class:`BandPass`, the band estimators' base), :mod:`.peer_band` (the peers')
and :mod:`.registry` (:data:`ESTIMATORS`, the estimators of a band).

==============================  ==============================  =================================
class                           shaders                         twin function
==============================  ==============================  =================================
:class:`GBufferPass`            ``gbuffer.vert/.frag``          :func:`twins.gbuffer`
:class:`DownsamplePass`         ``downsample.frag``             :func:`twins.downsample`
:class:`HorizonPass`            ``horizon.frag``                :func:`twins.horizon` (the default)
:class:`ObscurancePass`         ``obscurance.frag``             :func:`twins.obscurance`
``ssao.SSAOPass``               ``ssao.frag``                   :func:`twins.ssao`
``hbao.HBAOPass``               ``hbao.frag``                   :func:`twins.hbao`
``sao.SAOPass``                 ``sao.frag``                    :func:`twins.sao`
``gtao.GTAOPass``               ``gtao.frag``                   :func:`twins.gtao`
:class:`VoxelizePass`           ``voxelize.vert/.geom/.frag``   :func:`twins.voxelize`
:class:`VoxelObscurancePass`    ``voxel_obscurance.frag``       :func:`twins.voxel_obscurance`
:class:`TemporalPass`           ``temporal.frag``               :func:`twins.temporal`
:class:`FilterPass`             ``filter.frag``                 :func:`twins.filter`
:class:`CombinePass`            ``combine.frag``                :func:`twins.combine`, then
                                (``composite.glsl``)            :func:`twins.composite`
==============================  ==============================  =================================

(tests/test_architecture.py holds this table, README's and docs/architecture.md's to the code:
every pass class of this package and of :data:`ESTIMATORS`, each with its module's stem.)

The estimators of a band are listed once, in :data:`ESTIMATORS` (``passes.registry``): each
entry names its pass class (the two above, and the peers' ``ssao``, ``hbao``, ``sao``, ``gtao``
of :class:`PeerBandPass`), its twin and its settings; the renderer draws each band with its
entry's class. A new estimator is its own files and one entry there.

Every pass owns its output textures and framebuffer, reads exact texels of its inputs (no
filtering: each output pixel reads exact G-buffer texels) and takes its
constants as :class:`~obscurances.settings.UniformBlock` s (one, or a tuple of them bound to
consecutive binding points). Textures are in GL orientation
(row 0 at the bottom); :func:`read_texture` returns images top row first.

Inputs are read-only images (``layout(rgba32f) readonly uniform image2D``, ``imageLoad``) where a
shader declares them so, samplers (``texelFetch``) otherwise; :meth:`FullscreenPass._draw` binds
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

from .band import BandPass
from .base import (
    GL_IMAGE_2D,
    GL_SRGB8_ALPHA8,
    MOTION_DTYPE,
    NORMAL_DTYPE,
    OBSCURANCE_DTYPE,
    POSITION_DTYPE,
    Constants,
    FullscreenPass,
    read_texture,
    write_texture,
)
from .combine import CombinePass
from .downsample import DownsamplePass, read_gbuffer
from .filter import FilterPass
from .gbuffer import GBufferPass
from .horizon import HorizonPass
from .obscurance import ObscurancePass
from .peer_band import PeerBandPass
from .registry import ESTIMATORS, EstimatorEntry, estimator_entry
from .temporal import TemporalPass
from .voxel_obscurance import VOXEL_IMAGE_UNIT, VoxelObscurancePass
from .voxelize import VoxelizePass

__all__ = [
    "ESTIMATORS",
    "GL_IMAGE_2D",
    "GL_SRGB8_ALPHA8",
    "MOTION_DTYPE",
    "NORMAL_DTYPE",
    "OBSCURANCE_DTYPE",
    "POSITION_DTYPE",
    "VOXEL_IMAGE_UNIT",
    "BandPass",
    "CombinePass",
    "Constants",
    "DownsamplePass",
    "EstimatorEntry",
    "FilterPass",
    "FullscreenPass",
    "GBufferPass",
    "HorizonPass",
    "ObscurancePass",
    "PeerBandPass",
    "TemporalPass",
    "VoxelObscurancePass",
    "VoxelizePass",
    "estimator_entry",
    "read_gbuffer",
    "read_texture",
    "write_texture",
]
