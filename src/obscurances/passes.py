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
``imageLoad`` costs much less than a ``texelFetch`` of the same texel (measured; why, in llvmpipe's
generated code, was not investigated), and the image passes are bound by their reads. Measured on
Crytek Sponza at 800x600 (in-process interleaved A/B, medians of 16 frames, two runs on a loaded
2-core machine): high band 88 -> 51 and 96 -> 75 ms, mid 16.4 -> 12.8 and 17.3 -> 14.5, low 6.1 ->
4.8 and 6.4 -> 4.8, the filters 24 -> 15 and 26 -> 19, the combination 52 -> 38 and 79 -> 63, the
downsampling 14.5 -> 11.9, the temporal passes (``--temporal``) a quarter less; every map bit for
bit the same, still and temporal. A shader keeps at most 8 images (the least GL 4.5 guarantees a
fragment shader); the combination reads exactly 8.

The G-buffer is two textures: ``position`` (RGBA32F: camera-space xyz, and in w the albedo's code,
``albedo.glsl``, 0 on background) and ``normal`` (RG16F, octahedral, ``normal.glsl``).
:func:`read_gbuffer` unpacks it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import moderngl
import numpy as np

from . import reference
from .gl import ProgramCache, shader_source
from .scene import MeshPart, Scene
from .settings import (
    BandConstants,
    CombineConstants,
    CompositeConstants,
    FilterConstants,
    TemporalConstants,
    UniformBlock,
    VoxelConstants,
    band_defines,
    combine_defines,
    filter_defines,
    horizon_defines,
    temporal_defines,
    voxel_defines,
)

# Texture formats. Positions need fp32: camera-space coordinates of a large scene lose the
# centimetres that high-frequency relief lives in at fp16. Normals are unit-range and fp16 is
# enough (the acceptance bias, settings.SSOSettings.bias, absorbs its 5e-4 rounding), two
# channels of it octahedrally encoded (normal.glsl: one render target half as wide). The albedo
# rides in the position's w, 8 bits a channel (albedo.glsl: one read per sample brings position
# and colour; Crytek Sponza 800x600 on llvmpipe, median frame 165 -> 148 ms, docs/algorithm.md).
POSITION_DTYPE = "f4"
NORMAL_DTYPE = "f2"
# Bands stay fp32 although fp16 would do for values in [0, 1] (mean change of the combined map
# 3e-4 to 6e-4): measured on llvmpipe with the bands in RGBA16F, the frame got slower, not
# faster (Sponza 800x600 162 -> 166 ms, default scene 65 -> 71 ms; combination +14 %, filters up
# to +15 %; separate processes alternated, 6 rounds): its half-float reads and writes cost more
# than the bytes they save.
OBSCURANCE_DTYPE = "f4"
# Motion vectors in pixels need fp32: fp16 keeps 11 bits, a quarter of a pixel at 500 pixels.
MOTION_DTYPE = "f4"
GL_SRGB8_ALPHA8 = 0x8C43
GL_IMAGE_2D = 0x904D


def read_texture(texture: moderngl.Texture, components: int | None = None) -> np.ndarray:
    """(H, W, C) float32 copy of a float texture, top row first."""
    dtype = np.float16 if texture.dtype == "f2" else np.float32
    w, h = texture.size
    a = np.frombuffer(texture.read(), dtype=dtype).reshape(h, w, texture.components)
    a = np.flipud(a).astype(np.float32)
    return a if components is None else a[:, :, :components]


def read_gbuffer(source: GBufferPass | DownsamplePass) -> dict[str, np.ndarray]:
    """The G-buffer (or a level of it) unpacked, top row first: ``position``, ``normal``,
    ``albedo`` (H, W, 3) float32, 0 on background, and ``mask`` (H, W) bool."""
    pos = read_texture(source.position)
    mask = pos[:, :, 3] > 0.0
    cover = mask[:, :, None]
    normal = reference.decode_normal(read_texture(source.normal))
    albedo = reference.decode_albedo(pos[:, :, 3])
    return {
        "position": np.where(cover, pos[:, :, :3], 0.0).astype(np.float32),
        "normal": np.where(cover, normal, 0.0).astype(np.float32),
        "albedo": np.where(cover, albedo, 0.0).astype(np.float32),
        "mask": mask,
    }


def write_texture(texture: moderngl.Texture, image: np.ndarray) -> None:
    """Upload an (H, W, C) top-row-first image into a texture of the same size."""
    dtype = np.float16 if texture.dtype == "f2" else np.float32
    texture.write(np.ascontiguousarray(np.flipud(image), dtype=dtype).tobytes())


Constants = UniformBlock | tuple[UniformBlock, ...] | None


def _blocks(constants: Constants) -> tuple[UniformBlock, ...]:
    if constants is None:
        return ()
    return constants if isinstance(constants, tuple) else (constants,)


class _FullscreenPass:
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
        self.ubos: list[moderngl.Buffer] = []  # one per constants block, at its binding point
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
            data = c.pack()
            if unit == len(self.ubos):
                self.ubos.append(self.ctx.buffer(reserve=len(data)))
            elif self.ubos[unit].size != len(data):
                self.ubos[unit].release()
                self.ubos[unit] = self.ctx.buffer(reserve=len(data))
            self.ubos[unit].write(data)
            self.ubos[unit].bind_to_uniform_block(unit)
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
        for obj in (self.fbo, *self.outputs):
            if obj is not None:
                obj.release()
        self.outputs = []
        self.fbo = None

    def forget_programs(self) -> None:
        """Drop the vertex arrays bound to programs about to be released (shader reload)."""
        for vao in self._vaos.values():
            vao.release()
        self._vaos.clear()

    def release_all(self) -> None:
        """Free every GL object of this pass."""
        self.release()
        self.forget_programs()
        for ubo in self.ubos:
            ubo.release()
        self.ubos = []


class DownsamplePass(_FullscreenPass):
    """Phase 1b: the G-buffer at 1/k size for the bands below full resolution
    (``downsample.frag``, ``reference.downsample``).

    Outputs ``position`` (w: albedo code) and ``normal`` in the G-buffer's formats; each texel
    is the covered texel of its k x k block nearest to the camera. With ``motion`` (temporal
    accumulation) also :attr:`motion`, RGBA32F: that texel's motion vector in this level's texels
    from this texel's centre, its previous view depth and validity (``downsample.frag``).
    """

    FRAGMENT = "downsample.frag"
    OUTPUTS = ((4, POSITION_DTYPE), (2, NORMAL_DTYPE))

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache, scale: int):
        super().__init__(ctx, programs)
        self.scale = int(scale)
        self.motion: moderngl.Texture | None = None
        self._motion_fbo: moderngl.Framebuffer | None = None

    position = property(lambda self: self.outputs[0])
    normal = property(lambda self: self.outputs[1])

    def release(self) -> None:
        for obj in (self._motion_fbo, self.motion):
            if obj is not None:
                obj.release()
        self.motion = self._motion_fbo = None
        super().release()

    def render(self, gbuffer: GBufferPass, motion: bool = False) -> None:
        w, h = gbuffer.size
        k = self.scale
        self.resize(((w + k - 1) // k, (h + k - 1) // k))
        defines = {"SSO_SCALE": k}
        textures = {"u_position": gbuffer.position, "u_normal": gbuffer.normal}
        fbo = None
        if motion:
            if self.motion is None:
                self.motion = self.ctx.texture(self.size, 4, dtype=MOTION_DTYPE)
                self.motion.filter = (moderngl.NEAREST, moderngl.NEAREST)
                self._motion_fbo = self.ctx.framebuffer([*self.outputs, self.motion])
            defines["SSO_MOTION"] = 1
            textures["u_motion"] = gbuffer.motion
            fbo = self._motion_fbo
        self._draw(self._program(None, defines), None, textures, fbo)


@dataclass(eq=False)
class _GpuPart:
    """One part on the GPU. ``positions`` is [current] or, once the part has moved with motion
    vectors on, [current, previous frame's]: the two buffers swap roles at every move, so the
    previous positions are never copied. ``moved``: the last :meth:`GBufferPass.set_scene`
    moved it (the previous positions are ``positions[1]``)."""

    part: MeshPart  # whose arrays are on the GPU (compared by identity, like Scene's cache)
    program: moderngl.Program
    positions: list[moderngl.Buffer]
    normals: moderngl.Buffer | None  # smooth normals, rewritten when the part's change
    attributes: list[tuple[moderngl.Buffer, str, str]]  # colours, uvs: never change
    index: moderngl.Buffer
    texture: moderngl.Texture | None
    base_color: tuple[float, float, float]
    albedo_code: float  # base_color's code (albedo.glsl), drawn as is by a part of one colour
    moved: bool = False
    vaos: dict[tuple[int, int], moderngl.VertexArray] = field(default_factory=dict)


def _same_array(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    if a is b:
        return True
    return a is not None and b is not None and a.shape == b.shape and np.array_equal(a, b)


def _same_mesh(a: MeshPart, b: MeshPart) -> bool:
    """``b`` is ``a`` with at most new positions (and normals). The other arrays are compared
    by identity first: :meth:`Animation.scene_at <obscurances.animation.Animation.scene_at>`
    shares them, so an animation's frame costs no comparison of values."""
    return (
        a.positions.shape == b.positions.shape
        and _same_array(a.faces, b.faces)
        and _same_array(a.colors, b.colors)
        and _same_array(a.uvs, b.uvs)
        and _same_array(a.texture, b.texture)
        and np.array_equal(a.base_color, b.base_color)
    )


class GBufferPass:
    """Phase 1: draw the scene once into position and normal targets (``gbuffer.frag``).

    Outputs (GL orientation): ``position`` RGBA32F (xyz camera space, w = the linear albedo's
    code, ``albedo.glsl``: >= 1 on surfaces, 0 on background), ``normal`` RG16F (unit, camera
    space, facing the camera, octahedral: ``normal.glsl``), plus a 24-bit depth buffer. With
    ``motion`` (temporal accumulation) also ``motion`` RGBA32F: xy = previous window position −
    current one in pixels, z = the point's previous view depth, w = 1 where it was in front of
    the previous camera.

    A new Scene whose parts differ from the uploaded ones only by their position (and normal)
    arrays, as an animation's frames do, is written into the existing buffers; any other scene
    is uploaded anew, which :attr:`generation` counts (temporal history does not survive it).
    """

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache):
        self.ctx = ctx
        self.programs = programs
        self.size: tuple[int, int] | None = None
        self.position = self.normal = None
        self.motion: moderngl.Texture | None = None
        self.depth: moderngl.Renderbuffer | None = None
        self.fbo: moderngl.Framebuffer | None = None
        self._motion_fbo: moderngl.Framebuffer | None = None
        self._parts: list[_GpuPart] = []
        self._scene: Scene | None = None
        self._smooth = False
        self._with_motion = False
        self.generation = 0

    def resize(self, size: tuple[int, int]) -> None:
        if self.size == tuple(size):
            return
        self._release_targets()
        self.size = tuple(size)
        self.position = self.ctx.texture(size, 4, dtype=POSITION_DTYPE)
        self.normal = self.ctx.texture(size, 2, dtype=NORMAL_DTYPE)
        for t in (self.position, self.normal):
            t.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.depth = self.ctx.depth_renderbuffer(size)
        self.fbo = self.ctx.framebuffer([self.position, self.normal], self.depth)

    def _ensure_motion_target(self) -> None:
        if self.motion is None:
            self.motion = self.ctx.texture(self.size, 4, dtype=MOTION_DTYPE)
            self.motion.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._motion_fbo = self.ctx.framebuffer(
                [self.position, self.normal, self.motion], self.depth
            )

    def set_scene(self, scene: Scene, smooth_normals: bool = False, motion: bool = False) -> None:
        """Make ``scene`` the one drawn. The same Scene object again: nothing moved. A
        successor whose parts have only new position (or normal) arrays: those are written into
        the existing buffers, and with ``motion`` the previous positions stay bound as
        ``in_prev_position`` (a successor asking for ``motion`` first keeps its buffers: the
        parts only change program). Anything else (or a change of the normal mode or of
        ``motion``): uploaded anew."""
        if (
            motion
            and not self._with_motion
            and smooth_normals == self._smooth
            and self.is_successor(scene)
        ):
            self._with_motion = True  # an animation's second frame: nothing uploaded anew
            for gpu in self._parts:
                for vao in gpu.vaos.values():
                    vao.release()
                gpu.vaos.clear()
                gpu.program = self._program(gpu.part, self._smooth)
        if smooth_normals == self._smooth and motion == self._with_motion:
            if scene is self._scene:
                for gpu in self._parts:
                    gpu.moved = False
                return
            if self.is_successor(scene):
                for gpu, part in zip(self._parts, scene.parts, strict=True):
                    self._update(gpu, part)
                self._scene = scene
                return
        self._release_parts()
        self._scene, self._smooth, self._with_motion = scene, smooth_normals, motion
        self._parts = [self._upload(part, smooth_normals) for part in scene.parts]
        self.generation += 1

    @property
    def scene(self) -> Scene | None:
        """The scene last set."""
        return self._scene

    @property
    def with_motion(self) -> bool:
        """Whether the parts were uploaded for motion vectors (and the motion target drawn)."""
        return self._with_motion

    def is_successor(self, scene: Scene) -> bool:
        """``scene`` is another Scene object whose parts differ from the uploaded ones only by
        their position (and normal) arrays: the next frame of an animation."""
        return (
            self._scene is not None
            and scene is not self._scene
            and len(scene.parts) == len(self._parts)
            and all(
                _same_mesh(gpu.part, part)
                for gpu, part in zip(self._parts, scene.parts, strict=True)
            )
        )

    def _update(self, gpu: _GpuPart, part: MeshPart) -> None:
        """Write the new arrays of ``part`` (a successor of ``gpu.part``) into its buffers."""
        moved = part.positions is not gpu.part.positions
        gpu.moved = moved and self._with_motion  # previous positions bound where it matters
        if moved:
            data = np.ascontiguousarray(part.positions, np.float32).tobytes()
            if self._with_motion:
                if len(gpu.positions) == 1:
                    gpu.positions.append(self.ctx.buffer(reserve=len(data)))
                gpu.positions.reverse()  # last frame's becomes the previous; write the other
            gpu.positions[0].write(data)
        if self._smooth and part.smooth_normals() is not gpu.part.smooth_normals():
            gpu.normals.write(np.ascontiguousarray(part.smooth_normals(), np.float32).tobytes())
        gpu.part = part

    def _program(self, part: MeshPart, smooth: bool) -> moderngl.Program:
        defines = {
            "SSO_SMOOTH_NORMALS": int(smooth),
            "SSO_VERTEX_COLORS": int(part.colors is not None),
            "SSO_TEXTURED": int(part.texture is not None and part.uvs is not None),
        }
        if self._with_motion:
            defines["SSO_MOTION"] = 1
        return self.programs.get("gbuffer.vert", "gbuffer.frag", defines)

    def _upload(self, part: MeshPart, smooth: bool) -> _GpuPart:
        textured = part.texture is not None and part.uvs is not None
        program = self._program(part, smooth)
        positions = [self.ctx.buffer(np.ascontiguousarray(part.positions, np.float32).tobytes())]
        normals = None
        if smooth:
            normals = self.ctx.buffer(
                np.ascontiguousarray(part.smooth_normals(), np.float32).tobytes()
            )
        attributes = []
        for enabled, data, fmt, name in (
            (part.colors is not None, part.colors, "3f", "in_color"),
            (textured, part.uvs, "2f", "in_uv"),
        ):
            if enabled:
                buffer = self.ctx.buffer(np.ascontiguousarray(data, np.float32).tobytes())
                attributes.append((buffer, fmt, name))
        index = self.ctx.buffer(part.faces.tobytes())
        texture = None
        if textured:
            img = np.flipud(part.texture)  # GL's first row is the image's bottom (uv v = 0)
            texture = self.ctx.texture(
                (img.shape[1], img.shape[0]),
                4,
                np.ascontiguousarray(img),
                internal_format=GL_SRGB8_ALPHA8,
            )
            texture.build_mipmaps()
            texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            texture.repeat_x = texture.repeat_y = True
        base = tuple(float(c) for c in part.base_color)
        code = float(reference.encode_albedo(np.asarray(base, np.float32)))
        return _GpuPart(part, program, positions, normals, attributes, index, texture, base, code)

    def _vao(self, gpu: _GpuPart) -> moderngl.VertexArray:
        """The part's vertex array for its current binding of positions (and previous ones)."""
        current = gpu.positions[0]
        previous = gpu.positions[1] if gpu.moved else current
        key = (current.glo, previous.glo if self._with_motion else 0)
        vao = gpu.vaos.get(key)
        if vao is None:
            content = [(current, "3f", "in_position")]
            if self._with_motion:
                content.append((previous, "3f", "in_prev_position"))
            if gpu.normals is not None:
                content.append((gpu.normals, "3f", "in_normal"))
            content += gpu.attributes
            vao = gpu.vaos[key] = self.ctx.vertex_array(
                gpu.program, content, index_buffer=gpu.index, index_element_size=4
            )
        return vao

    def render(
        self,
        view: np.ndarray,
        projection: np.ndarray,
        previous_view: np.ndarray | None = None,
        previous_projection: np.ndarray | None = None,
        cull_back_faces: bool = False,
    ) -> None:
        """Draw the scene; with motion vectors (``set_scene(..., motion=True)``) relative to the
        previous frame's camera (by default this one: only moved parts have motion).
        ``cull_back_faces`` skips triangles that are clockwise on screen (faces are
        counter-clockwise seen from the front, :class:`~obscurances.scene.MeshPart`)."""
        fbo = self.fbo
        if self._with_motion:
            self._ensure_motion_target()
            fbo = self._motion_fbo
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.disable(moderngl.BLEND)
        # Two-sided by default: models are often not closed, and the normal is turned to the
        # viewer anyway.
        if cull_back_faces:
            self.ctx.front_face, self.ctx.cull_face = "ccw", "back"
            self.ctx.enable(moderngl.CULL_FACE)
        else:
            self.ctx.disable(moderngl.CULL_FACE)

        def gl(m: np.ndarray) -> bytes:
            return np.ascontiguousarray(np.asarray(m).T, np.float32).tobytes()  # column-major

        view32, proj32 = gl(view), gl(projection)
        if self._with_motion:
            prev_view32 = gl(view if previous_view is None else previous_view)
            prev_proj32 = gl(projection if previous_projection is None else previous_projection)
        for part in self._parts:
            program = part.program
            program["u_view"].write(view32)
            program["u_projection"].write(proj32)
            if "u_albedo_code" in program:  # one colour: gbuffer.frag writes the code as is
                program["u_albedo_code"].value = part.albedo_code
            else:
                program["u_base_color"].value = part.base_color
            if self._with_motion:
                program["u_prev_view"].write(prev_view32)
                program["u_prev_projection"].write(prev_proj32)
                program["u_size"].value = tuple(float(x) for x in self.size)
            if part.texture is not None:
                part.texture.use(0)
                program["u_texture"].value = 0
            self._vao(part).render(moderngl.TRIANGLES)

    def upload(
        self, position: np.ndarray, normal: np.ndarray, albedo: np.ndarray, mask: np.ndarray
    ) -> None:
        """Fill the targets from a user's own G-buffer (top-row-first arrays, see api)."""
        h, w = mask.shape
        self.resize((w, h))
        cover = mask.astype(np.float32)[:, :, None]
        code = np.where(mask, reference.encode_albedo(albedo), 0.0)[:, :, None]
        write_texture(self.position, np.concatenate([position * cover, code], axis=2))
        safe = np.where(cover, normal, np.float32([0, 0, 1]))  # background: any unit vector
        write_texture(self.normal, np.where(cover, reference.encode_normal(safe), 0.0))

    def forget_programs(self) -> None:
        """Drop the parts' vertex arrays (bound to programs about to be released); the next
        :meth:`set_scene` uploads the scene again."""
        self._release_parts()
        self._scene = None

    def _release_parts(self) -> None:
        for gpu in self._parts:
            for vao in gpu.vaos.values():
                vao.release()
            buffers = [*gpu.positions, gpu.index, *(b for b, _, _ in gpu.attributes)]
            for b in (*buffers, gpu.normals, gpu.texture):
                if b is not None:
                    b.release()
        self._parts = []

    def _release_targets(self) -> None:
        for obj in (
            self._motion_fbo,
            self.fbo,
            self.position,
            self.normal,
            self.motion,
            self.depth,
        ):
            if obj is not None:
                obj.release()
        self.motion = self._motion_fbo = None
        self.size = None

    def release(self) -> None:
        self._release_parts()
        self._release_targets()
        self._scene = None


class ObscurancePass(_FullscreenPass):
    """Phase 2: one frequency band of obscurances (``obscurance.frag``, ``reference.obscurance``).

    Output RGBA32F: rgb = obscurance with colour bleeding, a = scalar obscurance, 1 = open.
    """

    FRAGMENT = "obscurance.frag"

    def render(
        self, gbuffer: GBufferPass | DownsamplePass, constants: BandConstants
    ) -> moderngl.Texture:
        """One band on ``gbuffer`` (full size, or a :class:`DownsamplePass` level)."""
        self.resize(gbuffer.size)
        program = self._program(constants, band_defines(constants))
        return self._draw(
            program,
            constants,
            {
                "u_position": gbuffer.position,
                "u_normal": gbuffer.normal,
            },
        )


class HorizonPass(_FullscreenPass):
    """Phase 2, estimator ``horizon``: one band by slices of the depth buffer with sector
    bitmasks (``horizon.frag``, ``reference.horizon``). Output as :class:`ObscurancePass`."""

    FRAGMENT = "horizon.frag"

    def render(
        self, gbuffer: GBufferPass | DownsamplePass, constants: BandConstants
    ) -> moderngl.Texture:
        self.resize(gbuffer.size)
        program = self._program(constants, horizon_defines(constants))
        return self._draw(
            program, constants, {"u_position": gbuffer.position, "u_normal": gbuffer.normal}
        )


class FilterPass(_FullscreenPass):
    """Phase 2b: one band smoothed depth- and normal-aware at its own size (``filter.frag``,
    ``reference.filter``).

    Separable: ``filter.frag`` is drawn along x into an intermediate texture, then along y into
    :attr:`output` (RGBA32F, the band's layout).
    """

    FRAGMENT = "filter.frag"

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache):
        self._rows: moderngl.Texture | None = None  # the band filtered along x only
        self._rows_fbo: moderngl.Framebuffer | None = None
        super().__init__(ctx, programs)

    def resize(self, size: tuple[int, int]) -> None:
        if self.size == tuple(size):
            return
        super().resize(size)  # releases everything, the intermediate target too
        self._rows = self.ctx.texture(size, 4, dtype=OBSCURANCE_DTYPE)
        self._rows.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._rows_fbo = self.ctx.framebuffer(color_attachments=[self._rows])

    def release(self) -> None:
        for obj in (self._rows_fbo, self._rows):
            if obj is not None:
                obj.release()
        self._rows = self._rows_fbo = None
        super().release()

    def render(
        self,
        source: GBufferPass | DownsamplePass,
        band: moderngl.Texture,
        constants: FilterConstants,
    ) -> moderngl.Texture:
        """Filter ``band``, computed on ``source`` (the G-buffer or the level of its size)."""
        self.resize(source.size)
        geometry = {"u_position": source.position, "u_normal": source.normal}
        for axis, (values, target) in enumerate(((band, self._rows_fbo), (self._rows, None))):
            program = self._program(constants, filter_defines(constants, axis))
            self._draw(program, constants, {"u_band": values, **geometry}, target)
        return self.output


class TemporalPass(_FullscreenPass):
    """Phase 2b: one band blended with its history reprojected from the previous frame, at the
    band's own size (``temporal.frag``, ``reference.temporal``).

    Outputs, in two sets that swap every frame (this frame's are the next one's history):
    ``output`` RGBA32F, the accumulated band (its layout); ``outputs[1]`` RGBA32F, xyz = the
    texel's camera-space position, w = its history length in frames (0: none); ``outputs[2]``
    RG16F, its normal (the G-buffer's octahedral code). :attr:`history` is the set the last
    frame read.
    """

    FRAGMENT = "temporal.frag"
    OUTPUTS = ((4, OBSCURANCE_DTYPE), (4, POSITION_DTYPE), (2, NORMAL_DTYPE))

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache):
        self._sets: list[tuple[list[moderngl.Texture], moderngl.Framebuffer]] = []
        self._last = 0  # the set written last
        super().__init__(ctx, programs)

    @property
    def history(self) -> list[moderngl.Texture]:
        return self._sets[1 - self._last][0] if self._sets else []

    def resize(self, size: tuple[int, int]) -> None:
        if self.size == tuple(size):
            return
        self.release()
        for _ in range(2):
            outputs = [self.ctx.texture(size, c, dtype=d) for c, d in self.OUTPUTS]
            for t in outputs:
                t.filter = (moderngl.NEAREST, moderngl.NEAREST)
            fbo = self.ctx.framebuffer(color_attachments=outputs)
            fbo.clear(0.0, 0.0, 0.0, 0.0)  # history length 0: nothing to reproject
            self._sets.append((outputs, fbo))
        self._last = 0
        self.outputs, self.fbo = self._sets[0]

    def release(self) -> None:
        for outputs, fbo in self._sets:
            for obj in (fbo, *outputs):
                obj.release()
        self._sets = []
        self.outputs, self.fbo = [], None

    def render(
        self,
        source: GBufferPass | DownsamplePass,
        band: moderngl.Texture,
        constants: TemporalConstants,
        reset: bool = False,
    ) -> moderngl.Texture:
        """Blend ``band`` (computed on ``source``, whose ``motion`` it reads) with the history;
        ``reset`` forgets the history first (a new scene, size or settings)."""
        self.resize(source.size)
        history, history_fbo = self._sets[self._last]
        if reset:
            history_fbo.clear(0.0, 0.0, 0.0, 0.0)
        self._last = 1 - self._last
        self.outputs, self.fbo = self._sets[self._last]
        program = self._program(constants, temporal_defines(constants))
        textures = {
            "u_band": band,
            "u_position": source.position,
            "u_normal": source.normal,
            "u_motion": source.motion,
            "u_history": history[0],
            "u_history_position": history[1],
            "u_history_normal": history[2],
        }
        return self._draw(program, constants, textures)


class CombinePass(_FullscreenPass):
    """Phases 3 and 4: the bands, upsampled to full size where needed, into one obscurance map,
    and the lit image from it.

    ``combine.frag`` (which includes ``composite.glsl``), twin of ``reference.combine`` followed
    by ``reference.composite``. Outputs: the combined map (:attr:`output`), the lit image
    (:attr:`final`, linear RGB), then the low, mid and high bands at full size (:attr:`bands`).
    One pass for both phases: the composite needs only the pixel's normal, albedo and combined
    obscurance, and a pass of its own cost a full-screen draw that read four textures again
    (measured in ``composite.glsl``).
    """

    FRAGMENT = "combine.frag"
    OUTPUTS = ((4, OBSCURANCE_DTYPE),) * 5

    final = property(lambda self: self.outputs[1])
    bands = property(lambda self: self.outputs[2:])

    def resize(self, size: tuple[int, int]) -> None:
        super().resize(size)  # releases everything, this pass's extra framebuffer too
        if self._without_bands is None:
            self._without_bands = self.ctx.framebuffer(color_attachments=self.outputs[:2])

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache):
        self._without_bands: moderngl.Framebuffer | None = None
        super().__init__(ctx, programs)

    def release(self) -> None:
        if self._without_bands is not None:
            self._without_bands.release()
            self._without_bands = None
        super().release()

    def render(
        self,
        gbuffer: GBufferPass,
        bands: dict[str, moderngl.Texture],
        sources: dict[str, GBufferPass | DownsamplePass],
        constants: CombineConstants,
        composite: CompositeConstants,
        write_bands: bool = True,
    ) -> moderngl.Texture:
        """``bands[b]`` was computed on ``sources[b]`` (the G-buffer or one of its levels).

        ``write_bands`` also writes the full-size bands (:attr:`bands`), which only a reader of
        the maps needs: a frame that is only displayed saves their bandwidth. Returns
        :attr:`final`.
        """
        self.resize(gbuffer.size)
        defines = {**combine_defines(constants), "SSO_WRITE_BANDS": int(write_bands)}
        program = self._program((constants, composite), defines)
        textures = {
            "u_position": gbuffer.position,
            "u_normal": gbuffer.normal,
        }
        for b, texture in bands.items():
            textures[f"u_{b}"] = texture
            textures[f"u_{b}_position"] = sources[b].position
        self._draw(
            program, (constants, composite), textures, None if write_bands else self._without_bands
        )
        return self.final


class VoxelizePass:
    """The scene's voxel grid, made every frame from the G-buffer pass's vertex buffers
    (``voxelize.vert``, ``voxelize.geom``, ``voxelize.frag``; twin ``reference.voxelize``).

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


# The grid's image unit in voxel_obscurance.frag (its layout binding): after u_position and
# u_normal, which _FullscreenPass._draw binds to units 0 and 1. Measured on llvmpipe (default
# scene, 400x300, grid 128, medians of 5 frames, one process each, one after the other, on a
# shared machine): the trace 188 ms through a sampler3D, 26 ms through the image; the same map.
VOXEL_IMAGE_UNIT = 2


class VoxelObscurancePass(_FullscreenPass):
    """Phase 2, ``--low-source voxels``: the low band traced through the voxel grid
    (``voxel_obscurance.frag``, ``reference.voxel_obscurance``). Output as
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
