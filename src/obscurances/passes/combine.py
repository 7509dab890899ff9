"""Phases 3 and 4: the bands upsampled and combined, and the composite (``combine.frag``;
``twins.combine``, ``twins.composite``).
"""

from __future__ import annotations

import moderngl

from ..gl import ProgramCache
from ..settings import (
    CombineConstants,
    CompositeConstants,
    combine_defines,
)
from .base import OBSCURANCE_DTYPE, FullscreenPass, release_objects
from .downsample import DownsamplePass
from .gbuffer import GBufferPass


class CombinePass(FullscreenPass):
    """Phases 3 and 4: the bands, upsampled to full size where needed, into one obscurance map,
    and the lit image from it.

    ``combine.frag`` (which includes ``composite.glsl``), twin of ``twins.combine`` followed
    by ``twins.composite``. Outputs: the combined map (:attr:`output`), the lit image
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
        release_objects(self._without_bands)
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
