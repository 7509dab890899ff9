"""Phase 2, estimator ``gtao``: one band by GTAO (Jimenez et al. 2016): the analytic
cosine-weighted integral between two horizons per slice (``gtao.frag``;
``twins.gtao``)."""

from __future__ import annotations

from .peer_band import PeerBandPass


class GTAOPass(PeerBandPass):
    """Phase 2, estimator ``gtao`` (``gtao.frag``, ``twins.gtao``); output as
    :class:`PeerBandPass`."""

    FRAGMENT = "gtao.frag"
