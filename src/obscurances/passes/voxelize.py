"""Phase 2, the low band's far field: the scene's persistent voxel grid (``voxelize.vert``,
``.geom``, ``.frag``; ``twins.voxelize``)."""

from __future__ import annotations

import moderngl
import numpy as np

from ..gl import ProgramCache, shader_source, uniform_buffer
from ..scene import MeshPart
from ..settings import (
    VoxelConstants,
)
from .base import release_objects
from .gbuffer import GBufferPass, _GpuPart

# Image units of voxelize.frag (its layout bindings): the occupancy counts and the colours.
COUNT_UNIT, COLOUR_UNIT = 0, 1
# GL_R32UI: the colours' RGBA8 texture is bound to voxelize.frag in this format (the same 32 bits
# a texel: OpenGL 4.5 core, section 8.26, "compatible by size"), for imageAtomicMax; the trace and
# the viewer read it as RGBA8.
GL_R32UI = 0x8236


class VoxelizePass:
    """The scene's voxel grid, kept between frames and updated where parts moved
    (``voxelize.vert``, ``voxelize.geom``, ``voxelize.frag``; twin ``twins.voxelize``).

    Two 3-D textures of ``VoxelConstants.dims`` cells: :attr:`counts` (R32UI: how many of the
    scene's triangles touch the cell; occupied where > 0) and :attr:`colours` (RGBA8: rgb =
    √albedo of one triangle added there, the one of the largest packed code, ``imageAtomicMax``:
    the same whatever order the rasteriser's threads draw in; a = a scramble of that code,
    ``twins.voxelize.colour_code``). The grid is made once per scene upload (the G-buffer pass's
    :attr:`~GBufferPass.generation`) and grid shape; after that, each part whose positions array
    is not the one it was voxelised with (an animation's moving part, an API user's changed
    part: the G-buffer pass writes its new positions into the same buffer) is voxelised twice,
    at its old positions with −1 (``imageAtomicAdd``) and at its new ones with +1. The counts
    make "clear the cells it left" exact where parts overlap: a cell stays occupied while any
    triangle touches it. Nothing depends on the camera.

    :attr:`triangles_added` and :attr:`triangles_removed` count the triangles the last
    :meth:`render` drew with +1 and −1 (0 and 0 for a static scene after its first frame).
    """

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache):
        self.ctx = ctx
        self.programs = programs  # for the shader folder's reload; the programs are ours
        self.counts: moderngl.Texture3D | None = None
        self.colours: moderngl.Texture3D | None = None
        self._zeros: moderngl.Buffer | None = None
        self._fbo: moderngl.Framebuffer | None = None
        self._ubo: moderngl.Buffer | None = None
        self._programs: dict[tuple, moderngl.Program] = {}
        self._vaos: dict[tuple[int, int], moderngl.VertexArray] = {}
        self._key: tuple | None = None  # (generation, grid) the grid was made for
        self._parts: list[MeshPart] = []  # each part as it stands in the grid
        self._old: dict[int, moderngl.Buffer] = {}  # per part index: positions to remove
        self.triangles_added = 0
        self.triangles_removed = 0

    @property
    def nbytes(self) -> int:
        """GPU bytes of the grid: the counts and the colours, 4 bytes a cell each (the zeroed
        buffer a rebuild clears them from is as large as one of them again)."""
        return 0 if self.counts is None else int(np.prod(self.counts.size)) * 8

    def _resize(self, shape: tuple[int, int, int]) -> None:
        if self.counts is not None and self.counts.size == shape:
            return
        self.release()
        self.counts = self.ctx.texture3d(shape, 1, dtype="u4")
        self.colours = self.ctx.texture3d(shape, 4, dtype="f1")
        for t in (self.counts, self.colours):
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._zeros = self.ctx.buffer(bytes(int(np.prod(shape)) * 4))
        side = max(shape)
        self._fbo = self.ctx.empty_framebuffer((side, side))

    def _program(self, part) -> moderngl.Program:
        colours = int(part.colors is not None)
        textured = int(part.texture is not None and part.uvs is not None)
        key = (colours, textured)
        program = self._programs.get(key)
        if program is None:
            defines = {
                "SSO_VERTEX_COLORS": colours,
                "SSO_TEXTURED": textured,
                "SSO_COUNT_UNIT": COUNT_UNIT,
                "SSO_COLOUR_UNIT": COLOUR_UNIT,
            }
            includes = {"voxel_constants": self._block.glsl()}
            program = self._programs[key] = self.ctx.program(
                vertex_shader=shader_source("voxelize.vert", defines, includes),
                geometry_shader=shader_source("voxelize.geom", defines, includes),
                fragment_shader=shader_source("voxelize.frag", defines, includes),
            )
        return program

    def render(self, gbuffer: GBufferPass, constants: VoxelConstants) -> moderngl.Texture3D:
        """Bring the grid to the parts ``gbuffer`` last drew; returns :attr:`counts`."""
        self._block = constants
        grid = (constants.shape, constants.cell_size, tuple(constants.origin[:3].tolist()))
        key = (gbuffer.generation, grid)
        self.triangles_added = self.triangles_removed = 0
        if key != self._key:  # a new scene, or a new grid: made afresh
            self._forget_parts()
            self._resize(constants.shape)
            self.counts.write(self._zeros)
            self.colours.write(self._zeros)
        self._bind(constants)
        rebuild = key != self._key
        for i, gpu in enumerate(gbuffer._parts):
            if rebuild:
                self._draw(gpu, gpu.positions[0], +1)
            elif gpu.part.positions is not self._parts[i].positions:
                self._draw(gpu, self._old_positions(i, self._parts[i]), -1)
                self._draw(gpu, gpu.positions[0], +1)
        self._key = key
        self._parts = [gpu.part for gpu in gbuffer._parts]
        # The trace reads the grid by imageLoad: image stores and atomics must land first.
        self.ctx.memory_barrier()
        return self.counts

    def _bind(self, constants: VoxelConstants) -> None:
        self._ubo = uniform_buffer(self.ctx, self._ubo, constants.pack(), 0)
        self._fbo.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        self.counts.bind_to_image(COUNT_UNIT, read=True, write=True)
        self.colours.bind_to_image(COLOUR_UNIT, read=True, write=True, format=GL_R32UI)

    def _old_positions(self, index: int, part: MeshPart) -> moderngl.Buffer:
        """A buffer of ``part``'s positions (those the grid holds for part ``index``): the
        G-buffer pass has already written the new ones into its own buffer."""
        data = np.ascontiguousarray(part.positions, np.float32).tobytes()
        buffer = self._old.get(index)
        if buffer is None or buffer.size != len(data):
            if buffer is not None:  # its vertex arrays go with it (a new buffer may reuse its name)
                for key in [k for k in self._vaos if k[0] == buffer.glo]:
                    self._vaos.pop(key).release()
                buffer.release()
            buffer = self._old[index] = self.ctx.buffer(reserve=len(data))
        buffer.write(data)
        return buffer

    def _draw(self, gpu: _GpuPart, positions: moderngl.Buffer, delta: int) -> None:
        program = self._program(gpu.part)
        program["VoxelConstants"].binding = 0
        program["u_delta"].value = delta
        if "u_base_color" in program:
            program["u_base_color"].value = gpu.base_color
        if gpu.texture is not None and "u_texture" in program:
            gpu.texture.use(0)
            program["u_texture"].value = 0
            program["u_texture_size"].value = tuple(float(s) for s in gpu.texture.size)
        self._vao(gpu, positions, program).render(moderngl.TRIANGLES)
        n = len(gpu.part.faces)
        if delta > 0:
            self.triangles_added += n
        else:
            self.triangles_removed += n

    def _vao(
        self, gpu: _GpuPart, positions: moderngl.Buffer, program: moderngl.Program
    ) -> moderngl.VertexArray:
        key = (positions.glo, program.glo)
        vao = self._vaos.get(key)
        if vao is None:
            content = [(positions, "3f", "in_position")]
            content += [(b, f, n) for b, f, n in gpu.attributes if n in program]
            vao = self._vaos[key] = self.ctx.vertex_array(
                program, content, index_buffer=gpu.index, index_element_size=4
            )
        return vao

    def read(self) -> np.ndarray:
        """(nx, ny, nz, 4) float32 copy of the grid: rgb = √albedo, a = occupied (0 or 1)."""
        nx, ny, nz = self.counts.size
        a = np.frombuffer(self.colours.read(), np.uint8).reshape(nz, ny, nx, 4)
        a = a.transpose(2, 1, 0, 3).astype(np.float32) / 255.0
        a[..., 3] = self.read_counts() > 0
        return a

    def read_codes(self) -> np.ndarray:
        """(nx, ny, nz) uint32 copy of the colours' packed codes (``twins.voxelize.colour_code``:
        r, g, b and scramble bytes, r lowest; 0 where no triangle was added)."""
        nx, ny, nz = self.colours.size
        return np.frombuffer(self.colours.read(), "<u4").reshape(nz, ny, nx).transpose(2, 1, 0)

    def read_counts(self) -> np.ndarray:
        """(nx, ny, nz) uint32 copy of the counts: triangles touching each cell."""
        nx, ny, nz = self.counts.size
        return np.frombuffer(self.counts.read(), np.uint32).reshape(nz, ny, nx).transpose(2, 1, 0)

    def invalidate(self) -> None:
        """Make the grid afresh at the next :meth:`render` (a benchmark's first frame; the
        programs stay compiled)."""
        self._key = None

    def _forget_parts(self) -> None:
        """Drop what the grid was made from (a new scene's buffers: their names may be
        reused)."""
        release_objects(*self._vaos.values(), *self._old.values())
        self._vaos.clear()
        self._old.clear()
        self._parts = []
        self._key = None

    def forget_programs(self) -> None:
        """Drop the programs and vertex arrays (shader reload; a new scene's buffers)."""
        self._forget_parts()
        release_objects(*self._programs.values())
        self._programs.clear()

    def release(self) -> None:
        release_objects(self._fbo, self._zeros, self.counts, self.colours)
        self.counts = self.colours = self._zeros = self._fbo = None
        self._key = None

    def release_all(self) -> None:
        self.release()
        self.forget_programs()
        release_objects(self._ubo)
        self._ubo = None
