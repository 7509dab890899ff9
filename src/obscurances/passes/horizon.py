"""Phase 2, estimator ``horizon``: one band by slices of the depth buffer with sector
bitmasks (``horizon.frag``; ``twins.horizon``)."""

from __future__ import annotations

from ..settings import BandConstants, horizon_defines
from .band import BandPass

# horizon.frag's SSO_SKIP_FLAT (a tap on P's own plane skips its share in a loop of at most one
# turn) pays on llvmpipe only where a band's taps mostly stay on P's plane: a short screen reach.
# Measured (benchmarks/ab_shaders.py, Crytek Sponza 800x600, docs/performance.md, "Measurements
# behind choices in the code"): faster on the high band, whose reach is capped at 0.115 of the
# focal length, slower on the mid band (0.23) and the low band's near field (0.46), where most
# blocks have a lane that needs the share and the loop adds its cost. The cap between them is a
# choice from those three bands on one scene, not a derived bound. The maps are the same either
# way.
SKIP_FLAT_MAX_REACH = 0.15  # the band's max_radius_px over its focal_px


def _defines(c: BandConstants) -> dict[str, object]:
    skip = c.max_radius_px <= SKIP_FLAT_MAX_REACH * c.focal_px
    return {**horizon_defines(c), "SSO_SKIP_FLAT": int(skip)}


class HorizonPass(BandPass):
    """Phase 2, estimator ``horizon``: one band by slices of the depth buffer with sector
    bitmasks (``horizon.frag``, ``twins.horizon``). Output as :class:`ObscurancePass`."""

    FRAGMENT = "horizon.frag"
    DEFINES = staticmethod(_defines)
