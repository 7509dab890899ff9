"""The examples in examples/, run as a user runs them (a subprocess) and checked in process.

* ``pyvista_ssao.py``: PyVista draws off screen (VTK falls back to EGL or OSMesa without a
  display); the G-buffer rebuilt from its depth buffer must lie on the scene's floor where the
  floor is seen, with the floor's normal, so the depth and projection conventions are right.
* ``blender_exr.py``: a multi-layer EXR with Blender's layer naming (``ViewLayer.Depth.Z``,
  ``ViewLayer.Normal.X/Y/Z``, ``ViewLayer.DiffCol.R/G/B``, ``ViewLayer.Position.X/Y/Z``) is made
  from a frame of the package's own renderer, world-space normals and positions as Blender writes
  them; the example's obscurance must match the one computed from the original G-buffer.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from obscurances import Camera, SSOSettings, compute_obscurances, render_scene

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _run(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, timeout=timeout, env=env
    )


# ---------------------------------------------------------------------------------- PyVista
def _pyvista():
    return pytest.importorskip("pyvista", reason="PyVista is not installed (pip install pyvista)")


def test_pyvista_example_runs_and_darkens_the_contacts(tmp_path):
    """The example as a user runs it, headless."""
    _pyvista()
    out = tmp_path / "pv"
    r = _run(str(EXAMPLES / "pyvista_ssao.py"), "--out", str(out), "--size", "240x180")
    assert r.returncode == 0, r.stderr[-2000:]
    assert "covered" in r.stdout
    shot = np.asarray(Image.open(out / "screenshot.png").convert("RGB"), np.int16)
    sso = np.asarray(Image.open(out / "sso.png").convert("RGB"), np.int16)
    obs = np.asarray(Image.open(out / "obscurance.png"), np.float32) / 255
    assert shot.shape == sso.shape == (180, 240, 3)
    assert (sso <= shot + 1).all()  # obscurance only takes light away
    assert obs.min() < 0.6  # the contacts under the box, the sphere and the torus
    assert np.median(obs[obs < 1]) > 0.8  # open surfaces stay lit
    assert (np.abs(sso - shot).max(axis=-1) > 8).mean() > 0.02


_FLOOR_PROBE = """
import json, sys
import numpy as np
sys.path.insert(0, sys.argv[1])
import pyvista_ssao as ex
from obscurances.gbuffer_from_depth import gbuffer_from_depth

_, depth, proj, view = ex.capture((200, 150))
g = gbuffer_from_depth(depth, proj, kind="linear")
inv = np.linalg.inv(view)
world = g.position @ inv[:3, :3].T + inv[:3, 3]
n_world = g.normal @ inv[:3, :3].T
m = g.mask
floor = m & (np.abs(world[..., 2]) < 1e-3)
interior = floor.copy()  # away from the floor's outline and the objects' feet
for axis in (0, 1):
    for s in (1, -1):
        interior &= np.roll(floor, s, axis=axis) & np.roll(floor, 2 * s, axis=axis)
up = np.degrees(np.arccos(np.clip(n_world[interior][:, 2], -1, 1)))
print(json.dumps({
    "covered": int(m.sum()), "floor": int(floor.sum()),
    "xy_max": float(np.abs(world[m][:, :2]).max()),
    "z_min": float(world[m][:, 2].min()), "z_max": float(world[m][:, 2].max()),
    "up_p99": float(np.percentile(up, 99)), "up_max": float(up.max()),
}))
"""


def test_pyvista_depth_rebuilds_the_floor():
    """In a subprocess: VTK's EGL window terminates the EGL display it shares with the test
    session's context when it closes."""
    _pyvista()
    r = _run("-c", _FLOOR_PROBE, str(EXAMPLES))
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(r.stdout.strip().splitlines()[-1])
    # every point inside the scene's bounds (floor 6 x 6 at z = 0, objects up to z = 1.2)
    assert got["xy_max"] <= 3.01
    assert got["z_min"] > -0.01 and got["z_max"] < 1.25
    assert got["floor"] > 0.3 * got["covered"]  # within 1e-3 of z = 0; measured: 2.3e-4
    assert got["up_p99"] < 1.0 and got["up_max"] < 5.0


# ---------------------------------------------------------------------------------- Blender
def _blender_exr(maps, path: Path, passes=("Depth", "Normal", "DiffCol")) -> None:
    """A multi-layer EXR with Blender's naming from our own frame (world-space passes)."""
    OpenEXR = pytest.importorskip("OpenEXR", reason="the OpenEXR bindings (pip install openexr)")
    inv = np.linalg.inv(maps.view.astype(np.float64))
    mask = maps.mask
    depth = np.where(mask, -maps.position[..., 2], 1e10).astype(np.float32)
    n_world = np.where(mask[..., None], maps.normal @ inv[:3, :3].T, 0.0)
    p_world = np.where(mask[..., None], maps.position @ inv[:3, :3].T + inv[:3, 3], 0.0)
    data = {
        "Depth": {"Z": depth},
        "Normal": dict(zip("XYZ", np.moveaxis(n_world, -1, 0), strict=True)),
        "Position": dict(zip("XYZ", np.moveaxis(p_world, -1, 0), strict=True)),
        "DiffCol": dict(zip("RGB", np.moveaxis(maps.albedo, -1, 0), strict=True)),
    }
    channels = {
        f"ViewLayer.{name}.{c}": np.ascontiguousarray(a, np.float32)
        for name in passes
        for c, a in data[name].items()
    }
    channels["ViewLayer.Combined.R"] = np.ascontiguousarray(maps.final[..., 0], np.float32)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    OpenEXR.File(header, channels).write(str(path))


@pytest.fixture(scope="module")
def frame(_renderer):
    # Blender's default 50 mm lens on a 36 mm sensor: the horizontal field of view is
    # 2 atan(18 / 50); our Camera takes the vertical one.
    w, h = 160, 120
    fov = np.degrees(2 * np.arctan(18 / 50 * h / w))
    from obscurances.builtin import make

    scene = make("cornell")
    c = scene.bounds.mean(axis=0)
    cam = Camera(tuple(c + np.array([0.9, 0.6, 5.0])), tuple(c), fov=float(fov)).with_clip_planes(
        scene.bounds
    )
    return render_scene(scene, size=(w, h), camera=cam, renderer=_renderer)


def _view_args(maps) -> list[str]:
    return [" ".join(repr(float(v)) for v in maps.view.astype(np.float64).ravel())]


def test_blender_example_matches_the_original_gbuffer(frame, tmp_path, _renderer, ctx):
    exr = tmp_path / "render.exr"
    _blender_exr(frame, exr)
    out = tmp_path / "out"
    r = _run(str(EXAMPLES / "blender_exr.py"), str(exr), "--view", *_view_args(frame),
             "--out", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Depth, DiffCol, Normal" in r.stdout
    got = np.load(out / "maps.npz")
    np.testing.assert_array_equal(got["mask"], frame.mask)
    expected = compute_obscurances(
        frame.position, frame.normal, frame.albedo, frame.projection, SSOSettings(),
        mask=frame.mask, diagonal=None, renderer=_renderer,
    )  # fmt: skip
    diff = np.abs(got["obscurance"] - expected.obscurance)[frame.mask]
    assert diff.mean() < 2e-3 and np.percentile(diff, 99) < 0.02
    # the focal scales from --lens-mm 50 --sensor-mm 36 (near and far are the example's own)
    np.testing.assert_allclose(np.diag(got["projection"])[:2], np.diag(frame.projection)[:2], 1e-5)


@pytest.mark.parametrize(
    "passes", [("Depth",), ("Position", "Normal"), ("Depth", "DiffCol")], ids=str
)
def test_blender_example_with_fewer_passes(frame, tmp_path, passes):
    exr = tmp_path / "render.exr"
    _blender_exr(frame, exr, passes)
    out = tmp_path / "out"
    r = _run(str(EXAMPLES / "blender_exr.py"), str(exr), "--view", *_view_args(frame),
             "--out", str(out))  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    got = np.load(out / "maps.npz")
    np.testing.assert_array_equal(got["mask"], frame.mask)
    assert got["obscurance"][frame.mask].min() < 0.8  # the box's corners are found
    if "DiffCol" not in passes:
        np.testing.assert_allclose(got["albedo"][frame.mask], 0.5, atol=0.01)


def test_blender_example_names_a_missing_pass(frame, tmp_path):
    exr = tmp_path / "render.exr"
    _blender_exr(frame, exr, ("Normal",))
    r = _run(str(EXAMPLES / "blender_exr.py"), str(exr), "--out", str(tmp_path / "o"))
    assert r.returncode == 2
    assert "ViewLayer.Depth.Z" in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
