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
import json
import sys
import time
from pathlib import Path

import common
import numpy as np
from quality_temporal_report import GHOST_WINDOWS, section
from toolkit import log, read_json, write_json

from obscurances import Renderer, SSOSettings
from obscurances.animation import FixedBoundsScene, Still, animation_for
from obscurances.compare import compare_maps, to_json
from obscurances.loaders import load_scene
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
COST_SCENES = ("default", "city", "sponza")
METRIC_MAPS = ("obscurance", "obscurance_rgb")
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
    """``args`` as :class:`Options`: this module's own options left out (None or absent) at
    their defaults, or at --quick's."""
    quick = bool(getattr(args, "quick", False))
    scenes = tuple(args.scenes)
    # Flicker needs 3 x 60 frames: the built-in scenes (cheap), or the first scene.
    builtin = tuple(s for s in scenes if s not in common.MODELS) or scenes[:1]
    own = {
        "converged_samples": common.CONVERGED_SAMPLES,
        "multipliers": MULTIPLIERS,
        "flicker_scenes": builtin[:1] if quick else builtin,
        "flicker_frames": FLICKER_FRAMES,
        "animations": ANIMATIONS,
        "fps": DEFAULT_FPS,
        "anim_frames": ANIM_FRAMES,
        "cost_scenes": tuple(s for s in COST_SCENES if s in scenes),
    }
    for k, default in own.items():
        value = getattr(args, k, None)
        own[k] = value if value is not None else QUICK.get(k, default) if quick else default
    models = Path(getattr(args, "models", common.MODELS_DIR))
    threads = int(getattr(args, "threads", 2))
    run = {"size": tuple(args.size), "spp": args.spp, "rounds": args.rounds, "frames": args.frames}
    return Options(scenes=scenes, models=models, threads=threads, quick=quick, **run, **own)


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
    scene_name, *flags = name.split(":")
    return animation_for(load_scene(scene_name), *flags)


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
    # The scenes and animations have records of their own; the folder and threads are not
    # what the numbers depend on.
    listed = ("scenes", "models", "threads", "flicker_scenes", "animations")
    result = {
        "meta": {
            **{k: v for k, v in dataclasses.asdict(o).items() if k not in listed},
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
# Standalone
# ----------------------------------------------------------------------------------------------
def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    words = common.words
    common.add_run_arguments(p, "still-camera scenes; default all")
    p.add_argument("--flicker-scenes", type=words, help="default: the built-ins")
    p.add_argument("--flicker-frames", type=int, help=f"default {FLICKER_FRAMES}")
    p.add_argument("--animations", type=words, help=f"default {','.join(ANIMATIONS)}")
    p.add_argument("--fps", type=float, help=f"default {DEFAULT_FPS:g}")
    p.add_argument("--anim-frames", type=int, help=f"default {ANIM_FRAMES}")
    p.add_argument("--cost-scenes", type=words, help="default: default, city, sponza")
    p.add_argument("--multipliers", type=common.floats, help="unfiltered samples x m")
    p.add_argument("--quick", action="store_true", help="small check, as quality.py --quick")
    p.add_argument("--out", type=Path, default=None, help="write the .md and .json here")
    p.add_argument("--report-only", action="store_true", help=f"the .md from <out>/{JSON_FILE}")
    return common.run_defaults(p.parse_args(argv), {}, {})


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.report_only and args.out is None:
        raise SystemExit("quality_temporal.py: --report-only needs --out")
    if args.report_only:
        result = read_json(args.out / JSON_FILE)
    else:
        head = common.record_head()  # at the start: the load before the run
        result = run(Renderer(), args, log=log)
        result["meta"].update(head)
        if args.out is not None:  # the numbers first, whatever follows
            write_json(args.out / JSON_FILE, result, indent=None)
    text = "\n".join(section(result)) + "\n"
    print(text)
    if args.out is not None:
        (args.out / MD_FILE).write_text(text)
        log(f"quality_temporal: wrote {args.out / MD_FILE} and {args.out / JSON_FILE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
