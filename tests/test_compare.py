"""obscurances.compare: metrics with known answers, input errors, figures and the command."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from obscurances.cli.compare import add_parser as add_compare_parser
from obscurances.cli.compare import run as run_compare
from obscurances.compare import (
    MAP_NAMES,
    compare_maps,
    load_maps,
    ssim_masked,
    write_figures,
)
from obscurances.errors import ObscuranceError, SettingsError


def _frame(h=24, w=32, seed=0, value=None) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    mask = np.ones((h, w), bool)
    mask[:4] = False  # a band of background
    out = {"mask": mask}
    for name in MAP_NAMES:
        shape = (h, w, 3) if name.endswith("_rgb") else (h, w)
        img = rng.uniform(0.2, 0.8, shape) if value is None else np.full(shape, value)
        out[name] = img.astype(np.float32)
    return out


def test_identical_maps():
    a = _frame()
    m = compare_maps(a, dict(a))
    for name in MAP_NAMES:
        assert m[name]["mae"] == 0 and m[name]["rmse"] == 0 and m[name]["bias"] == 0
        assert m[name]["psnr"] == math.inf
        assert m[name]["ssim"] == pytest.approx(1.0)
        assert m[name]["pixels"] == 20 * 32


def test_constant_offset_gives_known_mae_rmse_bias_psnr():
    a = _frame()
    b = {k: (v if k == "mask" else v - np.float32(0.1)) for k, v in a.items()}
    m = compare_maps(a, b)
    for name in MAP_NAMES:
        assert m[name]["mae"] == pytest.approx(0.1, abs=1e-6)
        assert m[name]["rmse"] == pytest.approx(0.1, abs=1e-6)
        assert m[name]["bias"] == pytest.approx(0.1, abs=1e-6)
        assert m[name]["psnr"] == pytest.approx(20.0, abs=1e-3)  # 10 log10(1 / 0.01)
    m = compare_maps(b, a)
    assert m["low"]["bias"] == pytest.approx(-0.1, abs=1e-6)


def test_psnr_of_a_known_mse_and_background_is_ignored():
    a = _frame(value=0.5)
    b = _frame(value=0.5)
    b["obscurance"][4:, ::2] = 0.7  # half the covered pixels off by 0.2: MSE 0.02
    b["obscurance"][:4] = 0.0  # background differences do not count
    m = compare_maps(a, b)["obscurance"]
    assert m["rmse"] == pytest.approx(math.sqrt(0.02), rel=1e-5)
    assert m["mae"] == pytest.approx(0.1, rel=1e-5)
    assert m["bias"] == pytest.approx(-0.1, rel=1e-5)
    assert m["psnr"] == pytest.approx(10 * math.log10(1 / 0.02), rel=1e-5)


def test_mask_is_the_intersection():
    a, b = _frame(), _frame(seed=1)
    b["mask"] = b["mask"].copy()
    b["mask"][:, :16] = False
    m = compare_maps(a, b)
    assert m["low"]["pixels"] == 20 * 16
    diff = (a["low"] - b["low"])[a["mask"] & b["mask"]]
    assert m["low"]["mae"] == pytest.approx(float(np.abs(diff).mean()), rel=1e-6)


def test_ssim_drops_for_structure_and_handles_tiny_images():
    a = _frame(value=0.5)
    noisy = _frame(seed=3)
    assert ssim_masked(a["low"], noisy["low"], a["mask"]) < 0.5
    assert ssim_masked(np.zeros((2, 2)), np.zeros((2, 2)), np.ones((2, 2), bool)) is None
    tiny = np.random.default_rng(0).random((5, 5))
    assert ssim_masked(tiny, tiny, np.ones((5, 5), bool)) == pytest.approx(1.0)


def test_mismatched_shapes_and_bad_inputs_raise(tmp_path):
    a, b = _frame(24, 32), _frame(12, 16)
    with pytest.raises(SettingsError, match=r"32x24.*16x12"):
        compare_maps(a, b)
    broken = _frame()
    broken["mid"] = broken["mid"][:, :10]
    with pytest.raises(SettingsError, match="'mid'"):
        compare_maps(_frame(), broken)
    with pytest.raises(ObscuranceError, match="does not exist"):
        compare_maps(tmp_path / "missing.npz", a)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ObscuranceError, match="not a readable"):
        load_maps(tmp_path / "junk.npz")
    partial = {k: v for k, v in _frame().items() if k != "high"}
    with pytest.raises(ObscuranceError, match="'high'"):
        compare_maps(partial, _frame())
    none = _frame()
    none["mask"] = np.zeros_like(none["mask"])
    with pytest.raises(SettingsError, match="no covered pixel"):
        compare_maps(none, _frame())


def test_figures(tmp_path):
    paths = write_figures(_frame(), _frame(seed=1), tmp_path / "fig", labels=("SSO", "ref"))
    assert [p.name for p in paths] == [f"{n}_compare.png" for n in MAP_NAMES]
    from PIL import Image

    with Image.open(paths[0]) as im:
        assert im.size[0] > 3 * im.size[1]  # three panels side by side


def test_compare_command(tmp_path, capsys):
    np.savez(tmp_path / "a.npz", **_frame(), spp=np.asarray(256))
    np.savez(tmp_path / "b.npz", **_frame(seed=2))
    np.savez(tmp_path / "small.npz", **_frame(12, 16))
    parser = argparse.ArgumentParser()
    add_compare_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(
        ["compare", str(tmp_path / "a.npz"), str(tmp_path / "b.npz"), "--out", str(tmp_path / "o")]
    )
    assert run_compare(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["a_spp"] == 256 and set(MAP_NAMES) <= set(data)
    assert len(data["figures"]) == len(MAP_NAMES)
    same = parser.parse_args(["compare", str(tmp_path / "a.npz"), str(tmp_path / "a.npz")])
    run_compare(same)
    assert json.loads(capsys.readouterr().out)["low"]["psnr"] == "inf"  # strict JSON
    bad = parser.parse_args(["compare", str(tmp_path / "a.npz"), str(tmp_path / "small.npz")])
    with pytest.raises(SettingsError):
        run_compare(bad)
