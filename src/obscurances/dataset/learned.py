"""A learned estimator: a small convolutional network that corrects SSO's combined obscurance
towards the ray-traced reference, run as a post-process on the read-back maps (issue 24): what
a dataset of this package trains.

In the spirit of Holden, Saito and Komura, "Neural Network Ambient Occlusion" (NNAO, SIGGRAPH
Asia 2016: a small network from G-buffer samples to ray-traced AO, trained on such pairs) and
Nalbach et al., "Deep Shading" (EGSR 2017: a convolutional network from the G-buffer to shading,
AO among it). Unlike them it does not see the depth buffer at large: a network small enough to
commit as a few KB and to train in minutes on two CPU cores cannot look far, so it takes the
three SSO bands and their combination as inputs beside the G-buffer's normal and coverage, and
learns a per-pixel correction of the combination from a 7x7 neighbourhood.

The network (:data:`FEATURES` in, one map out), ``x`` the H x W x 8 features:

    h1 = relu(conv3x3(x, 8 -> 8))
    h2 = relu(conv3x3 dilated 2(h1, 8 -> 8))
    o  = clip(obscurance + conv1x1(h2, 8 -> 1), 0, 1), and 1 where no surface is

with zero padding ("same" size), the layout of torch.nn.Conv2d. Its weights are
``learned_weights.json`` beside this file, made by ``python benchmarks/learned.py train`` (the
training data, command and seed are in benchmarks/learned/ and docs/quality.md); the scores
against both references are in docs/quality.md, "A learned estimator".

:func:`learned_obscurance` is the post-process: (H, W) float32, 1 = fully open, from a
:class:`~obscurances.maps.Maps` or a dataset sample's arrays; the NumPy forward pass here is the
twin of the torch network that was trained (tests/test_learned.py checks them equal).
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..errors import ObscuranceError

#: The input channels, in order: the combined obscurance, the three bands (1 = open), the
#: camera-space normal (x, y, z) and the coverage mask.
FEATURES = ("obscurance", "low", "mid", "high", "normal_x", "normal_y", "normal_z", "mask")
WEIGHTS = Path(__file__).with_name("learned_weights.json")


def features(arrays: Mapping[str, np.ndarray]) -> np.ndarray:
    """(H, W, 8) float32 features from maps' arrays (``Maps.arrays()`` or a dataset sample)."""
    try:
        mask = np.asarray(arrays["mask"], np.float32)
        normal = np.asarray(arrays["normal"], np.float32)
        bands = [np.asarray(arrays[n], np.float32) for n in FEATURES[:4]]
    except KeyError as exc:
        raise ObscuranceError(
            f"the learned estimator needs the map {exc.args[0]}",
            "give Maps or a sample holding the gbuffer and sso groups",
        ) from None
    return np.stack([*bands, normal[..., 0], normal[..., 1], normal[..., 2], mask], axis=-1)


@functools.lru_cache(maxsize=4)
def load_weights(path: str | Path = WEIGHTS) -> tuple[dict, ...]:
    """The layers of a weights file: dicts of ``weight`` (Cout, Cin, k, k) float32, ``bias``
    (Cout,) float32 and ``dilation``."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        layers = tuple(
            {
                "weight": np.asarray(layer["weight"], np.float32),
                "bias": np.asarray(layer["bias"], np.float32),
                "dilation": int(layer["dilation"]),
            }
            for layer in data["layers"]
        )
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ObscuranceError(
            f"cannot read the learned estimator's weights '{path}' ({exc})",
            "remake them with python benchmarks/learned.py train",
        ) from None
    if layers[0]["weight"].shape[1] != len(FEATURES):
        raise ObscuranceError(
            f"weights '{path}' take {layers[0]['weight'].shape[1]} inputs, not {len(FEATURES)}",
            "remake them with python benchmarks/learned.py train",
        )
    return layers


def conv2d(x: np.ndarray, weight: np.ndarray, bias: np.ndarray, dilation: int = 1) -> np.ndarray:
    """torch.nn.Conv2d's "same" convolution (zero padding, stride 1) of (H, W, Cin) by
    (Cout, Cin, k, k): (H, W, Cout) float32, as a sum of k*k shifted matrix products."""
    k = weight.shape[-1]
    pad = dilation * (k // 2)
    h, w, _ = x.shape
    xp = np.pad(x, ((pad, pad), (pad, pad), (0, 0)))
    out = np.broadcast_to(bias, (h, w, bias.shape[0])).astype(np.float32)
    for dy in range(k):
        for dx in range(k):
            window = xp[dy * dilation : dy * dilation + h, dx * dilation : dx * dilation + w]
            out += window @ weight[:, :, dy, dx].T
    return out


def forward(x: np.ndarray, layers: tuple[dict, ...]) -> np.ndarray:
    """The network on features ``x`` (H, W, 8): the correction (H, W) before the residual."""
    h = x
    for i, layer in enumerate(layers):
        h = conv2d(h, layer["weight"], layer["bias"], layer["dilation"])
        if i < len(layers) - 1:
            h = np.maximum(h, 0.0)
    return h[..., 0]


def learned_obscurance(maps, weights: str | Path = WEIGHTS) -> np.ndarray:
    """The learned estimator's obscurance, (H, W) float32 in [0, 1], 1 = fully open and on the
    background, from ``maps`` (:class:`~obscurances.maps.Maps` or a dict of its arrays, e.g. a
    dataset sample holding ``gbuffer`` and ``sso``)."""
    arrays = maps.arrays() if hasattr(maps, "arrays") else maps
    x = features(arrays)
    o = np.clip(x[..., 0] + forward(x, load_weights(str(weights))), 0.0, 1.0)
    return np.where(x[..., -1] > 0, o, 1.0).astype(np.float32)
