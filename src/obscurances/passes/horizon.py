"""Phase 2, estimator ``horizon``: one band by slices of the depth buffer with sector
bitmasks (``horizon.frag``; ``reference.horizon``)."""

from __future__ import annotations

import moderngl

from ..settings import (
    BandConstants,
    horizon_defines,
)
from .base import _FullscreenPass
from .downsample import DownsamplePass
from .gbuffer import GBufferPass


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
