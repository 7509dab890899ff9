"""Animated scenes (obscurances.animation) and ``animate`` (obscurances.video).

* Scenes really move: two times give different positions for the moving parts only (as new
  arrays), the bounds of every frame are the whole animation's, and the SSO changes where the
  object moved.
* Camera paths: an orbit keeps distance and height, a dolly approaches the target.
* Writers: an MP4 read back with imageio has the frame count and size asked for (odd sizes
  padded to even for H.264 4:2:0), a GIF and a PNG sequence too; a rerun replaces a sequence
  whole. Bad input exits 2 with one line and leaves nothing; a failure mid-way leaves an earlier
  file as it was.

Frames are tiny (64 x 48 and 96 x 72) and few: llvmpipe renders each in a few milliseconds.
"""

from __future__ import annotations

import io
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from obscurances import SSOSettings
from obscurances.animation import (
    Animation,
    Dolly,
    FixedBoundsScene,
    Orbit,
    Roll,
    Slide,
    Still,
    own_motions,
)
from obscurances.camera import Camera
from obscurances.cli import main as cli_main
from obscurances.errors import EXIT_USER_ERROR, ObscuranceError
from obscurances.loaders import load_scene
from obscurances.progress import progress_bar
from obscurances.video import parse_target, write_animation

SIZE = (64, 48)


def _part(scene, name):
    return next(p for p in scene.parts if p.name == name)


def run_animate(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "obscurances", "animate", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=120,
    )


# ------------------------------------------------------------------------------ scenes over time
def test_default_scene_rolls_its_sphere_and_nothing_else():
    base = load_scene("default")
    anim = Animation(base)
    s0, s1 = anim.scene_at(0.0), anim.scene_at(1.5)
    moved = [a.name for a, b in zip(s0.parts, s1.parts, strict=True) if a is not b]
    assert moved == ["sphere"]
    for a, b in zip(s0.parts, s1.parts, strict=True):
        if a.name != "sphere":
            assert a.positions is b.positions  # untouched parts keep their arrays
    sphere0, sphere1 = _part(s0, "sphere"), _part(s1, "sphere")
    assert sphere1.positions is not sphere0.positions  # new arrays, never written into
    np.testing.assert_allclose(sphere0.positions, _part(base, "sphere").positions, atol=1e-6)
    # Rolling without slipping along +z: at t = 1.5 s (a quarter of 6 s) it has gone 1.4.
    roll = own_motions(base)[0]
    assert isinstance(roll, Roll)
    c0, c1 = sphere0.positions.mean(0), sphere1.positions.mean(0)
    np.testing.assert_allclose(c1 - c0, [0.0, 0.0, 1.4], atol=1e-4)
    r0 = np.linalg.norm(sphere0.positions - c0, axis=1)
    np.testing.assert_allclose(np.linalg.norm(sphere1.positions - c1, axis=1), r0, atol=1e-5)
    # The vertex at the top turned forward by 1.4 / 0.9 rad about +x.
    top = np.argmax(sphere0.positions[:, 1])
    v = sphere1.positions[top] - c1
    assert math.isclose(math.atan2(v[2], v[1]), 1.4 / 0.9, abs_tol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(sphere1.normals, axis=1), 1.0, atol=1e-5)
    # Every frame has the whole animation's bounds (here the room's), so reaches do not change.
    assert isinstance(s1, FixedBoundsScene)
    np.testing.assert_allclose(s1.bounds, base.bounds)
    np.testing.assert_allclose(s1.mean_albedo, base.mean_albedo, rtol=1e-6)


def test_slide_moves_the_box_off_the_wall_and_back():
    base = load_scene("slide")
    anim = Animation(base)
    assert anim.period == 4.0 and isinstance(anim.camera_path, Still)
    (slide,) = anim.motions
    assert isinstance(slide, Slide)
    rest = _part(base, "box").positions
    for t, s in ((0.0, 0.0), (1.0, 0.5), (2.0, 1.0), (4.0, 0.0)):
        box = _part(anim.scene_at(t), "box").positions
        np.testing.assert_allclose(box - rest, np.broadcast_to(slide.offset * s, rest.shape), 1e-5)
    hi = anim.bounds[1]
    assert hi[0] >= rest[:, 0].max() + 2.4 - 1e-6 and hi[2] >= rest[:, 2].max() + 0.9 - 1e-6


def test_static_scenes_get_one_scene_object_and_viewer_scenes_a_sphere():
    cornell = load_scene("cornell")
    assert own_motions(cornell) == ()
    static = Animation(cornell, motions=(), camera_path=Orbit(8.0))
    assert static.scene_at(0.0) is static.scene_at(3.0)  # uploaded once
    viewer = Animation(cornell)  # the viewer's --animate: something always moves
    assert viewer.scene_at(0.0).parts[-1].name == "animated sphere"
    assert viewer.scene_at(1.0).parts[-1].positions is not viewer.scene_at(0.0).parts[-1].positions


def test_camera_paths():
    base = Camera((4.0, 2.0, 0.0), (0.0, 1.0, 0.0), fov=50.0)
    orbit = Orbit(8.0)
    for t in (0.0, 1.0, 2.0, 5.5):
        cam = orbit.camera(base, t)
        offset = np.subtract(cam.eye, cam.target)
        assert math.isclose(np.linalg.norm(offset[[0, 2]]), 4.0, rel_tol=1e-9)
        assert math.isclose(offset[1], 1.0, abs_tol=1e-9) and cam.fov == 50.0
    quarter = orbit.camera(base, 2.0)  # a quarter turn, counter-clockwise seen from above
    np.testing.assert_allclose(quarter.eye, (0.0, 2.0, -4.0), atol=1e-9)
    dolly = Dolly(8.0, 0.5)
    np.testing.assert_allclose(dolly.camera(base, 4.0).eye, (2.0, 1.5, 0.0), atol=1e-9)
    np.testing.assert_allclose(dolly.camera(base, 0.0).eye, base.eye)
    # Through an Animation: clip planes fitted to the fixed bounds, the same at every t.
    anim = Animation(load_scene("cornell"), motions=(), camera_path=orbit)
    cams = [anim.camera_at(t, SIZE) for t in (0.0, 1.0, 3.0)]
    assert len({(round(c.near, 9), round(c.far, 9)) for c in cams}) == 1
    assert len({c.eye for c in cams}) == 3


def test_sso_changes_where_the_object_moved(renderer):
    anim = Animation(load_scene("slide"))
    camera = Camera((0.6, 1.6, 4.2), (0.0, 0.6, 0.5), fov=50.0).with_clip_planes(anim.bounds)
    maps = []
    for t in (0.0, 2.0):
        renderer.set_scene(anim.scene_at(t))
        renderer.render(camera, SSOSettings(), (96, 72))
        maps.append(renderer.read_maps(SSOSettings()))
    a, b = maps
    moved = np.abs(a.position - b.position).max(axis=2) > 1e-4  # where the box was or now is
    assert 0.05 < moved.mean() < 0.5
    change = np.abs(a.obscurance - b.obscurance)
    assert change[moved].mean() > 0.05
    # Wall and floor pixels away from both box positions change less (the low band reaches a
    # quarter of the scene, so they do change: the box is an occluder for them too).
    far = ~moved & a.mask
    assert change[far].mean() < 0.75 * change[moved].mean()


# ------------------------------------------------------------------------------ writers
def _animation():
    """The slide scene seen from close by, so that the box fills a good part of the frame."""
    camera = Camera((0.6, 1.6, 4.2), (0.0, 0.6, 0.5), fov=50.0)
    return Animation(load_scene("slide"), camera=camera)


def test_mp4_has_the_frames_and_size(tmp_path, renderer):
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as imageio

    for size, expected in ((SIZE, SIZE), ((65, 49), (66, 50))):
        out = tmp_path / f"v{size[0]}.mp4"
        path = write_animation(_animation(), out, size=size, frames=6, fps=12, renderer=renderer)
        assert path == out and out.stat().st_size > 0
        reader = imageio.get_reader(out)
        frames = [f for f in reader]
        meta = reader.get_meta_data()
        reader.close()
        assert len(frames) == 6
        assert frames[0].shape == (expected[1], expected[0], 3)
        assert meta["fps"] == 12 and tuple(meta["size"]) == expected
        assert np.abs(frames[0].astype(int) - frames[3]).mean() > 0.5  # the box moved
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v64.mp4", "v65.mp4"]


def test_gif_and_png_sequences(tmp_path, renderer):
    gif = write_animation(_animation(), tmp_path / "a.gif", size=SIZE, frames=5, fps=10,
                          renderer=renderer)  # fmt: skip
    with Image.open(gif) as im:
        assert im.n_frames == 5 and im.size == SIZE
        assert im.info["duration"] == 100 and im.info["loop"] == 0
    folder = tmp_path / "frames"
    write_animation(_animation(), f"{folder}/", size=SIZE, frames=4, renderer=renderer,
                    image="obscurance")  # fmt: skip
    names = sorted(p.name for p in folder.iterdir())
    assert names == [f"frame_{i:04d}.png" for i in range(4)]
    first = np.asarray(Image.open(folder / names[0]))
    surface = (first != (204, 217, 237)).any(axis=-1)  # elsewhere: the maps' background
    assert first.shape == (48, 64, 3) and surface.any() and (~surface).any()
    assert (first[surface, 0] == first[surface, 1]).all()  # a grey map
    (folder / "notes.txt").write_text("mine")
    write_animation(_animation(), folder, size=SIZE, frames=2, renderer=renderer)
    # A rerun replaces the sequence whole (no stale frame 2, 3) and leaves other files alone.
    assert sorted(p.name for p in folder.iterdir()) == [
        "frame_0000.png",
        "frame_0001.png",
        "notes.txt",
    ]
    pattern = tmp_path / "seq" / "f_%02d.png"
    write_animation(_animation(), pattern, size=SIZE, frames=3, renderer=renderer,
                    image="panel")  # fmt: skip
    assert sorted(p.name for p in pattern.parent.iterdir()) == ["f_00.png", "f_01.png", "f_02.png"]
    assert not list(tmp_path.glob(".obscurances-*"))


def test_failure_mid_way_leaves_the_earlier_file(tmp_path, renderer, monkeypatch):
    out = tmp_path / "keep.gif"
    out.write_bytes(b"earlier run")
    calls = {"n": 0}
    import obscurances.video as video

    real = video._frame_image

    def failing(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError(28, "No space left on device")
        return real(*args, **kwargs)

    monkeypatch.setattr(video, "_frame_image", failing)
    with pytest.raises(ObscuranceError, match="No space left"):
        write_animation(_animation(), out, size=SIZE, frames=5, renderer=renderer)
    assert out.read_bytes() == b"earlier run"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.gif"]
    new = tmp_path / "new" / "deeper" / "frames"
    calls["n"] = 0
    with pytest.raises(ObscuranceError):
        write_animation(_animation(), f"{new}/", size=SIZE, frames=5, renderer=renderer)
    assert not (tmp_path / "new").exists()  # the folders it made are gone again


def test_targets():
    assert parse_target("a/b.mp4").kind == "mp4"
    assert parse_target("b.GIF").kind == "gif"
    t = parse_target("out/f_%03d.png")
    assert (t.kind, t.path, t.pattern) == ("png", Path("out"), "f_%03d.png")
    assert parse_target("frames/").pattern == "frame_%04d.png"
    for bad in ("a.avi", "still.png", "two_%d_%d.png"):
        with pytest.raises(ObscuranceError):
            parse_target(bad)


def test_progress_only_on_a_terminal():
    quiet = io.StringIO()
    bar = progress_bar(3, "animate", "frame", stream=quiet)
    for _ in range(3):
        bar.update(1)
    bar.close()
    assert quiet.getvalue() == ""

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty = Terminal()
    bar = progress_bar(3, "animate", "frame", stream=tty)
    bar.update(3)
    bar.close()
    text = tty.getvalue()
    assert "animate" in text and "3/3 [" in text and "frame/s" in text and text.endswith("\n")
    off = Terminal()
    bar = progress_bar(3, "animate", "frame", enabled=False, stream=off)
    bar.update(3)
    bar.close()
    assert off.getvalue() == ""


# ------------------------------------------------------------------------------ command line
def test_animate_command_writes_a_video(tmp_path, capsys):
    pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as imageio

    out = tmp_path / "clip.mp4"
    rc = cli_main(["animate", "cornell", "--size", "64x48", "--frames", "4", "--fps", "8",
                   "--out", str(out), "--no-mid", "--seed", "2"])  # fmt: skip
    assert rc == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("cornell: 4 frames 64x48 at 8 fps") and line.endswith(str(out))
    reader = imageio.get_reader(out)
    frames = [f for f in reader]
    reader.close()
    assert len(frames) == 4
    assert np.abs(frames[0].astype(int) - frames[2]).mean() > 1.0  # the orbit moved the camera


@pytest.mark.parametrize(
    "argv, words",
    [
        (["slide", "--out", "clip.avi"], "clip.avi"),
        (["slide", "--out", "still.png"], "frame number field"),
        (["slide", "--frames", "0", "--out", "a.gif"], "--frames 0"),
        (["slide", "--fps", "0", "--out", "a.gif"], "--fps 0"),
        (["no-such-model.obj", "--out", "a.gif"], "no-such-model.obj"),
        (["slide", "--low-samples", "0", "--out", "a.gif"], "--low-samples"),
        (["slide", "--orbit", "--still", "--out", "a.gif"], "not allowed with"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_no_files(tmp_path, argv, words):
    frames = [] if "--frames" in argv else ["--frames", "2"]
    proc = run_animate(*argv, "--size", "32x24", *frames, cwd=tmp_path)
    assert proc.returncode == EXIT_USER_ERROR, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("obscurances"), proc.stderr
    assert words in lines[0]
    assert os.listdir(tmp_path) == []
