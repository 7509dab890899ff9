"""Phase 1b: the G-buffer at the smaller sizes the bands ask for (``downsample.frag``;
``twins.downsample``), and the read-back of any G-buffer level.
"""

from __future__ import annotations

import moderngl
import numpy as np

from .. import codecs
from ..gl import ProgramCache
from .base import (
    MOTION_DTYPE,
    NORMAL_DTYPE,
    POSITION_DTYPE,
    FullscreenPass,
    read_texture,
    release_objects,
)
from .gbuffer import GBufferPass


def read_gbuffer(source: GBufferPass | DownsamplePass) -> dict[str, np.ndarray]:
    """The G-buffer (or a level of it) unpacked, top row first: ``position``, ``normal``,
    ``albedo`` (H, W, 3) float32, 0 on background, and ``mask`` (H, W) bool."""
    pos = read_texture(source.position)
    mask = pos[:, :, 3] > 0.0
    cover = mask[:, :, None]
    normal = codecs.decode_normal(read_texture(source.normal))
    albedo = codecs.decode_albedo(pos[:, :, 3])
    return {
        "position": np.where(cover, pos[:, :, :3], 0.0).astype(np.float32),
        "normal": np.where(cover, normal, 0.0).astype(np.float32),
        "albedo": np.where(cover, albedo, 0.0).astype(np.float32),
        "mask": mask,
    }


class DownsamplePass(FullscreenPass):
    """Phase 1b: the G-buffer at 1/k size for the bands below full resolution
    (``downsample.frag``, ``twins.downsample``).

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
        release_objects(self._motion_fbo, self.motion)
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
