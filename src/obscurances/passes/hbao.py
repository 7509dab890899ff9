"""Phase 2, estimator ``hbao``: one band by HBAO (Bavoil, Sainz, Dimitrov 2008): the horizon
angle along screen directions, attenuated (``hbao.frag``;
``twins.hbao``)."""

from __future__ import annotations

from .peer_band import PeerBandPass


class HBAOPass(PeerBandPass):
    """Phase 2, estimator ``hbao`` (``hbao.frag``, ``twins.hbao``); output as
    :class:`PeerBandPass`."""

    FRAGMENT = "hbao.frag"
