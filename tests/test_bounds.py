"""benchmarks/bounds.py (issue 12, item 1): sources of information beyond one depth layer.

A floor with a wall just behind the camera and another just left of the frame: neither is in
the view, so the one-layer height field sees a flat, open floor; the scene reference darkens the
floor's near edge (the wall behind) and its left edge (the side wall). The voxel grid sees the
wall behind, the guard band the side wall, each as the reference says.
"""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("embreex")

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import bounds

from obscurances import Camera
from obscurances.scene import MeshPart, Scene

SIZE = (64, 48)


def _quad(corners) -> MeshPart:
    return MeshPart(np.asarray(corners, np.float32), np.array([[0, 1, 2], [0, 2, 3]]))


@pytest.fixture(scope="module")
def scene_and_camera():
    floor = _quad([[-6, 0, 1], [6, 0, 1], [6, 0, -10], [-6, 0, -10]])
    behind = _quad([[-6, 0, 0.4], [-6, 3, 0.4], [6, 3, 0.4], [6, 0, 0.4]])  # z = 0.4 > eye's 0
    side = _quad([[-3, 0, 1], [-3, 0, -10], [-3, 3, -10], [-3, 3, 1]])  # left of frame
    scene = Scene([floor, behind, side], name="walls").validate()
    camera = Camera((0.0, 1.0, 0.0), (0.0, -1.0, -3.0), fov=45.0).with_clip_planes(scene.bounds)
    return scene, camera


@pytest.fixture(scope="module")
def traced(scene_and_camera, _renderer):
    view = bounds.View("walls", *scene_and_camera, _renderer, SimpleNamespace(
        size=SIZE, spp=32, threads=2))  # fmt: skip
    out = {
        "scene": bounds.source_scene(view)[0],
        "heightfield": bounds.source_heightfield(view)[0],
        "guard": bounds.source_guard(view, 0.5)[0],
        "voxels": bounds.source_voxels(view, 64)[0],
    }
    return view, out


def _mean(low: np.ndarray, mask: np.ndarray, rows=slice(None), cols=slice(None)) -> float:
    return float(low[rows, cols][mask[rows, cols]].mean())


def test_the_walls_are_out_of_the_view(traced):
    view, _ = traced
    mask = np.asarray(view.gmaps.mask, bool)
    assert mask.all()  # only the floor is seen, every pixel of it
    assert np.allclose(np.asarray(view.gmaps.normal)[..., 1].std(), 0.0, atol=1e-3)


def test_voxels_darken_the_floor_before_the_wall_behind_the_camera(traced):
    view, t = traced
    mask = np.asarray(view.gmaps.mask, bool)
    near = slice(-8, None)  # the bottom rows, the floor nearest the camera and the wall behind
    cols = slice(24, 40)  # the middle, away from the side wall
    ref, hf, vox = (
        _mean(t[k]["low"], mask, near, cols) for k in ("scene", "heightfield", "voxels")
    )
    assert hf > 0.99  # a flat open floor as far as one layer knows
    assert ref < hf - 0.05  # the wall behind darkens it
    assert abs(vox - ref) < 0.35 * (hf - ref)  # the voxels close most of the gap
    assert _mean(t["guard"]["low"], mask, near, cols) > 0.99  # behind the eye: no frustum sees it


def test_the_guard_band_darkens_the_floor_beside_the_wall_left_of_the_frame(traced):
    view, t = traced
    mask = np.asarray(view.gmaps.mask, bool)
    rows, left = slice(0, 6), slice(0, 8)  # the far floor: its wall is in the guard band
    ref, hf, guard = (
        _mean(t[k]["low"], mask, rows, left) for k in ("scene", "heightfield", "guard")
    )
    assert hf > 0.99
    assert ref < hf - 0.05
    # The wall's far part is in the widened frame (its near part beyond even that frustum):
    assert abs(guard - ref) < 0.5 * (hf - ref)
    # the combined map agrees: the guard band's error against the scene is below the height field's
    err = {k: np.abs(t[k]["obscurance"] - t["scene"]["obscurance"])[mask].mean() for k in t}
    assert err["guard"] < err["heightfield"] and err["voxels"] < err["heightfield"]
