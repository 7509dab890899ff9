"""``falloff.glsl``: the weight of an occluder in the peer estimators."""

from __future__ import annotations

import numpy as np

from ..settings import BandConstants, Falloff
from ._common import F32
from .transfer import transfer


def falloff(d: np.ndarray, own: np.ndarray, c: BandConstants) -> np.ndarray:
    """``sso_falloff``: ``own`` (the peer's weight) or 1 − ρ(d / d_max) inside d_max, 0 beyond."""
    if c.falloff == Falloff.OWN:
        return np.asarray(own, F32)
    d = np.asarray(d, F32)
    inside = d < F32(c.d_max)
    rho = transfer(np.where(inside, d / F32(c.d_max), 0), c.transfer)
    return np.where(inside, F32(1.0) - rho, F32(0.0)).astype(F32)
