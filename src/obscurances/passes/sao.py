"""Phase 2, estimator ``sao``: one band by Alchemy AO / SAO (McGuire et al. 2011, 2012):
a spiral of taps on a point mip chain (``sao.frag``;
``twins.sao``)."""

from __future__ import annotations

from .peer_band import PeerBandPass


class SAOPass(PeerBandPass):
    """Phase 2, estimator ``sao`` (``sao.frag``, ``twins.sao``); output as
    :class:`PeerBandPass`."""

    FRAGMENT = "sao.frag"
