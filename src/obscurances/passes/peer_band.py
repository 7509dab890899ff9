"""Phase 2, the peer estimators: what ssao.py, hbao.py, sao.py and gtao.py share."""

from __future__ import annotations

import moderngl

from ..settings import BandConstants
from ..settings.peers import peer_constants, peer_defines
from .band import BandPass
from .downsample import DownsamplePass
from .gbuffer import GBufferPass


class PeerBandPass(BandPass):
    """Phase 2: one band by a peer's estimator (``FRAGMENT``), reading the band's
    :class:`BandConstants` at binding 0 and the peers' :class:`PeerConstants` made from them
    (:func:`~obscurances.settings.peers.peer_constants`) at binding 1.

    Output RGBA32F, every channel the peer's value (no colour bleeding), 1 = open.
    """

    DEFINES = staticmethod(peer_defines)

    def render(
        self, gbuffer: GBufferPass | DownsamplePass, constants: BandConstants
    ) -> moderngl.Texture:
        """One band on ``gbuffer`` (the G-buffer, or a downsampled level of it)."""
        self.resize(gbuffer.size)
        blocks = (constants, peer_constants(constants))
        program = self._program(blocks, self.DEFINES(constants))
        return self._draw(
            program, blocks, {"u_position": gbuffer.position, "u_normal": gbuffer.normal}
        )
