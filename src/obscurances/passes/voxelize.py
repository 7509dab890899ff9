"""Phase 2, ``--low-source voxels``: the scene's voxel grid (``voxelize.vert``, ``.geom``,
``.frag``; ``twins.voxelize``)."""

from __future__ import annotations

import moderngl
import numpy as np

from ..gl import ProgramCache, shader_source
from ..settings import (
    VoxelConstants,
)
from .gbuffer import GBufferPass, _GpuPart


class VoxelizePass:
    """The scene's voxel grid, made every frame from the G-buffer pass's vertex buffers
    (``voxelize.vert``, ``voxelize.geom``, ``voxelize.frag``; twin ``twins.voxelize``).

    :attr:`voxels` is an RGBA8 3-D texture of ``VoxelConstants.dims`` cells: rgb = √albedo,
    a = 1 where a triangle touches the cell. Each frame clears it (a copy from a zeroed buffer,
    on the GPU) and draws every part once with the dominant-axis projection, so whatever the
    parts' current positions are (an animation's frame), the grid is theirs: nothing is baked.
    """

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache):
        self.ctx = ctx
        self.programs = programs  # for the shader folder's reload; the programs are ours
        self.voxels: moderngl.Texture3D | None = None
        self._zeros: moderngl.Buffer | None = None
        self._fbo: moderngl.Framebuffer | None = None
        self._ubo: moderngl.Buffer | None = None
        self._programs: dict[tuple, moderngl.Program] = {}
        self._vaos: dict[tuple[int, int], moderngl.VertexArray] = {}
        self._generation = -1

    @property
    def nbytes(self) -> int:
        """GPU bytes of the grid (the texture; its zeroed twin buffer is as large)."""
        return 0 if self.voxels is None else int(np.prod(self.voxels.size)) * 4

    def _resize(self, shape: tuple[int, int, int]) -> None:
        if self.voxels is not None and self.voxels.size == shape:
            return
        self.release()
        self.voxels = self.ctx.texture3d(shape, 4, dtype="f1")
        self.voxels.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._zeros = self.ctx.buffer(bytes(int(np.prod(shape)) * 4))
        side = max(shape)
        self._fbo = self.ctx.empty_framebuffer((side, side))

    def _program(self, part) -> moderngl.Program:
        colours = int(part.colors is not None)
        textured = int(part.texture is not None and part.uvs is not None)
        key = (colours, textured)
        program = self._programs.get(key)
        if program is None:
            defines = {"SSO_VERTEX_COLORS": colours, "SSO_TEXTURED": textured}
            includes = {"voxel_constants": self._block.glsl()}
            program = self._programs[key] = self.ctx.program(
                vertex_shader=shader_source("voxelize.vert", defines, includes),
                geometry_shader=shader_source("voxelize.geom", defines, includes),
                fragment_shader=shader_source("voxelize.frag", defines, includes),
            )
        return program

    def render(self, gbuffer: GBufferPass, constants: VoxelConstants) -> moderngl.Texture3D:
        """Voxelise the parts ``gbuffer`` last drew (its vertex buffers, as they are now)."""
        self._block = constants
        if gbuffer.generation != self._generation:  # new buffers: their names may be reused
            for vao in self._vaos.values():
                vao.release()
            self._vaos.clear()
            self._generation = gbuffer.generation
        self._resize(constants.shape)
        self.voxels.write(self._zeros)
        data = constants.pack()
        if self._ubo is None or self._ubo.size != len(data):
            if self._ubo is not None:
                self._ubo.release()
            self._ubo = self.ctx.buffer(reserve=len(data))
        self._ubo.write(data)
        self._ubo.bind_to_uniform_block(0)
        self._fbo.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        self.voxels.bind_to_image(0, read=False, write=True)
        for gpu in gbuffer._parts:
            program = self._program(gpu.part)
            program["VoxelConstants"].binding = 0
            program["u_voxels"].value = 0
            if "u_base_color" in program:
                program["u_base_color"].value = gpu.base_color
            if gpu.texture is not None and "u_texture" in program:
                gpu.texture.use(0)
                program["u_texture"].value = 0
                program["u_texture_size"].value = tuple(float(s) for s in gpu.texture.size)
            self._vao(gpu, program).render(moderngl.TRIANGLES)
        # The trace reads the grid by texelFetch: image stores must land first.
        self.ctx.memory_barrier()
        return self.voxels

    def _vao(self, gpu: _GpuPart, program: moderngl.Program) -> moderngl.VertexArray:
        current = gpu.positions[0]
        key = (current.glo, program.glo)
        vao = self._vaos.get(key)
        if vao is None:
            content = [(current, "3f", "in_position")]
            content += [(b, f, n) for b, f, n in gpu.attributes if n in program]
            vao = self._vaos[key] = self.ctx.vertex_array(
                program, content, index_buffer=gpu.index, index_element_size=4
            )
        return vao

    def read(self) -> np.ndarray:
        """(nx, ny, nz, 4) float32 copy of the grid: rgb = √albedo, a = occupied (0 or 1)."""
        nx, ny, nz = self.voxels.size
        a = np.frombuffer(self.voxels.read(), np.uint8).reshape(nz, ny, nx, 4)
        return a.transpose(2, 1, 0, 3).astype(np.float32) / 255.0

    def forget_programs(self) -> None:
        """Drop the programs and vertex arrays (shader reload; a new scene's buffers)."""
        for obj in (*self._vaos.values(), *self._programs.values()):
            obj.release()
        self._vaos.clear()
        self._programs.clear()

    def release(self) -> None:
        for obj in (self._fbo, self._zeros, self.voxels):
            if obj is not None:
                obj.release()
        self.voxels = self._zeros = self._fbo = None

    def release_all(self) -> None:
        self.release()
        self.forget_programs()
        if self._ubo is not None:
            self._ubo.release()
            self._ubo = None
