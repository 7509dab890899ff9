"""Phase 2: one frequency band by the paper's image-space samples (``obscurance.frag``;
``twins.obscurance``)."""

from __future__ import annotations

from ..settings import band_defines
from .band import BandPass


class ObscurancePass(BandPass):
    """Phase 2: one frequency band of obscurances, estimators ``paper`` and ``hemisphere``
    (``obscurance.frag``, ``twins.obscurance``)."""

    FRAGMENT = "obscurance.frag"
    DEFINES = staticmethod(band_defines)
