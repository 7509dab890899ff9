"""``obscurances view``: the real window under Xvfb, driven headless and by replay files.

The window tests start their own X server (``Xvfb -displayfd``, which picks a free display
number) and run the viewer as a subprocess (``python -m obscurances.viewer``) with ``DISPLAY``
set; they are skipped, with the reason, only where Xvfb cannot be started. Each run renders a
160x120 window (GLX under Xvfb is llvmpipe too, but slow) and writes what the window shows; the
images are compared with offscreen renders (:func:`obscurances.render_scene` on the session's EGL
renderer) of the same scene, camera, size and settings.

Tolerance for window vs offscreen: mean |difference| < 2/255 and 99 % of pixels within 8/255 in
every channel. Both paths run the same shaders on llvmpipe, and the window's sRGB encoding is
done in ``view.frag`` with the formula of :func:`obscurances.color.linear_to_srgb`, so in practice
the images agree to the last bit; the slack covers a GLX driver that is not the EGL one.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import select
import shutil
import subprocess
import sys
import time
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from obscurances import render_scene
from obscurances.animation import Animation
from obscurances.api import frame_camera
from obscurances.camera import Camera
from obscurances.cli import settings_from_args
from obscurances.cli import view as view_command
from obscurances.color import to_srgb8
from obscurances.errors import ObscuranceError, SettingsError
from obscurances.loaders import load_scene
from obscurances.output import factor8, images
from obscurances.settings import SSOSettings
from obscurances.settings_io import load_settings, save_settings
from obscurances.viewer import ViewCamera, camera_from_matrices, load_replay

from .conftest import write_diff

W, H = 160, 120
SIZE = f"{W}x{H}"
MEAN_TOL, PIXEL_TOL, PIXEL_FRACTION = 2.0, 8, 0.99
CAMERA_LINE = re.compile(r"^camera: --eye (\S+) --target (\S+) --up (\S+) --fov (\S+)$", re.M)


# ----------------------------------------------------------------------------------------------
# Helpers
# ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def display():
    """A private Xvfb server for this module: yields its DISPLAY string."""
    xvfb = shutil.which("Xvfb")
    if xvfb is None:
        reason = "no X server for the viewer tests: Xvfb is not installed (apt-get install xvfb)"
        print(reason)
        pytest.skip(reason)
    r, w = os.pipe()
    proc = subprocess.Popen(
        [
            xvfb,
            "-displayfd",
            str(w),
            "-screen",
            "0",
            "1280x1024x24",
            "-nolisten",
            "tcp",
            "-noreset",
        ],
        pass_fds=(w,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(w)
    # Xvfb writes "N\n" once it listens, possibly in two writes: read up to the newline, and keep
    # our end open while it runs (a closed pipe makes its second write fail, and it exits).
    text, deadline = "", time.monotonic() + 30.0
    while not text.endswith("\n") and time.monotonic() < deadline and proc.poll() is None:
        ready, _, _ = select.select([r], [], [], 0.5)
        if ready:
            chunk = os.read(r, 32).decode()
            if not chunk:
                break
            text += chunk
    number = text.strip()
    if not number.isdigit() or proc.poll() is not None:
        proc.kill()
        proc.wait()
        os.close(r)
        reason = "no X server for the viewer tests: Xvfb did not start within 30 s"
        print(reason)
        pytest.skip(reason)
    yield f":{number}"
    proc.terminate()
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
    os.close(r)


def _env(display: str | None, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("WAYLAND_DISPLAY", "DISPLAY")}
    env.pop("OBSCURANCES_SHADER_DIR", None)
    if display is not None:
        env["DISPLAY"] = display
    env.update(extra)
    return env


def _command(*args: str) -> list[str]:
    # --no-temporal: these tests compare the window with single offscreen frames and paused
    # frames with each other, which accumulation (on by default in the viewer) would make
    # converge instead of repeat; test_the_viewer_accumulates_by_default covers the default.
    return [sys.executable, "-m", "obscurances.viewer", *args, "--no-temporal"]


def view(display: str | None, cwd: Path, *args: str, check: bool = True, **env: str):
    """Run the viewer; with ``check``, fail with its stderr unless it exits 0."""
    proc = subprocess.run(
        _command(*args),
        cwd=cwd,
        env=_env(display, **env),
        capture_output=True,
        text=True,
        timeout=180,
    )
    if check:
        assert proc.returncode == 0, f"viewer exited {proc.returncode}:\n{proc.stderr}"
    return proc


def replay(tmp_path: Path, events: list[dict]) -> str:
    path = tmp_path / "replay.json"
    path.write_text(json.dumps(events))
    return str(path)


def png(path: Path) -> np.ndarray:
    return np.asarray(Image.open(path).convert("RGB"))


def camera_of(stdout: str) -> dict[str, np.ndarray]:
    """The camera the viewer printed on exit."""
    m = CAMERA_LINE.search(stdout)
    assert m, f"no camera line in {stdout!r}"
    eye, target, up = (np.array([float(x) for x in g.split(",")]) for g in m.groups()[:3])
    return {"eye": eye, "target": target, "up": up, "fov": float(m.group(4))}


def assert_matches(name: str, actual: np.ndarray, expected: np.ndarray) -> None:
    """Window image vs offscreen image, within the module's stated tolerance."""
    assert actual.shape == expected.shape, f"{name}: shape {actual.shape} != {expected.shape}"
    diff = np.abs(actual.astype(np.int16) - expected.astype(np.int16))
    mean = float(diff.mean())
    within = float((diff.max(axis=2) <= PIXEL_TOL).mean())
    if mean >= MEAN_TOL or within < PIXEL_FRACTION:
        path = write_diff(name, actual, expected)
        pytest.fail(
            f"{name}: mean |diff| {mean:.3f}/255 (allowed < {MEAN_TOL}), {within:.2%} of pixels "
            f"within {PIXEL_TOL}/255 (required {PIXEL_FRACTION:.0%}); diff: {path}"
        )


def mean_diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())


def offscreen(renderer, scene, camera: Camera, size=(W, H), settings=None):
    return render_scene(scene, size=size, camera=camera, settings=settings, renderer=renderer)


# ----------------------------------------------------------------------------------------------
# The window
# ----------------------------------------------------------------------------------------------
def test_headless_screenshot_matches_offscreen_render(display, tmp_path, renderer):
    """--frames N --screenshot --hide-ui: the window shows exactly the render's final.png."""
    proc = view(
        display,
        tmp_path,
        "default",
        "--size",
        SIZE,
        "--frames",
        "3",
        "--hide-ui",
        "--screenshot",
        "shot.png",
    )
    shot = png(tmp_path / "shot.png")
    scene = load_scene("default")
    camera = frame_camera(scene, (W, H))
    expected = images(offscreen(renderer, scene, camera))["final"]
    assert_matches("viewer_headless", shot, expected)
    printed = camera_of(proc.stdout)
    np.testing.assert_allclose(printed["eye"], camera.eye, rtol=1e-5)
    np.testing.assert_allclose(printed["target"], camera.target, atol=1e-5)


def test_viewer_from_python_with_plain_arguments(display, tmp_path, renderer):
    """``Viewer(scene, camera, settings, ...)`` needs no command line: a script opens it with a
    camera and settings of its own, and the window shows what render_scene draws with them."""
    camera = Camera((2.5, 2.0, 6.0), (0.0, 0.8, 0.0), fov=50.0)
    settings = SSOSettings(bleeding=0.3).replace_band("high", enabled=False)
    script = (
        "from obscurances.camera import Camera\n"
        "from obscurances.loaders import load_scene\n"
        "from obscurances.settings import SSOSettings\n"
        "from obscurances.viewer import Viewer\n"
        f"v = Viewer(load_scene('cornell'), Camera({camera.eye}, {camera.target}, fov=50.0),\n"
        "           SSOSettings(bleeding=0.3).replace_band('high', enabled=False),\n"
        f"           size=({W}, {H}), frames=2, screenshot='py.png', hide_ui=True)\n"
        "try:\n    v.run()\nfinally:\n    v.close()\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", script],
        cwd=tmp_path,
        env=_env(display),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stderr
    expected = images(offscreen(renderer, load_scene("cornell"), camera, settings=settings))
    assert_matches("viewer_python", png(tmp_path / "py.png"), expected["final"])


@pytest.mark.parametrize("mode", ["albedo", "normal"])
def test_gbuffer_views_show_the_decoded_gbuffer(display, tmp_path, renderer, mode):
    """--view albedo / normal decode the G-buffer's codes (albedo.glsl, normal.glsl) as the
    maps do: sRGB-encoded albedo, 0.5 + n / 2, black background."""
    view(
        display,
        tmp_path,
        "cornell",
        "--size",
        SIZE,
        "--frames",
        "2",
        "--hide-ui",
        "--view",
        mode,
        "--screenshot",
        "g.png",
    )
    scene = load_scene("cornell")
    maps = offscreen(renderer, scene, frame_camera(scene, (W, H)))
    rgb = to_srgb8(maps.albedo) if mode == "albedo" else factor8(0.5 + 0.5 * maps.normal)
    expected = np.where(maps.mask[..., None], rgb, 0).astype(np.uint8)
    assert_matches(f"viewer_{mode}", png(tmp_path / "g.png"), expected)


def _expected_view(mode: str, maps, camera: Camera, diagonal: float, grid=None) -> np.ndarray:
    """What --view MODE must show: the map ``render`` writes for it (its PNG's encoding)."""
    im = images(maps)
    cover = maps.mask[..., None]
    if mode in im:  # final, obscurance, low, mid, high, bleeding
        return im[mode] if im[mode].ndim == 3 else np.repeat(im[mode][..., None], 3, axis=2)
    if mode == "position":
        rgb = factor8(0.5 + maps.position / diagonal)
    elif mode == "normal":
        rgb = factor8(0.5 + 0.5 * maps.normal)
    elif mode == "albedo":
        rgb = to_srgb8(maps.albedo)
    elif mode == "grid":  # the camera's rays through the offscreen frame's grid, as its twin
        from obscurances.twins.voxel_obscurance import voxel_view

        inverse = np.linalg.inv(maps.projection.astype(np.float64))
        rgb, hit = voxel_view(inverse, maps.mask.shape[::-1], *grid)
        return np.where(hit[..., None], to_srgb8(rgb), 0).astype(np.uint8)
    else:  # depth: near white, far black, between the camera's clip planes
        t = np.clip((-maps.position[..., 2] - camera.near) / (camera.far - camera.near), 0, 1)
        rgb = factor8(np.repeat((1 - t)[..., None], 3, axis=2))
    return np.where(cover, rgb, 0).astype(np.uint8)


VIEW_MODES = ("final", "obscurance", "bleeding", "low", "mid", "high", "position", "normal",
              "albedo", "depth", "grid")  # fmt: skip


def test_every_view_mode_shows_the_map_render_writes(display, tmp_path, renderer):
    """One window, each view mode in turn: the low and mid bands fill the window at full size
    (they showed their 1/4- and 1/2-size texture in a corner), like render's low.png, mid.png."""
    events = []
    for k, mode in enumerate(VIEW_MODES):
        events += [{"frame": 2 + k, "view": mode}, {"frame": 2 + k, "screenshot": f"{mode}.png"}]
    view(display, tmp_path, "cornell", "--size", SIZE, "--frames", str(2 + len(VIEW_MODES)),
         "--hide-ui", "--replay", replay(tmp_path, events))  # fmt: skip
    scene = load_scene("cornell")
    camera = frame_camera(scene, (W, H)).with_clip_planes(scene.bounds)
    maps = offscreen(renderer, scene, camera)
    grid = (renderer.voxelizer.read(), renderer.voxel_constants)  # the frame's voxel grid
    for mode in VIEW_MODES:
        shot = png(tmp_path / f"{mode}.png")
        assert_matches(
            f"viewer_mode_{mode}", shot, _expected_view(mode, maps, camera, scene.diagonal, grid)
        )
    low = png(tmp_path / "low.png")[:, :, 0]
    assert (low[: H // 2, W // 2 :] < 250).mean() > 0.05  # the top-right quarter is drawn too


def test_panel_is_drawn_over_the_image(display, tmp_path, renderer):
    """Without --hide-ui the panel (left) and the overlay (top right) cover part of the image."""
    w, h = 480, 360
    view(
        display,
        tmp_path,
        "default",
        "--size",
        f"{w}x{h}",
        "--frames",
        "3",
        "--screenshot",
        "ui.png",
    )
    shot = png(tmp_path / "ui.png").astype(int)
    scene = load_scene("default")
    plain = images(offscreen(renderer, scene, frame_camera(scene, (w, h)), size=(w, h)))["final"]
    diff = shot - plain.astype(int)
    changed = np.abs(diff).max(axis=2) > 8
    assert changed[:, :300].mean() > 0.5, "no panel on the left"
    text = diff.max(axis=2) > 60  # light text on the overlay's dark background
    assert text[:60, -150:].mean() > 0.02, "no fps overlay at the top right"
    assert changed[h // 2 :, 400:430].mean() < 0.05, "the image itself changed"


def test_panel_leaves_most_of_an_800x600_window_to_the_image(display, tmp_path, renderer):
    """At 800x600 the panel took 380 px, nearly half the window; now 30 % of the width, and
    its drop hint wraps inside it (panel.panel_width)."""
    from obscurances.viewer.panel import panel_width

    assert panel_width(800) == 250 and panel_width(1920) == 380 and panel_width(200) == 184
    w, h = 800, 600
    view(display, tmp_path, "default", "--size", f"{w}x{h}", "--frames", "2",
         "--screenshot", "ui.png")  # fmt: skip
    shot = png(tmp_path / "ui.png").astype(int)
    scene = load_scene("default")
    plain = images(offscreen(renderer, scene, frame_camera(scene, (w, h)), size=(w, h)))["final"]
    changed = np.abs(shot - plain.astype(int)).max(axis=2) > 8
    rows = slice(h // 3, h - 40)  # below the fps overlay, above the panel's last rows
    covered = changed[rows].mean(axis=0) > 0.5
    assert covered[20:250].mean() > 0.7, "no panel on the left"  # (it starts at x = 8)
    assert not covered[280:].any(), f"the panel reaches x = {np.nonzero(covered)[0].max()}"


def test_replay_orbit_f12_and_band_switches(display, tmp_path, renderer):
    """Scripted input: an orbit changes the image (and F12's maps hold that camera); turning
    the low band off can only open obscurance; the AO transfer can only close it; pan and
    zoom move the printed camera as documented."""
    events = [
        {"frame": 2, "screenshot": "s0.png"},
        {"frame": 3, "drag": {"button": "left", "from": [80, 60], "to": [110, 45]}},
        {"frame": 3, "key": "F12"},
        {"frame": 3, "screenshot": "s1.png"},
        {"frame": 4, "view": "obscurance"},
        {"frame": 4, "screenshot": "o_all.png"},
        {"frame": 5, "set": {"low.enabled": False}},
        {"frame": 5, "screenshot": "o_nolow.png"},
        {"frame": 6, "set": {"low.enabled": True, "transfer": "ao"}},
        {"frame": 6, "screenshot": "o_ao.png"},
        {
            "frame": 7,
            "drag": {"button": "left", "from": [80, 60], "to": [90, 70], "mods": ["shift"]},
        },
        {"frame": 7, "scroll": 3},
    ]
    proc = view(
        display,
        tmp_path,
        "default",
        "--size",
        SIZE,
        "--frames",
        "7",
        "--hide-ui",
        "--replay",
        replay(tmp_path, events),
    )
    s0, s1 = png(tmp_path / "s0.png"), png(tmp_path / "s1.png")
    assert mean_diff(s0, s1) > 5.0, "orbiting did not change the image"

    scene = load_scene("default")
    start = frame_camera(scene, (W, H))
    folders = sorted(tmp_path.glob("view-*"))
    assert len(folders) == 1, f"F12 wrote {folders}"
    out = folders[0]
    assert {"window.png", "final.png", "maps.npz", "obscurance.png"} <= {
        p.name for p in out.iterdir()
    }
    np.testing.assert_array_equal(png(out / "window.png"), s1)
    with np.load(out / "maps.npz") as maps:
        view_m, proj = maps["view"], maps["projection"]
        final = maps["final"]
    distance = float(np.linalg.norm(np.subtract(start.eye, start.target)))
    orbited = camera_from_matrices(view_m, proj, distance)
    np.testing.assert_allclose(orbited.target, start.target, atol=1e-4)  # orbit keeps the target
    assert np.linalg.norm(np.subtract(orbited.eye, start.eye)) > 0.1 * distance
    assert_matches("viewer_f12_final", images_from_final(final), s1)
    assert_matches("viewer_orbit", s1, images(offscreen(renderer, scene, orbited))["final"])

    o_all, o_nolow, o_ao = (
        png(tmp_path / f"{n}.png")[:, :, 0].astype(int) for n in ("o_all", "o_nolow", "o_ao")
    )
    assert (o_nolow >= o_all - 1).mean() > 0.999, "disabling a band darkened obscurance"
    assert o_nolow.mean() > o_all.mean() + 2.0
    assert (o_ao <= o_all + 1).mean() > 0.999, "the AO transfer opened obscurance"
    assert o_ao.mean() < o_all.mean() - 2.0

    end = camera_of(proc.stdout)
    np.testing.assert_allclose(
        np.linalg.norm(end["eye"] - end["target"]),
        distance * ViewCamera.ZOOM_PER_STEP**3,
        rtol=1e-4,
    )
    assert np.linalg.norm(end["target"] - np.asarray(start.target)) > 1e-3, "pan did not move"


def images_from_final(final: np.ndarray) -> np.ndarray:
    from obscurances.color import to_srgb8

    return to_srgb8(final)


def test_drop_bad_and_good_models_and_resize(display, tmp_path, renderer):
    """A model that fails to load keeps the previous scene; a good one replaces it, framed;
    resizing the window renders at the new size."""
    (tmp_path / "bad.obj").write_text("this is not a model\n")
    box = load_scene("bigbox")
    lines = [f"v {x} {y} {z}" for part in box.parts for x, y, z in part.positions]
    offset, faces = 0, []
    for part in box.parts:
        faces += [f"f {a + 1 + offset} {b + 1 + offset} {c + 1 + offset}" for a, b, c in part.faces]
        offset += len(part.positions)
    (tmp_path / "box.obj").write_text("\n".join(lines + faces) + "\n")
    events = [
        {"frame": 1, "screenshot": "d0.png"},
        {"frame": 2, "drop": ["bad.obj"]},
        {"frame": 2, "screenshot": "d1.png"},
        {"frame": 3, "drop": "missing.ply"},
        {"frame": 3, "screenshot": "d2.png"},
        {"frame": 4, "drop": "box.obj"},
        {"frame": 4, "screenshot": "d3.png"},
        {"frame": 5, "resize": [200, 150]},
        {"frame": 5, "screenshot": "d4.png"},
    ]
    proc = view(
        display,
        tmp_path,
        "cornell",
        "--size",
        SIZE,
        "--frames",
        "5",
        "--hide-ui",
        "--replay",
        replay(tmp_path, events),
    )
    d0 = png(tmp_path / "d0.png")
    np.testing.assert_array_equal(png(tmp_path / "d1.png"), d0)
    np.testing.assert_array_equal(png(tmp_path / "d2.png"), d0)
    assert "could not load 'bad.obj'" in proc.stderr
    assert "could not load 'missing.ply'" in proc.stderr
    assert mean_diff(png(tmp_path / "d3.png"), d0) > 5.0, "the dropped model did not load"

    scene = load_scene(str(tmp_path / "box.obj"))
    camera = frame_camera(scene, (W, H))  # framed on drop, at the window's aspect
    d3 = png(tmp_path / "d3.png")
    assert_matches("viewer_dropped", d3, images(offscreen(renderer, scene, camera))["final"])
    d4 = png(tmp_path / "d4.png")
    assert d4.shape == (150, 200, 3), f"after resize the window image is {d4.shape}"
    expected = images(offscreen(renderer, scene, camera, size=(200, 150)))["final"]
    assert_matches("viewer_resized", d4, expected)


def test_settings_file_matches_render_with_the_same_settings(display, tmp_path, renderer):
    """--settings FILE (plus a flag over it) in the viewer == load_settings + render_scene."""
    settings = (
        SSOSettings(transfer="linear", combine="min", bleeding=0.5, ambient=1.1, seed=3)
        .replace_band("low", angle=40.0, samples=16)
        .replace_band("high", enabled=False)
    )
    path = save_settings(settings, tmp_path / "tuned.toml")
    eye, target = "0.4,1.3,3.4", "0,0.9,0"
    view(
        display,
        tmp_path,
        "cornell",
        "--size",
        SIZE,
        "--frames",
        "2",
        "--hide-ui",
        "--settings",
        str(path),
        "--mid-samples",
        "20",
        "--eye",
        eye,
        "--target",
        target,
        "--screenshot",
        "tuned.png",
    )
    loaded = load_settings(path).replace_band("mid", samples=20)
    camera = Camera((0.4, 1.3, 3.4), (0.0, 0.9, 0.0))
    expected = images(offscreen(renderer, "cornell", camera, settings=loaded))["final"]
    shot = png(tmp_path / "tuned.png")
    assert_matches("viewer_settings_file", shot, expected)
    default = images(offscreen(renderer, "cornell", camera))["final"]
    assert mean_diff(shot, default) > 2.0, "the settings file made no difference"


def test_f5_reloads_shaders_from_the_override_folder(display, tmp_path):
    """F5 recompiles from OBSCURANCES_SHADER_DIR; a broken shader keeps the previous ones."""
    shaders = tmp_path / "shaders"
    shaders.mkdir()
    for f in resources.files("obscurances").joinpath("shaders").iterdir():
        if f.name.endswith((".vert", ".frag", ".glsl", ".geom")):
            (shaders / f.name).write_text(f.read_text(encoding="utf-8"))
    events = [
        {"frame": 2, "screenshot": "before.png"},
        {"frame": 3, "wait_for": {"path": "edited", "timeout": 60}},
        {"frame": 3, "key": "F5"},
        {"frame": 3, "screenshot": "after.png"},
        {"frame": 4, "wait_for": {"path": "broken", "timeout": 60}},
        {"frame": 4, "key": "F5"},
        {"frame": 4, "screenshot": "kept.png"},
    ]
    proc = subprocess.Popen(
        _command(
            "default",
            "--size",
            SIZE,
            "--frames",
            "4",
            "--hide-ui",
            "--replay",
            replay(tmp_path, events),
        ),
        cwd=tmp_path,
        env=_env(display, OBSCURANCES_SHADER_DIR=str(shaders)),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        while not (tmp_path / "before.png").exists():
            assert proc.poll() is None, f"viewer exited early: {proc.communicate()[1]}"
            assert time.monotonic() < deadline, "no first screenshot"
            time.sleep(0.05)
        composite = shaders / "composite.glsl"
        text = composite.read_text()
        marker = "return albedo * light;"
        assert marker in text
        composite.write_text(text.replace(marker, "return vec3(1.0, 0.0, 1.0);"))
        (tmp_path / "edited").touch()
        while not (tmp_path / "after.png").exists():
            assert proc.poll() is None, f"viewer exited early: {proc.communicate()[1]}"
            assert time.monotonic() < deadline, "no second screenshot"
            time.sleep(0.05)
        composite.write_text(composite.read_text() + "\nthis is not GLSL(\n")
        (tmp_path / "broken").touch()
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, stderr
    before, after, kept = (png(tmp_path / f"{n}.png") for n in ("before", "after", "kept"))
    surface = np.abs(before.astype(int) - after.astype(int)).max(axis=2) > 0
    assert surface.mean() > 0.3, "F5 did not pick up the edited composite.glsl"
    np.testing.assert_array_equal(
        after[surface], np.broadcast_to([255, 0, 255], after[surface].shape)
    )
    np.testing.assert_array_equal(kept, after)
    assert "shaders reloaded from" in stderr
    assert "shader reload failed, kept the previous shaders" in stderr


def test_reference_views_use_the_reference_camera(display, tmp_path, renderer):
    """--reference: the viewer starts at the reference's camera; the compare views show SSO,
    the reference and their signed difference."""
    scene = load_scene("default")
    camera = Camera((-2.0, 2.5, 6.0), (0.2, 1.0, -0.5)).with_clip_planes(scene.bounds)
    maps = offscreen(renderer, scene, camera)
    arrays = maps.arrays()
    arrays["obscurance"] = np.clip(arrays["obscurance"] - 0.1, 0.0, 1.0)  # SSO 0.1 brighter
    np.savez(tmp_path / "reference.npz", **arrays)
    events = [
        {"frame": 1, "view": "sso"},
        {"frame": 1, "screenshot": "sso.png"},
        {"frame": 2, "view": "reference"},
        {"frame": 2, "screenshot": "ref.png"},
        {"frame": 3, "view": "error"},
        {"frame": 3, "screenshot": "err.png"},
    ]
    view(
        display,
        tmp_path,
        "default",
        "--size",
        SIZE,
        "--frames",
        "3",
        "--hide-ui",
        "--reference",
        "reference.npz",
        "--replay",
        replay(tmp_path, events),
    )
    sso = png(tmp_path / "sso.png")
    assert_matches("viewer_reference_sso", sso, images(maps)["obscurance"])  # its background too
    ref = png(tmp_path / "ref.png")
    assert np.abs(ref[:, :, 0].astype(int) - factor8(arrays["obscurance"])).max() <= 1
    err = png(tmp_path / "err.png").astype(int)
    shifted = maps.mask & (maps.obscurance >= 0.1)
    # error +0.1 at gain 4: red (255, 153, 153); white would mean the camera was not matched
    assert (err[shifted, 0] == 255).mean() > 0.99
    assert np.abs(np.median(err[shifted, 1]) - 153) <= 2
    assert (err[~maps.mask] == 0).all()


def test_animate_moves_the_sphere_and_p_pauses(display, tmp_path, renderer):
    """--animate: frame k shows the scene at t = k/30 s (Animation.scene_at); P freezes it."""
    events = [
        {"frame": 2, "screenshot": "a2.png"},
        {"frame": 45, "screenshot": "a45.png"},
        {"frame": 46, "key": "P"},
        {"frame": 47, "screenshot": "a47.png"},
        {"frame": 50, "screenshot": "a50.png"},
    ]
    view(
        display,
        tmp_path,
        "default",
        "--animate",
        "--size",
        SIZE,
        "--frames",
        "50",
        "--hide-ui",
        "--replay",
        replay(tmp_path, events),
    )
    a2, a45 = png(tmp_path / "a2.png"), png(tmp_path / "a45.png")
    # The sphere moved: a share of the image changed clearly (a mean difference over the whole
    # image sat within 10 % of its threshold and moved with unrelated settings).
    changed = (np.abs(a2.astype(int) - a45.astype(int)).max(axis=2) > 24).mean()
    assert changed > 0.01, f"the sphere did not move ({changed:.2%} of the pixels changed)"
    np.testing.assert_array_equal(png(tmp_path / "a47.png"), png(tmp_path / "a50.png"))
    base = load_scene("default")
    for k, shot in ((2, a2), (45, a45)):
        moved = Animation(base).scene_at(k / 30)
        expected = images(offscreen(renderer, moved, frame_camera(base, (W, H))))["final"]
        assert_matches(f"viewer_animated_{k}", shot, expected)


def test_fly_with_right_button_and_w(display, tmp_path):
    """Right button held + W moves eye and target forward by 0.4 diagonal per second."""
    events = [
        {"frame": 2, "mouse": {"button": "right", "action": "press", "pos": [80, 60]}},
        {"frame": 2, "key": {"key": "W", "action": "press"}},
        {"frame": 7, "key": {"key": "W", "action": "release"}},
        {"frame": 7, "mouse": {"button": "right", "action": "release", "pos": [80, 60]}},
    ]
    proc = view(
        display,
        tmp_path,
        "default",
        "--size",
        SIZE,
        "--frames",
        "8",
        "--hide-ui",
        "--replay",
        replay(tmp_path, events),
    )
    scene = load_scene("default")
    start = frame_camera(scene, (W, H))
    end = camera_of(proc.stdout)
    forward = np.subtract(start.target, start.eye)
    forward /= np.linalg.norm(forward)
    step = 5 * 0.4 * scene.diagonal / 30.0  # frames 2..6 at the fixed 1/30 s step
    np.testing.assert_allclose(end["eye"], np.add(start.eye, forward * step), atol=1e-4)
    np.testing.assert_allclose(end["target"], np.add(start.target, forward * step), atol=1e-4)


# ----------------------------------------------------------------------------------------------
# User errors (no X server needed)
# ----------------------------------------------------------------------------------------------
def test_no_display_is_one_clear_error(tmp_path):
    proc = view(None, tmp_path, "default", "--frames", "1", check=False)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith(
        "obscurances: error: no display: set DISPLAY or run under xvfb-run"
    )
    assert len(proc.stderr.strip().splitlines()) == 1


def test_unreachable_display_is_one_clear_error(tmp_path):
    proc = view(":987", tmp_path, "default", "--frames", "1", check=False)
    assert proc.returncode == 2, proc.stderr
    assert "no display: set DISPLAY or run under xvfb-run" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("not json", "is not readable JSON"),
        ('{"frame": 1}', "is not a JSON list"),
        ('[{"frame": 0, "key": "F"}]', "event 0 has no whole 'frame' >= 1"),
        ('[{"frame": 1, "key": "F", "scroll": 1}]', "exactly one action"),
        ('[{"frame": 1, "jump": 1}]', "exactly one action"),
    ],
)
def test_bad_replay_files(tmp_path, content, message):
    path = tmp_path / "r.json"
    path.write_text(content)
    with pytest.raises(ObscuranceError, match=re.escape(message)) as info:
        load_replay(path)
    assert str(path) in str(info.value)


def test_replay_errors_during_the_run_name_the_event(display, tmp_path):
    events = [{"frame": 1, "set": {"low.angle": 120.0}}]
    proc = view(
        display,
        tmp_path,
        "default",
        "--size",
        SIZE,
        "--frames",
        "2",
        "--hide-ui",
        "--replay",
        replay(tmp_path, events),
        check=False,
    )
    assert proc.returncode == 2
    assert "event 0 (set)" in proc.stderr and "low-angle = 120" in proc.stderr


def _parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    view_command.add_parser(sub)
    return parser.parse_args(["view", *argv])


def test_run_view_rejects_bad_arguments_before_opening_a_window(tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)  # were a check skipped, the window would fail
    with pytest.raises(SettingsError, match="--frames 0 must be at least 1"):
        view_command.run(_parse("default", "--frames", "0"))
    with pytest.raises(ObscuranceError, match=r"is not a \.png path"):
        view_command.run(_parse("default", "--screenshot", str(tmp_path / "x.jpg")))
    with pytest.raises(SettingsError, match="view mode 'error' compares with a reference"):
        view_command.run(_parse("default", "--view", "error"))
    with pytest.raises(ObscuranceError, match="not a built-in scene name"):
        view_command.run(_parse("no-such-scene"))
    with pytest.raises(SettingsError, match="--fov = 0 is outside"):
        view_command.run(_parse("default", "--fov", "0"))
    with pytest.raises(ObscuranceError, match="has no 'obscurance'"):
        np.savez(tmp_path / "empty.npz", final=np.zeros((2, 2, 3)))
        view_command.run(_parse("default", "--reference", str(tmp_path / "empty.npz")))


def test_settings_flags_apply_over_the_settings_file(tmp_path):
    path = save_settings(
        SSOSettings(bleeding=0.25).replace_band("low", angle=30.0), tmp_path / "s.toml"
    )
    args = _parse("default", "--settings", str(path), "--low-samples", "20", "--no-high")
    expected = (
        load_settings(path).replace_band("low", samples=20).replace_band("high", enabled=False)
    )
    assert view_command.view_settings(args) == expected
    plain = _parse("default", "--low-samples", "20")
    assert view_command.view_settings(plain) == settings_from_args(plain, sequence=True)
    parser = argparse.ArgumentParser()
    view_command.configure_parser(parser)
    assert parser.parse_args([]).scene == "default"


# ----------------------------------------------------------------------------------------------
# Camera control (pure NumPy)
# ----------------------------------------------------------------------------------------------
def _cam() -> ViewCamera:
    return ViewCamera(Camera((0.0, 1.0, 5.0), (0.0, 1.0, 0.0)))


def test_orbit_keeps_distance_and_target_and_never_reaches_the_pole():
    cam = _cam()
    cam.orbit(50.0, 0.0)
    assert np.isclose(cam.distance, 5.0) and np.allclose(cam.target, (0, 1, 0))
    assert cam.eye[0] < 0  # drag right: the camera goes left, the scene turns right
    cam.orbit(0.0, -40.0)  # drag up: look from below
    assert cam.eye[1] < 1.0
    cam.orbit(0.0, 1e5)  # far past the pole: refused, the camera stays valid
    cam.camera()
    assert abs(np.dot(-cam.forward, cam.up)) < np.cos(np.radians(ViewCamera.MIN_POLE_DEG))


def test_pan_zoom_look_fly_and_frame():
    cam = _cam()
    cam.pan(10.0, 0.0, 100.0)
    assert cam.target[0] < 0 and np.isclose(cam.distance, 5.0)
    np.testing.assert_allclose(cam.forward, (0, 0, -1), atol=1e-12)
    cam = _cam()
    cam.zoom(2)
    assert np.isclose(cam.distance, 5.0 * 0.85**2)
    cam.zoom(-2)
    assert np.isclose(cam.distance, 5.0)
    eye = cam.eye.copy()
    cam.look(30.0, 0.0)
    np.testing.assert_allclose(cam.eye, eye)
    assert cam.forward[0] > 0  # mouse right: turn right
    cam = _cam()
    cam.fly(1.0, 0.0, 0.0, 2.0)
    np.testing.assert_allclose(cam.eye, (0, 1, 3))
    scene = load_scene("cornell")
    cam.frame(scene.bounds, 4 / 3)
    np.testing.assert_allclose(cam.target, scene.bounds.mean(axis=0))
    np.testing.assert_allclose(cam.forward, (0, 0, -1), atol=1e-12)


def test_camera_from_matrices_round_trip():
    cam = Camera((1.0, 2.0, 3.0), (0.5, 0.0, -1.0), fov=37.0)
    back = camera_from_matrices(cam.view(), cam.projection(1.5), 2.0)
    np.testing.assert_allclose(back.view(), cam.view(), atol=1e-9)
    assert np.isclose(back.fov, 37.0)
    assert back.up == (0.0, 1.0, 0.0)


def test_animation_moves_only_the_sphere():
    base = load_scene("default")
    anim = Animation(base)
    s0, s1 = anim.scene_at(0.0), anim.scene_at(1.5)
    assert s0 is not s1
    moved = [
        i
        for i, (a, b) in enumerate(zip(s0.parts, s1.parts, strict=True))
        if not np.array_equal(a.positions, b.positions)
    ]
    assert [s0.parts[i].name for i in moved] == ["sphere"]
    np.testing.assert_allclose(s1.bounds, base.bounds)
    other = Animation(load_scene("cornell"))
    assert other.scene_at(0.0).parts[-1].name == "animated sphere"
    assert len(other.scene_at(0.0).parts) == len(load_scene("cornell").parts) + 1


def test_the_viewer_accumulates_by_default(tmp_path):
    """A live view is a sequence of frames: temporal accumulation is on unless --no-temporal or
    a settings file says otherwise (docs/quality.md, issue 6)."""
    assert view_command.view_settings(_parse("default")).temporal is True
    assert view_command.view_settings(_parse("default", "--no-temporal")).temporal is False
    path = save_settings(SSOSettings(), tmp_path / "s.toml")  # temporal = false in the file
    assert view_command.view_settings(_parse("default", "--settings", str(path))).temporal is False
