"""Phase 2, estimator ``ssao``: one band by Crytek SSAO (Mittring 2007): points in a sphere
around P compared with the depth buffer (``ssao.frag``;
``twins.ssao``)."""

from __future__ import annotations

from .peer_band import PeerBandPass


class SSAOPass(PeerBandPass):
    """Phase 2, estimator ``ssao`` (``ssao.frag``, ``twins.ssao``); output as
    :class:`PeerBandPass`."""

    FRAGMENT = "ssao.frag"
