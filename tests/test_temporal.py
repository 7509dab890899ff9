"""Temporal accumulation (``--temporal``): motion vectors, the temporal pass and what it buys.

* GPU against reference: the G-buffer's motion vectors (a moving box and a moving camera)
  against :func:`twins.gbuffer` with ``previous``; the downsampled ones against
  :func:`twins.downsample`; every band's temporal pass against :func:`twins.temporal`
  on the inputs read back from the same frame (tolerance 1e-4; measured: 2e-7). A still
  scene's motion made from the cameras (no motion target) against the motion target and
  :func:`twins.gbuffer`'s, and the bands accumulated either way.
* Off is off: with ``temporal`` off nothing changes between frames, and the first frame of an
  accumulation is the still image, bit for bit; any setting change starts afresh.
* Flicker: a still view over 30 frames at 96 x 72 (filters off): the mean absolute
  frame-to-frame difference of the combined obscurance is at least 4 times lower accumulated
  (16 frames) than frame by frame with the same advancing sample pattern (measured: 6.2).
* Ghosting: the ``slide`` box moves off the wall. At every band texel of wall or floor that the
  box uncovered, the pass gives what it would give had the box left no history at all (at full
  size: the present value, history length 1; on the coarse levels a neighbour's wall history
  may be reused); four frames after the box stops, the uncovered wall is within 0.04 of its
  converged obscurance (measured: 0.024; one frame's noise: 0.08).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

from obscurances import Camera, Renderer, SSOSettings, codecs, twins
from obscurances.animation import Animation
from obscurances.api import frame_camera
from obscurances.errors import SettingsError
from obscurances.loaders import load_scene
from obscurances.passes import read_gbuffer, read_texture
from obscurances.settings import BANDS, pattern_key, rotation_tile

from .conftest import assert_images_close

SIZE = (96, 72)


def _no_filters(settings: SSOSettings) -> SSOSettings:
    for b in BANDS:
        settings = settings.replace_band(b, filter_radius=0)
    return settings


@pytest.fixture(scope="module")
def slide():
    return Animation(load_scene("slide"))


def _close(anim, dx: float = 0.0) -> Camera:
    return Camera((0.6 + dx, 1.6, 4.2 - 0.5 * dx), (0.0, 0.6, 0.5), fov=50.0).with_clip_planes(
        anim.bounds
    )


def _level(renderer, settings, b):
    k = settings.band(b).resolution
    return renderer.gbuffer if k == 1 else renderer.levels[k]


def _on_wall_or_floor(world: np.ndarray) -> np.ndarray:
    """The slide scene's static surfaces: the wall z = 0 and the floor y = 0."""
    return (np.abs(world[..., 2]) < 1e-3) | (np.abs(world[..., 1]) < 1e-3)


# ------------------------------------------------------------------------------ GPU vs reference
def test_motion_vectors_and_temporal_pass_match_reference(renderer, slide):
    settings = SSOSettings(temporal=True, seed=1).validate()
    times, shifts = (0.0, 0.3, 0.6), (0.0, 0.15, 0.3)
    for t, dx in zip(times, shifts, strict=True):
        renderer.set_scene(slide.scene_at(t))
        renderer.render(_close(slide, dx), settings, SIZE)
    assert renderer.frame == 2
    maps = renderer.read_maps(settings)
    ref = twins.gbuffer(
        slide.scene_at(times[-1]),
        _close(slide, shifts[-1]),
        SIZE,
        previous=(slide.scene_at(times[-2]), _close(slide, shifts[-2])),
    )
    motion = read_texture(renderer.gbuffer.motion)
    both = ref["mask"] & maps.mask
    assert (ref["mask"] == maps.mask).mean() > 0.99
    assert np.abs(motion[both, :2]).max() > 3.0  # the camera and the box really moved
    assert_images_close("motion", motion, ref["motion"], 1e-3, 0.01, both)
    for k in {settings.band(b).resolution for b in BANDS} - {1}:
        level = renderer.levels[k]
        down = twins.downsample(
            maps.position, maps.normal, maps.albedo, maps.mask, k, motion=motion
        )
        assert_images_close(f"motion_level_{k}", read_texture(level.motion), down["motion"], 1e-5)
    for b in BANDS:
        src, temporal = _level(renderer, settings, b), renderer.temporals[b]
        pos = read_texture(src.position)
        history = [read_texture(t) for t in temporal.history]
        expected = twins.temporal(
            read_texture(renderer.bands[b].output),
            pos[..., :3],
            read_gbuffer(src)["normal"],
            read_texture(src.motion),
            pos[..., 3] > 0,
            history[0],
            history[1],
            codecs.decode_normal(history[2]),
            renderer.temporal_constants[b],
        )
        assert history[1][..., 3].max() == pytest.approx(2.0, abs=0.05)  # two frames behind
        for name, gpu, ref_out in zip(
            ("band", "position", "normal"), temporal.outputs, expected, strict=True
        ):
            out = read_texture(gpu)
            if name == "normal":  # the G-buffer's octahedral code; background: length 0
                covered = read_texture(temporal.outputs[1])[..., 3:] > 0
                out = np.where(covered, codecs.decode_normal(out), 0.0)
            assert_images_close(f"temporal_{b}_{name}", out, ref_out, 1e-4, 0.005)


# ------------------------------------------------------------------------------ off is off
def test_still_scene_takes_its_motion_from_the_camera(renderer, slide):
    # The same still scene seen from a moving camera, twice: once as the same Scene object every
    # frame (no motion target: the temporal pass makes the motion from the two cameras), once as
    # a new Scene object of the same parts every frame (an animation that does not move: the
    # G-buffer draws motion vectors). The accumulated bands agree.
    still = slide.scene_at(0.0)
    settings = SSOSettings(temporal=True, seed=4).validate()
    renderer = Renderer(renderer.ctx)  # its own G-buffer: no scene uploaded before this one
    cams = [_close(slide, dx) for dx in (0.0, 0.12, 0.25)]
    out = {}
    for label in ("camera", "target"):
        renderer.reset_history()
        for cam in cams:
            scene = still if label == "camera" else copy.copy(still)
            renderer.set_scene(scene)
            renderer.render(cam, settings, SIZE)
        assert renderer.frame == 2
        assert renderer.gbuffer.with_motion == (label == "target")
        out[label] = [read_texture(renderer.temporals[b].output) for b in BANDS]
        if label == "camera":
            tc = renderer.temporal_constants["high"]  # full size, with the cameras' matrices
            assert tc.camera_motion
        else:  # the twin of the camera path against the motion target
            motion = read_texture(renderer.gbuffer.motion)
            maps = renderer.read_maps(settings)
            made = twins.camera_motion(maps.position, maps.mask, tc)
            ref = twins.gbuffer(still, cams[-1], SIZE, previous=(still, cams[-2]))["motion"]
            both = maps.mask & (ref[..., 3] > 0)
            assert np.abs(motion[both, :2]).max() > 1.0  # the camera really moved
            assert_images_close("camera_motion_vs_target", made, motion, 2e-3, 0.001, both)
            assert_images_close("camera_motion_vs_reference", made, ref, 2e-3, 0.001, both)
    renderer.release()
    for b, cam_band, target_band in zip(BANDS, out["camera"], out["target"], strict=True):
        assert_images_close(f"camera_motion_{b}", cam_band, target_band, 1e-3, 0.002)


def test_off_is_the_still_image_and_changes_start_afresh(renderer):
    scene = load_scene("cornell")
    camera = frame_camera(scene, SIZE).with_clip_planes(scene.bounds)
    renderer.set_scene(scene)
    still = SSOSettings(seed=4)
    renderer.render(camera, still, SIZE)
    a = renderer.read_maps(still)
    renderer.render(camera, still, SIZE)
    b = renderer.read_maps(still)
    assert renderer.frame == 0 and np.array_equal(a.obscurance_rgb, b.obscurance_rgb)
    on = still.replace(temporal=True)
    renderer.render(camera, on, SIZE)
    first = renderer.read_maps(on)
    assert renderer.frame == 0
    assert np.array_equal(first.obscurance_rgb, a.obscurance_rgb)  # frame 0: the still image
    assert np.array_equal(first.final, a.final)
    renderer.render(camera, on, SIZE)
    assert renderer.frame == 1
    assert not np.array_equal(renderer.read_maps(on).obscurance, a.obscurance)
    renderer.render(camera, on.replace(seed=5), SIZE)  # any setting: afresh
    assert renderer.frame == 0
    renderer.render(camera, on.replace(seed=5), (SIZE[0] - 8, SIZE[1]))  # any size too
    assert renderer.frame == 0
    # The pattern advances with the frame index; frame 0 is the still image's pattern.
    assert np.array_equal(rotation_tile(4, "low", frame=0), rotation_tile(4, "low"))
    assert not np.allclose(rotation_tile(4, "low", frame=1), rotation_tile(4, "low"))
    assert not np.array_equal(pattern_key(4, "mid", 1), pattern_key(4, "mid", 0))
    # render --frames N: the history is N frames long, capped at temporal_frames.
    renderer.accumulate(camera, on.replace(temporal_frames=3), SIZE, frames=5)
    assert renderer.frame == 4
    lengths = read_texture(renderer.temporals["high"].outputs[1])[..., 3]
    assert lengths.max() == pytest.approx(3.0)
    renderer.reset_history()
    renderer.render(camera, on, SIZE)
    assert renderer.frame == 0


def test_temporal_settings_are_validated():
    assert SSOSettings(temporal_frames=8.0).temporal_frames == 8  # a float flag value
    for bad in (0, 257, 2.5):
        with pytest.raises(SettingsError, match="temporal-frames"):
            SSOSettings(temporal_frames=bad).validate()


# ------------------------------------------------------------------------------ what it buys
def test_accumulation_cuts_flicker_at_least_four_times(renderer):
    scene = load_scene("default")
    camera = frame_camera(scene, SIZE).with_clip_planes(scene.bounds)
    renderer.set_scene(scene)

    def flicker(settings: SSOSettings, frames: int = 30) -> float:
        renderer.render(camera, settings.replace(temporal=False), SIZE)  # forget the history
        previous, diffs = None, []
        for _ in range(frames):
            renderer.render(camera, settings, SIZE)
            maps = renderer.read_maps(settings)
            if previous is not None:
                diffs.append(np.abs(maps.obscurance - previous)[maps.mask].mean())
            previous = maps.obscurance
        return float(np.mean(diffs))

    accumulating = _no_filters(SSOSettings(temporal=True))
    single = flicker(accumulating.replace(temporal_frames=1))  # the pattern turns, no history
    accumulated = flicker(accumulating)
    assert single > 0.01  # the pattern does move frame to frame
    assert single / accumulated >= 4.0, f"flicker {single:.4f} -> {accumulated:.4f}"


def test_still_accumulation_is_the_mean_of_its_frames(renderer):
    """On a still camera the first N frames of accumulation are the plain mean of the N frames'
    bands, at every band size: each texel must read its own history. Measured from the coarse
    texel's centre instead of by the point's displacement, the motion of a band below full size
    read the history between neighbours every frame and the low band drifted brighter (0.03 on
    the default scene after 32 frames)."""
    scene = load_scene("default")
    camera = frame_camera(scene, SIZE).with_clip_planes(scene.bounds)
    renderer.set_scene(scene)
    frames = 12
    accumulating = _no_filters(SSOSettings(temporal=True, temporal_frames=frames))
    single = accumulating.replace(temporal_frames=1)  # the same turning pattern, no history

    def bands(settings: SSOSettings) -> list[dict[str, np.ndarray]]:
        renderer.render(camera, settings.replace(temporal=False), SIZE)  # forget the history
        out = []
        for _ in range(frames):
            renderer.render(camera, settings, SIZE)
            maps = renderer.read_maps(settings)  # upsampling is linear in the band: a mean
            out.append({b: getattr(maps, b) for b in BANDS})  # commutes with it
        return out

    mean = {b: np.mean([f[b] for f in bands(single)], axis=0) for b in BANDS}
    last = bands(accumulating)[-1]
    for b in BANDS:
        k = accumulating.band(b).resolution
        covered = mean[b] < 1.0  # covered pixels that see some occlusion
        drift = float((last[b] - mean[b])[covered].mean())
        # The neighbourhood clamp moves a few texels whose history lies outside the present's
        # 3 x 3 range; that is the whole allowance, a tenth of the drift the old motion made.
        # Measured with the horizon default: 0.0010, 0.0004, 0.0019 (low, mid, high).
        assert abs(drift) < 0.004, f"{b} (1/{k}): accumulation {drift:+.4f} off the frames' mean"


def test_uncovered_wall_starts_afresh_and_converges(renderer, slide):
    # The low band from the screen: from the scene (the default), the revealed wall's low band
    # also changes with the box's place where no texel was uncovered (the grid sees the box),
    # and the history follows that at the clamp's pace: 8 frames after the slide, 0.0027 from
    # the converged map against one frame's noise of 0.0025 (measured at issue 20's defaults).
    settings = SSOSettings(temporal=True, low_source="screen")
    camera = _close(slide)

    def frame(t: float, s: SSOSettings = settings):
        renderer.set_scene(slide.scene_at(t))
        renderer.render(camera, s, SIZE)
        return renderer.read_maps(s)

    frame(2.0, settings.replace(temporal=False))
    for _ in range(24):
        converged = frame(2.0)  # the box at rest at the end of its slide
    single = frame(2.0, settings.replace(temporal=False))
    frame(0.0, settings.replace(temporal=False))
    for _ in range(16):
        start = frame(0.0)
    inv = np.linalg.inv(start.view.astype(np.float64))  # the camera does not move

    def world(p: np.ndarray) -> np.ndarray:
        return p[..., :3] @ inv[:3, :3].T + inv[:3, 3]

    uncovered_texels = 0
    for i in range(1, 9):  # the box slides off in 8 frames, 0.3 + 0.11 world units a frame
        end = frame(2.0 * i / 8)
        for b in BANDS:
            src, temporal = _level(renderer, settings, b), renderer.temporals[b]
            now = read_texture(src.position)
            history = [read_texture(t) for t in temporal.history]
            out = [read_texture(t) for t in temporal.outputs]
            # A wall or floor texel whose point last frame was another (the box's): uncovered.
            still_now = _on_wall_or_floor(world(now))
            still_before = _on_wall_or_floor(world(history[1]))
            uncovered = still_now & (now[..., 3] > 0) & (history[1][..., 3] > 0)
            uncovered &= np.abs(now[..., :3] - history[1][..., :3]).max(-1) > 0.05
            uncovered_texels += int(uncovered.sum())
            # What the pass gives there is what it would give if the box had left no history.
            without_box = history[1].copy()
            without_box[~still_before, 3] = 0.0
            raw = read_texture(renderer.bands[b].output)
            expected = twins.temporal(
                raw,
                now[..., :3],
                read_gbuffer(src)["normal"],
                read_texture(src.motion),
                now[..., 3] > 0,
                history[0],
                without_box,
                codecs.decode_normal(history[2]),
                renderer.temporal_constants[b],
            )
            if not uncovered.any():
                continue
            assert np.abs(out[0][uncovered] - expected[0][uncovered]).max() < 1e-4, b
            if b == "high":  # full size: the texel itself was the box, nothing to reuse
                assert np.all(out[1][uncovered, 3] < 1.01)
                assert np.abs(out[0][uncovered] - raw[uncovered]).max() < 1e-3
    assert uncovered_texels > 100
    for _ in range(8):  # the box stays: a plain mean of 8 frames, 1/sqrt(8) of one's noise
        end = frame(2.0)
    world_start, world_end = world(start.position), world(end.position)
    on_box = start.mask & np.all(
        (world_start > (-1.81, -0.01, 0.0)) & (world_start < (-0.79, 1.01, 1.02)), -1
    )
    wall = end.mask & (np.abs(world_end[..., 2]) < 1e-3)
    revealed = on_box & wall
    assert revealed.sum() > 200
    error = np.abs(end.obscurance - converged.obscurance)[revealed].mean()
    noise = np.abs(single.obscurance - converged.obscurance)[revealed].mean()
    assert error < 0.04 and error < 0.5 * noise, f"error {error:.4f}, one frame {noise:.4f}"
