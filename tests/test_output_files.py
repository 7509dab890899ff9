"""The PNGs that ``render`` writes hold the maps they are named after (issue 14, item 12).

One real ``python -m obscurances render`` run; each PNG against the array of the same name in the
``maps.npz`` beside it, encoded as the file format documents (factors as value x 255 without
gamma, ``final.png`` sRGB-encoded: IEC 61966-2-1, written out here, not taken from the code).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

FACTOR_PNGS = {  # file stem: the maps.npz array it shows
    "low": "low",
    "mid": "mid",
    "high": "high",
    "obscurance": "obscurance",
    "bleeding": "obscurance_rgb",
}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("render") / "out"
    cmd = [sys.executable, "-m", "obscurances", "render", "default", "--size", "96x72"]
    proc = subprocess.run(
        [*cmd, "--seed", "5", "--out", str(out)], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    with np.load(out / "maps.npz") as z:
        maps = {k: z[k] for k in z.files}
    pngs = {p.stem: np.asarray(Image.open(p)).astype(np.int32) for p in out.glob("*.png")}
    return maps, pngs


def _factor8(x: np.ndarray) -> np.ndarray:
    return np.round(np.clip(x.astype(np.float64), 0, 1) * 255).astype(np.int32)


def _srgb8(x: np.ndarray) -> np.ndarray:
    c = np.clip(x.astype(np.float64), 0, 1)
    s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)
    return np.round(s * 255).astype(np.int32)


@pytest.mark.parametrize("stem", sorted(FACTOR_PNGS))
def test_factor_png_shows_its_own_map(written, stem):
    maps, pngs = written
    expected = _factor8(maps[FACTOR_PNGS[stem]])
    if expected.ndim == 2:
        expected = np.repeat(expected[..., None], 3, axis=2)
    # Pixels no surface covers: pale blue-grey, a value no map has (white is "fully open").
    expected = np.where(maps["mask"][..., None], expected, [204, 217, 237])
    assert pngs[stem].shape == expected.shape
    # One step of 255 at most: float32 and float64 may round a value at .5 apart.
    assert np.abs(pngs[stem] - expected).max() <= 1, f"{stem}.png is not the {stem} map"


def test_band_pngs_can_be_told_apart(written):
    maps, _ = written
    low, mid, high = (_factor8(maps[b]) for b in ("low", "mid", "high"))
    for a, b, name in ((low, mid, "low/mid"), (mid, high, "mid/high"), (low, high, "low/high")):
        assert (np.abs(a - b) > 1).mean() > 0.02, f"the {name} maps are too alike to test"
    rgb = _factor8(maps["obscurance_rgb"])
    assert (np.abs(rgb - _factor8(maps["obscurance"])[..., None]) > 1).mean() > 0.02


def test_final_png_is_the_final_map_srgb_encoded(written):
    maps, pngs = written
    expected = _srgb8(maps["final"])
    assert pngs["final"].shape == expected.shape
    assert np.abs(pngs["final"] - expected).max() <= 1
    assert (np.abs(_factor8(maps["final"]) - expected) > 1).mean() > 0.5  # encoding matters
