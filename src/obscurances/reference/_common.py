"""Shared by the twins: float32 and a few vector helpers in it."""

from __future__ import annotations

import numpy as np

F32 = np.float32


def _atan2(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.arctan2(y, x).astype(F32)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(axis=-1, dtype=F32)


def _normalize(v: np.ndarray) -> np.ndarray:
    return (v / np.sqrt(_dot(v, v))[:, None]).astype(F32)
