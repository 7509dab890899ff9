"""Phase 2, ``--low-source voxels``: the low band's far field traced through the voxel grid,
times its near field from the screen (``voxel_obscurance.frag``; ``twins.voxel_obscurance``)."""

from __future__ import annotations

import moderngl
import numpy as np

from ..settings import (
    BandConstants,
    VoxelConstants,
    voxel_defines,
)
from .base import FullscreenPass
from .downsample import DownsamplePass
from .gbuffer import GBufferPass

# The grid's image units in voxel_obscurance.frag (its layout bindings: the counts, then the
# colours): after u_position, u_normal and u_near, which FullscreenPass._draw binds to units 0,
# 1 and 2. Images, not sampler3Ds: far cheaper reads on llvmpipe, the same map
# (docs/performance.md, "Measurements behind choices in the code").
VOXEL_IMAGE_UNIT = 3


class VoxelObscurancePass(FullscreenPass):
    """Phase 2, ``--low-source voxels``: the low band, its far field traced through the voxel
    grid and its near field the screen estimator's (``voxel_obscurance.frag``,
    ``twins.voxel_obscurance``). Output as :class:`ObscurancePass`, so the temporal pass, the
    filter and the combination take it as they take the screen-space band."""

    FRAGMENT = "voxel_obscurance.frag"

    def render(
        self,
        gbuffer: GBufferPass | DownsamplePass,
        constants: BandConstants,
        grid: tuple[moderngl.Texture3D, moderngl.Texture3D] | None = None,
        voxels: VoxelConstants | None = None,
        near: moderngl.Texture | None = None,
    ) -> moderngl.Texture:
        """The low band on ``gbuffer`` through ``grid`` (:attr:`VoxelizePass.counts` and
        :attr:`~VoxelizePass.colours`, made with ``voxels``) times ``near`` (the near field, the
        same size as ``gbuffer``; read where ``voxels.far_start`` > 0). Without a grid, one
        cell: what a shader check builds."""
        self.resize(gbuffer.size)
        if voxels is None:
            voxels = VoxelConstants(np.eye(3, 4, dtype=np.float32), np.zeros(4), np.ones(4), 1.0)
        blocks = (constants, voxels)
        defines = {**voxel_defines(constants, voxels), "SSO_VOXEL_UNIT": VOXEL_IMAGE_UNIT}
        program = self._program(blocks, defines)
        if grid is not None:
            counts, colours = grid
            counts.bind_to_image(VOXEL_IMAGE_UNIT, read=True, write=False)
            colours.bind_to_image(VOXEL_IMAGE_UNIT + 1, read=True, write=False)
        textures = {"u_position": gbuffer.position, "u_normal": gbuffer.normal}
        if near is not None and voxels.far_start > 0.0:
            textures["u_near"] = near
        return self._draw(program, blocks, textures)
