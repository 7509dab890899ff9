"""Phase 2, estimator ``horizon``: one band by slices of the depth buffer with sector
bitmasks (``horizon.frag``; ``twins.horizon``)."""

from __future__ import annotations

from ..settings import horizon_defines
from .band import BandPass


class HorizonPass(BandPass):
    """Phase 2, estimator ``horizon``: one band by slices of the depth buffer with sector
    bitmasks (``horizon.frag``, ``twins.horizon``). Output as :class:`ObscurancePass`."""

    FRAGMENT = "horizon.frag"
    DEFINES = staticmethod(horizon_defines)
