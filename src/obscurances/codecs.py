"""The G-buffer's codes, written by the passes and read by the twins, the API and the tracers:
the albedo packed into the position's w (``albedo.glsl``) and the normal as two octahedral
fp16 channels (``normal.glsl``). Bit for bit what the shaders compute, in float32."""

from __future__ import annotations

import numpy as np

F32 = np.float32


def encode_albedo(albedo: np.ndarray) -> np.ndarray:
    """(...) float32 code of a linear ``albedo`` (..., 3), as ``albedo.glsl``'s
    ``sso_encode_albedo`` writes it into the position's w: each channel clamped to [0, 1],
    c = floor(255 sqrt(a) + 0.5), and r + 256 g + 65536 b + 1 (an integer, exact in fp32)."""
    a = np.clip(np.asarray(albedo, F32), F32(0), F32(1))
    c = np.floor(np.sqrt(a) * F32(255) + F32(0.5)).astype(np.uint32)
    return (c[..., 0] | (c[..., 1] << 8) | (c[..., 2] << 16)).astype(F32) + F32(1)


def decode_albedo(code: np.ndarray) -> np.ndarray:
    """(..., 3) float32 linear albedo of a covered texel's w (``sso_decode_albedo``): (c / 255)^2
    per channel. Background (w = 0) decodes to garbage: mask it."""
    u = np.maximum(np.asarray(code, F32), F32(1)).astype(np.uint32) - np.uint32(1)
    c = np.stack([u & 255, (u >> 8) & 255, (u >> 16) & 255], -1).astype(F32) / F32(255)
    return c * c


def encode_normal(normal: np.ndarray) -> np.ndarray:
    """(..., 2) float32 octahedral code of unit vectors (..., 3), as ``normal.glsl``'s
    ``sso_encode_normal`` (Cigolle et al., JCGT 2014); the G-buffer stores it in fp16."""
    n = np.asarray(normal, F32)
    p = n[..., :2] / np.abs(n).sum(-1, keepdims=True)
    sign = np.where(p >= 0, F32(1), F32(-1))
    folded = (F32(1) - np.abs(p[..., ::-1])) * sign
    return np.where(n[..., 2:3] >= 0, p, folded).astype(F32)


def decode_normal(code: np.ndarray) -> np.ndarray:
    """(..., 3) float32 unit vectors of octahedral codes (..., 2) (``sso_decode_normal``)."""
    e = np.asarray(code, F32)[..., :2]
    z = F32(1) - np.abs(e[..., 0]) - np.abs(e[..., 1])
    sign = np.where(e >= 0, F32(1), F32(-1))
    xy = np.where((z < 0)[..., None], (F32(1) - np.abs(e[..., ::-1])) * sign, e)
    v = np.concatenate([xy, z[..., None]], -1)
    return (v / np.linalg.norm(v, axis=-1, keepdims=True)).astype(F32)
