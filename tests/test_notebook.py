"""The notebook experience without a browser: maps and comparisons that display themselves, and
the live viewer's kernel side (obscurances.notebook) against offscreen renders of the same
camera and settings.

Tolerance of a viewer frame against ``render``'s PNG of the same map: mean |diff| below
``MEAN_TOL`` 8-bit levels (the window's display pass, view.frag, encodes sRGB on the GPU, the PNG
writer in NumPy: they round apart by one level on a few pixels), as tests/test_viewer.py states.
"""

from __future__ import annotations

import io
import os
import re
import subprocess
import sys
import threading

import numpy as np
import pytest
from PIL import Image

from obscurances import SSOSettings, frame_camera, render_scene
from obscurances.compare import compare, compare_maps, write_figures
from obscurances.errors import ObscuranceError, SettingsError
from obscurances.loaders import load_scene
from obscurances.maps import SHOWN, figure3, images, map8
from obscurances.settings import BANDS, BandSettings
from obscurances.settings.fields import specs
from obscurances.viewer.controls import ViewCamera
from obscurances.viewer.panel import setting_flag

SIZE = (160, 120)
MEAN_TOL = 0.5


def _png(data: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def mean_diff(a: np.ndarray, b: np.ndarray) -> float:
    assert a.shape == b.shape, f"shape {a.shape} != {b.shape}"
    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())


@pytest.fixture(scope="module")
def scene():
    return load_scene("default")


@pytest.fixture(scope="module")
def maps(scene):
    return render_scene(scene, size=SIZE)


# ---------------------------------------------------------------------- pictures (no extra)
def test_maps_display_as_their_panel_png(maps, tmp_path):
    """A Maps in a cell is panel.png: the same pixels as the file render writes."""
    from obscurances.output import write_outputs

    write_outputs(maps, tmp_path)
    shown = _png(maps._repr_png_())
    assert np.array_equal(shown, np.asarray(Image.open(tmp_path / "panel.png").convert("RGB")))
    assert np.array_equal(maps.show().image, figure3(maps))


@pytest.mark.parametrize("name", list(SHOWN))
def test_show_one_map_beside_its_colour_scale(maps, name):
    """show(name): the map's own PNG pixels at full size, and a scale from white (1, open) at
    the top to black (0) below, beside it."""
    img = maps.show(name).image
    own = images(maps)[name]
    h, w = own.shape[:2]
    label = img.shape[0] - h  # the title row above the map
    assert label > 0 and np.array_equal(img[label:, :w], own)
    assert np.array_equal(_png(maps.show(name)._repr_png_()), img)
    if SHOWN[name][1] is None:  # the final image has no scale
        assert img.shape[1] == w
        return
    ramp = img[label:, w + 12, 0].astype(int)  # a column through the bar
    bar = ramp[9 : h - 41]  # inside the outline (rows 8 and h - 40)
    assert bar[0] >= 245 and bar[-1] <= 10 and (np.diff(bar) <= 0).all()


def test_show_refuses_an_unknown_map(maps):
    with pytest.raises(SettingsError, match="no map named 'ultra'"):
        maps.show("ultra")


def test_a_comparison_displays_the_figure_compare_writes(scene, maps, tmp_path):
    """compare(a, b): compare_maps' metrics, and in a cell the A | B | error figure that
    write_figures writes for the same map, pixel for pixel."""
    pytest.importorskip("matplotlib", reason="the comparison figures need matplotlib")
    other = render_scene(scene, size=SIZE, settings=SSOSettings().replace_band("mid", dmax=0.3))
    c = compare(maps, other, labels=("default", "mid dmax 0.3"))
    assert c.metrics == compare_maps(maps, other)
    assert c.metrics["mid"]["mae"] > 0.01 and c.metrics["low"]["mae"] == 0
    write_figures(maps, other, tmp_path, names=("obscurance", "mid"), labels=c.labels)
    for name in ("obscurance", "mid"):
        written = np.asarray(Image.open(tmp_path / f"{name}_compare.png").convert("RGB"))
        assert np.array_equal(c.show(name).image, written)
    assert np.array_equal(_png(c._repr_png_()), c.show("obscurance").image)
    assert "MAE" in str(c) and "mid" in str(c)
    with pytest.raises(SettingsError, match="was not compared"):
        c.show("final")


# ---------------------------------------------------------------------- the live viewer
notebook = pytest.importorskip("obscurances.notebook", reason="pip install 'obscurances[notebook]'")
form = pytest.importorskip("obscurances.notebook.form")


@pytest.fixture
def viewer(scene):
    v = notebook.Viewer(scene, size=SIZE)
    yield v
    v.close()


def test_the_first_frame_is_the_render_of_the_same_camera(viewer, scene):
    frame = viewer.wait()
    expected = images(render_scene(scene, size=SIZE, camera=frame.camera))["final"]
    assert mean_diff(_png(viewer.frame), expected) < MEAN_TOL
    assert np.array_equal(_png(viewer.frame), frame.image)
    assert viewer.frame_version == frame.version == 1
    assert set(viewer.readout["passes_ms"]) >= {"gbuffer", "mid", "combine"}


def test_orbit_pan_zoom_move_the_camera_as_the_window_does(viewer, scene):
    """The viewer's camera is the window's ViewCamera: the same moves give the same camera,
    and the frame is the offscreen render of it."""
    start = viewer.wait().camera
    viewer.orbit(60, 25)
    viewer.pan(-10, 8)
    viewer.zoom(1.5)
    cam = ViewCamera(start)
    cam.orbit(60, 25)
    cam.pan(-10, 8, SIZE[1])
    cam.zoom(1.5, 1e-4 * scene.diagonal)
    expected_camera = cam.camera(scene.bounds)
    frame = viewer.wait()
    assert np.allclose(frame.camera.eye, expected_camera.eye)
    assert np.allclose(frame.camera.target, expected_camera.target)
    expected = images(render_scene(scene, size=SIZE, camera=expected_camera))["final"]
    assert mean_diff(frame.image, expected) < MEAN_TOL
    assert mean_diff(frame.image, viewer.picture().image) == 0


@pytest.mark.parametrize("mode", ["mid", "obscurance", "low"])
def test_a_setting_changes_the_map_as_render_with_it_does(viewer, scene, mode):
    viewer.mode = mode
    before = viewer.wait().image
    viewer.set("mid.dmax", 0.3)
    viewer.set("low.enabled", mode != "low")
    frame = viewer.wait()
    assert frame.settings.mid.dmax == 0.3
    maps = render_scene(scene, size=SIZE, camera=frame.camera, settings=frame.settings)
    expected = map8(getattr(maps, mode), maps.mask)
    assert mean_diff(frame.image, expected) < MEAN_TOL
    if mode != "low":  # the low band switched off is all white: the frame must have changed
        assert mean_diff(frame.image, before) > 4 * MEAN_TOL


def test_no_frame_is_sent_when_nothing_changed(viewer):
    viewer.set("mid.dmax", 0.2)
    first = viewer.wait()
    sent = viewer._session.rendered
    viewer.set("mid.dmax", 0.2)  # the value it has
    viewer.mode = "final"  # the mode it shows
    viewer.orbit(0, 0)
    assert viewer.wait() is first and viewer._session.rendered == sent
    assert viewer.frame_version == first.version


class _SlowFirstFrame(notebook.LiveSession):
    """A session whose next frame waits until the test lets it go: requests pile up meanwhile."""

    def __init__(self, *args, **kwargs):
        self.hold = threading.Event()
        self.started = threading.Event()
        self.versions: list[int] = []
        super().__init__(*args, **kwargs)

    def _render_frame(self, gl, req):
        self.started.set()
        self.hold.wait(60)
        self.versions.append(req.version)
        return super()._render_frame(gl, req)


def test_a_slow_frame_never_queues_others_behind_it(scene, maps):
    """Ten requests made while a frame renders give one more frame, of the newest state."""
    camera = ViewCamera(frame_camera(scene, SIZE))
    session = _SlowFirstFrame(scene, camera.camera(), SSOSettings(), SIZE)
    try:
        assert session.started.wait(60)
        for _ in range(10):
            session.orbit(12, 0)
        session.hold.set()
        frame = session.wait()
        assert session.versions == [1, 11] and frame.version == 11
        for _ in range(10):
            camera.orbit(12, 0)
        assert np.allclose(frame.camera.eye, camera.camera(scene.bounds).eye)
    finally:
        session.hold.set()
        session.close()


def test_a_bad_setting_from_the_browser_is_one_line_and_keeps_the_frame(viewer):
    first = viewer.wait()
    viewer._on_message(viewer, {"kind": "set", "key": "mid.dmax", "value": -1}, [])
    assert "mid.dmax" in viewer.error and "outside" in viewer.error
    assert viewer.values["mid.dmax"] == first.settings.mid.dmax
    viewer._on_message(viewer, {"kind": "set", "key": "mid.dmax", "value": 0.12}, [])
    assert viewer.error == "" and viewer.wait().settings.mid.dmax == 0.12
    viewer._on_message(viewer, {"kind": "set", "key": "ultra.dmax", "value": 1}, [])
    assert "no setting named 'ultra.dmax'" in viewer.error
    viewer._on_message(viewer, {"kind": "preset", "name": "paper"}, [])
    assert viewer.wait().settings == SSOSettings.preset("paper") and viewer.error == ""
    assert viewer.values == form.values(SSOSettings.preset("paper"))
    viewer._on_message(viewer, {"kind": "preset", "name": "ultra"}, [])
    assert "unknown preset 'ultra'" in viewer.error


def test_every_setting_has_a_control_with_range_unit_and_default(viewer):
    """The controls are the declarations: one per setting of every band and of the method,
    each tooltip the setting's line of --help (help, unit, range, default) and its flag."""
    by_key = {c["key"]: c for c in viewer.controls}
    declared = [f"{b}.{s.name}" for b in BANDS for s in specs(BandSettings)]
    declared += [s.name for s in specs(SSOSettings)]
    assert list(by_key) == declared
    defaults = SSOSettings()
    for key, c in by_key.items():
        band, _, name = key.rpartition(".")
        holder = defaults.band(band) if band else defaults
        spec = next(s for s in specs(holder) if s.name == name)
        line, flag = c["tip"].split("\nflag: ")
        assert line == spec.describe(getattr(holder, name))
        assert flag.split(", ")[0] == setting_flag(spec, band)
        if spec.unit:
            assert f"[{spec.unit}]" in line
        if spec.range_text():
            assert spec.range_text() in line
        assert c["widget"] == spec.widget.value
    assert "default 0.08" in by_key["mid.dmax"]["tip"] and by_key["mid.dmax"]["default"] == 0.08
    assert by_key["low.enabled"]["tip"].endswith("flag: --no-low")
    assert by_key["transfer"]["choices"] == ["sqrt", "linear", "exp", "ao"]
    # A logarithmic slider over [0, hi] keeps 0 (its first position), over (0, hi] it cannot.
    assert by_key["thickness"]["zero"] and not by_key["mid.dmax"]["zero"]
    assert by_key["mid.dmax"]["min"] > 0 and by_key["mid.dmax"]["max"] == 10.0


def test_the_reference_and_error_modes_show_the_reference(scene, maps):
    """With a reference (here another frame of the same camera), the reference view shows its
    obscurance, and the error view is neutral where both agree."""
    other = render_scene(scene, size=SIZE, settings=SSOSettings().replace_band("mid", dmax=0.3))
    v = notebook.Viewer(scene, reference=other, mode="reference")
    try:
        frame = v.wait()
        covered = other.mask & maps.mask
        shown = frame.image[..., 0][covered].astype(int)
        expected = map8(other.obscurance, other.mask)[..., 0][covered].astype(int)
        assert np.abs(shown - expected).mean() < MEAN_TOL
        assert {"sso", "reference", "error"} <= {m["key"] for m in v.modes}
        # the window's numbers of SSO (the default) against the reference (mid dmax 0.3), read
        # from the frame's texture: maps.npz's obscurance agrees to 1e-3
        error = maps.obscurance[covered].astype(np.float64) - other.obscurance[covered]
        note = v.readout["note"]
        assert note.startswith("SSO - reference: mean |error| "), note
        stated = [float(x) for x in re.findall(r"[-+]?\d+\.\d+", note)]
        expected_stats = [np.abs(error).mean(), np.sqrt((error**2).mean()), error.mean()]
        assert np.allclose(stated, expected_stats, atol=1e-3), (stated, expected_stats)
        assert error.mean() > 0.01  # the reference reaches further: darker
        v.orbit(40, 0)
        v.wait()
        assert "moved off the reference's view" in v.readout["note"]
        v.mode = "final"
        v.wait()
        assert "moved off the reference's view" in v.readout["note"]
    finally:
        v.close()


def test_the_viewer_works_with_no_display(tmp_path):
    """No DISPLAY, no X server: the viewer renders through EGL alone."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    code = (
        "from obscurances.notebook import Viewer\n"
        "v = Viewer('cornell', size=(96, 72)); f = v.wait()\n"
        "print(f.image.shape, f.image.std() > 5, len(v.frame) > 100); v.close()\n"
    )
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip() == "(72, 96, 3) True True"


def test_bad_input_is_one_line_not_a_traceback(scene, viewer):
    """A size, a camera or a move out of bounds: a SettingsError naming it, from Python and from
    the browser alike; the viewer keeps its frame."""
    with pytest.raises(SettingsError, match="size"):
        notebook.Viewer(scene, size=(0, 5))
    with pytest.raises(SettingsError, match="image size 20000x20000 is outside"):
        notebook.Viewer(scene, size=(20000, 20000))  # above GL 4.5's guaranteed 16384
    with pytest.raises(SettingsError, match="camera must be a Camera"):
        notebook.Viewer(scene, size=SIZE, camera="front")
    first = viewer.wait()
    with pytest.raises(SettingsError, match="unknown view mode 'ultra'"):
        viewer.mode = "ultra"
    with pytest.raises(SettingsError, match="compares with a reference"):
        viewer.mode = "error"  # no reference given
    assert viewer.mode == "final"
    viewer._on_message(viewer, {"kind": "mode", "key": "ultra"}, [])
    assert "unknown view mode" in viewer.error and viewer.mode == "final"
    with pytest.raises(SettingsError, match="camera must be a Camera"):
        viewer.camera = (0, 0, 5)
    with pytest.raises(SettingsError, match="settings must be"):
        viewer.settings = 3
    with pytest.raises(SettingsError, match="zoom steps"):
        viewer.zoom(-1e308)  # 0.85 ** 1e308 overflows
    for message in ({"kind": "zoom", "steps": 1e308}, {"kind": "orbit", "dx": None, "dy": 0}):
        viewer._on_message(viewer, message, [])
        assert "is not a number within" in viewer.error
    assert viewer.wait() is first
    viewer.close()
    with pytest.raises(ObscuranceError, match="closed"):
        viewer.orbit(5, 0) or viewer.wait()


@pytest.mark.parametrize(
    ("key", "sent", "expected"),
    [
        ("transfer", "linear", {"transfer": "linear"}),
        ("estimator", "paper", {"estimator": "paper"}),
        ("low.dmax_abs", 2.5, {"low": {"dmax_abs": 2.5}}),
        ("mid.samples", 12.0, {"mid": {"samples": 12}}),  # a count as JSON sends it
        ("bleeding", 0, {"bleeding": 0.0}),  # a strength switched off
        ("seed", 7, {"seed": 7}),
        ("light_dir", [0, 1, 0], {"light_dir": (0.0, 1.0, 0.0)}),
        ("ambient_color", [1, 0.5, 0.2], {"ambient_color": (1.0, 0.5, 0.2)}),
        ("high.enabled", False, {"high": {"enabled": False}}),
    ],
)
def test_a_value_from_the_browser_is_the_setting_from_a_dict(key, sent, expected):
    """Each kind of control, its value as the browser sends it (JSON), gives the settings that
    SSOSettings.from_dict gives for the same value (the TOML form)."""
    got = form.apply(SSOSettings(), key, sent)
    assert got == SSOSettings.from_dict(expected)
    assert form.values(got)[key] == form.to_json(
        getattr(got.band(key.split(".")[0]) if "." in key else got, key.split(".")[-1])
    )
