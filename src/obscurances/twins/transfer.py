"""``transfer.glsl``: the obscurance transfer functions."""

from __future__ import annotations

import numpy as np

from ..settings import (
    Transfer,
)
from ._common import F32


def transfer(x: np.ndarray, kind: Transfer) -> np.ndarray:
    """ρ(x) for x = d / d_max in [0, 1)."""
    x = np.asarray(x, F32)
    if kind == Transfer.SQRT:
        return np.sqrt(x)
    if kind == Transfer.LINEAR:
        return x
    if kind == Transfer.EXP:
        return ((1.0 - np.exp(-x)) / (1.0 - np.exp(F32(-1.0)))).astype(F32)
    return np.zeros_like(x)
