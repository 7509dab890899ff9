"""Phase 2: one frequency band by the paper's image-space samples (``obscurance.frag``;
``reference.obscurance``)."""

from __future__ import annotations

import moderngl

from ..settings import (
    BandConstants,
    band_defines,
)
from .base import _FullscreenPass
from .downsample import DownsamplePass
from .gbuffer import GBufferPass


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
