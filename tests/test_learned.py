"""The learned estimator (issue 24, obscurances.dataset.learned): its NumPy network against a direct
sum and against torch (the network it was trained as), and the post-process on a real render.
"""

from __future__ import annotations

import numpy as np
import pytest

from obscurances import SSOSettings, render_scene
from obscurances.dataset.learned import FEATURES, conv2d, forward, learned_obscurance, load_weights
from obscurances.errors import ObscuranceError

TORCH = "torch is not installed (pip install torch==2.13.0, the CPU build; the learn extra)"


def test_conv2d_is_the_direct_sum_of_a_same_size_convolution():
    rng = np.random.default_rng(7)
    x = rng.normal(size=(9, 11, 3)).astype(np.float32)
    w = rng.normal(size=(2, 3, 3, 3)).astype(np.float32)
    b = rng.normal(size=2).astype(np.float32)
    for dilation in (1, 2):
        got = conv2d(x, w, b, dilation)
        want = np.zeros((9, 11, 2))
        for i in range(9):
            for j in range(11):
                for dy in range(3):
                    for dx in range(3):
                        y, xx = i + (dy - 1) * dilation, j + (dx - 1) * dilation
                        if 0 <= y < 9 and 0 <= xx < 11:
                            want[i, j] += w[:, :, dy, dx] @ x[y, xx]
        np.testing.assert_allclose(got, want + b, rtol=1e-5, atol=1e-5)


def test_the_numpy_network_is_the_twin_of_the_torch_network():
    torch = pytest.importorskip("torch", reason=TORCH)
    layers = load_weights()
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 1, size=(30, 40, len(FEATURES))).astype(np.float32)
    t = torch.from_numpy(x.transpose(2, 0, 1)[None].copy())
    with torch.no_grad():
        for i, layer in enumerate(layers):
            k = layer["weight"].shape[-1]
            t = torch.nn.functional.conv2d(
                t,
                torch.from_numpy(layer["weight"]),
                torch.from_numpy(layer["bias"]),
                padding=layer["dilation"] * (k // 2),
                dilation=layer["dilation"],
            )
            if i < len(layers) - 1:
                t = torch.relu(t)
    np.testing.assert_allclose(forward(x, layers), t[0, 0].numpy(), rtol=1e-5, atol=1e-5)


def test_the_learned_map_is_open_on_the_background_and_bounded(renderer):
    maps = render_scene("cornell", size=(96, 72), settings=SSOSettings(), renderer=renderer)
    o = learned_obscurance(maps)
    assert o.shape == (72, 96) and o.dtype == np.float32
    assert (o[~maps.mask.astype(bool)] == 1.0).all()
    assert 0.0 <= o.min() and o.max() <= 1.0
    np.testing.assert_array_equal(o, learned_obscurance(maps.arrays()))  # a sample's dict too


def test_unreadable_weights_are_one_line_naming_the_remake(tmp_path):
    bad = tmp_path / "w.json"
    bad.write_text("{not json")
    with pytest.raises(ObscuranceError) as err:
        load_weights(str(bad))
    assert "cannot read the learned estimator's weights" in str(err.value)
    assert "benchmarks/learned.py train" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("scene", ["wall", "city"])
def test_on_a_training_scene_it_is_closer_to_the_scene_trace_than_what_it_corrects(renderer, scene):
    """The shipped weights learned something: on scenes of its training data (other views at
    256x192; here the render's own camera at 128x96 against a 32-ray trace), the corrected map's
    MAE is below the default's (wall: at most 0.85 of it). docs/quality.md
    scores it on all nine scenes, the unseen ones included."""
    from obscurances.loaders import load_scene
    from obscurances.trace import trace_reference

    s = load_scene(scene)
    maps = render_scene(s, size=(128, 96), settings=SSOSettings(), renderer=renderer)
    ref = trace_reference(s, maps, SSOSettings(), spp=32, seed=1, threads=2).maps.obscurance
    covered = maps.mask.astype(bool)
    before = np.abs(maps.obscurance - ref)[covered].mean()
    after = np.abs(learned_obscurance(maps) - ref)[covered].mean()
    assert after < {"wall": 0.85, "city": 1.0}[scene] * before
