"""Issue 6's temporal measurements: accumulation, flicker, animated scenes and feature costs.

    python benchmarks/quality_temporal.py [--scenes default,wall] [--size 400x300] [--quick]
                                          [--animations default,slide,city,cornell] [--out DIR]

Run by ``benchmarks/quality.py`` after its scenes (``result["temporal"]``, the report section
right after "Issue 6: the per-band filter at equal frame time"; ``--no-temporal`` skips it), or
alone: then it writes ``<out>/quality_temporal.md`` and ``<out>/quality_temporal.json`` and
prints the markdown. Every number in the section comes from :func:`run`'s JSON; the reference
is :func:`obscurances.trace.trace_reference` (seed 1, as quality.py) and the metrics
:func:`obscurances.compare.compare_maps`, as in quality.py. What is measured:

1. **Accumulation on a still camera** (every scene): the combined ``obscurance`` (MAE, SSIM) and
   ``obscurance_rgb`` (MAE) of the unfiltered single frame (every band filter off), the default
   frame (filters on, temporal off) and ``SSOSettings(temporal=True)`` after N frames, each also
   against the same method unfiltered at ``CONVERGED_SAMPLES`` (the part of the error that more
   samples can remove). Equal frame time: the unfiltered frame with every band's samples times m
   for each of ``--multipliers`` is timed with the temporal frame (interleaved,
   :func:`quality.time_configs`); a line through the unfiltered frames' cost in m gives the m
   whose frame costs what one accumulated frame does, and the aim (at least 30 % lower MAE and a
   higher SSIM than that unfiltered frame) is judged after ``temporal_frames`` frames.
2. **Flicker** (``--flicker-scenes``): mean |O_t - O_(t-1)| of the combined obscurance over
   covered pixels, ``--flicker-frames`` frames of a still view whose sample pattern advances every
   frame (temporal on with ``temporal_frames`` 1: the pattern turns, nothing is kept), unfiltered
   and filtered, against the accumulation (temporal on, defaults). Aim: 4 times lower.
3. **Animated scenes** (``--animations``, each as ``obscurances animate NAME`` builds it):
   frames at t = i / fps from t = 0 with temporal on (the history of every preceding frame);
   at ``--anim-frames`` frames spread over the loop, the reference traced against that frame's
   scene and camera, and the frame with temporal off (unfiltered and default). Ghosting, for the
   still-camera animations with moving parts: the pixels that show a static part now but showed
   a moving part in one of the last w frames (found from the G-buffer positions against a render
   of the static parts alone), their excess darkness with temporal on against off and against
   the reference, and the same over the static pixels that nothing crossed (the control).
4. **Cost per feature** (``--cost-scenes``): per-pass medians from the same interleaved timing
   (``Renderer.render(timing=True)``): filter passes, temporal passes (and what motion vectors add
   to the G-buffer and downsampling), and the patterns tile / hash / ign.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import datetime
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import common
import numpy as np
from _provenance import git_state
from common import fmt, md_table, pct

from obscurances import Renderer, SSOSettings
from obscurances.animation import FixedBoundsScene, Still
from obscurances.cli import build_parser
from obscurances.cli.animate import animation_from_args
from obscurances.compare import compare_maps, to_json
from obscurances.passes import read_texture
from obscurances.settings import BANDS, Pattern
from obscurances.trace import trace_reference
from obscurances.video import DEFAULT_FPS

TEMPORAL_NS = (1, 4, 16)  # frames of accumulation measured, plus temporal_frames and twice it
MULTIPLIERS = (1.0, 2.0, 3.0, 4.0, 6.0)  # every band's samples x m for the unfiltered frame
FLICKER_FRAMES = 60
FLICKER_MIN_RATIO = 4.0  # issue 6: accumulation flickers at least 4 times less
# ``obscurances animate`` scenes, ``:FLAG`` adding its --FLAG: the built-in animations (a ball
# rolling, the slide disocclusion, a dolly) and an orbiting camera (city: every view of it has
# something to obscure, where the cornell box seen from behind is a plain outside wall).
ANIMATIONS = ("default", "slide", "city", "city:orbit")
ANIM_FRAMES = 4
GHOST_WINDOWS = (1, 4)  # uncovered within the last w frames; temporal_frames is added
COST_SCENES = ("default", "city", "sponza")
METRIC_MAPS = ("obscurance", "obscurance_rgb")
# A mean signed difference between the accumulated frame and the mean of the single frames it
# accumulates beyond this is a drift, not noise: averaged over thousands of pixels, the mean of
# 60 frames leaves a residual noise two orders of magnitude below the single frame's flicker
# (0.02-0.04 per pixel on the built-in scenes).
DRIFT_TOL = 0.005
# Excess darkness (temporal off − on) of the uncovered pixels beyond the control's that counts as
# a ghost: the same order as DRIFT_TOL, far below one frame's per-pixel noise (about 0.1).
GHOST_TOL = 0.005
# --quick: enough to run every part, not to conclude anything.
QUICK = {
    "flicker_frames": 30,
    "fps": 15.0,
    "anim_frames": 2,
    "animations": ("slide", "city"),
    "multipliers": (1.0, 2.0, 4.0),
}
JSON_FILE = "quality_temporal.json"
MD_FILE = "quality_temporal.md"


# ----------------------------------------------------------------------------------------------
# Options: quality.py's args (size, scenes, models, spp, threads, rounds, frames, quick) plus
# this module's own, each with its default where the namespace lacks it.
# ----------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Options:
    size: tuple[int, int]
    scenes: tuple[str, ...]
    models: Path
    spp: int
    threads: int
    rounds: int
    frames: int
    converged_samples: int
    multipliers: tuple[float, ...]
    flicker_scenes: tuple[str, ...]
    flicker_frames: int
    animations: tuple[str, ...]
    fps: float
    anim_frames: int
    cost_scenes: tuple[str, ...]
    quick: bool


def options(args) -> Options:
    quick = bool(getattr(args, "quick", False))

    def pick(name: str, default):
        value = getattr(args, name, None)
        if value is None:
            value = QUICK.get(name, default) if quick else default
        return value

    scenes = tuple(args.scenes)
    # Flicker needs 3 x 60 frames: the built-in scenes (cheap), or the first scene.
    builtin = tuple(s for s in scenes if s not in common.MODELS) or scenes[:1]
    return Options(
        size=tuple(args.size),
        scenes=scenes,
        models=Path(getattr(args, "models", common.MODELS_DIR)),
        spp=int(args.spp),
        threads=int(getattr(args, "threads", 2)),
        rounds=int(args.rounds),
        frames=int(args.frames),
        converged_samples=int(pick("converged_samples", common.CONVERGED_SAMPLES)),
        multipliers=tuple(float(m) for m in pick("multipliers", MULTIPLIERS)),
        flicker_scenes=tuple(pick("flicker_scenes", builtin[:1] if quick else builtin)),
        flicker_frames=int(pick("flicker_frames", FLICKER_FRAMES)),
        animations=tuple(pick("animations", ANIMATIONS)),
        fps=float(pick("fps", DEFAULT_FPS)),
        anim_frames=int(pick("anim_frames", ANIM_FRAMES)),
        cost_scenes=tuple(pick("cost_scenes", tuple(s for s in COST_SCENES if s in scenes))),
        quick=quick,
    )


# ----------------------------------------------------------------------------------------------
# Settings
# ----------------------------------------------------------------------------------------------
def unfiltered(base: SSOSettings, m: float = 1.0) -> SSOSettings:
    """Every band filter off and every band's samples times ``m``: the single frame that spends
    the filter's (or the history's) time on samples instead."""
    s = common.all_bands(base, filter_radius=0)
    for b in BANDS:
        s = s.replace_band(b, samples=min(256, round(base.band(b).samples * m)))
    return s.validate()


def single_advancing(s: SSOSettings) -> SSOSettings:
    """``s`` whose sample pattern advances every frame but keeps no history: temporal on with a
    history of one frame (with temporal off the frame index, hence the pattern, stays 0)."""
    return s.replace(temporal=True, temporal_frames=1).validate()


def accumulation_ns(cap: int) -> tuple[int, ...]:
    return tuple(sorted({*TEMPORAL_NS, cap, 2 * cap}))


# ----------------------------------------------------------------------------------------------
# Measuring
# ----------------------------------------------------------------------------------------------
def _ref_arrays(ref) -> dict:
    a = ref.arrays() if hasattr(ref, "arrays") else ref
    return {k: np.asarray(a[k]) for k in ("mask", *METRIC_MAPS)}


def _metrics(maps, ref: dict) -> dict:
    return compare_maps(maps, ref, names=METRIC_MAPS)


def _distance(maps, converged) -> float:
    """MAE of the combined obscurance against the same method at many samples."""
    both = maps.mask & converged.mask
    return float(np.abs(maps.obscurance - converged.obscurance)[both].mean())


def _flicker(diffs: list[float], cap: int) -> dict:
    """Mean frame-to-frame difference over all frames, and over those after the history filled
    (diff k is between frames k and k + 1, counted from 1)."""
    steady = diffs[cap:]
    return {
        "mean": float(np.mean(diffs)),
        "steady": float(np.mean(steady)) if steady else None,
        "diffs": [float(d) for d in diffs],
    }


def _run_flicker(renderer, camera, settings, size, frames, mask) -> tuple[list[float], np.ndarray]:
    """Frame-to-frame differences of the combined obscurance over ``frames`` frames from a fresh
    history, and the mean of those frames' combined maps (H, W, 4: rgb with bleeding, scalar)."""
    renderer.reset_history()
    previous, diffs, total = None, [], 0.0
    for _ in range(frames):
        renderer.render(camera, settings, size, keep_bands=False)
        combined = read_texture(renderer.combiner.output)
        now = combined[:, :, 3]
        total = total + combined.astype(np.float64)
        if previous is not None:
            diffs.append(float(np.abs(now - previous)[mask].mean()))
        previous = now
    return diffs, (total / frames).astype(np.float32)


@dataclasses.dataclass
class _Still:
    """A still camera on one scene: where :func:`static_scene` draws and what it measures
    every run against (the reference, and the converged map of the same method)."""

    renderer: Renderer
    camera: object
    size: tuple[int, int]
    reference: dict
    converged: object
    runs: list[dict] = dataclasses.field(default_factory=list)

    def draw(self, s: SSOSettings, **options) -> None:
        self.renderer.render(self.camera, s, self.size, **options)

    def record(self, kind: str, s: SSOSettings, maps, **extra) -> dict:
        run = {
            "kind": kind,
            **extra,
            **common.describe(s),
            "temporal": s.temporal,
            "metrics": _metrics(maps, self.reference),
            "distance_to_converged": _distance(maps, self.converged),
        }
        self.runs.append(run)
        return run


def _still_reference(name, scene, default_maps, base, o: Options, reference, log):
    """The scene reference (quality.py's where given, else traced) and what is known of it."""
    if reference is None:
        log(f"[temporal {name}] tracing the reference at {o.spp} spp ...")
        traced = trace_reference(scene, default_maps, base, spp=o.spp, seed=1, threads=o.threads)
        return _ref_arrays(traced), {"spp": traced.spp, "seconds": traced.seconds, "reused": False}
    ref_info = {"spp": int(reference.get("spp", o.spp)), "reused": True}
    return _ref_arrays(reference), ref_info


def _single_flicker(view: _Still, base: SSOSettings, cap: int, o: Options, mask):
    """The single frames' flicker with the advancing pattern, unfiltered and filtered, and the
    filtered frames' mean: also what the accumulation should converge to (the filter's weights
    do not depend on the values, so filtering and averaging commute up to its range clamp)."""
    single_unf = single_advancing(common.all_bands(base, filter_radius=0))
    single_fil = single_advancing(base)
    f = o.flicker_frames
    d_unf, _ = _run_flicker(view.renderer, view.camera, single_unf, view.size, f, mask)
    d_fil, mean = _run_flicker(view.renderer, view.camera, single_fil, view.size, f, mask)
    single_mean = {"mask": mask, "obscurance": mean[:, :, 3], "obscurance_rgb": mean[:, :, :3]}
    out_flicker = {
        "frames": f,
        "single_unfiltered": _flicker(d_unf, cap),
        "single_filtered": _flicker(d_fil, cap),
        "single_filtered_mean": {
            "metrics": _metrics(single_mean, view.reference),
            "distance_to_converged": _distance(_Obscurance(single_mean), view.converged),
        },
    }
    return out_flicker, single_mean


def _accumulate(view: _Still, temporal, ns, length, flicker, default_maps, single_mean, cap):
    """One accumulating sequence of ``length`` frames, read back after each of ``ns`` frames
    (on a flicker scene every frame's combined map is read for the frame-to-frame change).
    Returns the changes, whether frame 1 is the still image and the run after ``cap``."""
    mask = default_maps.mask
    view.renderer.reset_history()
    previous, diffs, identical = None, [], None
    timed_temporal = None
    for i in range(1, length + 1):
        keep = i in ns
        view.draw(temporal, keep_bands=keep)
        if flicker:
            now = read_texture(view.renderer.combiner.output)[:, :, 3]
            if previous is not None:
                diffs.append(float(np.abs(now - previous)[mask].mean()))
            previous = now
        if not keep:
            continue
        maps = view.renderer.read_maps(temporal)
        run = view.record("temporal", temporal, maps, frames=i, history=view.renderer.frame + 1)
        if single_mean is not None:
            # Against its intended limit: the mean of the single frames (signed: + brighter).
            both = maps.mask & mask
            diff = (maps.obscurance - single_mean["obscurance"])[both]
            run["vs_single_mean"] = {"mae": float(np.abs(diff).mean()), "bias": float(diff.mean())}
        if i == 1:  # frame 0 of an accumulation should be the still image, bit for bit
            identical = bool(np.array_equal(maps.obscurance_rgb, default_maps.obscurance_rgb))
        if i == cap:
            timed_temporal = run
    return diffs, identical, timed_temporal


def static_scene(renderer: Renderer, name: str, o: Options, reference, log) -> dict:
    """Part 1 (and 2 and 4 where the scene is listed): a still camera on ``name``."""
    t0 = time.perf_counter()
    size = o.size
    scene, camera = common.load(name, o.models, size)
    renderer.set_scene(scene)
    base = common.paper_centre().validate()
    cap = int(base.temporal_frames)
    renderer.render(camera, base, size)
    default_maps = renderer.read_maps(base)
    mask = default_maps.mask
    reference, ref_info = _still_reference(name, scene, default_maps, base, o, reference, log)
    converged_s = common.all_bands(unfiltered(base), samples=o.converged_samples)
    renderer.render(camera, converged_s, size)
    view = _Still(renderer, camera, size, reference, renderer.read_maps(converged_s))
    runs = view.runs
    configs: list[tuple[SSOSettings, dict]] = [(base, view.record("default", base, default_maps))]
    for m in o.multipliers:
        s = unfiltered(base, m)
        view.draw(s)
        configs.append((s, view.record("unfiltered", s, renderer.read_maps(s), multiplier=m)))
    # Flicker first: the filtered single frames' mean is what accumulation should reach.
    flicker = name in o.flicker_scenes
    out_flicker, single_mean = None, None
    if flicker:
        out_flicker, single_mean = _single_flicker(view, base, cap, o, mask)
    temporal = base.replace(temporal=True).validate()
    ns = accumulation_ns(cap)
    length = max(*ns, o.flicker_frames if flicker else 0)
    diffs, identical, timed_temporal = _accumulate(
        view, temporal, ns, length, flicker, default_maps, single_mean, cap
    )
    out = {
        "scene": name,
        "triangles": scene.triangle_count,
        "coverage": float(mask.mean()),
        "temporal_frames": cap,
        "ns": list(ns),
        "reference": ref_info,
        "first_frame_is_still_image": identical,
        "runs": runs,
    }
    if flicker:
        out_flicker["accumulated"] = _flicker(diffs[: o.flicker_frames - 1], cap)
        out["flicker"] = fl = out_flicker
        log(
            f"[temporal {name}] flicker {fl['single_unfiltered']['mean']:.4f} (unfiltered) / "
            f"{fl['single_filtered']['mean']:.4f} (filtered) -> {fl['accumulated']['mean']:.4f}"
        )
    # Timing, interleaved (common.time_configs): the unfiltered frames at each m, the default,
    # the accumulating frame and, on the cost scenes, the other patterns.
    configs.append((temporal, timed_temporal))
    if name in o.cost_scenes:
        for p in Pattern:
            if p != base.pattern:
                s = base.replace(pattern=p).validate()
                run = {"kind": "pattern", **common.describe(s), "temporal": False}
                runs.append(run)
                configs.append((s, run))
    log(f"[temporal {name}] timing {len(configs)} configurations, {o.rounds} rounds ...")
    common.time_configs(renderer, camera, size, configs, o.rounds, o.frames)
    out["seconds"] = time.perf_counter() - t0
    d, t = runs[0]["metrics"]["obscurance"], timed_temporal["metrics"]["obscurance"]
    log(
        f"[temporal {name}] MAE default {d['mae']:.4f}, temporal x{cap} {t['mae']:.4f}; "
        f"frame {runs[0]['frame_ms']:.1f} -> {timed_temporal['frame_ms']:.1f} ms; "
        f"{out['seconds']:.0f} s"
    )
    return out


class _Obscurance:
    """A mapping of mask and obscurance seen as maps (for :func:`_distance`)."""

    def __init__(self, arrays: dict):
        self.mask, self.obscurance = arrays["mask"], arrays["obscurance"]


def _static_parts_scene(anim) -> FixedBoundsScene | None:
    """The animation's parts that never move, with its bounds (so the same clip planes)."""
    moving = set()
    names = [p.name for p in anim.parts]
    for m in anim.motions:
        if isinstance(m.part, str):
            moving.add(names.index(m.part))  # the first part of that name, as Animation does
        else:
            moving.update(i for i, p in enumerate(anim.parts) if p is m.part)
    static = [p for i, p in enumerate(anim.parts) if i not in moving]
    if not static:
        return None
    return FixedBoundsScene(static, anim.name, anim.bounds, anim.mean_albedo)


def _ghost_stats(values: dict[str, np.ndarray]) -> dict:
    n = int(values["off_minus_on"].size)
    if n == 0:
        return {"pixels": 0}
    out = {"pixels": n}
    for k, v in values.items():
        out[f"{k}_mean"] = float(v.mean())
        out[f"{k}_max"] = float(v.max())
        out[f"{k}_p95"] = float(np.percentile(v, 95))
    return out


def _animation_named(name: str, size: tuple[int, int]):
    """``name`` (SCENE or SCENE:FLAG) as ``obscurances animate SCENE [--FLAG]`` builds it."""
    w, h = size
    scene_name, *flags = name.split(":")
    argv = ["animate", scene_name, "--size", f"{w}x{h}", *(f"--{f}" for f in flags)]
    return animation_from_args(build_parser().parse_args(argv))


def _still_parts(renderer: Renderer, anim, base: SSOSettings, size):
    """Where the parts that never move show (positions, mask) and the position tolerance, for
    ghosting, which needs pixel-to-pixel correspondence between frames: None unless the
    camera is still and something moves."""
    static_scene = _static_parts_scene(anim) if anim.motions else None
    if not (isinstance(anim.camera_path, Still) and static_scene is not None):
        return None
    renderer.set_scene(static_scene)
    renderer.render(anim.camera_at(0.0, size), base, size)
    still = renderer.read_maps(base)
    return still.position, still.mask, 1e-4 * anim.diagonal


def _play(renderer, anim, temporal, measured, o: Options, still, windows, cap):
    """The animation with temporal on from t = 0 up to the last measured frame: its maps at
    the measured frames and, with ``still``, the pixel sets ghosting is read on (uncovered
    within each window, and the control)."""
    size = o.size
    history: collections.deque = collections.deque(maxlen=max(windows))
    on_maps, sets = {}, {}
    for i in range(measured[-1] + 1):
        t = i / o.fps
        renderer.set_scene(anim.scene_at(t))
        keep = i in measured
        renderer.render(anim.camera_at(t, size), temporal, size, keep_bands=keep)
        if still is not None:
            static_pos, static_mask, tol = still
            pos = read_texture(renderer.gbuffer.position)
            shows_static = (
                static_mask
                & (pos[:, :, 3] > 0)
                & (np.abs(pos[:, :, :3] - static_pos).max(axis=2) < tol)
            )
        if keep:
            on_maps[i] = renderer.read_maps(temporal)
            if still is not None:
                past = list(history)
                sets[i] = {
                    f"uncovered_{wnd}": shows_static
                    & np.any([static_mask & ~p for p in past[-wnd:]], axis=0)
                    for wnd in windows
                    if past
                }
                # The control: static pixels that showed the static part in every frame of
                # the last temporal_frames (nothing crossed them within the history).
                sets[i]["control"] = shows_static & np.all(past[-cap:], axis=0)
        if still is not None:
            history.append(shows_static)
    return on_maps, sets


def _ghost_frame(off, on, ref: dict, sets: dict, pooled) -> dict:
    """Per pixel set, the darkness of temporal on against off and against the reference (the
    values also pooled over the frames into ``pooled``)."""
    both = off.mask & on.mask & ref["mask"]
    out = {}
    for key, sel in sets.items():
        sel = sel & both
        values = {
            "off_minus_on": (off.obscurance - on.obscurance)[sel],
            "ref_minus_on": (ref["obscurance"] - on.obscurance)[sel],
            "ref_minus_off": (ref["obscurance"] - off.obscurance)[sel],
        }
        out[key] = _ghost_stats(values)
        for k, v in values.items():
            pooled[key][k].append(v)
    return out


def _animated_frame(renderer, anim, i: int, on, base, o: Options, traced_for: dict):
    """Frame ``i``: temporal on (``on``), off and unfiltered against the reference traced for
    that frame's scene and camera. There-and-back motions and the dolly repeat their poses (t
    and period - t), where only the history differs: the same G-buffer traces to the same
    reference (fixed seed), so ``traced_for`` keeps them by G-buffer."""
    t = i / o.fps
    scene = anim.scene_at(t)
    camera = anim.camera_at(t, o.size)
    renderer.set_scene(scene)
    renderer.render(camera, base, o.size)
    off = renderer.read_maps(base)
    unf = unfiltered(base)
    renderer.render(camera, unf, o.size)
    single = renderer.read_maps(unf)
    key = off.position.tobytes() + off.view.tobytes()
    if key not in traced_for:
        traced = trace_reference(scene, off, base, spp=o.spp, seed=1, threads=o.threads)
        traced_for[key] = _ref_arrays(traced)
    ref = traced_for[key]
    frame = {
        "index": i,
        "t": t,
        "history_frames": i + 1,
        "metrics": {
            "unfiltered": _metrics(single, ref),
            "default": _metrics(off, ref),
            "temporal": _metrics(on, ref),
        },
    }
    return frame, off, ref


def animation(renderer: Renderer, name: str, o: Options, log) -> dict:
    """Part 3: ``name`` (SCENE or SCENE:FLAG) as ``obscurances animate SCENE [--FLAG]`` renders
    it, temporal on from t = 0."""
    t0 = time.perf_counter()
    size = o.size
    anim = _animation_named(name, size)
    base = common.paper_centre().validate()
    cap = int(base.temporal_frames)
    temporal = base.replace(temporal=True).validate()
    count = max(1, round(anim.period * o.fps))
    measured = sorted(
        {min(count - 1, (2 * k + 1) * count // (2 * o.anim_frames)) for k in range(o.anim_frames)}
    )
    windows = tuple(sorted({*GHOST_WINDOWS, cap}))
    still = _still_parts(renderer, anim, base, size)
    ghost = still is not None
    log(
        f"[animation {name}] {count} frames at {o.fps:g} fps, {type(anim.camera_path).__name__} "
        f"camera, measuring frames {measured} ..."
    )
    on_maps, sets = _play(renderer, anim, temporal, measured, o, still, windows, cap)
    frames, pooled = [], collections.defaultdict(lambda: collections.defaultdict(list))
    traced_for: dict[bytes, dict] = {}
    for i in measured:
        frame, off, ref = _animated_frame(renderer, anim, i, on_maps[i], base, o, traced_for)
        if ghost:
            frame["ghost"] = _ghost_frame(off, on_maps[i], ref, sets[i], pooled)
        frames.append(frame)
        mo = frame["metrics"]["default"]["obscurance"]
        mt = frame["metrics"]["temporal"]["obscurance"]
        log(
            f"[animation {name}] t = {frame['t']:.2f} s: MAE off {mo['mae']:.4f}, on "
            f"{mt['mae']:.4f}"
            + (
                f"; {frame['ghost'][f'uncovered_{windows[1]}']['pixels']} pixels uncovered in "
                f"the last {windows[1]} frames"
                if ghost and f"uncovered_{windows[1]}" in frame["ghost"]
                else ""
            )
        )
    return {
        "animation": name,
        "period": anim.period,
        "fps": o.fps,
        "frames": count,
        "camera_path": type(anim.camera_path).__name__,
        "moving_parts": [getattr(m.part, "name", m.part) for m in anim.motions],
        "temporal_frames": cap,
        "measured": frames,
        "ghost_windows": list(windows) if ghost else [],
        "ghost": {
            key: _ghost_stats({k: np.concatenate(v) for k, v in vals.items()})
            for key, vals in pooled.items()
        }
        if ghost
        else None,
        "seconds": time.perf_counter() - t0,
    }


def run(renderer: Renderer, args, log=print, references: dict | None = None) -> dict:
    """Every measurement, as JSON-serialisable numbers. ``args``: quality.py's namespace (or
    this module's); ``references``: traced references per scene to reuse (quality.py's, the
    same G-buffer of the same defaults), each a mapping with mask, obscurance, obscurance_rgb."""
    started = time.perf_counter()
    o = options(args)
    references = references or {}
    log(
        f"temporal: scenes {', '.join(o.scenes)}; flicker on {', '.join(o.flicker_scenes)}; "
        f"animations {', '.join(o.animations)}; {o.size[0]}x{o.size[1]}, {o.spp} spp"
    )
    result = {
        "meta": {
            "size": list(o.size),
            "spp": o.spp,
            "rounds": o.rounds,
            "frames": o.frames,
            "converged_samples": o.converged_samples,
            "multipliers": list(o.multipliers),
            "flicker_frames": o.flicker_frames,
            "fps": o.fps,
            "anim_frames": o.anim_frames,
            "cost_scenes": list(o.cost_scenes),
            "quick": o.quick,
            "gl_renderer": renderer.ctx.info["GL_RENDERER"],
            "defaults": common.describe(common.paper_centre()),
            "temporal_frames": int(common.paper_centre().temporal_frames),
            "aim_gain": common.FILTER_MIN_GAIN,
            "aim_flicker": FLICKER_MIN_RATIO,
        },
        "scenes": [],
        "animations": [],
    }
    for name in o.scenes:
        result["scenes"].append(static_scene(renderer, name, o, references.get(name), log))
    for name in o.animations:
        result["animations"].append(animation(renderer, name, o, log))
    result["meta"]["seconds"] = time.perf_counter() - started
    log(f"temporal: done in {result['meta']['seconds']:.0f} s")
    return json.loads(to_json(result))


# ----------------------------------------------------------------------------------------------
# Reading the record
# ----------------------------------------------------------------------------------------------
def _runs(rec: dict, kind: str) -> list[dict]:
    return [r for r in rec["runs"] if r["kind"] == kind]


def _temporal_at(rec: dict, n: int) -> dict | None:
    return next((r for r in _runs(rec, "temporal") if r["frames"] == n), None)


def _unfiltered_at(rec: dict, m: float) -> dict | None:
    return next((r for r in _runs(rec, "unfiltered") if r["multiplier"] == m), None)


def _m(run: dict | None, name: str = "mae", map_name: str = "obscurance") -> float | None:
    return None if run is None else run["metrics"][map_name][name]


def _cost(run: dict) -> float:
    """A frame's ms for cost comparisons: its fastest timed frame (other load on the shared
    machine only ever adds time), as quality.py's equal-time comparison."""
    return run["frame_ms_min"]


def _temporal_ms(run: dict, key: str = "pass_ms") -> float:
    return sum(v for k, v in run[key].items() if k.endswith("_temporal"))


def equal_time(rec: dict) -> dict | None:
    """The unfiltered single frame at the accumulating frame's cost (quality.equal_time's rule
    on whole frames: a line through the unfiltered frames' cost in m, the metrics interpolated
    at the m where it reaches the temporal frame's cost, and the best unfiltered frame within
    that time)."""
    cap = rec["temporal_frames"]
    on = _temporal_at(rec, cap)
    unf = sorted(_runs(rec, "unfiltered"), key=lambda r: r["multiplier"])
    if on is None or "frame_ms_min" not in on or len(unf) < 2:
        return None
    m = np.array([r["multiplier"] for r in unf], float)
    cost = np.array([_cost(r) for r in unf], float)
    slope, icpt = np.polyfit(m, cost, 1)
    m_star = (_cost(on) - icpt) / slope if slope > 0 else float(m[-1])
    m_eval = float(np.clip(m_star, m[0], m[-1]))

    def at(name: str) -> float:
        return float(np.interp(m_eval, m, [_m(r, name) for r in unf]))

    interp = {"mae": at("mae"), "ssim": at("ssim")}
    within = [r for r in unf if r["multiplier"] <= m_eval] or unf[:1]
    best = min(within, key=lambda r: _m(r))
    if interp["mae"] < _m(best):
        budget = {**interp, "multiplier": m_eval}
    else:
        budget = {"mae": _m(best), "ssim": _m(best, "ssim"), "multiplier": best["multiplier"]}
    gain = 1.0 - _m(on) / budget["mae"]
    return {
        "temporal": on,
        "multiplier": float(m_star),
        "beyond": bool(m_star > m[-1]),
        "interp": interp,
        "budget": budget,
        "gain": gain,
        "met": gain >= common.FILTER_MIN_GAIN and _m(on, "ssim") > budget["ssim"],
    }


def _rel(a: float | None, b: float | None) -> float | None:
    """a / b − 1, None where b is not positive."""
    return None if a is None or b is None or b <= 0 else a / b - 1.0


def _median(xs) -> float | None:
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def _yes(ok: bool) -> str:
    return "yes" if ok else "**no**"


def _count(oks: list[bool]) -> str:
    return f"{sum(oks)} of {len(oks)}"


# ----------------------------------------------------------------------------------------------
# Report
# ----------------------------------------------------------------------------------------------
def section(result: dict) -> list[str]:
    """The report section (markdown lines) from :func:`run`'s dict."""
    meta = result["meta"]
    cap = meta["temporal_frames"]
    recs = result["scenes"]
    lines = [
        "## Issue 6: temporal accumulation, flicker, animation and feature costs",
        "",
        f"Measured by `benchmarks/quality_temporal.py` at {meta['size'][0]}x{meta['size'][1]} "
        f"({meta['gl_renderer']}) in {meta['seconds'] / 60:.1f} min, against the same "
        f"ray-traced reference ({meta['spp']} rays per pixel, seed 1) and with the same "
        "metrics as above. *Temporal*: `SSOSettings(temporal=True)`, every other setting at its "
        f"default (history cap `temporal_frames` = {cap}); *default*: filters on, temporal "
        "off; *unfiltered*: every band filter off. *Distance to converged*: MAE against the same "
        f"method unfiltered at {meta['converged_samples']} samples per band, the part of the "
        "error that more samples can remove (see the filter section above); the rest is the "
        "estimator's bias against the reference, which neither a filter nor accumulation "
        "removes.",
    ]
    lines += _accumulation_part(result, recs, cap)
    lines += _flicker_part(result, recs, cap)
    lines += _animation_part(result, cap)
    lines += _cost_part(result, recs)
    lines += _verdict_part(result, recs, cap)
    return lines


def _accumulation_tables(meta: dict, recs: list[dict], cap: int, ns: list[int]) -> list[str]:
    """The still camera's MAE / SSIM by frames accumulated, with colour bleeding and the
    distance to converged."""
    lines = [
        "",
        "### Accumulation on a still camera, at equal frame time",
        "",
        f"Aim: at equal frame time, the frame with filtering and temporal accumulation has at "
        f"least {meta['aim_gain']:.0%} lower MAE and a higher SSIM than the unfiltered single "
        "frame, on every scene. An accumulated frame of a still view costs one frame plus the "
        "temporal passes, so the unfiltered frame gets that time as samples: every band's "
        f"samples times m (m = {', '.join(f'{m:g}' for m in meta['multipliers'])}, timed "
        f"interleaved with the temporal frame, {meta['rounds']} rounds of {meta['frames']} "
        "frames, each frame's fastest time), m at equal time from a line fitted through those "
        "costs, and the aim judged against the best unfiltered frame within that time after "
        f"{cap} accumulated frames (the history cap). Combined obscurance, MAE / SSIM:",
        "",
    ]
    rows = []
    for rec in recs:
        row = [
            rec["scene"],
            fmt(_m(_unfiltered_at(rec, 1.0)))
            + " / "
            + fmt(_m(_unfiltered_at(rec, 1.0), "ssim"), 3),
            fmt(_m(_runs(rec, "default")[0]))
            + " / "
            + fmt(_m(_runs(rec, "default")[0], "ssim"), 3),
        ]
        for n in ns:
            r = _temporal_at(rec, n)
            row.append(fmt(_m(r)) + " / " + fmt(_m(r, "ssim"), 3) if r else "–")
        rows.append(row)
    lines += md_table(
        ["scene", "unfiltered", "default", *(f"temporal, {_frames(n)}" for n in ns)], rows
    )
    lines += [
        "",
        "With colour bleeding (`obscurance_rgb`), MAE; and the distance to converged of the "
        "combined obscurance:",
        "",
    ]
    rows = []
    for rec in recs:
        unf, dft = _unfiltered_at(rec, 1.0), _runs(rec, "default")[0]
        t = _temporal_at(rec, cap)
        rows.append(
            [
                rec["scene"],
                fmt(_m(unf, "mae", "obscurance_rgb")),
                fmt(_m(dft, "mae", "obscurance_rgb")),
                fmt(_m(t, "mae", "obscurance_rgb")),
                fmt(unf["distance_to_converged"]),
                fmt(dft["distance_to_converged"]),
                *(
                    fmt(_temporal_at(rec, n)["distance_to_converged"])
                    if _temporal_at(rec, n)
                    else "–"
                    for n in ns
                ),
            ]
        )
    lines += md_table(
        [
            "scene",
            "rgb MAE unfiltered",
            "rgb default",
            f"rgb temporal {cap}",
            "distance unfiltered",
            "default",
            *(f"temporal {n}" for n in ns),
        ],
        rows,
    )
    return lines


def _accumulation_equal_time(recs: list[dict], cap: int) -> list[str]:
    """The accumulated frame against the unfiltered one at equal frame time."""
    lines: list[str] = []
    rows, oks = [], []
    for rec in recs:
        eq = equal_time(rec)
        if eq is None:
            continue
        on, bud = eq["temporal"], eq["budget"]
        oks.append(eq["met"])
        rows.append(
            [
                rec["scene"],
                f"{_runs(rec, 'default')[0]['frame_ms_min']:.1f}",
                f"{_cost(on):.1f}",
                f"{_temporal_ms(on):.1f}",
                f"{_cost(_unfiltered_at(rec, 1.0)):.1f}",
                "< 1 (timing noise)"
                if eq["multiplier"] < 1.0
                else ("≥ " if eq["beyond"] else "") + f"{eq['multiplier']:.2f}",
                fmt(eq["interp"]["mae"]) + " / " + fmt(eq["interp"]["ssim"], 3),
                f"{bud['multiplier']:.2f}: " + fmt(bud["mae"]) + " / " + fmt(bud["ssim"], 3),
                fmt(_m(on)) + " / " + fmt(_m(on, "ssim"), 3),
                pct(-eq["gain"]),
                _yes(eq["met"]),
            ]
        )
    lines += [
        "",
        f"Equal frame time: the aim holds on {_count(oks)} scenes.",
        "",
        *md_table(
            [
                "scene",
                "default frame ms",
                "temporal frame ms",
                "temporal passes ms (median)",
                "unfiltered frame ms",
                "equal-time m",
                "unfiltered at equal time: MAE / SSIM",
                "best unfiltered within the time: m: MAE / SSIM",
                f"temporal, {cap} frames: MAE / SSIM",
                "MAE change",
                "aim met",
            ],
            rows,
        ),
    ]
    return lines


def _accumulation_limit(recs: list[dict], ns: list[int]) -> list[str]:
    """The first frame against the still image, and where accumulation should converge."""
    lines: list[str] = []
    same = [rec["first_frame_is_still_image"] for rec in recs]
    lines += [
        "",
        f"The first accumulated frame is the still image bit for bit on {_count(same)} scenes "
        "(the history starts with the default frame).",
    ]
    limits = [rec for rec in recs if rec.get("flicker")]
    if limits:
        rows = []
        for rec in limits:
            lim = rec["flicker"]["single_filtered_mean"]
            rows.append(
                [
                    rec["scene"],
                    fmt(_m(lim)) + " / " + fmt(_m(lim, "ssim"), 3),
                    fmt(lim["distance_to_converged"]),
                    *(
                        fmt(r["vs_single_mean"]["mae"])
                        + " / "
                        + f"{r['vs_single_mean']['bias']:+.4f}"
                        if (r := _temporal_at(rec, n)) and "vs_single_mean" in r
                        else "–"
                        for n in ns
                    ),
                ]
            )
        lines += [
            "",
            "What accumulation should converge to, on the flicker scenes: the mean of the "
            f"{limits[0]['flicker']['frames']} filtered single frames with the same advancing "
            "pattern (the filter's weights come from the G-buffer, not from the values, so "
            "averaging and filtering commute up to its range clamp). Its error against the "
            "reference (MAE / SSIM) and distance to converged, and the accumulated frame against "
            "it after N frames (MAE / mean signed difference, positive: the accumulation is "
            "brighter):",
            "",
            *md_table(
                [
                    "scene",
                    "mean of single frames: MAE / SSIM",
                    "its distance to converged",
                    *(f"temporal {n} vs that mean" for n in ns),
                ],
                rows,
            ),
        ]
    return lines


def _accumulation_part(result, recs, cap) -> list[str]:
    meta = result["meta"]
    ns = sorted({n for rec in recs for n in rec["ns"]})
    return [
        *_accumulation_tables(meta, recs, cap, ns),
        *_accumulation_equal_time(recs, cap),
        *_accumulation_limit(recs, ns),
    ]


def _flicker_part(result, recs, cap) -> list[str]:
    meta = result["meta"]
    flick = [r for r in recs if r.get("flicker")]
    if not flick:
        return []
    rows, oks = [], []
    for rec in flick:
        fl = rec["flicker"]
        su, sf, acc = fl["single_unfiltered"], fl["single_filtered"], fl["accumulated"]
        ratio = su["mean"] / acc["mean"]
        oks.append(ratio >= meta["aim_flicker"])
        steady = su["steady"] / acc["steady"] if su["steady"] and acc["steady"] else None
        rows.append(
            [
                rec["scene"],
                fmt(su["mean"]),
                fmt(sf["mean"]),
                fmt(acc["mean"]),
                f"{ratio:.1f}",
                _yes(ratio >= meta["aim_flicker"]),
                f"{sf['mean'] / acc['mean']:.1f}",
                "–" if steady is None else f"{steady:.1f}",
            ]
        )
    return [
        "",
        "### Flicker on a still camera",
        "",
        "Mean |O_t − O_t−1| of the combined obscurance over covered pixels, "
        f"{meta['flicker_frames']} frames of a still view whose sample pattern advances every "
        "frame. *Single*: no history "
        "(`temporal_frames` = 1, so the pattern turns but nothing is kept; with temporal off the "
        "pattern would not move at all), unfiltered or with the default filters; *accumulated*: "
        f"temporal on. Aim: at least {meta['aim_flicker']:g} times lower than the unfiltered "
        f"single frames; it holds on {_count(oks)} scenes. *After the cap*: the same over the "
        f"frames after the {cap}th, when the history is full.",
        "",
        *md_table(
            [
                "scene",
                "single, unfiltered",
                "single, filtered",
                "accumulated",
                "ratio to unfiltered",
                "aim met",
                "ratio to filtered",
                "ratio to unfiltered after the cap",
            ],
            rows,
        ),
    ]


def _animation_part(result, cap) -> list[str]:
    anims = result["animations"]
    if not anims:
        return []
    meta = result["meta"]
    lines = [
        "",
        "### Animated scenes",
        "",
        f"Each animation as `obscurances animate NAME` renders it, at {meta['fps']:g} fps from "
        "t = 0 with temporal on (so the history holds every preceding frame); at the frames "
        "listed, the reference traced against that frame's scene and camera, and the same frame "
        "with temporal off (default) and unfiltered. Combined obscurance, MAE / SSIM:",
        "",
    ]
    rows = []
    for a in anims:
        desc = a["camera_path"] + (
            ", moving " + ", ".join(a["moving_parts"]) if a["moving_parts"] else ""
        )
        for fr in a["measured"]:
            m = fr["metrics"]
            on, off = m["temporal"]["obscurance"], m["default"]["obscurance"]
            rows.append(
                [
                    a["animation"],
                    desc,
                    f"{fr['t']:.2f} ({fr['history_frames']})",
                    fmt(m["unfiltered"]["obscurance"]["mae"])
                    + " / "
                    + fmt(m["unfiltered"]["obscurance"]["ssim"], 3),
                    fmt(off["mae"]) + " / " + fmt(off["ssim"], 3),
                    fmt(on["mae"]) + " / " + fmt(on["ssim"], 3),
                    pct(_rel(on["mae"], off["mae"])),
                    f"{on['ssim'] - off['ssim']:+.3f}",
                ]
            )
    lines += md_table(
        [
            "animation",
            "camera, moving",
            "t s (frames so far)",
            "unfiltered",
            "temporal off (default)",
            "temporal on",
            "MAE change, on vs off",
            "SSIM change",
        ],
        rows,
        "lll" + "r" * 5,
    )
    return lines + _ghost_lines([a for a in anims if a.get("ghost")], cap)


def _ghost_lines(ghosts: list[dict], cap: int) -> list[str]:
    """The ghosting table of the animations with a still camera (none: no lines)."""
    if not ghosts:
        return []
    lines = [
        "",
        "Ghosting at disocclusions (still camera): the pixels that show a static part now but "
        "showed a moving one in at least one of the last w frames, pooled over the measured "
        "frames; *excess darkness* = temporal off − temporal on (positive: the accumulated "
        "frame is darker, as a ghost of the moving part's occlusion would make it), and "
        "each against the reference (reference − frame; positive: darker than the truth). "
        "*Control*: static pixels that nothing crossed during the last "
        f"{cap} frames. The off frame is a single frame, so its per-pixel noise enters the "
        "maximum and the 95th percentile; the mean is what a ghost would shift.",
        "",
    ]
    rows = []
    for a in ghosts:
        keys = [f"uncovered_{w}" for w in a["ghost_windows"]] + ["control"]
        for key in keys:
            g = a["ghost"].get(key)
            if not g or not g.get("pixels"):
                continue
            label = "control" if key == "control" else f"uncovered, last {key.split('_')[1]}"
            rows.append(
                [
                    a["animation"],
                    label,
                    f"{g['pixels']:,}",
                    fmt(g["off_minus_on_mean"]),
                    fmt(g["off_minus_on_p95"]),
                    fmt(g["off_minus_on_max"]),
                    fmt(g["ref_minus_off_mean"]),
                    fmt(g["ref_minus_on_mean"]),
                ]
            )
    lines += md_table(
        [
            "animation",
            "pixel set",
            "pixels",
            "excess darkness: mean",
            "95th pct",
            "max",
            "reference − off: mean",
            "reference − on: mean",
        ],
        rows,
        "ll" + "r" * 6,
    )
    return lines


def _cost_part(result, recs) -> list[str]:
    costs = [r for r in recs if r["scene"] in result["meta"]["cost_scenes"]]
    if not costs:
        return []
    meta = result["meta"]
    rows = []
    for rec in costs:
        dft = _runs(rec, "default")[0]
        unf = _unfiltered_at(rec, 1.0)
        tmp = _temporal_at(rec, rec["temporal_frames"])
        pats = {dft["pattern"]: dft, **{r["pattern"]: r for r in _runs(rec, "pattern")}}
        pm = dft["pass_ms"]
        extra = sum(tmp["pass_ms"].get(k, 0.0) - pm.get(k, 0.0) for k in ("gbuffer", "downsample"))
        rows.append(
            [
                rec["scene"],
                f"{rec['triangles']:,}",
                f"{unf['frame_ms']:.1f}",
                f"{dft['frame_ms']:.1f}",
                f"{tmp['frame_ms']:.1f}",
                f"{sum(v for k, v in pm.items() if k.endswith('_filter')):.1f}",
                " / ".join(f"{tmp['pass_ms'].get(f'{b}_temporal', 0.0):.1f}" for b in BANDS),
                f"{extra:+.1f}",
                *(
                    f"{sum(pats[p]['pass_ms'].get(b, 0.0) for b in BANDS):.1f} / "
                    f"{pats[p]['frame_ms']:.1f}"
                    if p in pats
                    else "–"
                    for p in (pt.name.lower() for pt in Pattern)
                ),
            ]
        )
    return [
        "",
        "### Cost of each feature",
        "",
        f"Milliseconds per frame at {meta['size'][0]}x{meta['size'][1]}, medians over "
        f"{meta['rounds']} × {meta['frames']} frames interleaved per scene "
        "(`Renderer.render(timing=True)`: wall clock per pass closed by `ctx.finish()`). On "
        "llvmpipe single frames vary by half their median; differences under about 15 % are "
        "noise. *Filter passes*: the default frame's; *temporal passes* per band; *motion "
        "extra*: what the temporal frame's G-buffer and downsampling cost more than the default "
        "frame's (a still view draws no motion target: its motion is the camera's, made in the "
        "temporal pass; an animation's frames draw one); patterns: the three band passes / the "
        "frame.",
        "",
        *md_table(
            [
                "scene",
                "triangles",
                "unfiltered frame",
                "default frame",
                "temporal frame",
                "filter passes",
                "temporal passes low / mid / high",
                "motion extra",
                *(f"{p.name.lower()}: bands / frame" for p in Pattern),
            ],
            rows,
        ),
    ]


def _frames(n: int) -> str:
    return f"{n} frame" + ("" if n == 1 else "s")


def _scenes(n: int) -> str:
    return f"{n} scene" + ("" if n == 1 else "s")


def _span(xs: list[float], fmt: str = "{:.1f}") -> str:
    lo, hi = fmt.format(min(xs)), fmt.format(max(xs))
    return lo if lo == hi else f"{lo} to {hi}"


def _drift(recs, cap) -> dict | None:
    """The accumulation after twice the cap against the mean of its own single frames (the
    flicker scenes), and that mean's error against the reference."""
    pairs = []
    for rec in recs:
        r = _temporal_at(rec, 2 * cap)
        if rec.get("flicker") and r and "vs_single_mean" in r:
            pairs.append((rec, r, rec["flicker"]["single_filtered_mean"]))
    if not pairs:
        return None
    bias = _median(r["vs_single_mean"]["bias"] for _, r, _ in pairs)
    return {
        "scenes": len(pairs),
        "mae": _median(r["vs_single_mean"]["mae"] for _, r, _ in pairs),
        "bias": bias,
        "drifts": abs(bias) > DRIFT_TOL,
        "vs_own_limit": _median(_rel(_m(r), _m(lim)) for _, r, lim in pairs),
        "limit_vs_default": _median(
            _rel(_m(lim), _m(_runs(rec, "default")[0])) for rec, _, lim in pairs
        ),
    }


def _accumulation_verdict(meta: dict, recs: list[dict], eqs: list, cap: int, drift) -> list[str]:
    """Accumulation at equal frame time, against the unfiltered and the default frame."""
    met = [eq["met"] for _, eq in eqs]
    unf_d = [_unfiltered_at(rec, 1.0)["distance_to_converged"] for rec, _ in eqs]
    unf_mae = [_m(_unfiltered_at(rec, 1.0)) for rec, _ in eqs]
    t_d = [eq["temporal"]["distance_to_converged"] for _, eq in eqs]
    vs_default = [_rel(_m(eq["temporal"]), _m(_runs(rec, "default")[0])) for rec, eq in eqs]
    share = _median(d / e for d, e in zip(unf_d, unf_mae, strict=True) if e > 0)
    change = _median(_rel(a, b) for a, b in zip(t_d, unf_d, strict=True))
    cost = _median(_rel(_cost(eq["temporal"]), _cost(_runs(rec, "default")[0])) for rec, eq in eqs)
    ssim_up = sum(_m(eq["temporal"], "ssim") > eq["budget"]["ssim"] for _, eq in eqs)
    gain = _median(eq["gain"] for _, eq in eqs)
    text = (
        f"**Accumulation at equal frame time.** After {cap} frames the aim holds on "
        f"{_count(met)} scenes: the MAE changes by a median {pct(-gain)} "
        "against the best unfiltered frame within the same time (SSIM higher on "
        f"{ssim_up} of {len(eqs)}), and by a median {pct(_median(vs_default))} against the "
        f"default frame, while a temporal frame costs a median {pct(cost)} more than a "
        f"default one. The distance to converged is a median {share:.0%} of the unfiltered "
        f"frame's MAE, and accumulation changes it by a median {pct(change)}. At best, "
        "accumulation reaches the mean of the per-frame estimate over the turning pattern: "
        f"for `{meta['defaults']['estimator']}`, whose value changes with the sample count, "
        "that is neither the many-sample value nor the reference, so the estimator's own "
        "error stays."
    )
    if drift:
        text += (
            f" On the {_scenes(drift['scenes'])} where that mean was measured, it has a "
            f"median {pct(drift['limit_vs_default'])} MAE against the default frame's (the "
            f"most accumulation could gain there), while after {2 * cap} frames the "
            f"accumulated frame is a median {drift['mae']:.4f} (MAE) from it, with a median "
            f"signed difference of {drift['bias']:+.4f}, and its own MAE a median "
            f"{pct(drift['vs_own_limit'])} from the mean's."
        )
        if drift["drifts"]:
            text += (
                " So the accumulation does not converge to the mean of its own frames: it "
                "drifts " + ("brighter" if drift["bias"] > 0 else "darker") + ", an error "
                "of the temporal pass, not of the estimator."
            )
    return [text, ""]


def _flicker_verdict(meta: dict, recs: list[dict]) -> tuple[list[str], bool | None]:
    """Flicker against the aim; whether it holds everywhere (None: not measured)."""
    lines: list[str] = []
    flick = [r for r in recs if r.get("flicker")]
    flicker_ok = None
    if flick:
        ratios = [
            r["flicker"]["single_unfiltered"]["mean"] / r["flicker"]["accumulated"]["mean"]
            for r in flick
        ]
        ok = [x >= meta["aim_flicker"] for x in ratios]
        flicker_ok = all(ok)
        lines += [
            f"**Flicker.** Accumulation flickers {_span(ratios)} times less than unfiltered "
            f"single frames with the same advancing pattern; the {meta['aim_flicker']:g}× aim "
            f"holds on {_count(ok)} scenes. Steadiness of a sequence of frames of one view (the "
            "viewer, `animate`, `render --frames N`) is what accumulation buys.",
            "",
        ]
    return lines, flicker_ok


def _ghost_text(a: dict) -> str:
    """The uncovered pixels' excess darkness of animation ``a`` against its control and the
    reference (empty where not measured)."""
    w = GHOST_WINDOWS[-1]
    g = (a.get("ghost") or {}).get(f"uncovered_{w}")
    c = (a.get("ghost") or {}).get("control")
    if not (g and g.get("pixels") and c and c.get("pixels")):
        return ""
    excess = g["off_minus_on_mean"] - c["off_minus_on_mean"]
    text = (
        f" On `{a['animation']}`, the excess darkness (off − on) of the "
        f"{g['pixels']:,} pixel-frames uncovered in the last {w} frames averages "
        f"{g['off_minus_on_mean']:+.4f}, against {c['off_minus_on_mean']:+.4f} on the "
        f"control (largest single pixel {g['off_minus_on_max']:.3f}, control "
        f"{c['off_minus_on_max']:.3f}, one frame's noise): "
        + (
            f"{excess:+.4f} beyond the control."
            if excess > GHOST_TOL
            else "no darkness beyond the control's."
        )
    )
    # Darker than off is a ghost only where it is darker than the truth: the pixels
    # beside a box that just moved may still be obscured by it (the reference says).
    tail_on, tail_off = g["ref_minus_on_p95"], g["ref_minus_off_p95"]
    closer = abs(g["ref_minus_on_mean"]) < abs(g["ref_minus_off_mean"])
    text += (
        f" Against the reference there, the accumulated frame is "
        f"{'closer' if closer else 'farther'} on the mean (reference − frame "
        f"{g['ref_minus_on_mean']:+.4f} on, {g['ref_minus_off_mean']:+.4f} off), and "
        f"its 95th percentile of darkness beyond the truth is {tail_on:.4f} against "
        f"{tail_off:.4f} off: "
        + (
            f"a faint ghost in the tail ({tail_on - tail_off:+.4f}): some of these "
            "pixels keep a darkness the present scene does not have."
            if tail_on - tail_off > GHOST_TOL
            else "no ghost."
        )
    )
    return text


def _animation_verdict(result: dict) -> tuple[list[str], tuple[int, int] | None]:
    """Temporal on against off in the animations; (frames better, frames) or None."""
    lines: list[str] = []
    anims = result["animations"]
    anim_better = None
    if anims:
        changes, better = [], []
        for a in anims:
            for fr in a["measured"]:
                on = fr["metrics"]["temporal"]["obscurance"]["mae"]
                off = fr["metrics"]["default"]["obscurance"]["mae"]
                if off > 0:  # a frame with nothing to obscure (an outside wall) says nothing
                    changes.append(on / off - 1.0)
                    better.append(on < off)
        anim_better = (sum(better), len(better))
        text = (
            f"**Animation.** Over {len(changes)} measured frames of {len(anims)} animations (with "
            f"something to obscure), temporal on has the lower MAE against each frame's own "
            f"reference on {sum(better)}"
            + (
                f" (median change {pct(_median(changes))}, from {pct(min(changes))} to "
                f"{pct(max(changes))})."
                if changes
                else "."
            )
        )
        for a in anims:
            text += _ghost_text(a)
        lines += [text, ""]
    return lines, anim_better


def _cost_verdict(meta: dict, recs: list[dict]) -> list[str]:
    """The temporal passes' cost on the cost scenes."""
    lines: list[str] = []
    costs = [r for r in recs if r["scene"] in meta["cost_scenes"]]
    if costs:
        parts = []
        for rec in costs:
            tmp = _temporal_at(rec, rec["temporal_frames"])
            dft = _runs(rec, "default")[0]
            parts.append(
                f"{rec['scene']} {_temporal_ms(tmp):.1f} ms of temporal passes, frame "
                f"{dft['frame_ms']:.1f} → {tmp['frame_ms']:.1f} ms"
            )
        lines += [
            f"**Cost.** At {meta['size'][0]}x{meta['size'][1]} (medians): "
            + "; ".join(parts)
            + ".",
            "",
        ]
    return lines


def _default_verdict(recs, met, drift, flicker_ok, anim_better) -> list[str]:
    """Whether temporal should be on by default, for a single frame and for sequences."""
    lines: list[str] = []
    identical = all(rec["first_frame_is_still_image"] for rec in recs)
    text = "**On by default?** " + (
        "A single `render` frame is the first of an accumulation, identical to the "
        "temporal-off image on every scene, so it would only pay the temporal passes: "
        "`SSOSettings.temporal` stays off for `render`. "
        if identical
        else "The first accumulated frame is not the still image on every scene, as the "
        "renderer promises it is: a bug to fix before any default changes. "
    )
    worse = drift is not None and drift["drifts"]
    anim_worse = anim_better is not None and anim_better[0] * 2 < anim_better[1]
    if flicker_ok and not worse and not anim_worse:
        text += (
            "For sequences of frames (the viewer, `animate`, `render --frames N`) the "
            "flicker aim holds everywhere it was measured and moving scenes lose nothing, "
            "so those accumulate by default (`cli.settings_from_args(sequence=True)`; "
            "`--no-temporal` turns it off)"
            + (
                "."
                if all(met)
                else f", for stability: the accuracy aim at equal frame time holds on "
                f"{_count(met)} scenes only."
            )
        )
    elif flicker_ok:
        text += (
            "For sequences of frames (the viewer, `animate`, `render --frames N`) the "
            "flicker aim holds everywhere it was measured, but "
            + (
                "the accumulation drifts away from the mean of its frames"
                + (" and " if anim_worse else "")
                if worse
                else ""
            )
            + (
                f"moving scenes get worse (lower MAE on {anim_better[0]} of "
                f"{anim_better[1]} animated frames)"
                if anim_worse
                else ""
            )
            + ", so temporal should stay opt-in (`--temporal`) until that is fixed; "
            "steadiness is then worth turning it on for the viewer and `animate`."
        )
    elif flicker_ok is not None:
        text += (
            "The flicker aim does not hold on every scene measured, so temporal should stay "
            "opt-in (`--temporal`) for every use."
        )
    lines += [text]
    return lines


def _verdict_part(result, recs, cap) -> list[str]:
    """One paragraph per aim, every statement read from the numbers."""
    meta = result["meta"]
    eqs = [(rec, equal_time(rec)) for rec in recs]
    eqs = [(rec, eq) for rec, eq in eqs if eq is not None]
    drift = _drift(recs, cap)
    met = [eq["met"] for _, eq in eqs]
    flicker_lines, flicker_ok = _flicker_verdict(meta, recs)
    animation_lines, anim_better = _animation_verdict(result)
    return [
        "",
        "### Verdict",
        "",
        *(_accumulation_verdict(meta, recs, eqs, cap, drift) if eqs else []),
        *flicker_lines,
        *animation_lines,
        *_cost_verdict(meta, recs),
        *(_default_verdict(recs, met, drift, flicker_ok, anim_better) if eqs else []),
    ]


# ----------------------------------------------------------------------------------------------
# Standalone
# ----------------------------------------------------------------------------------------------
def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--size", type=common.size, default=None, help="WxH; default 400x300 (quick 200x150)"
    )
    p.add_argument(
        "--scenes", type=common.words, default=None, help="still-camera scenes; default all"
    )
    common.add_models_argument(p)
    p.add_argument(
        "--flicker-scenes", type=common.words, default=None, help="default: the built-ins"
    )
    p.add_argument("--flicker-frames", type=int, default=None, help=f"default {FLICKER_FRAMES}")
    p.add_argument(
        "--animations", type=common.words, default=None, help=f"default {','.join(ANIMATIONS)}"
    )
    p.add_argument("--fps", type=float, default=None, help=f"default {DEFAULT_FPS:g}")
    p.add_argument("--anim-frames", type=int, default=None, help=f"default {ANIM_FRAMES}")
    p.add_argument(
        "--cost-scenes", type=common.words, default=None, help="default: default, city, sponza"
    )
    p.add_argument("--multipliers", type=common.floats, default=None, help="unfiltered samples x m")
    p.add_argument("--spp", type=int, default=None, help="reference rays per pixel; default 256")
    p.add_argument("--rounds", type=int, default=None, help="timing rounds; default 3")
    p.add_argument("--frames", type=int, default=None, help="timed frames per round; default 2")
    p.add_argument("--threads", type=int, default=2, help="tracing threads; default 2")
    p.add_argument("--quick", action="store_true", help="small check, as quality.py --quick")
    p.add_argument("--out", type=Path, default=None, help="write the .md and .json here")
    p.add_argument(
        "--report-only", action="store_true", help=f"rewrite the .md from <out>/{JSON_FILE}"
    )
    a = p.parse_args(argv)
    quick = {"size": (200, 150), "spp": 64, "rounds": 1, "frames": 1}
    full = {"size": (400, 300), "spp": 256, "rounds": 3, "frames": 2}
    for key, value in (quick if a.quick else full).items():
        if getattr(a, key) is None:
            setattr(a, key, value)
    if a.scenes is None:
        a.scenes = common.found_scenes(a.models)
    return a


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.report_only:
        if args.out is None:
            raise SystemExit("quality_temporal.py: --report-only needs --out")
        result = json.loads((args.out / JSON_FILE).read_text())
    else:
        renderer = Renderer()
        result = run(renderer, args, log=common.log)
        result["meta"].update(
            command=" ".join(["python benchmarks/quality_temporal.py", *(argv or sys.argv[1:])]),
            date=datetime.datetime.now().isoformat(timespec="minutes"),
            machine=f"{platform.machine()}, {os.cpu_count()} CPUs",
            git=git_state(),
        )
    if args.out is not None and not args.report_only:  # the numbers first, whatever follows
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / JSON_FILE).write_text(json.dumps(result, separators=(",", ":")) + "\n")
    text = "\n".join(section(result)) + "\n"
    print(text)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / MD_FILE).write_text(text)
        common.log(f"quality_temporal: wrote {args.out / MD_FILE} and {args.out / JSON_FILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
