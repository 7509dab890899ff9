"""Phase 1: the G-buffer (``gbuffer.vert``, ``gbuffer.frag``; ``twins.gbuffer``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import moderngl
import numpy as np

from .. import codecs
from ..gl import ProgramCache
from ..scene import MeshPart, Scene
from .base import (
    GL_SRGB8_ALPHA8,
    MOTION_DTYPE,
    NORMAL_DTYPE,
    POSITION_DTYPE,
    release_objects,
    write_texture,
)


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
        code = float(codecs.encode_albedo(np.asarray(base, np.float32)))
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
        code = np.where(mask, codecs.encode_albedo(albedo), 0.0)[:, :, None]
        write_texture(self.position, np.concatenate([position * cover, code], axis=2))
        safe = np.where(cover, normal, np.float32([0, 0, 1]))  # background: any unit vector
        write_texture(self.normal, np.where(cover, codecs.encode_normal(safe), 0.0))

    def _release_parts(self) -> None:
        for gpu in self._parts:
            buffers = [*gpu.positions, gpu.index, *(b for b, _, _ in gpu.attributes)]
            release_objects(*gpu.vaos.values(), *buffers, gpu.normals, gpu.texture)
        self._parts = []

    def _release_targets(self) -> None:
        release_objects(
            self._motion_fbo, self.fbo, self.position, self.normal, self.motion, self.depth
        )
        self.motion = self._motion_fbo = None
        self.size = None

    def release(self) -> None:
        self._release_parts()
        self._release_targets()
        self._scene = None
