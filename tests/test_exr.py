"""maps.exr: every float map of a rendered frame in one multi-layer OpenEXR file.

The file is read back with the OpenEXR bindings themselves (not only through ``read_exr``) and
every layer's values are checked against the frame: float layers exactly, half layers exactly
as NumPy rounds them to half. Where the OpenEXR command-line tools are installed (Debian's
``openexr`` package), ``exrheader`` must list every channel too.
"""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from obscurances import render_scene
from obscurances.errors import ObscuranceError

OpenEXR = pytest.importorskip("OpenEXR", reason="the OpenEXR bindings (pip install openexr)")

from obscurances.exr import LAYERS, read_exr, write_exr  # noqa: E402


@pytest.fixture(scope="module")
def maps(_renderer):
    return render_scene("cornell", size=(96, 72), renderer=_renderer)


def test_every_layer_reads_back_with_the_openexr_bindings(maps, tmp_path, ctx):
    path = write_exr(maps, tmp_path / "maps.exr")
    f = OpenEXR.File(str(path), separate_channels=True)
    channels = f.channels()
    expected = {f"{layer}.{c}" for layer, (names, _) in LAYERS.items() for c in names} | {
        "R",
        "G",
        "B",
        "A",
    }
    assert set(channels) == expected
    for layer in (
        "position", "normal", "albedo", "low", "mid", "high",
        "obscurance", "obscurance_rgb", "final",
    ):  # fmt: skip
        assert layer in LAYERS
    for layer, (names, dtype) in LAYERS.items():
        a = np.asarray(getattr(maps, layer))
        a = a[:, :, None] if a.ndim == 2 else a
        for k, c in enumerate(names):
            px = channels[f"{layer}.{c}"].pixels
            assert px.dtype == dtype, f"{layer}.{c}"
            assert px.shape == maps.mask.shape
            np.testing.assert_array_equal(px, a[:, :, k].astype(dtype), err_msg=f"{layer}.{c}")
    assert channels["position.Z"].pixels.dtype == np.float32
    assert channels["final.R"].pixels.dtype == np.float16
    np.testing.assert_array_equal(channels["A"].pixels > 0, maps.mask)
    np.testing.assert_array_equal(channels["G"].pixels, maps.final[:, :, 1].astype(np.float16))
    # The maps are not constant: a file of zeros would not pass.
    assert maps.mask.any() and not maps.mask.all()
    assert np.ptp(channels["obscurance.Y"].pixels[maps.mask]) > 0.1
    header = f.header()
    np.testing.assert_array_equal(header["worldToCamera"], maps.view.T)
    np.testing.assert_array_equal(header["obscurances:projection"], maps.projection)
    assert header["obscurances:settings"] == maps.settings


def test_read_exr_gives_the_maps_back(maps, tmp_path, ctx):
    back = read_exr(write_exr(maps, tmp_path / "maps.exr"))
    np.testing.assert_array_equal(back.position, maps.position)
    np.testing.assert_array_equal(back.mask, maps.mask)
    for name in ("normal", "albedo", "low", "mid", "high", "obscurance_rgb", "final"):
        # half: 11 significant bits (relative error at most 2^-11); below 2^-14 the subnormals'
        # step is 2^-24, so rounding there moves a value by at most 2^-25.
        np.testing.assert_allclose(
            getattr(back, name), getattr(maps, name), rtol=2**-11, atol=2**-25
        )
    np.testing.assert_array_equal(back.view, maps.view)
    assert back.settings == maps.settings


def test_read_exr_names_a_file_that_is_not_exr(tmp_path):
    bad = tmp_path / "maps.exr"
    bad.write_bytes(b"not an exr")
    with pytest.raises(ObscuranceError, match="cannot read"):
        read_exr(bad)


@pytest.mark.skipif(shutil.which("exrheader") is None, reason="exrheader (apt openexr) absent")
def test_exrheader_lists_every_layer(maps, tmp_path, ctx):
    path = write_exr(maps, tmp_path / "maps.exr")
    out = subprocess.run(["exrheader", str(path)], capture_output=True, text=True, check=True)
    for layer, (names, dtype) in LAYERS.items():
        kind = "32-bit floating-point" if dtype == np.float32 else "16-bit floating-point"
        for c in names:
            assert f"{layer}.{c}, {kind}" in out.stdout


def test_render_writes_maps_exr_beside_maps_npz(tmp_path):
    """``obscurances render`` (the one output writer) puts maps.exr beside maps.npz."""
    import sys

    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "obscurances", "render", "wall", "--size", "64x48"]
    subprocess.run([*cmd, "--out", str(out)], check=True, capture_output=True, timeout=300)
    npz = np.load(out / "maps.npz")
    back = read_exr(out / "maps.exr")
    np.testing.assert_array_equal(back.position, npz["position"])
    np.testing.assert_array_equal(back.mask, npz["mask"])
    for name in ("obscurance", "obscurance_rgb", "final", "low", "mid", "high"):
        np.testing.assert_array_equal(
            getattr(back, name), npz[name].astype(np.float16).astype(np.float32), err_msg=name
        )


@pytest.mark.skipif(shutil.which("oiiotool") is None, reason="oiiotool (apt openimageio-tools)")
def test_oiiotool_reads_the_obscurance_layer(maps, tmp_path, ctx):
    """OpenImageIO reads the layer's pixels: its statistics are the map's."""
    path = write_exr(maps, tmp_path / "maps.exr")
    out = subprocess.run(
        ["oiiotool", str(path), "--ch", "obscurance.Y", "--printstats"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    stats = dict(
        line.strip().split(": ", 1)
        for line in out.splitlines()
        if "Stats " in line and ": " in line
    )
    half = maps.obscurance.astype(np.float16).astype(np.float64)
    assert float(stats["Stats Min"].split()[0]) == pytest.approx(half.min(), abs=1e-6)
    assert float(stats["Stats Avg"].split()[0]) == pytest.approx(half.mean(), abs=1e-5)
