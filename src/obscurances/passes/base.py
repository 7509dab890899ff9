"""What every pass shares: texture formats, read-back and upload, and the full-screen pass that
draws one triangle into its outputs with its constants bound.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..gl import ProgramCache, uniform_buffer
from ..settings import UniformBlock

# Texture formats. Positions need fp32: camera-space coordinates of a large scene lose the
# centimetres that high-frequency relief lives in at fp16. Normals are unit-range and fp16 is
# enough (the acceptance bias, settings.SSOSettings.bias, absorbs its 5e-4 rounding), two
# channels of it octahedrally encoded (normal.glsl: one render target half as wide). The albedo
# rides in the position's w, 8 bits a channel (albedo.glsl: one read per sample brings position
# and colour). Measured: docs/performance.md, "Measurements behind choices in the code".
POSITION_DTYPE = "f4"
NORMAL_DTYPE = "f2"
# Bands stay fp32 although fp16 would do for values in [0, 1]: on llvmpipe half-float reads and
# writes cost more than the bytes they save (measured: docs/performance.md, "Measurements behind
# choices in the code").
OBSCURANCE_DTYPE = "f4"
# Motion vectors in pixels need fp32: fp16 keeps 11 bits, a quarter of a pixel at 500 pixels.
MOTION_DTYPE = "f4"
GL_SRGB8_ALPHA8 = 0x8C43
GL_IMAGE_2D = 0x904D


def release_objects(*objects: object) -> None:
    """Release each GL object given, skipping None (a target not made yet): the one release
    loop of the passes."""
    for obj in objects:
        if obj is not None:
            obj.release()  # type: ignore[attr-defined]


def read_texture(texture: moderngl.Texture, components: int | None = None) -> np.ndarray:
    """(H, W, C) float32 copy of a float texture, top row first."""
    dtype = np.float16 if texture.dtype == "f2" else np.float32
    w, h = texture.size
    a = np.frombuffer(texture.read(), dtype=dtype).reshape(h, w, texture.components)
    a = np.flipud(a).astype(np.float32)
    return a if components is None else a[:, :, :components]


def write_texture(texture: moderngl.Texture, image: np.ndarray) -> None:
    """Upload an (H, W, C) top-row-first image into a texture of the same size."""
    dtype = np.float16 if texture.dtype == "f2" else np.float32
    texture.write(np.ascontiguousarray(np.flipud(image), dtype=dtype).tobytes())


Constants = UniformBlock | tuple[UniformBlock, ...] | None


def _blocks(constants: Constants) -> tuple[UniformBlock, ...]:
    if constants is None:
        return ()
    return constants if isinstance(constants, tuple) else (constants,)


class FullscreenPass:
    """A fragment pass drawn as one full-screen triangle into its output textures.

    ``OUTPUTS`` lists (components, dtype) per render target; :attr:`outputs` holds them and
    :attr:`output` is the first.
    """

    FRAGMENT = ""
    OUTPUTS: tuple[tuple[int, str], ...] = ((4, OBSCURANCE_DTYPE),)

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache):
        self.ctx = ctx
        self.programs = programs
        self.outputs: list[moderngl.Texture] = []
        self.fbo: moderngl.Framebuffer | None = None
        self.ubos: list[moderngl.Buffer | None] = []  # one per constants block, at its binding
        self._vaos: dict[int, moderngl.VertexArray] = {}

    @property
    def output(self) -> moderngl.Texture | None:
        return self.outputs[0] if self.outputs else None

    @property
    def size(self) -> tuple[int, int] | None:
        return self.outputs[0].size if self.outputs else None

    def resize(self, size: tuple[int, int]) -> None:
        if self.size == tuple(size):
            return
        self.release()
        self.outputs = [self.ctx.texture(size, c, dtype=d) for c, d in self.OUTPUTS]
        for t in self.outputs:
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.fbo = self.ctx.framebuffer(color_attachments=self.outputs)

    def clear(self, size: tuple[int, int], value: float = 1.0) -> None:
        """Resize and fill every output with ``value`` (a disabled band: fully open)."""
        self.resize(size)
        self.fbo.clear(value, value, value, value)

    def _program(self, constants: Constants, defines: dict[str, int]) -> moderngl.Program:
        includes = {}
        for c in _blocks(constants):
            name = "".join(ch if ch.islower() else "_" + ch.lower() for ch in c.BLOCK).lstrip("_")
            includes[name] = c.glsl()
        return self.programs.get("fullscreen.vert", self.FRAGMENT, defines, includes)

    def _draw(
        self,
        program: moderngl.Program,
        constants: Constants,
        textures: dict[str, moderngl.Texture],
        fbo: moderngl.Framebuffer | None = None,
    ) -> moderngl.Texture:
        for unit, c in enumerate(_blocks(constants)):
            if unit == len(self.ubos):
                self.ubos.append(None)
            self.ubos[unit] = uniform_buffer(self.ctx, self.ubos[unit], c.pack(), unit)
            # Every generated block says binding 0 (UniformBlock.glsl); the n-th of a pass's
            # blocks reads binding point n.
            program[c.BLOCK].binding = unit
        samplers = images = 0  # image units and texture units are numbered apart
        for name, texture in textures.items():
            if name not in program:
                continue
            if program[name].gl_type == GL_IMAGE_2D:
                texture.bind_to_image(images, read=True, write=False)
                program[name].value = images
                images += 1
            else:
                texture.use(samplers)
                program[name].value = samplers
                samplers += 1
        vao = self._vaos.get(program.glo)
        if vao is None:
            vao = self._vaos[program.glo] = self.ctx.vertex_array(program, [])
        (fbo or self.fbo).use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        vao.render(moderngl.TRIANGLES, vertices=3)
        return self.output

    def release(self) -> None:
        """Free the output textures and framebuffer (a resize makes new ones)."""
        release_objects(self.fbo, *self.outputs)
        self.outputs = []
        self.fbo = None

    def forget_programs(self) -> None:
        """Drop the vertex arrays bound to programs about to be released (shader reload)."""
        release_objects(*self._vaos.values())
        self._vaos.clear()

    def release_all(self) -> None:
        """Free every GL object of this pass."""
        self.release()
        self.forget_programs()
        release_objects(*self.ubos)
        self.ubos = []
