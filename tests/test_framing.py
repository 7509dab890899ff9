"""--up-axis (a model's up axis turned to +Y) and --framing inside (a closed interior from inside).

Lucy (Z-up) and Crytek Sponza (an atrium) from ../shared/models, the cases the issue names; the
tests that need them skip with the reason when the folder is absent.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from obscurances.builtin import make
from obscurances.errors import SettingsError
from obscurances.framing import UP_AXES, interior_camera, up_rotation, with_up_axis

MODELS = Path(__file__).resolve().parents[2] / "shared" / "models"
LUCY = MODELS / "lucy" / "lucy.ply"
SPONZA = MODELS / "crytek-sponza" / "sponza.glb"


def _need(path: Path) -> None:
    if not path.is_file():
        pytest.skip(f"{path.name} is not there ({MODELS} holds the shared models)")


@pytest.mark.parametrize("axis", [a for a in UP_AXES if a != "auto"])
def test_up_rotation_turns_the_axis_to_plus_y(axis):
    r = up_rotation(axis)
    v = np.zeros(3)
    v["xyz".index(axis[-1])] = -1.0 if axis.startswith("-") else 1.0
    np.testing.assert_allclose(r @ v, [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)  # a rotation: no mirrored model


def test_z_up_is_the_usual_conversion_and_bad_axes_are_named():
    np.testing.assert_allclose(up_rotation("z") @ [0, 1, 0], [0, 0, -1], atol=1e-12)
    with pytest.raises(SettingsError, match="up axis 'w'"):
        up_rotation("w")


def test_with_up_axis_turns_every_part():
    scene = make("bigbox")  # 10 x 3 x 10, +Y up
    turned = with_up_axis(scene, "-z")  # as if it had been written with -Z up
    ext = np.ptp(turned.bounds, axis=0)
    np.testing.assert_allclose(ext, [10, 10, 3], atol=1e-5)
    assert turned.triangle_count == scene.triangle_count
    assert with_up_axis(scene, "auto") is scene and with_up_axis(scene, "y") is scene


def _render(tmp_path: Path, *args: str) -> dict:
    out = tmp_path / "out"
    r = subprocess.run(
        [sys.executable, "-m", "obscurances", "render", *args, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stderr
    with np.load(out / "maps.npz") as z:
        return {k: z[k] for k in ("mask", "position")}


def _silhouette_aspect(mask: np.ndarray) -> float:
    rows, cols = np.nonzero(mask.any(axis=1))[0], np.nonzero(mask.any(axis=0))[0]
    return (rows[-1] - rows[0] + 1) / (cols[-1] - cols[0] + 1)


def test_lucy_stands_up_with_up_axis_z(tmp_path):
    _need(LUCY)
    lying = _render(tmp_path, str(LUCY), "--size", "96x96")
    standing = _render(tmp_path, str(LUCY), "--size", "96x96", "--up-axis", "z")
    assert _silhouette_aspect(lying["mask"]) < 1.0 < _silhouette_aspect(standing["mask"])


def test_inside_framing_puts_the_camera_in_the_atrium(tmp_path):
    _need(SPONZA)
    outside = _render(tmp_path, str(SPONZA), "--size", "64x48")
    inside = _render(tmp_path, str(SPONZA), "--size", "64x48", "--framing", "inside")
    assert outside["mask"].mean() < 0.9  # the outer walls with sky around them
    assert inside["mask"].all()  # walls, floor, arcades all round: nothing open in view
    # the nearest walls are far closer than from outside
    assert np.median(-inside["position"][..., 2]) < 0.5 * np.median(
        -outside["position"][..., 2][outside["mask"]]
    )


def test_interior_camera_inside_the_bounds():
    bounds = make("bigbox").bounds
    cam = interior_camera(bounds, fov=60)
    assert (np.asarray(cam.eye) > bounds[0]).all() and (np.asarray(cam.eye) < bounds[1]).all()
    assert cam.eye[1] == pytest.approx(0.75)  # a quarter of the 3-unit height
