"""Phase 2, estimator ``horizon``: one band by slices of the depth buffer with sector
bitmasks (``horizon.frag``; ``twins.horizon``)."""

from __future__ import annotations

from ..settings import BandConstants, horizon_defines
from .band import BandPass

# horizon.frag's SSO_SKIP_FLAT (a tap on P's own plane skips its share in a loop of at most one
# turn) pays on llvmpipe where a band takes few steps per side (the high band's 3), and costs
# more than it skips where it takes more (the mid band's 6, the low band's 8): measured with
# benchmarks/ab_shaders.py, docs/performance.md, "Measurements behind choices in the code".
# The maps are the same either way.
SKIP_FLAT_MAX_STEPS = 4


def _defines(c: BandConstants) -> dict[str, object]:
    return {**horizon_defines(c), "SSO_SKIP_FLAT": int(c.steps <= SKIP_FLAT_MAX_STEPS)}


class HorizonPass(BandPass):
    """Phase 2, estimator ``horizon``: one band by slices of the depth buffer with sector
    bitmasks (``horizon.frag``, ``twins.horizon``). Output as :class:`ObscurancePass`."""

    FRAGMENT = "horizon.frag"
    DEFINES = staticmethod(_defines)
