"""Phase 2, ``--low-source voxels``: the low band traced through the voxel grid
(``voxel_obscurance.frag``; ``twins.voxel_obscurance``)."""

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

# The grid's image unit in voxel_obscurance.frag (its layout binding): after u_position and
# u_normal, which FullscreenPass._draw binds to units 0 and 1. An image, not a sampler3D: far
# cheaper reads on llvmpipe, the same map (docs/performance.md, "Measurements behind choices in
# the code").
VOXEL_IMAGE_UNIT = 2


class VoxelObscurancePass(FullscreenPass):
    """Phase 2, ``--low-source voxels``: the low band traced through the voxel grid
    (``voxel_obscurance.frag``, ``twins.voxel_obscurance``). Output as
    :class:`ObscurancePass`, so the temporal pass, the filter and the combination take it as
    they take the screen-space band."""

    FRAGMENT = "voxel_obscurance.frag"

    def render(
        self,
        gbuffer: GBufferPass | DownsamplePass,
        constants: BandConstants,
        voxels: moderngl.Texture3D | None = None,
        grid: VoxelConstants | None = None,
    ) -> moderngl.Texture:
        """The low band on ``gbuffer`` through ``voxels`` (:attr:`VoxelizePass.voxels`, made
        with ``grid``; without a grid, one cell: what a shader check builds)."""
        self.resize(gbuffer.size)
        if grid is None:
            grid = VoxelConstants(np.eye(3, 4, dtype=np.float32), np.zeros(4), np.ones(4), 1.0)
        blocks = (constants, grid)
        defines = {**voxel_defines(constants, grid), "SSO_VOXEL_UNIT": VOXEL_IMAGE_UNIT}
        program = self._program(blocks, defines)
        if voxels is not None:
            voxels.bind_to_image(VOXEL_IMAGE_UNIT, read=True, write=False)
        textures = {"u_position": gbuffer.position, "u_normal": gbuffer.normal}
        return self._draw(program, blocks, textures)
