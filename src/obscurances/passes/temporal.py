"""Phase 2b: temporal accumulation (``temporal.frag``; ``twins.temporal``)."""

from __future__ import annotations

import moderngl

from ..gl import ProgramCache
from ..settings import (
    TemporalConstants,
    temporal_defines,
)
from .base import (
    NORMAL_DTYPE,
    OBSCURANCE_DTYPE,
    POSITION_DTYPE,
    FullscreenPass,
    release_objects,
)
from .downsample import DownsamplePass
from .gbuffer import GBufferPass


class TemporalPass(FullscreenPass):
    """Phase 2b: one band blended with its history reprojected from the previous frame, at the
    band's own size (``temporal.frag``, ``twins.temporal``).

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
            release_objects(fbo, *outputs)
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
