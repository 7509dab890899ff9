"""Phase 2: what both band passes share (``obscurance.py``, ``horizon.py``)."""

from __future__ import annotations

import moderngl

from ..settings import BandConstants
from .base import FullscreenPass
from .downsample import DownsamplePass
from .gbuffer import GBufferPass


class BandPass(FullscreenPass):
    """Phase 2: one frequency band from a G-buffer level and its :class:`BandConstants`;
    a subclass names its shader (``FRAGMENT``) and the function of its #defines (``DEFINES``).

    Output RGBA32F: rgb = obscurance with colour bleeding, a = scalar obscurance, 1 = open.
    """

    DEFINES = staticmethod(lambda constants: {})

    def render(
        self, gbuffer: GBufferPass | DownsamplePass, constants: BandConstants
    ) -> moderngl.Texture:
        """One band on ``gbuffer`` (the G-buffer, or a downsampled level of it)."""
        self.resize(gbuffer.size)
        program = self._program(constants, self.DEFINES(constants))
        return self._draw(
            program, constants, {"u_position": gbuffer.position, "u_normal": gbuffer.normal}
        )
