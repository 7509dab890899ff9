"""Phase 2c: the band's depth- and normal-aware filter (``filter.frag``; ``twins.filter``)."""

from __future__ import annotations

import moderngl

from ..gl import ProgramCache
from ..settings import (
    FilterConstants,
    filter_defines,
)
from .base import OBSCURANCE_DTYPE, FullscreenPass, release_objects
from .downsample import DownsamplePass
from .gbuffer import GBufferPass


class FilterPass(FullscreenPass):
    """Phase 2b: one band smoothed depth- and normal-aware at its own size (``filter.frag``,
    ``twins.filter``).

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
        release_objects(self._rows_fbo, self._rows)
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
