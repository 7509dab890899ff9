"""How close SSO gets to the ray-traced reference, knob by knob, and at what cost.

    python benchmarks/quality.py [--size 400x300] [--scenes default,wall,sponza]
                                 [--sweep-scenes default,cornell] [--quick] [--spp 256]
                                 [--log FILE] [--out docs] [--report-only]

For every scene (built-in: default, wall, city, cornell; from the shared models folder when it
exists: sponza, sibenik, breakfast-room, cornell-box, bunny) the SSO G-buffer of the current
defaults (``SSOSettings()``, read at run time) is rendered once and traced once at ``--spp`` rays
per pixel (:func:`obscurances.trace.trace_reference`). None of the knobs measured here changes
what the reference computes (reaches, transfer function and bleeding stay those of the defaults);
each combination mode only recombines the traced bands. Then a set of configurations is rendered
and compared with :func:`obscurances.compare.compare_maps` (MAE, RMSE, PSNR, SSIM, bias of
``obscurance``, ``obscurance_rgb`` and each band, over the covered pixels):

* ``grid``: estimator x combination mode x samples per band (every band the same count), every
  other knob at its default;
* one-factor-at-a-time sweeps around a *centre*, the paper centre with the estimator set to
  each of ``--sweep-estimators`` (by default both, so that the other estimator's defaults are
  measured too):
  - ``seed``: the centre with other seeds of the sample pattern (the spread of its error is the
    noise floor of every comparison below);
  - ``resolution``: the centre with every filter off, once at the default band resolutions and
    once with every band at full size (issue 4, target 2);
  - ``filter``: the centre (its filters as they are) against every filter off, with the samples
    of the filtered bands multiplied by each of ``--filter-multipliers``, so that the unfiltered
    error can be read at the filtered frame's cost (issue 6); ``filter_band``: a band whose
    filter is off, with radius ``FILTER_TRY``; ``converged``: the same method unfiltered at
    ``--converged-samples`` samples, the limit that more samples or a filter approach (every run
    of that estimator records its ``noise_mae`` distance to it);
  - ``pattern``: each sample pattern;
  - ``angle``: each band's limit angle at each of ``--angles`` (and its default), one band at a
    time;
  - ``angleset`` (the defaults' estimator): the three bands' limit angles together, every
    combination of ``ANGLE_SETS`` (and the defaults), untimed (angles do not change the cost):
    the bands make up for each other in the combined map, so their angles are chosen together;
  - ``samples`` (the defaults' estimator): one band's sample count at each of ``--sample-try``,
    the other bands at their defaults, so that its effect on the combined map is read alone.

The report's "Choosing the defaults" section applies fixed rules to these numbers (an option
replaces the current value only where it is better beyond the seed spread on most scenes, and
the frame may not get dearer), so after the defaults change a re-run checks the new set.

Timing: ``Renderer.render(timing=True, keep_bands=False)`` (wall clock per pass closed by
``ctx.finish()``, as ``obscurances bench``), interleaved over all of a scene's configurations
round by round (``--rounds``; one untimed frame after each switch, then ``--frames`` timed ones).
``frame_ms`` and ``pass_ms`` are medians over the timed frames; ``band_ms`` is the band and
filter passes' sum (the part of the frame the knobs change). The ``*_min`` twins are the fastest
frame's: on a shared machine other load only ever adds time, so the cost comparisons (equal
frame time, a band's cost) use them.

Two more numbers per scene bound what is reachable:

* reference noise: the RMSE of the reference itself, from a second trace at spp / 4 with another
  seed (RMSE² between them = σ²/(spp/4) + σ²/spp, so the reference's RMSE is that / √5);
* height field: the traced obscurance against the depth buffer only (what a perfect screen-space
  method could know) compared with the scene reference: the visibility error no screen-space
  method avoids.

After the scenes, ``benchmarks/quality_temporal.py`` measures temporal accumulation, flicker,
the animated scenes and the cost of each feature (its own docstring; ``--no-temporal`` skips it),
reusing the references traced here; its numbers go to ``result["temporal"]`` and its section
follows the filter's issue 6 section.

Writes ``<out>/quality.md`` (tables, plots, a gallery), ``<out>/bench/quality.json`` (every raw
number) and the images ``<out>/img/quality_*.png``; ``--report-only`` rewrites the report and
plots from the JSON. Nothing in the report is typed by hand.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import enum
import itertools
import json
import math
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import common
import numpy as np
import quality_temporal
from _provenance import git_state, loadavg
from common import (
    CONVERGED_SAMPLES,
    FILTER_MIN_GAIN,
    MULTIRES_MAX_LOSS,
    ROOT,
    all_bands,
    describe,
    fmt,
    geomean,
    load,
    log,
    md_table,
    ms_text,
    paper_centre,
    pct,
)

from obscurances import Renderer, SSOSettings
from obscurances.compare import compare_maps, to_json, write_figures
from obscurances.settings import BANDS, Pattern
from obscurances.trace import combine_bands, trace_reference

ESTIMATORS = ("paper", "hemisphere")
COMBINES = ("product", "min", "mean")
SAMPLES = (4, 8, 16, 32, 64)
PATTERNS = tuple(p.name.lower() for p in Pattern)
ANGLES = (30.0, 45.0, 60.0, 75.0, 90.0)  # plus each band's default
FILTER_MULTIPLIERS = (1.0, 1.5, 2.0, 3.0, 4.0, 6.0)
SEEDS = (1, 2, 3)  # besides the centre's own
# The joint limit-angle grid (degrees), each band's default added: 4 x 5 x 4 frames per scene.
# Around the angles an earlier, finer exploration found best for the combined map (low 35-55,
# mid 45-75, high 45-85); the one-factor ``--angles`` sweep covers 30-90 degrees band by band.
ANGLE_SETS = {
    "low": (35.0, 40.0, 45.0, 50.0),
    "mid": (45.0, 60.0, 65.0, 70.0, 75.0),
    "high": (45.0, 55.0, 65.0, 75.0),
}
SAMPLE_TRY = (4, 8, 12, 16)  # one band at a time, the others at their defaults
ANGLE_SET_ROWS = 8  # rows of the joint angle table in the report
SSIM_TOL = 0.01  # a band's choice may not lose more SSIM than this against the current one
FILTER_TRY = 2  # filter radius tried on a band whose default is off (2 cancels the 4x4 tile)
METRIC_MAPS = ("low", "mid", "high", "obscurance", "obscurance_rgb")
NOISE_MAPS = ("low", "mid", "high", "obscurance")
JSON_NAME = Path("bench") / "quality.json"
SUMMARY_NAME = Path("bench") / "quality_verdicts.json"  # what docs/performance.md quotes
JSON_DIGITS = 6  # significant digits of the raw record's floats
# Each scene's traced reference (mask and combined maps), kept for quality_temporal.run: the
# same camera and G-buffer of the same defaults, so it need not trace them again.
REFERENCES: dict[str, dict] = {}


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "--size", type=common.size, default=None, help="WxH; default 400x300 (quick 200x150)"
    )
    p.add_argument(
        "--scenes", type=common.words, default=None, help="comma list; default all found"
    )
    p.add_argument(
        "--sweep-scenes",
        type=common.words,
        default=None,
        help="scenes that also get the one-factor sweeps; default all of --scenes",
    )
    common.add_models_argument(p)
    p.add_argument("--estimators", type=common.words, default=ESTIMATORS, help="grid estimators")
    p.add_argument("--combines", type=common.words, default=COMBINES, help="grid combination modes")
    p.add_argument("--samples", type=common.ints, default=None, help="grid; default 4,8,16,32,64")
    p.add_argument(
        "--sweep-estimators",
        type=common.words,
        default=ESTIMATORS,
        help="the sweeps' centres: the defaults with each of these estimators",
    )
    p.add_argument(
        "--angles", type=common.floats, default=ANGLES, help="limit angles (deg) per band"
    )
    p.add_argument("--patterns", type=common.words, default=PATTERNS)
    p.add_argument("--filter-multipliers", type=common.floats, default=FILTER_MULTIPLIERS)
    p.add_argument("--seeds", type=common.ints, default=SEEDS, help="extra seeds of the centre")
    p.add_argument(
        "--sample-try",
        type=common.ints,
        default=SAMPLE_TRY,
        help="one band's samples at a time (the others at their defaults)",
    )
    p.add_argument("--no-angle-sets", action="store_true", help="skip the joint limit-angle grid")
    p.add_argument("--converged-samples", type=int, default=CONVERGED_SAMPLES)
    p.add_argument(
        "--alternative",
        action="append",
        default=[],
        metavar="LABEL:CHANGES",
        help="also measure the defaults with these changes on every scene and set them against "
        "the defaults in the summary, e.g. 'previous:mid.angle=65,mid.samples=12,high.angle=80' "
        "(repeatable; BAND.FIELD or FIELD = value)",
    )
    p.add_argument("--spp", type=int, default=None, help="reference rays per pixel; default 256")
    p.add_argument("--rounds", type=int, default=None, help="timing rounds; default 3")
    p.add_argument("--frames", type=int, default=None, help="timed frames per round; default 2")
    p.add_argument("--threads", type=int, default=2, help="tracing threads; default 2")
    p.add_argument("--no-heightfield", action="store_true", help="skip the height-field trace")
    p.add_argument("--no-noise", action="store_true", help="skip the reference-noise trace")
    p.add_argument(
        "--quick",
        action="store_true",
        help="small check: 200x150, spp 64, samples 4,16,64, 1 round of 1 frame, and the "
        "temporal measurements' quick set (explicit flags win)",
    )
    p.add_argument(
        "--no-temporal",
        action="store_true",
        help="skip the temporal measurements (benchmarks/quality_temporal.py)",
    )
    p.add_argument("--out", type=Path, default=ROOT / "docs", help="report folder; default docs/")
    p.add_argument("--log", type=Path, default=None, help="also append progress to this file")
    p.add_argument(
        "--report-only",
        action="store_true",
        help="rewrite the report from <out>/bench/quality.json",
    )
    a = p.parse_args(argv)
    quick = {"size": (200, 150), "spp": 64, "samples": (4, 16, 64), "rounds": 1, "frames": 1}
    full = {"size": (400, 300), "spp": 256, "samples": SAMPLES, "rounds": 3, "frames": 2}
    for key, value in (quick if a.quick else full).items():
        if getattr(a, key) is None:
            setattr(a, key, value)
    if a.scenes is None:
        a.scenes = common.found_scenes(a.models)
    if a.sweep_scenes is None:
        a.sweep_scenes = a.scenes
    return a


# ----------------------------------------------------------------------------------------------
# Configurations
# ----------------------------------------------------------------------------------------------
@dataclasses.dataclass
class Config:
    """One rendered configuration and the studies it belongs to (deduplicated by settings)."""

    settings: SSOSettings
    label: str
    studies: list[dict]
    timed: bool = True


def parse_alternative(text: str) -> tuple[str, str]:
    label, sep, spec = text.partition(":")
    if not sep or not label.strip() or not spec.strip():
        raise SystemExit(f"quality.py: --alternative '{text}' is not LABEL:FIELD=VALUE,...")
    return label.strip(), spec.strip()


def apply_changes(base: SSOSettings, spec: str) -> SSOSettings:
    """``base`` with ``spec`` ('mid.angle=65,estimator=hemisphere') applied, values typed like
    the fields they replace."""

    def typed(current, text: str):
        if isinstance(current, bool):
            return text.lower() in ("1", "true", "yes", "on")
        if isinstance(current, enum.IntEnum) or isinstance(current, str):
            return text
        if isinstance(current, int):
            return int(text)
        return float(text)

    s = base
    for item in spec.split(","):
        key, sep, value = (t.strip() for t in item.partition("="))
        if not sep:
            raise SystemExit(f"quality.py: '{item}' in --alternative is not FIELD=VALUE")
        if "." in key:
            band, name = key.split(".", 1)
            s = s.replace_band(band, **{name: typed(getattr(s.band(band), name), value)})
        else:
            s = s.replace(**{key: typed(getattr(s, key), value)})
    return s.validate()


def grid_settings(base: SSOSettings, estimator: str, combine: str, samples: int) -> SSOSettings:
    return all_bands(base.replace(estimator=estimator, combine=combine), samples=int(samples))


class _Configs:
    """Configurations by settings, each rendered once with every study it serves."""

    def __init__(self) -> None:
        self.by_key: dict[str, Config] = {}

    def add(self, s: SSOSettings, label: str, study: dict, timed: bool = True) -> None:
        s = s.validate()
        key = s.to_json()
        if key not in self.by_key:
            self.by_key[key] = Config(s, label, [], timed)
        self.by_key[key].studies.append(study)
        self.by_key[key].timed |= timed


def _grid_studies(add, base: SSOSettings, args) -> None:
    """The grid (estimator x combination x samples), the centre and the ``--alternative``s."""
    for est in args.estimators:
        for comb in args.combines:
            for n in args.samples:
                add(
                    grid_settings(base, est, comb, n),
                    f"{est}/{comb}/{n}",
                    {"study": "grid", "estimator": est, "combine": comb, "samples": int(n)},
                )
    d = base.estimator.name.lower()
    add(base, f"{d} centre", {"study": "centre", "center": d})
    for text in args.alternative:
        label, spec = parse_alternative(text)
        add(
            apply_changes(base, spec), label, {"study": "alternative", "label": label, "spec": spec}
        )


def _noise_studies(add, c: SSOSettings, est: str, args) -> None:
    """Around centre ``c``: the seeds, the band resolutions, the filters against more samples
    and the converged limit (every filter off)."""
    add(c, f"{est} centre", {"study": "centre", "center": est})
    add(c, f"{est} centre", {"study": "seed", "center": est, "value": c.seed})
    for seed in args.seeds:
        add(
            c.replace(seed=seed),
            f"{est} seed {seed}",
            {"study": "seed", "center": est, "value": seed},
        )
    off = all_bands(c, filter_radius=0)
    add(off, f"{est} filters off", {"study": "resolution", "center": est, "value": "multi"})
    add(
        all_bands(off, resolution=1),
        f"{est} filters off, full size",
        {"study": "resolution", "center": est, "value": "full"},
    )
    add(c, f"{est} centre", {"study": "filter", "center": est, "value": "on"})
    for m in args.filter_multipliers:
        s = off
        for b in BANDS:
            if c.band(b).filter_radius > 0:
                s = s.replace_band(b, samples=min(256, round(c.band(b).samples * m)))
        add(
            s,
            f"{est} filters off, samples x{m:g}",
            {"study": "filter", "center": est, "value": m},
        )
    for b in BANDS:  # a band whose filter is off by default, with one
        if c.band(b).filter_radius == 0:
            add(
                c.replace_band(b, filter_radius=FILTER_TRY),
                f"{est} {b} filter {FILTER_TRY}",
                {"study": "filter_band", "center": est, "band": b, "value": FILTER_TRY},
            )
    add(
        all_bands(off, samples=int(args.converged_samples)),
        f"{est} filters off, {args.converged_samples} samples",
        {"study": "converged", "center": est, "value": int(args.converged_samples)},
        timed=False,
    )


def _knob_studies(add, c: SSOSettings, est: str, args) -> None:
    """Around centre ``c``: each sample pattern and each band's limit angle."""
    for pat in args.patterns:
        add(
            c.replace(pattern=pat),
            f"{est} pattern {pat}",
            {"study": "pattern", "center": est, "value": pat},
        )
    for b in BANDS:
        for a in sorted({*args.angles, c.band(b).angle}):
            add(
                c.replace_band(b, angle=float(a)),
                f"{est} {b} angle {a:g}",
                {"study": "angle", "center": est, "band": b, "value": float(a)},
            )


def _sample_studies(add, c: SSOSettings, est: str, args) -> None:
    """Each band's sample count alone, at the centre's seed and the extra seeds (those
    untimed): a sample count moves the error by about as much as the seed does, so the rule
    reads seed means."""
    for b in BANDS:
        for n in sorted({*args.sample_try, c.band(b).samples}):
            for seed in (c.seed, *args.seeds):
                add(
                    c.replace_band(b, samples=int(n)).replace(seed=seed),
                    f"{est} {b} samples {n}, seed {seed}",
                    {"study": "samples", "center": est, "band": b, "value": int(n), "seed": seed},
                    timed=seed == c.seed,
                )


def _angle_set_studies(add, c: SSOSettings, est: str) -> None:
    """The three limit angles together, every combination of ANGLE_SETS (untimed)."""
    grids = [sorted({*ANGLE_SETS[b], c.band(b).angle}) for b in BANDS]
    for angles in itertools.product(*grids):
        s = c
        for b, a in zip(BANDS, angles, strict=True):
            s = s.replace_band(b, angle=float(a))
        add(
            s,
            f"{est} angles " + "/".join(f"{a:g}" for a in angles),
            {"study": "angleset", "center": est, "angles": [float(a) for a in angles]},
            timed=False,
        )


def build_configs(base: SSOSettings, args, sweeps: bool) -> list[Config]:
    """Every configuration of a scene, each settings once, with the studies it serves."""
    configs = _Configs()
    _grid_studies(configs.add, base, args)
    if sweeps:
        d = base.estimator.name.lower()
        for est in args.sweep_estimators:
            c = base.replace(estimator=est)
            _noise_studies(configs.add, c, est, args)
            _knob_studies(configs.add, c, est, args)
            if est != d:
                continue
            _sample_studies(configs.add, c, est, args)
            if not args.no_angle_sets:
                _angle_set_studies(configs.add, c, est)
    return list(configs.by_key.values())


# ----------------------------------------------------------------------------------------------
# Measuring
# ----------------------------------------------------------------------------------------------
def reference_for(ref_arrays: dict, base: SSOSettings, combine: str) -> dict:
    """The traced arrays with the combined maps recombined in ``combine`` mode."""
    band4 = {
        b: np.concatenate([ref_arrays[f"{b}_rgb"], ref_arrays[b][:, :, None]], axis=2)
        for b in BANDS
    }
    comb = combine_bands(band4, base.replace(combine=combine))
    mask = ref_arrays["mask"]
    out = dict(ref_arrays)
    out["obscurance"] = np.where(mask, comb[:, :, 3], 1.0).astype(np.float32)
    out["obscurance_rgb"] = np.where(mask[:, :, None], comb[:, :, :3], 1.0).astype(np.float32)
    return out


def _trace(name: str, scene, gmaps, base: SSOSettings, args):
    """The scene reference at ``args.spp``, kept in REFERENCES for quality_temporal.run."""
    ref = trace_reference(scene, gmaps, base, spp=args.spp, seed=1, threads=args.threads)
    log(
        f"[{name}]   {ref.rays:,} rays in {ref.seconds:.1f} s = "
        f"{ref.rays_per_second / 1e6:.2f} M rays/s"
    )
    ref_arrays = ref.arrays()
    REFERENCES[name] = {
        "spp": ref.spp,
        **{k: ref_arrays[k] for k in ("mask", "obscurance", "obscurance_rgb")},
    }
    return ref, ref_arrays


def _occlusion(refs: dict[str, dict], mask: np.ndarray) -> dict:
    """How much each reference map is obscured (mean 1 − W over covered pixels): the scale that
    makes errors against different combination modes' references comparable."""
    return {
        c: {k: float((1.0 - np.asarray(r[k], np.float64))[mask].mean()) for k in METRIC_MAPS}
        for c, r in refs.items()
    }


def _reference_noise(name: str, scene, gmaps, base: SSOSettings, ref: dict, args) -> dict:
    """Per map, the RMSE of the reference itself, from a second trace at spp / 4."""
    low_spp = max(1, args.spp // 4)
    noisy = trace_reference(scene, gmaps, base, spp=low_spp, seed=2, threads=args.threads)
    m = compare_maps(noisy.arrays(), ref)
    # RMSE(noisy − ref)² = σ²/low + σ²/spp, so the reference's σ/√spp = RMSE / √(1 + spp/low).
    factor = 1.0 / np.sqrt(1.0 + args.spp / low_spp)
    noise = {k: m[k]["rmse"] * factor for k in METRIC_MAPS}
    log(f"[{name}]   reference noise (RMSE of obscurance) {noise['obscurance']:.4f}")
    return noise


def _heightfield(name: str, scene, gmaps, base: SSOSettings, ref: dict, args) -> dict:
    """The depth buffer's height field traced and compared with the scene reference."""
    hf = trace_reference(
        scene, gmaps, base, spp=args.spp, seed=1, heightfield=True, threads=args.threads
    )
    out = {
        "triangles": hf.triangles,
        "seconds": hf.seconds,
        "metrics": compare_maps(hf.arrays(), ref),
    }
    mae = out["metrics"]["obscurance"]["mae"]
    log(f"[{name}]   height field vs scene: obscurance MAE {mae:.4f}")
    return out


def _gallery(name: str, maps, ref: dict, args, img_dir: Path) -> list[str]:
    """The centre's maps beside the reference's, as images under ``img_dir``."""
    paths = []
    with tempfile.TemporaryDirectory() as tmp:
        for p in write_figures(
            maps,
            ref,
            tmp,
            names=("obscurance", "obscurance_rgb"),
            labels=("SSO defaults", f"reference {args.spp} spp"),
        ):
            dst = img_dir / f"quality_{name}_{p.stem.replace('_compare', '')}.png"
            shutil.move(str(p), dst)
            shrink_png(dst)
            paths.append(str(dst.relative_to(args.out)))
    return paths


def _measure(c: Config, maps, ref: dict, base: SSOSettings, converged: dict) -> dict:
    """The run record of configuration ``c`` drawn as ``maps``; a converged run's maps go into
    ``converged``, and every run of that estimator gets its ``noise_mae`` distance to them."""
    s = c.settings
    run = {
        "label": c.label,
        "studies": c.studies,
        **describe(s),
        "metrics": compare_maps(maps, ref),
    }
    est = s.estimator.name.lower()
    for t in c.studies:
        if t["study"] == "converged":
            converged[t["center"]] = {k: getattr(maps, k) for k in NOISE_MAPS}
    if est in converged and s.combine == base.combine:
        run["noise_mae"] = {
            est: {
                k: float(np.abs(getattr(maps, k) - converged[est][k])[maps.mask].mean())
                for k in NOISE_MAPS
            }
        }
    return run


def _measure_configs(name, renderer, camera, configs, refs, base, args, img_dir, record) -> list:
    """Render and compare every configuration (into ``record``: its runs, and the gallery of
    the centre); returns the (config, run) pairs to time."""
    converged: dict[str, dict] = {}
    runs: list[tuple[Config, dict]] = []
    default_key = base.to_json()
    for i, c in enumerate(configs, 1):
        s = c.settings
        renderer.render(camera, s, args.size)
        maps = renderer.read_maps(s)
        ref = refs[s.combine.name.lower()]
        run = _measure(c, maps, ref, base, converged)
        record["runs"].append(run)
        runs.append((c, run))
        o = run["metrics"]["obscurance"]
        log(
            f"[{name}] {i}/{len(configs)} {c.label:40s} MAE {o['mae']:.4f} RMSE {o['rmse']:.4f} "
            f"SSIM {o['ssim']:.3f} bias {o['bias']:+.4f}"
        )
        if s.to_json() == default_key:
            record["gallery"] = _gallery(name, maps, ref, args, img_dir)
    return runs


def run_scene(name: str, args, renderer: Renderer, img_dir: Path) -> dict:
    """Trace scene ``name``'s reference and measure and time its configurations."""
    size = args.size
    t0 = time.perf_counter()
    scene, camera = load(name, args.models, size)
    renderer.set_scene(scene)
    base = paper_centre().validate()
    renderer.render(camera, base, size)
    gmaps = renderer.read_maps(base)
    coverage = float(gmaps.mask.mean())
    log(
        f"[{name}] {scene.triangle_count:,} triangles, coverage {coverage:.0%}; tracing the "
        f"reference at {args.spp} spp ..."
    )
    ref, ref_arrays = _trace(name, scene, gmaps, base, args)
    combines = sorted({*args.combines, base.combine.name.lower()})
    refs = {c: reference_for(ref_arrays, base, c) for c in combines}
    sweeps = name in args.sweep_scenes
    record = {
        "scene": name,
        "triangles": scene.triangle_count,
        "coverage": coverage,
        "sweeps": sweeps,
        "camera": {"eye": camera.eye, "target": camera.target, "fov": camera.fov},
        "settings": json.loads(base.resolved(scene.diagonal).to_json()),
        "diagonal": float(scene.diagonal),
        "reference": {
            "spp": ref.spp,
            "rays": ref.rays,
            "seconds": ref.seconds,
            "build_seconds": ref.build_seconds,
            "rays_per_second": ref.rays_per_second,
            "occlusion": _occlusion(refs, np.asarray(ref_arrays["mask"], bool)),
        },
        "runs": [],
    }
    base_ref = refs[base.combine.name.lower()]
    if not args.no_noise:
        record["reference"]["noise_rmse"] = _reference_noise(
            name, scene, gmaps, base, base_ref, args
        )
    if not args.no_heightfield:
        record["heightfield"] = _heightfield(name, scene, gmaps, base, base_ref, args)
    # The converged runs first: every run of the same estimator is also compared with them
    # (``noise_mae``: the part of its error that more samples or a filter can remove).
    configs = sorted(
        build_configs(base, args, sweeps),
        key=lambda c: not any(t["study"] == "converged" for t in c.studies),
    )
    runs = _measure_configs(name, renderer, camera, configs, refs, base, args, img_dir, record)
    log(f"[{name}] timing {sum(c.timed for c in configs)} configurations, {args.rounds} rounds ...")
    common.time_configs(
        renderer,
        camera,
        size,
        [(c.settings, r) for c, r in runs if c.timed],
        args.rounds,
        args.frames,
    )
    record["loadavg_after"] = loadavg()
    record["seconds"] = time.perf_counter() - t0
    log(f"[{name}] done in {record['seconds']:.0f} s")
    return record


# ----------------------------------------------------------------------------------------------
# Reading the record
# ----------------------------------------------------------------------------------------------
def find(rec: dict, study: str, **match) -> list[dict]:
    """Runs of ``rec`` tagged with ``study`` whose tag has every key=value of ``match``."""
    out = []
    for run in rec["runs"]:
        for tag in run["studies"]:
            if tag["study"] == study and all(tag.get(k) == v for k, v in match.items()):
                out.append((tag, run))
                break
    return out


def one(rec: dict, study: str, **match) -> dict | None:
    hits = find(rec, study, **match)
    return hits[0][1] if hits else None


def band_cost(run: dict) -> float:
    """The band and filter passes' ms of a run for cost comparisons: the fastest timed frame's
    (the machine is shared, and other load only ever adds time), the median where older
    records have no minimum."""
    return run.get("band_ms_min", run["band_ms"])


def pass_cost(run: dict, name: str) -> float:
    """One pass's ms for cost comparisons (its fastest timed frame; see :func:`band_cost`)."""
    return run.get("pass_ms_min", run["pass_ms"]).get(name, 0.0)


def metric(run: dict | None, name: str = "mae", map_name: str = "obscurance") -> float | None:
    if run is None:
        return None
    return run["metrics"][map_name][name]


def defaults_run(rec: dict, result: dict) -> dict | None:
    """The run of the paper centre (the centre whose estimator is the default's)."""
    return one(rec, "centre", center=result["meta"]["defaults"]["estimator"])


def _seed_mean_noise(recs: list[dict], center: str) -> tuple[float, int]:
    """The noise of a difference between two seed means of the geometric-mean combined MAE:
    the standard deviation over the centre's seeds of that geometric mean, relative to its mean,
    times √(2 / n) for two means of n seeds each; and n. (0, 1) without seed runs."""
    per_seed: dict[int, list[float]] = {}
    for rec in recs:
        for tag, run in find(rec, "seed", center=center):
            per_seed.setdefault(tag["value"], []).append(metric(run))
    means = [geomean(v) for v in per_seed.values() if len(v) == len(recs)]
    if len(means) < 2:
        return 0.0, 1
    sigma = statistics.stdev(means) / statistics.mean(means)
    return sigma * math.sqrt(2.0 / len(means)), len(means)


def seed_spread(rec: dict, center: str, name: str = "mae", map_name: str = "obscurance"):
    vals = [metric(r, name, map_name) for _, r in find(rec, "seed", center=center)]
    return (max(vals) - min(vals)) if len(vals) > 1 else None


def equal_time(rec: dict, center: str, map_name: str = "obscurance") -> dict | None:
    """The unfiltered error at the filtered centre's band cost.

    The band+filter cost of the unfiltered runs is fitted as a line in the sample multiplier m
    (a pass costs a fixed part plus a part per sample); m* = where that line reaches the filtered
    centre's cost, and the unfiltered metrics are interpolated piecewise linearly in m. Where m*
    is beyond the largest multiplier measured, that one is used (which favours the unfiltered)."""
    on = one(rec, "filter", center=center, value="on")
    unf = sorted(
        ((t["value"], r) for t, r in find(rec, "filter", center=center) if t["value"] != "on"),
        key=lambda x: x[0],
    )
    if on is None or len(unf) < 2 or "band_ms" not in on:
        return None
    m = np.array([u[0] for u in unf], float)
    cost = np.array([band_cost(u[1]) for u in unf], float)
    slope, icpt = np.polyfit(m, cost, 1)
    target = band_cost(on)
    m_star = (target - icpt) / slope if slope > 0 else float(m[-1])
    beyond = m_star > m[-1]
    m_eval = float(np.clip(m_star, m[0], m[-1]))

    def at(name):
        return float(np.interp(m_eval, m, [u[1]["metrics"][map_name][name] for u in unf]))

    same = unf[0][1] if unf[0][0] == 1.0 else None
    # The unfiltered frame may also spend less than the budget: the best run within it.
    within = [(k, r) for k, r in unf if k <= m_eval] or unf[:1]
    best_m, best = min(within, key=lambda x: x[1]["metrics"][map_name]["mae"])
    interp = {"mae": at("mae"), "ssim": at("ssim"), "rmse": at("rmse")}
    if interp["mae"] < best["metrics"][map_name]["mae"]:
        budget = {**interp, "multiplier": m_eval}
    else:
        budget = {k: best["metrics"][map_name][k] for k in ("mae", "ssim", "rmse")}
        budget["multiplier"] = float(best_m)
    return {
        "filtered": on,
        "same_samples": same,
        "multiplier": float(m_star),
        "multiplier_used": m_eval,
        "beyond": bool(beyond),
        "fit": [float(icpt), float(slope)],
        **interp,
        "budget": budget,
    }


# ----------------------------------------------------------------------------------------------
# Plots
# ----------------------------------------------------------------------------------------------
def shrink_png(path: Path) -> None:
    """Rewrite a figure as a 256-colour palette PNG (a third of the bytes; figures only)."""
    from PIL import Image

    with Image.open(path) as img:
        small = img.convert("RGB").quantize(256, method=Image.Quantize.MEDIANCUT)
    small.save(path, optimize=True)


def _figure(w, h):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=90, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def plot_scene(record: dict, img_dir: Path) -> Path:
    fig = _figure(11, 4)
    ax_n, ax_t = fig.subplots(1, 2)
    styles = {"product": "-", "min": "--", "mean": ":"}
    colors = {"paper": "tab:blue", "hemisphere": "tab:orange"}
    groups: dict[tuple[str, str], list[dict]] = {}
    for tag, run in find(record, "grid"):
        groups.setdefault((tag["estimator"], tag["combine"]), []).append((tag["samples"], run))
    for (est, comb), runs in groups.items():
        runs = sorted(runs, key=lambda r: r[0])
        x = [n for n, _ in runs]
        t = [r.get("frame_ms", math.nan) for _, r in runs]
        y = [r["metrics"]["obscurance"]["mae"] for _, r in runs]
        kw = {"color": colors.get(est), "linestyle": styles.get(comb, "-"), "marker": "o"}
        ax_n.plot(x, y, label=f"{est}, {comb}", **kw)
        ax_t.plot(t, y, label=f"{est}, {comb}", **kw)
    for ax in (ax_n, ax_t):
        hf = record.get("heightfield")
        if hf:
            mae = hf["metrics"]["obscurance"]["mae"]
            ax.axhline(mae, color="black", linewidth=0.8, linestyle="-.", label="height field")
        ax.set_ylabel("MAE of the combined obscurance")
        ax.grid(True, alpha=0.3)
    ax_n.set_xscale("log", base=2)
    ax_n.set_xlabel("samples per pixel per band")
    ax_t.set_xlabel("frame time, ms (median)")
    ax_n.set_title(f"{record['scene']}: error vs samples")
    ax_t.set_title(f"{record['scene']}: error vs time")
    ax_t.legend(fontsize=8)
    path = img_dir / f"quality_{record['scene']}_error.png"
    fig.savefig(path)
    shrink_png(path)
    return path


def plot_sweeps(result: dict, center: str, img_dir: Path) -> Path | None:
    """Per band: that band's MAE against its limit angle, relative to its default angle; and the
    filter: combined MAE against band cost, unfiltered curve and filtered point, per scene."""
    recs = [r for r in result["scenes"] if r.get("sweeps")]
    if not recs:
        return None
    fig = _figure(15, 3.8)
    axes = fig.subplots(1, 4)
    cmap = __import__("matplotlib").colormaps["tab10"]
    dflt = result["meta"]["defaults"]["bands"]
    for i, rec in enumerate(recs):
        col = cmap(i % 10)
        for ax, b in zip(axes[:3], BANDS, strict=True):
            pts = sorted((t["value"], r) for t, r in find(rec, "angle", center=center, band=b))
            ref = [metric(r, "mae", b) for a, r in pts if a == dflt[b]["angle"]]
            if not pts or not ref:
                continue
            ax.plot(
                [a for a, _ in pts],
                [metric(r, "mae", b) / ref[0] for _, r in pts],
                marker="o",
                color=col,
                label=rec["scene"],
            )
        eq = equal_time(rec, center)
        if eq:
            unf = sorted(
                (t["value"], r) for t, r in find(rec, "filter", center=center) if t["value"] != "on"
            )
            base = eq["filtered"]
            axes[3].plot(
                [band_cost(r) / band_cost(base) for _, r in unf],
                [metric(r) / metric(base) for _, r in unf],
                marker="o",
                color=col,
                label=rec["scene"],
            )
            axes[3].plot([1.0], [1.0], marker="*", markersize=14, color=col)
    for ax, b in zip(axes[:3], BANDS, strict=True):
        ax.axvline(dflt[b]["angle"], color="gray", linewidth=0.8)
        ax.set_title(f"{b} band: MAE vs limit angle")
        ax.set_xlabel("limit angle, degrees")
        ax.set_ylabel(f"{b} MAE / at the default angle")
        ax.grid(True, alpha=0.3)
    axes[3].set_title("filters off, samples x m (lines) vs on (stars)")
    axes[3].set_xlabel("band + filter ms / filtered defaults'")
    axes[3].set_ylabel("combined MAE / filtered defaults'")
    axes[3].grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    path = img_dir / f"quality_sweeps_{center}.png"
    fig.savefig(path)
    shrink_png(path)
    return path


# ----------------------------------------------------------------------------------------------
# Report
# ----------------------------------------------------------------------------------------------
def defaults_text(d: dict) -> list[str]:
    lines = [
        "The package's default is the horizon estimator, chosen in \"Estimators against both "
        "references\" above; this report tunes the paper's estimator around its centre, the "
        "f9b8da4 default (`--preset paper` with the bands at 1/4, 1/2, 1 and filtered 3, 2, 0): "
        f"estimator `{d['estimator']}`, combination `{d['combine']}`, "
        f"pattern `{d['pattern']}`, seed {d['seed']}.",
        "",
    ]
    rows = [
        [
            b,
            f"{d['bands'][b]['angle']:g}°",
            f"{d['bands'][b]['samples']}",
            f"1/{d['bands'][b]['resolution']}",
            f"{d['bands'][b]['filter_radius']}",
            f"{d['bands'][b]['dmax']:g}",
        ]
        for b in BANDS
    ]
    return lines + md_table(
        ["band", "limit angle", "samples", "resolution", "filter radius", "d_max (× diagonal)"],
        rows,
    )


def summary_section(result: dict) -> list[str]:
    d = result["meta"]["defaults"]
    lines = [
        "## The paper centre against the reference",
        "",
        f"Combined maps (`obscurance`, and `obscurance_rgb` with colour bleeding) of the defaults "
        f"above. *Seed spread*: max − min MAE over the centre and seeds "
        f"{', '.join(str(s) for s in result['meta']['seeds'])} of the sample pattern, the noise "
        "floor of every difference in this report (scenes without the sweeps have none). "
        "*Reference noise*: the reference's own RMSE. *Height field*: MAE of a perfect "
        "screen-space method (rays against the depth buffer) against the scene reference.",
        "",
    ]
    rows = []
    for rec in result["scenes"]:
        r = defaults_run(rec, result)
        if r is None:  # a scene without sweeps: the grid run with the defaults' knobs, if any
            continue
        o, c = r["metrics"]["obscurance"], r["metrics"]["obscurance_rgb"]
        hf = rec.get("heightfield", {}).get("metrics", {}).get("obscurance", {})
        rows.append(
            [
                rec["scene"],
                fmt(o["mae"]),
                fmt(o["rmse"]),
                fmt(o["ssim"], 3),
                f"{o['bias']:+.4f}",
                fmt(c["mae"]),
                fmt(c["ssim"], 3),
                ms_text(r),
                fmt(seed_spread(rec, d["estimator"])),
                fmt(rec["reference"].get("noise_rmse", {}).get("obscurance")),
                fmt(hf.get("mae")),
            ]
        )
    lines += md_table(
        [
            "scene",
            "MAE",
            "RMSE",
            "SSIM",
            "bias",
            "rgb MAE",
            "rgb SSIM",
            "ms",
            "seed spread",
            "ref. noise",
            "height field MAE",
        ],
        rows,
    )
    return lines


def alternatives_section(result: dict) -> list[str]:
    """Each ``--alternative`` set against the paper centre, scene by scene."""
    meta = result["meta"]
    est = meta["defaults"]["estimator"]
    lines = []
    for alt in meta.get("alternatives", []):
        label = alt["label"]
        rows = []
        for rec in result["scenes"]:
            a, c = one(rec, "alternative", label=label), defaults_run(rec, result)
            if a is None or c is None:
                continue

            def rel(run, m, k="mae", c=c):
                return pct(metric(run, k, m) / metric(c, k, m) - 1.0)

            rows.append(
                [
                    rec["scene"],
                    f"{fmt(metric(a))} ({rel(a, 'obscurance')})",
                    f"{fmt(metric(a, 'mae', 'obscurance_rgb'))} ({rel(a, 'obscurance_rgb')})",
                    f"{fmt(metric(a, 'ssim'), 3)} / {fmt(metric(c, 'ssim'), 3)}",
                    f"{fmt(metric(a, 'ssim', 'obscurance_rgb'), 3)} / "
                    f"{fmt(metric(c, 'ssim', 'obscurance_rgb'), 3)}",
                    f"{metric(a, 'bias'):+.4f} / {metric(c, 'bias'):+.4f}",
                    ", ".join(f"{b} {rel(a, b)}" for b in BANDS),
                    f"{ms_text(a)} / {ms_text(c)}",
                ]
            )
        if not rows:
            continue
        recs = [r for r in result["scenes"] if one(r, "alternative", label=label)]
        pick = lambda rec, label=label: one(rec, "alternative", label=label)  # noqa: E731
        base = lambda rec: defaults_run(rec, result)  # noqa: E731
        v = versus(recs, est, pick, base)
        vc = versus(recs, est, pick, base, map_name="obscurance_rgb")
        lines += [
            "",
            f"**Alternative `{label}`** (the defaults with `{alt['spec']}`) against the current "
            f"defaults: combined MAE {pct(v['ratio'] - 1.0)} (geometric mean), better / worse "
            f"beyond the seed spread on {v['wins']} / {v['losses']} of {v['n']} scenes; colour "
            f"bleeding map {pct(vc['ratio'] - 1.0)}, {vc['wins']} / {vc['losses']}. Per scene, "
            "the alternative's value (its change) or alternative / current:",
            "",
            *md_table(
                [
                    "scene",
                    "MAE",
                    "rgb MAE",
                    "SSIM",
                    "rgb SSIM",
                    "bias",
                    "band MAE change",
                    "ms",
                ],
                rows,
            ),
        ]
    return lines


def _multires_runs(rec: dict, est: str) -> tuple[dict, dict, dict | None] | None:
    """The ``resolution`` study of ``rec`` around the ``est`` centre: the multi-resolution
    and the full-size runs (every filter off) and the filtered centre; None where not run."""
    multi = one(rec, "resolution", center=est, value="multi")
    full = one(rec, "resolution", center=est, value="full")
    if multi is None or full is None:
        return None
    return multi, full, one(rec, "centre", center=est)


def multires_losses(result: dict) -> dict[str, dict[str, float]]:
    """Per sweep estimator and scene, MAE(multi-resolution) / MAE(full size) − 1 on the
    combined obscurance, every filter off."""
    losses: dict[str, dict[str, float]] = {}
    for est in result["meta"]["sweep_estimators"]:
        for rec in result["scenes"]:
            runs = _multires_runs(rec, est)
            if runs is not None:
                losses.setdefault(est, {})[rec["scene"]] = metric(runs[0]) / metric(runs[1]) - 1.0
    return losses


def multires_verdicts(losses: dict[str, dict[str, float]]) -> dict[str, tuple[int, int]]:
    """Per estimator, (scenes where the multi-resolution loss is within MULTIRES_MAX_LOSS,
    scenes)."""
    return {
        est: (sum(x <= MULTIRES_MAX_LOSS for x in by_scene.values()), len(by_scene))
        for est, by_scene in losses.items()
    }


def _multires_row(rec: dict, multi: dict, full: dict, on: dict | None) -> list[str]:
    loss = metric(multi) / metric(full) - 1.0
    small = [b for b in BANDS if multi["bands"][b]["resolution"] > 1]
    per_band = ", ".join(
        f"{b} {pct(metric(multi, 'mae', b) / metric(full, 'mae', b) - 1.0)}" for b in small
    )
    return [
        rec["scene"],
        fmt(metric(full)),
        ms_text(full),
        fmt(metric(multi)),
        ms_text(multi),
        pct(loss),
        "yes" if loss <= MULTIRES_MAX_LOSS else "**no**",
        per_band or "–",
        fmt(metric(multi, "ssim"), 3) + " / " + fmt(metric(full, "ssim"), 3),
        fmt(metric(on)),
        pct(metric(on) / metric(full) - 1.0),
    ]


def multires_section(result: dict) -> list[str]:
    """The band resolutions: the multi-resolution defaults against every band at full size."""
    lines = [
        "## Issue 4, target 2: band resolutions",
        "",
        f"Target: the multi-resolution defaults lose no more than {MULTIRES_MAX_LOSS:.0%} of MAE "
        "against every band at full size, both with every filter off (same samples, same angles). "
        "Loss = MAE(multi) / MAE(full) − 1 on the combined obscurance; the last columns add the "
        "filtered defaults against the same full-size, unfiltered frame.",
        "",
    ]
    verdicts = multires_verdicts(multires_losses(result))
    for est in result["meta"]["sweep_estimators"]:
        found = [(rec, _multires_runs(rec, est)) for rec in result["scenes"]]
        rows = [_multires_row(rec, *runs) for rec, runs in found if runs is not None]
        if not rows:
            continue
        held, n = verdicts[est]
        lines += [
            "",
            f"Estimator `{est}`"
            + (" (the paper centre's)" if est == result["meta"]["defaults"]["estimator"] else "")
            + f": the target holds on {held} of {n} scenes.",
            "",
            *md_table(
                [
                    "scene",
                    "full size MAE",
                    "ms",
                    "multi-res MAE",
                    "ms",
                    "loss",
                    "≤ 10 %",
                    "band MAE loss of the smaller bands",
                    "SSIM multi / full",
                    "filtered defaults MAE",
                    "vs full",
                ],
                rows,
            ),
        ]
    return lines


def _filter_row(rec: dict, est: str, eq: dict) -> tuple[list[str], bool, bool]:
    """One scene's row of the filter section from its :func:`equal_time` comparison, and
    whether the aim holds against the best unfiltered frame within the time and against the
    equal-time one."""
    on, same, bud = eq["filtered"], eq["same_samples"], eq["budget"]
    gain_eq = 1.0 - metric(on) / eq["mae"]
    gain = 1.0 - metric(on) / bud["mae"]
    passed = gain >= FILTER_MIN_GAIN and metric(on, "ssim") > bud["ssim"]
    passed_eq = gain_eq >= FILTER_MIN_GAIN and metric(on, "ssim") > eq["ssim"]
    row = [
        rec["scene"],
        fmt(metric(on)),
        fmt(metric(on, "ssim"), 3),
        f"{band_cost(on):.1f}",
        fmt(metric(same)) + " / " + fmt(metric(same, "ssim"), 3),
        "< 1 (timing noise)"
        if eq["multiplier"] < 1.0
        else ("≥ " if eq["beyond"] else "") + f"{eq['multiplier']:.2f}",
        fmt(eq["mae"]) + " / " + fmt(eq["ssim"], 3),
        pct(-gain_eq),
        f"{bud['multiplier']:.2f}: " + fmt(bud["mae"]) + " / " + fmt(bud["ssim"], 3),
        pct(-gain),
        "yes" if passed else "**no**",
        fmt(_noise_part(rec, est, on)) + " / " + fmt(_noise_part(rec, est, same)),
    ]
    return row, passed, passed_eq


def _converged_shares(result: dict, est: str) -> tuple[list[float], list[float]]:
    """Per scene, the unfiltered frame's distance to converged as a share of its MAE, and the
    part of that distance the filter takes off."""
    share, cut = [], []
    for rec in result["scenes"]:
        eq = equal_time(rec, est)
        if eq is None or eq["same_samples"] is None:
            continue
        d_on = _noise_part(rec, est, eq["filtered"])
        d_off = _noise_part(rec, est, eq["same_samples"])
        if d_on is not None and d_off:
            share.append(d_off / metric(eq["same_samples"]))
            cut.append(1.0 - d_on / d_off)
    return share, cut


FILTER_HEADER = [
    "scene",
    "filtered MAE",
    "SSIM",
    "band ms (fastest frame)",
    "unfiltered, same samples: MAE / SSIM",
    "equal-time m",
    "unfiltered, equal time: MAE / SSIM",
    "MAE change",
    "best unfiltered within the time: m: MAE / SSIM",
    "MAE change",
    "aim met",
    "distance to converged, filtered / unfiltered",
]


def filter_section(result: dict) -> list[str]:
    """The per-band filter against the unfiltered single frame at equal frame time."""
    lines = [
        "## Issue 6: the per-band filter at equal frame time",
        "",
        f"Aim: at equal frame time, the filtered frame has at least {FILTER_MIN_GAIN:.0%} lower "
        "MAE than the unfiltered single frame, and a higher SSIM, on every scene. *Filtered*: the "
        "centre as it is. *Unfiltered*: every filter off, the samples of the filtered bands "
        "multiplied by m. *Equal time*: the unfiltered error interpolated at the m where its "
        "band passes cost what the filtered band + filter passes do (a line fitted through the "
        "measured costs in m; every other pass of the frame is the same in both). *Best within "
        "the time*: the lowest unfiltered MAE at that m or below (where more samples raise the "
        "error, the unfiltered frame does better with fewer); the aim is judged against it. "
        "*Distance to converged*: MAE against the same method unfiltered at the converged "
        "sample count, the part of the error that more samples (or a filter) can remove: for an "
        "unbiased estimator the noise, for `paper` also the change of its value with the sample "
        "count. The rest of the error is the method's bias against the reference, which no "
        "filter removes.",
        "",
    ]
    for est in result["meta"]["sweep_estimators"]:
        found = [(rec, equal_time(rec, est)) for rec in result["scenes"]]
        scored = [_filter_row(rec, est, eq) for rec, eq in found if eq is not None]
        if not scored:
            continue
        rows = [row for row, _, _ in scored]
        ok = [passed for _, passed, _ in scored]
        ok_eq = [passed_eq for _, _, passed_eq in scored]
        share, cut = _converged_shares(result, est)
        lines += [
            "",
            f"Estimator `{est}`"
            + (" (the paper centre's)" if est == result["meta"]["defaults"]["estimator"] else "")
            + f": the aim holds on {sum(ok)} of {len(ok)} scenes against the best unfiltered "
            f"frame within the time ({sum(ok_eq)} of {len(ok_eq)} against the equal-time one)."
            + (
                f" The distance to the converged result is a median {statistics.median(share):.0%} "
                "of the unfiltered frame's MAE, and the filter takes a median "
                f"{statistics.median(cut):.0%} off that distance."
                if share
                else ""
            ),
            "",
            *md_table(FILTER_HEADER, rows),
        ]
    return lines


def _noise_part(
    rec: dict, center: str, run: dict | None, map_name: str = "obscurance"
) -> float | None:
    """MAE of a run's combined obscurance against the converged unfiltered run (stored)."""
    if run is None:
        return None
    return run.get("noise_mae", {}).get(center, {}).get(map_name)


def _grid_relative_lines(meta: dict, recs: list[dict]) -> list[str]:
    """The grid's MAE relative to the defaults' estimator and combination, by samples."""
    lines: list[str] = []
    d = meta["defaults"]
    n_def = min(meta["samples"], key=lambda n: abs(n - d["bands"]["low"]["samples"]))
    ref_vals = {
        rec["scene"]: metric(
            one(rec, "grid", estimator=d["estimator"], combine=d["combine"], samples=n_def)
        )
        for rec in recs
    }
    header = ["estimator", "combine"] + [f"{n}" for n in meta["samples"]]
    rows = []
    for est in meta["estimators"]:
        for comb in meta["combines"]:
            row = [est, comb]
            for n in meta["samples"]:
                rel = [
                    metric(one(rec, "grid", estimator=est, combine=comb, samples=n))
                    / ref_vals[rec["scene"]]
                    for rec in recs
                    if ref_vals[rec["scene"]]
                ]
                row.append(fmt(geomean(rel), 3))
            rows.append(row)
    lines += [
        f"MAE relative to `{d['estimator']}/{d['combine']}/{n_def}` (geometric mean over "
        f"{len(recs)} scenes), by samples per band:",
        "",
        *md_table(header, rows, "ll" + "r" * len(meta["samples"])),
        "",
    ]
    return lines


def _grid_wins_lines(meta: dict, recs: list[dict]) -> list[str]:
    """Per combination and samples, the scenes on which each estimator has the lower MAE."""
    lines: list[str] = []
    rows = []
    for comb in meta["combines"]:
        for n in meta["samples"]:
            wins = {e: 0 for e in meta["estimators"]}
            for rec in recs:
                vals = {
                    e: metric(one(rec, "grid", estimator=e, combine=comb, samples=n))
                    for e in meta["estimators"]
                }
                wins[min(vals, key=vals.get)] += 1
            rows.append([comb, str(n), *(str(wins[e]) for e in meta["estimators"])])
    lines += [
        "Scenes on which each estimator has the lower combined MAE:",
        "",
        *md_table(
            ["combine", "samples", *meta["estimators"]], rows, "ll" + "r" * len(meta["estimators"])
        ),
        "",
    ]
    return lines


def _grid_band_lines(meta: dict, recs: list[dict]) -> list[str]:
    """Per estimator and band: MAE and pass cost against samples (the defaults' combination
    mode; bands do not depend on the mode)."""
    d = meta["defaults"]
    lines: list[str] = []
    comb0 = d["combine"] if d["combine"] in meta["combines"] else meta["combines"][0]
    for est in meta["estimators"]:
        rows = []
        for b in BANDS:
            for n in meta["samples"]:
                vals = [one(rec, "grid", estimator=est, combine=comb0, samples=n) for rec in recs]
                rel = [
                    metric(v, "mae", b)
                    / metric(
                        one(
                            rec, "grid", estimator=est, combine=comb0, samples=max(meta["samples"])
                        ),
                        "mae",
                        b,
                    )
                    for v, rec in zip(vals, recs, strict=True)
                ]
                ms = [pass_cost(v, b) + pass_cost(v, f"{b}_filter") for v in vals if "pass_ms" in v]
                rows.append(
                    [
                        b,
                        str(n),
                        fmt(statistics.mean(metric(v, "mae", b) for v in vals)),
                        fmt(geomean(rel), 3),
                        fmt(statistics.mean(metric(v, "ssim", b) for v in vals), 3),
                        fmt(statistics.mean(metric(v, "bias", b) for v in vals)),
                        fmt(statistics.median(ms), 2) if ms else "–",
                    ]
                )
        lines += [
            f"Per band, estimator `{est}` (band map against the traced band; filters and "
            "resolutions at their defaults): mean MAE over the scenes, MAE relative to the "
            f"grid's largest count ({max(meta['samples'])}, geometric mean), mean SSIM, mean "
            "bias, and the band's pass + filter ms (fastest frame, median over the scenes):",
            "",
            *md_table(
                ["band", "samples", "MAE", "rel. MAE", "SSIM", "bias", "ms"], rows, "llrrrrr"
            ),
            "",
        ]
    return lines


def main_grid_section(result: dict) -> list[str]:
    """The grid: estimator x combination x samples per band."""
    recs = result["scenes"]
    meta = result["meta"]
    lines = [
        "## Estimator × combination × samples",
        "",
        "Every band at the same sample count, every other knob at its default. Each combination "
        "mode is compared with the traced bands combined the same way, so the columns of one "
        "mode measure how well SSO reproduces that mode, not which mode is right. Cells: MAE of "
        "the combined obscurance, geometric mean over the scenes relative to the current "
        "defaults' estimator and combination at the grid's sample count nearest theirs; then, "
        "per mode and count, the number of scenes on which each estimator has the lower MAE.",
        "",
    ]
    return [
        *lines,
        *_grid_relative_lines(meta, recs),
        *_grid_wins_lines(meta, recs),
        *_grid_band_lines(meta, recs),
    ]


def sweep_section(result: dict) -> list[str]:
    meta = result["meta"]
    recs = [r for r in result["scenes"] if r.get("sweeps")]
    if not recs:
        return []
    lines = [
        "## One factor at a time",
        "",
        f"Around each centre (the paper centre with estimator "
        f"{' / '.join(f'`{e}`' for e in meta['sweep_estimators'])}), on "
        f"{len(recs)} scenes ({', '.join(r['scene'] for r in recs)}). *Δ* is the change of the "
        "combined MAE against the centre; it counts as a win (or loss) on a scene only where it "
        "exceeds that scene's seed spread.",
        "",
    ]
    for est in meta["sweep_estimators"]:
        lines += [f"### Centre: estimator `{est}`", ""]
        # Patterns.
        rows = []
        for pat in meta["patterns"]:
            cells, wins, losses = [], 0, 0
            for rec in recs:
                r = one(rec, "pattern", center=est, value=pat)
                c = one(rec, "centre", center=est)
                dlt = metric(r) - metric(c)
                sp = seed_spread(rec, est) or 0.0
                wins += dlt < -sp
                losses += dlt > sp
                cells.append(f"{fmt(metric(r))} / {fmt(metric(r, 'ssim'), 3)} / {ms_text(r)}")
            rows.append([pat, *cells, f"{wins} / {losses}"])
        lines += [
            "Sample pattern: combined MAE / SSIM / ms per scene; scenes better / worse than the "
            "centre beyond the seed spread:",
            "",
            *md_table(["pattern", *(r["scene"] for r in recs), "better / worse"], rows),
            "",
        ]
        # Angles.
        for b in BANDS:
            angles = sorted(
                {t["value"] for rec in recs for t, _ in find(rec, "angle", center=est, band=b)}
            )
            rows = []
            for a in angles:
                cells, rel_b, rel_o = [], [], []
                for rec in recs:
                    r = one(rec, "angle", center=est, band=b, value=a)
                    c = one(rec, "centre", center=est)
                    cells.append(f"{fmt(metric(r, 'mae', b))} / {fmt(metric(r))}")
                    rel_b.append(metric(r, "mae", b) / metric(c, "mae", b))
                    rel_o.append(metric(r) / metric(c))
                mark = " (default)" if a == meta["defaults"]["bands"][b]["angle"] else ""
                rows.append(
                    [f"{a:g}°{mark}", *cells, fmt(geomean(rel_b), 3), fmt(geomean(rel_o), 3)]
                )
            lines += [
                f"Limit angle of the {b} band: {b} band MAE / combined MAE per scene; then both "
                "relative to the centre (geometric mean over the scenes):",
                "",
                *md_table(
                    ["angle", *(r["scene"] for r in recs), f"{b} rel.", "combined rel."], rows
                ),
                "",
            ]
    return lines


def scene_sections(result: dict) -> list[str]:
    lines = []
    meta = result["meta"]
    for rec in result["scenes"]:
        r = rec["reference"]
        lines += [
            "",
            f"## Scene: {rec['scene']}",
            "",
            f"{rec['triangles']:,} triangles, {rec['coverage']:.0%} of the pixels covered; "
            f"sweeps: {'yes' if rec.get('sweeps') else 'no (grid only)'}. "
            f"Reference: {r['rays']:,} rays in {r['seconds']:.1f} s "
            f"({r['rays_per_second'] / 1e6:.2f} M rays/s, BVH {r['build_seconds']:.2f} s). "
            f"Run time of the scene: {rec['seconds']:.0f} s.",
        ]
        if "heightfield" in rec:
            m = rec["heightfield"]["metrics"]["obscurance"]
            lines.append(
                f"Height-field reference ({rec['heightfield']['triangles']:,} G-buffer triangles) "
                f"vs scene reference, combined obscurance: MAE {fmt(m['mae'])}, RMSE "
                f"{fmt(m['rmse'])}, SSIM {fmt(m['ssim'], 3)}, bias {m['bias']:+.4f}."
            )
        if "noise_rmse" in r:
            n = r["noise_rmse"]
            lines.append(
                "Reference noise (RMSE): "
                + ", ".join(f"{k} {fmt(n[k])}" for k in METRIC_MAPS if k in n)
                + "."
            )
        rows = []
        for tag, run in sorted(
            find(rec, "grid"), key=lambda x: (x[0]["estimator"], x[0]["combine"], x[0]["samples"])
        ):
            m = run["metrics"]
            o = m["obscurance"]
            rows.append(
                [
                    tag["estimator"],
                    tag["combine"],
                    str(tag["samples"]),
                    ms_text(run),
                    fmt(o["mae"]),
                    fmt(o["rmse"]),
                    fmt(o["ssim"], 3),
                    f"{o['bias']:+.4f}",
                    *(f"{fmt(m[b]['mae'])} / {m[b]['bias']:+.3f}" for b in BANDS),
                    f"{fmt(m['obscurance_rgb']['mae'])} / {fmt(m['obscurance_rgb']['ssim'], 3)}",
                ]
            )
        lines += [
            "",
            *md_table(
                [
                    "estimator",
                    "combine",
                    "samples",
                    "ms",
                    "MAE",
                    "RMSE",
                    "SSIM",
                    "bias",
                    "low MAE / bias",
                    "mid MAE / bias",
                    "high MAE / bias",
                    "rgb MAE / SSIM",
                ],
                rows,
                "lll" + "r" * 9,
            ),
        ]
        if rec.get("plot"):
            lines += ["", f"![{rec['scene']} error]({rec['plot']})"]
        if rec.get("gallery"):
            lines += ["", f"The paper centre against the reference ({meta['spp']} spp):", ""]
            lines += [f"![{rec['scene']} gallery]({p})" for p in rec["gallery"]]
    return lines


def temporal_section(result: dict) -> list[str]:
    if "temporal" not in result:
        return []
    return [*quality_temporal.section(result["temporal"]), ""]


ESTIMATORS_BEGIN, ESTIMATORS_END = "<!-- estimators:begin -->", "<!-- estimators:end -->"


def _kept_block(path: Path) -> list[str]:
    """The section benchmarks/estimators.py wrote into the report (kept across reruns)."""
    text = path.read_text() if path.exists() else ""
    if ESTIMATORS_BEGIN not in text or ESTIMATORS_END not in text:
        return []
    block = text[text.index(ESTIMATORS_BEGIN) : text.index(ESTIMATORS_END) + len(ESTIMATORS_END)]
    return [*block.splitlines(), ""]


def write_report(result: dict, out: Path) -> Path:
    meta = result["meta"]
    img_dir = out / "img"
    for rec in result["scenes"]:
        rec["plot"] = str(plot_scene(rec, img_dir).relative_to(out))
    sweep_plots = {}
    for est in meta["sweep_estimators"]:
        p = plot_sweeps(result, est, img_dir)
        if p:
            sweep_plots[est] = str(p.relative_to(out))
    sweep_scenes = [r["scene"] for r in result["scenes"] if r.get("sweeps")]
    losses = multires_losses(result)
    multires = multires_verdicts(losses)
    choice_lines, recommended = choice_section(result, multires)
    lines = [
        "# Quality: SSO against a ray-traced reference",
        "",
        f"Generated by `{meta['command']}` on {meta['date']} ({meta['machine']}; GL: "
        f"{meta['gl_renderer']}; code at {meta.get('git', {}).get('head', '?')[:10]}). Image "
        f"size {meta['size'][0]}x{meta['size'][1]}, reference {meta['spp']} rays per pixel, frame "
        f"times (*ms*) the median of {meta['rounds']} × {meta['frames']} frames interleaved over "
        "each scene's configurations; the cost comparisons (equal frame time, a band's cost) use "
        "each pass's fastest frame, since other load on the shared machine only adds time. Run "
        f"time {meta['seconds'] / 60:.1f} min. Scenes: "
        f"{', '.join(r['scene'] for r in result['scenes'])}; one-factor sweeps on "
        f"{', '.join(sweep_scenes) if sweep_scenes else 'none'}. Raw numbers: "
        f"[bench/quality.json](bench/quality.json).",
        "",
        "**Reference** (`obscurances.trace`): at every covered pixel of the SSO G-buffer, "
        "cosine-weighted rays over the flat normal's hemisphere against the whole scene (Embree), "
        "nearest hit d, per band W = mean of ρ(d/d_max) (1 for no hit within d_max) and colour "
        "bleeding as the SSO pass defines it; the combined map applies the same combination mode "
        "to the traced bands. The reference integrates the whole hemisphere, so a band's limit "
        "angle is an error knob here, and its reaches d_max are the defaults' (they define what "
        "is measured and are not tuned against themselves). **Metrics** "
        "(`obscurances.compare`): over covered pixels; bias = mean(SSO − reference), positive = "
        "SSO too bright; SSIM over the image with the background equal in both, averaged over "
        "covered pixels. Frame times on llvmpipe on a 2-core machine shared with other work: "
        "single frames vary by half their median, so differences in *ms* under about 15 % are "
        "within their noise; the error metrics are deterministic (same numbers on every run).",
        "",
        *_kept_block(out / "quality.md"),
        "## The paper centre",
        "",
        *defaults_text(meta["defaults"]),
        "",
        *summary_section(result),
        *alternatives_section(result),
        "",
        *multires_section(result),
        "",
        *filter_section(result),
        "",
        *temporal_section(result),
        *choice_lines,
        "",
        *main_grid_section(result),
        *sweep_section(result),
    ]
    for est, p in sweep_plots.items():
        lines += [f"![sweeps around the {est} centre]({p})", ""]
    lines += scene_sections(result)
    path = out / "quality.md"
    path.write_text("\n".join(lines) + "\n")
    # The verdicts other reports quote (docs/performance.md, issue 4's target 2), small and
    # readable beside the raw record.
    summary = {
        "command": meta["command"],
        "date": meta["date"],
        "git": meta.get("git", {}),
        "defaults": meta["defaults"],
        "max_loss": MULTIRES_MAX_LOSS,
        "issue4_target2": {
            est: {"holds": held, "scenes": n, "loss": losses[est]}
            for est, (held, n) in multires.items()
        },
        "recommended": recommended,
    }
    (out / SUMMARY_NAME).write_text(json.dumps(summary, indent=1) + "\n")
    return path


# ----------------------------------------------------------------------------------------------
# Choosing the defaults
# ----------------------------------------------------------------------------------------------
def versus(recs, est, pick, base=None, map_name="obscurance") -> dict:
    """``pick(rec)`` against ``base(rec)`` (default: the ``est`` centre), scene by scene: the
    geometric-mean MAE ratio, scenes better / worse beyond the seed spread of ``map_name``, the
    mean SSIM change and the median relative frame-time change."""
    base = base or (lambda rec: one(rec, "centre", center=est))
    ratios, dssim, dms, wins, losses = [], [], [], 0, 0
    for rec in recs:
        a, c = pick(rec), base(rec)
        if a is None or c is None:
            continue
        d = metric(a, "mae", map_name) - metric(c, "mae", map_name)
        spread = seed_spread(rec, est, "mae", map_name) or 0.0
        wins += d < -spread
        losses += d > spread
        ratios.append(metric(a, "mae", map_name) / metric(c, "mae", map_name))
        dssim.append(metric(a, "ssim", map_name) - metric(c, "ssim", map_name))
        if "frame_ms" in a and "frame_ms" in c:
            dms.append(a["frame_ms"] / c["frame_ms"] - 1.0)
    return {
        "n": len(ratios),
        "ratio": geomean(ratios),
        "wins": wins,
        "losses": losses,
        "dssim": statistics.mean(dssim) if dssim else None,
        "dms": statistics.median(dms) if dms else None,
    }


def _better(v: dict) -> bool:
    """An option replaces the current one when it is better beyond the noise on more than half
    of the scenes and better on the geometric mean."""
    return v["n"] > 0 and v["ratio"] is not None and v["ratio"] < 1.0 and 2 * v["wins"] > v["n"]


def _vs_cells(v: dict) -> list[str]:
    return [
        pct(None if v["ratio"] is None else v["ratio"] - 1.0),
        f"{v['wins']} / {v['losses']} of {v['n']}",
        "–" if v["dssim"] is None else f"{v['dssim']:+.3f}",
        pct(v["dms"]),
    ]


VS_HEADER = ["MAE vs current", "better / worse", "SSIM change", "ms change"]


def band_curve(rec: dict, est: str, band: str, comb: str) -> tuple[dict | None, list]:
    """The filtered run of ``band`` and the unfiltered runs to hold it against, as
    (samples of that band, run): the ``filter`` study where the centre filters the band, else
    the centre and the grid (where the band is unfiltered) against the ``filter_band`` run."""
    centre = one(rec, "centre", center=est)
    if centre is None:
        return None, []
    if centre["bands"][band]["filter_radius"] > 0:
        curve = [(r["bands"][band]["samples"], r) for t, r in find(rec, "filter", center=est)]
        curve = [(n, r) for n, r in curve if r["bands"][band]["filter_radius"] == 0]
        return centre, sorted(curve, key=lambda x: x[0])
    filtered = one(rec, "filter_band", center=est, band=band)
    curve = [(centre["bands"][band]["samples"], centre)] + [
        (t["samples"], r) for t, r in find(rec, "grid", estimator=est, combine=comb)
    ]
    return filtered, sorted(curve, key=lambda x: x[0])


def band_equal_time(rec: dict, est: str, band: str, comb: str) -> dict | None:
    """Band MAE filtered against unfiltered at the same band cost (pass + filter ms), the
    unfiltered cost fitted as a line in the band's samples and its MAE interpolated."""
    filtered, curve = band_curve(rec, est, band, comb)
    curve = [(n, r) for n, r in curve if "pass_ms" in r]
    if filtered is None or "pass_ms" not in filtered or len(curve) < 2:
        return None
    n = np.array([c[0] for c in curve], float)
    cost = np.array([pass_cost(c[1], band) for c in curve], float)
    slope, icpt = np.polyfit(n, cost, 1)
    target = pass_cost(filtered, band) + pass_cost(filtered, f"{band}_filter")
    n_star = (target - icpt) / slope if slope > 0 else float(n[-1])
    n_eval = float(np.clip(n_star, n[0], n[-1]))
    mae = float(np.interp(n_eval, n, [metric(c[1], "mae", band) for c in curve]))
    n_f = filtered["bands"][band]["samples"]
    same = [r for k, r in curve if k == n_f]
    # The unfiltered band may also spend less than the budget: its best MAE within it.
    within = [metric(r, "mae", band) for k, r in curve if k <= n_eval]
    return {
        "filtered": filtered,
        "samples_equal": float(n_star),
        "beyond": bool(n_star > n[-1]),
        "mae_equal": mae,
        "mae_budget": min([mae, *within]),
        "same": same[0] if same else None,
        "cost": target,
        "cost_unfiltered": float(icpt + slope * n_f),
    }


def whole_set_lines(result: dict) -> list[str]:
    """The measured ``--alternative`` sets against the current ones, in the choice's terms:
    combined, colour-bleeding and band MAE, where the rules above judge band by band."""
    meta = result["meta"]
    est = meta["defaults"]["estimator"]
    out = []
    low_bias = [
        metric(defaults_run(rec, result), "bias", "low")
        for rec in result["scenes"]
        if defaults_run(rec, result)
    ]
    for alt in meta.get("alternatives", []):
        label = alt["label"]
        recs = [r for r in result["scenes"] if one(r, "alternative", label=label)]
        if not recs:
            continue
        pick = lambda rec, label=label: one(rec, "alternative", label=label)  # noqa: E731
        base = lambda rec: defaults_run(rec, result)  # noqa: E731
        v = versus(recs, est, pick, base)
        vc = versus(recs, est, pick, base, map_name="obscurance_rgb")
        vb = {b: versus(recs, est, pick, base, map_name=b) for b in BANDS}
        out += [
            "",
            f"As a whole against `{label}` (`{alt['spec']}`, measured on every scene; table "
            f"under the summary): `{label}` has {pct(v['ratio'] - 1.0)} combined MAE "
            f"(better / worse on {v['wins']} / {v['losses']} of {v['n']}), "
            f"{pct(vc['ratio'] - 1.0)} on the colour-bleeding map ({vc['wins']} / "
            f"{vc['losses']}), and band MAE "
            + ", ".join(f"{b} {pct(vb[b]['ratio'] - 1.0)}" for b in BANDS)
            + ".",
        ]
        worse = [b for b in BANDS if vb[b]["ratio"] > 1.0 and 2 * vb[b]["losses"] > vb[b]["n"]]
        if v["ratio"] < 1.0 and worse and low_bias:
            out.append(
                f"It is closer combined while its {' and '.join(worse)} band(s) are further "
                "from their traced bands: its errors cancel in the product. The low band reads "
                f"too bright (mean bias {statistics.mean(low_bias):+.4f} with the current "
                "defaults; it misses occluders a screen-space method cannot see, see the height "
                "field column), and darker higher bands make up for part of that. The rules "
                "above judge the angles and sample counts on the combined map, the frame a user "
                "sees; a band's own error is shown beside it, not chosen on."
            )
        if 2 * v["wins"] > v["n"] and v["ratio"] < 1.0 and vc["losses"] <= vc["wins"]:
            out.append(
                f"On the combined maps, what a frame shows and what issues 4 and 6 measure, "
                f"`{label}` is the better set: lower MAE on most scenes beyond the noise, and "
                "the colour-bleeding map no worse on balance."
            )
    return out


def _estimator_choice(meta: dict, recs: list[dict]) -> tuple[list[str], str]:
    """The centres of the sweep estimators against each other: the lines, the estimator chosen."""
    d = meta["defaults"]
    lines: list[str] = []
    # 1. Estimator: the centres against each other.
    est = d["estimator"]
    rows = []
    choice = est
    best_ratio = 1.0
    vc = None
    for e in meta["sweep_estimators"]:
        if e == est:
            continue
        pick = lambda rec, e=e: one(rec, "centre", center=e)  # noqa: E731
        v = versus(recs, est, pick)
        vc = versus(recs, est, pick, map_name="obscurance_rgb")
        bias = [metric(one(rec, "centre", center=e), "bias") for rec in recs]
        rows.append([f"`{e}`", *_vs_cells(v), fmt(statistics.mean(bias)), *_vs_cells(vc)[:3]])
        if _better(v) and v["ratio"] < best_ratio:
            choice, best_ratio = e, v["ratio"]
    bias_d = [metric(one(rec, "centre", center=est), "bias") for rec in recs]
    rows.insert(
        0, [f"`{est}` (current)", "–", "–", "–", "–", fmt(statistics.mean(bias_d)), "–", "–", "–"]
    )
    lines += [
        f"### Estimator: `{choice}`",
        "",
        "The centres (all other knobs at their defaults) against each other; mean bias over the "
        "scenes (positive: too bright). The grid below repeats the comparison at every sample "
        "count and combination mode.",
        "",
        *md_table(
            [
                "estimator",
                *VS_HEADER,
                "mean bias",
                "rgb MAE vs current",
                "better / worse",
                "rgb SSIM change",
            ],
            rows,
        ),
        "",
        "The `hemisphere` estimator counts every sample that is not an accepted occluder as an "
        "open direction. Its samples are spread uniformly over a disk of the image, not over "
        "cosine-weighted directions: most of them land on P's own surface, while a nearby wall "
        "that fills much of the hemisphere covers only a sliver of the disk, so it reads too "
        "bright, and more samples do not change what it converges to. The `paper` estimator "
        "averages over the occluders found: not the hemisphere integral either, and its value "
        "changes with the sample count (a pixel that finds one occluder among many samples is "
        "as dark as one that finds many), so its sample count is a bias knob as well as a "
        "noise knob.",
        "",
    ]
    hemi_bias = {
        e: statistics.mean(metric(one(rec, "centre", center=e), "bias") for rec in recs)
        for e in meta["sweep_estimators"]
    }
    if "hemisphere" in hemi_bias and "paper" in hemi_bias and vc is not None:
        lines += [
            f"Measured: mean bias {hemi_bias['hemisphere']:+.4f} for `hemisphere`, "
            f"{hemi_bias['paper']:+.4f} for `paper`; the chosen estimator is `{choice}`"
            + (
                ", the same for the colour-bleeding map."
                if _better(vc) == (choice != est)
                else "; on the colour-bleeding map the comparison goes the other way, a trade-off."
            ),
            "",
        ]
    return lines, choice


def _combination_lines(meta: dict, scenes: list[dict], E: str) -> list[str]:
    """The grid's combination modes, each against its own reference's occlusion (it stays)."""
    d = meta["defaults"]
    lines: list[str] = []
    # 2. Combination mode: grid, errors relative to each mode's own reference occlusion.
    comb_d = d["combine"]
    n_grid = min(meta["samples"], key=lambda n: abs(n - d["bands"]["low"]["samples"]))
    rows, norm = [], {}
    for comb in meta["combines"]:
        vals, ssim, wins = [], [], 0
        for rec in scenes:
            r = one(rec, "grid", estimator=E, combine=comb, samples=n_grid)
            occ = rec["reference"]["occlusion"][comb]["obscurance"]
            vals.append(metric(r) / occ)
            ssim.append(metric(r, "ssim"))
            per = {
                c: metric(one(rec, "grid", estimator=E, combine=c, samples=n_grid))
                / rec["reference"]["occlusion"][c]["obscurance"]
                for c in meta["combines"]
            }
            wins += min(per, key=per.get) == comb
        norm[comb] = geomean(vals)
        occs = [rec["reference"]["occlusion"][comb]["obscurance"] for rec in scenes]
        rows.append(
            [
                f"`{comb}`" + (" (current)" if comb == comb_d else ""),
                fmt(statistics.mean(occs)),
                fmt(norm[comb], 3),
                fmt(statistics.mean(ssim), 3),
                f"{wins} of {len(scenes)}",
            ]
        )
    best_comb = min(norm, key=norm.get)
    lines += [
        f"### Combination: `{comb_d}` stays",
        "",
        f"Grid runs with estimator `{E}` at {n_grid} samples per band, on all "
        f"{len(scenes)} scenes. Each mode is compared with the traced bands combined "
        "the same way, and the modes' references differ in how much they are obscured, so the "
        "plain MAE favours the lightest mode; *relative MAE* divides it by the reference's mean "
        "occlusion (mean 1 − W). *best on*: scenes where the mode has the lowest relative MAE.",
        "",
        *md_table(["mode", "reference occlusion", "relative MAE", "SSIM", "best on"], rows),
        "",
        f"Lowest relative MAE: `{best_comb}`. The mode decides *what* is being approximated "
        "(the paper's aim, every band's detail kept, is what `product` does; `min` and `mean` "
        "let one band hide another), so it is not chosen on these numbers alone: it stays "
        f"`{comb_d}` unless the relative error of another mode is much lower on most scenes.",
        "",
    ]

    return lines


def _band_angle_lines(meta: dict, recs: list[dict], E: str) -> list[str]:
    """Each band's limit angle alone, the others at their defaults: band and combined MAE."""
    d = meta["defaults"]
    lines: list[str] = []
    # 3. Angles per band, one at a time: the band's own MAE and the combined one.
    lines += [
        f"### Limit angle and samples per band (centre `{E}`)",
        "",
        "A band's map depends only on its own knobs. First each band's angle alone, the others "
        "at their defaults: the band's own MAE (against its traced band), then the combined "
        "MAE, against the current angle:",
        "",
    ]
    rows = []
    for b in BANDS:
        cur = d["bands"][b]["angle"]
        angles = sorted(
            {t["value"] for rec in recs for t, _ in find(rec, "angle", center=E, band=b)}
        )
        for a in angles:
            if a == cur:
                continue
            pick = lambda rec, a=a, b=b: one(rec, "angle", center=E, band=b, value=a)  # noqa: E731
            vb = versus(recs, E, pick, map_name=b)
            vo = versus(recs, E, pick)
            rows.append([b, f"{a:g}°", *_vs_cells(vb)[:3], *_vs_cells(vo)[:3]])
    lines += [
        *md_table(
            [
                "band",
                "angle",
                "band MAE vs current",
                "better / worse",
                "band SSIM change",
                "combined MAE vs current",
                "better / worse",
                "combined SSIM change",
            ],
            rows,
            "ll" + "r" * 6,
        ),
        "",
    ]
    return lines


def _angle_set_choice(meta: dict, recs: list[dict], E: str) -> tuple[list[str], list[float]]:
    """The three limit angles together (the angleset study): the lines, the angles chosen."""
    d = meta["defaults"]
    lines: list[str] = []
    # The three angles together (the angleset study): judged on the combined map, since the
    # reference integrates the whole hemisphere and the bands make up for each other there.
    cur_angles = [float(d["bands"][b]["angle"]) for b in BANDS]
    sets = sorted({tuple(t["angles"]) for rec in recs for t, _ in find(rec, "angleset", center=E)})
    angle_choice = cur_angles
    if sets:

        def pick_set(a):
            return lambda rec: one(rec, "angleset", center=E, angles=list(a))

        scored = []
        for a in sets:
            if list(a) == cur_angles:
                continue
            v = versus(recs, E, pick_set(a))
            if v["n"]:
                scored.append((v["ratio"], a, v))
        scored.sort(key=lambda x: x[0])
        best = scored[0] if scored else None
        if best is not None and _better(best[2]):
            angle_choice = list(best[1])
        spreads = [
            (seed_spread(rec, E) or 0.0) / metric(one(rec, "centre", center=E)) for rec in recs
        ]
        rows = []
        for _ratio, a, v in scored[:ANGLE_SET_ROWS]:
            vc = versus(recs, E, pick_set(a), map_name="obscurance_rgb")
            vb = {b: versus(recs, E, pick_set(a), map_name=b) for b in BANDS}
            rows.append(
                [
                    "/".join(f"{x:g}°" for x in a)
                    + (" **(chosen)**" if list(a) == angle_choice else ""),
                    *_vs_cells(v)[:3],
                    pct(vc["ratio"] - 1.0),
                    ", ".join(f"{b} {pct(vb[b]['ratio'] - 1.0)}" for b in BANDS),
                ]
            )
        worst = scored[-1] if scored else None
        lines += [
            "Then the three angles together: every combination of "
            + ", ".join(
                f"{b} {'/'.join(f'{x:g}' for x in sorted({*meta['angle_sets'][b], cur_angles[i]}))}"
                for i, b in enumerate(BANDS)
            )
            + f" degrees ({len(sets)} sets), judged on the combined map, the frame a user sees. "
            "The reference integrates the whole hemisphere, so an angle decides how much of it "
            "a band sees, and in the product the bands make up for each other (the low band "
            "misses what screen space cannot see; wider nearer bands find part of that "
            "darkness), so the angles that bring each band closest to its own traced band (the "
            "table above) are not the ones that bring the frame closest. The lowest set "
            "replaces the current one when it is better on the geometric mean and beyond the "
            "seed spread on more than half of the scenes. The "
            f"{min(ANGLE_SET_ROWS, len(scored))} lowest of the {len(scored)} other sets, against "
            f"the current {'/'.join(f'{x:g}°' for x in cur_angles)} (median seed spread "
            f"{statistics.median(spreads):.1%} of the combined MAE):",
            "",
            *md_table(
                [
                    "low / mid / high",
                    "combined MAE vs current",
                    "better / worse",
                    "SSIM change",
                    "rgb MAE vs current",
                    "band MAE vs current",
                ],
                rows,
                "l" + "r" * 5,
            ),
            "",
            (
                f"Chosen: {'/'.join(f'{x:g}°' for x in angle_choice)}"
                + (
                    " (the current angles: no set is better beyond the noise on most scenes)."
                    if angle_choice == cur_angles
                    else "."
                )
                + (
                    f" The farthest set, {'/'.join(f'{x:g}°' for x in worst[1])}, is "
                    f"{pct(worst[0] - 1.0)} off."
                    if worst is not None
                    else ""
                )
            ),
            "",
        ]
    return lines, angle_choice


def _samples_choice(meta: dict, recs: list[dict], E: str) -> tuple[list[str], dict[str, int]]:
    """Each band's sample count alone (the samples study): the lines, the counts chosen."""
    d = meta["defaults"]
    counts_chosen: dict[str, int] = {}
    lines: list[str] = []
    # Samples, one band at a time (the samples study): also judged on the combined map. With
    # the paper's estimator the count moves the value as well as the noise (fewer samples can
    # bring a band closer to its traced band while the frame moves away), so a band's own
    # error would mislead here as well.
    tol_set, n_seeds = _seed_mean_noise(recs, E)

    def seed_mean(b: str, n: int):
        """``pick(rec)``: the runs of ``b`` at ``n`` samples averaged over the seeds (errors),
        with the centre seed's times."""

        def pick(rec):
            runs = [r for _, r in find(rec, "samples", center=E, band=b, value=n)]
            if not runs:
                return None
            timed = next((r for r in runs if "frame_ms" in r), runs[0])
            mean = {
                m: {k: statistics.mean(r["metrics"][m][k] for r in runs) for k in ("mae", "ssim")}
                for m in METRIC_MAPS
            }
            return {**timed, "metrics": mean}

        return pick

    lines += [
        "Samples, one band at a time (the others at their defaults), on the combined map, each "
        f"count's error the mean over {n_seeds} seeds of the pattern: a count replaces the "
        "current one when it is better on the geometric mean and beyond the seed spread on more "
        "than half of the scenes; a cheaper count also does when its geometric-mean MAE is "
        "higher by no more than the noise of a difference of two such seed means (the standard "
        "deviation over the seeds of the centre's geometric mean times √(2 / "
        f"{n_seeds}): {tol_set:.1%}) and its SSIM at most {SSIM_TOL:g} lower: the frame gets "
        "cheaper only where its loss cannot be told from the choice of seed. *ms*: the band's "
        "pass + filter, fastest frame, median over the scenes.",
        "",
    ]
    rows = []
    for b in BANDS:
        cur_n = int(d["bands"][b]["samples"])
        counts = sorted(
            {t["value"] for rec in recs for t, _ in find(rec, "samples", center=E, band=b)}
        )
        chosen = cur_n
        better = None
        current = seed_mean(b, cur_n)
        for n in counts:
            if n == cur_n:
                continue
            v = versus(recs, E, seed_mean(b, n), current)
            if _better(v) and (better is None or v["ratio"] < better[1]):
                better = (n, v["ratio"])
        if better is not None:
            chosen = better[0]
        else:
            cheaper = []
            for n in counts:
                if n >= cur_n:
                    continue
                v = versus(recs, E, seed_mean(b, n), current)
                if (
                    v["ratio"] is not None
                    and v["ratio"] - 1.0 <= tol_set
                    and (v["dssim"] or 0.0) >= -SSIM_TOL
                ):
                    cheaper.append(n)
            if cheaper:
                chosen = min(cheaper)
        counts_chosen[b] = chosen
        for n in counts:
            pick = seed_mean(b, n)
            v = versus(recs, E, pick, current)
            ms = [
                pass_cost(pick(rec), b) + pass_cost(pick(rec), f"{b}_filter")
                for rec in recs
                if pick(rec) is not None and "pass_ms" in pick(rec)
            ]
            label = f"{n}" + (" (current)" if n == cur_n else "")
            if n == chosen:
                label = f"**{label}**"
            cells = ["–", "–", "–"] if n == cur_n else _vs_cells(v)[:3]
            rows.append([b, label, *cells, fmt(statistics.median(ms), 2) if ms else "–"])
    lines += [
        *md_table(
            ["band", "samples", "combined MAE vs current", "better / worse", "SSIM change", "ms"],
            rows,
            "ll" + "r" * 4,
        ),
        "",
    ]

    return lines, counts_chosen


def _grid_samples_lines(meta: dict, recs: list[dict], E: str) -> list[str]:
    """Every band at each of the grid's sample counts: band MAE, SSIM, bias and cost."""
    d = meta["defaults"]
    comb_d = d["combine"]
    lines: list[str] = []
    # 4. Samples per band at the default angles (the estimator x samples grid).
    lines += [
        f"Samples per band at the default angles (the grid, estimator `{E}`, combination "
        f"`{comb_d}`; every band at the count): band MAE relative to the current count's "
        "(geometric mean), mean band SSIM and bias, and the band's pass + filter ms (fastest "
        "frame, median over the scenes):",
        "",
    ]
    rows = []
    for b in BANDS:
        cur = d["bands"][b]["samples"]
        counts = sorted({*meta["samples"], cur})
        for n in counts:
            ratios, ms, ss, bs = [], [], [], []
            for rec in recs:
                c = one(rec, "centre", center=E)
                r = c if n == cur else one(rec, "grid", estimator=E, combine=comb_d, samples=n)
                if r is None or c is None:
                    continue
                ratios.append(metric(r, "mae", b) / metric(c, "mae", b))
                ss.append(metric(r, "ssim", b))
                bs.append(metric(r, "bias", b))
                if "pass_ms" in r:
                    ms.append(pass_cost(r, b) + pass_cost(r, f"{b}_filter"))
            rows.append(
                [
                    b,
                    f"{n}" + (" (current)" if n == cur else ""),
                    fmt(geomean(ratios), 3),
                    fmt(statistics.mean(ss), 3) if ss else "–",
                    fmt(statistics.mean(bs)) if bs else "–",
                    fmt(statistics.median(ms), 2) if ms else "–",
                ]
            )
    lines += [
        *md_table(
            ["band", "samples", "band MAE rel.", "band SSIM", "band bias", "ms"], rows, "llrrrr"
        ),
        "",
    ]

    return lines


def _filter_choice(meta: dict, recs: list[dict], E: str) -> tuple[list[str], dict[str, int]]:
    """Each band filtered against unfiltered within its cost: the lines, the radii chosen."""
    d = meta["defaults"]
    comb_d = d["combine"]
    radii: dict[str, int] = {}
    lines: list[str] = []
    # 5. Filter per band.
    lines += [
        f"### Filter per band (centre `{E}`)",
        "",
        "Band MAE of the band filtered (the centre, or the band with radius "
        f"{FILTER_TRY} where the centre has it off) against the same band unfiltered: at the "
        "same samples, and the lowest MAE the unfiltered band reaches without costing more than "
        "the filtered one (pass + filter ms; the unfiltered cost fitted as a line in the band's "
        "samples, its MAE interpolated at the equal cost, or lower at fewer samples, since with "
        "some estimators more samples do not lower the error). A filter that is on stays on "
        "unless the unfiltered band beats it within its cost on more than half of the scenes "
        "beyond the seed spread. One that is off is not switched on by this table, since it "
        "makes the frame dearer: where it wins at equal cost, the row says what it would buy.",
        "",
    ]
    rows, options = [], []
    for b in BANDS:
        cur = d["bands"][b]["filter_radius"]
        same_r, eq_r, wins, losses, n = [], [], 0, 0, 0
        radius = cur
        costs = []
        for rec in recs:
            bt = band_equal_time(rec, E, b, comb_d)
            if bt is None:
                continue
            n += 1
            f_mae = metric(bt["filtered"], "mae", b)
            radius = bt["filtered"]["bands"][b]["filter_radius"]
            if bt["same"] is not None:
                same_r.append(f_mae / metric(bt["same"], "mae", b))
            eq_r.append(f_mae / bt["mae_budget"])
            spread = seed_spread(rec, E, "mae", b) or 0.0
            wins += f_mae < bt["mae_budget"] - spread
            losses += f_mae > bt["mae_budget"] + spread
            costs.append(bt["cost"] / bt["cost_unfiltered"] - 1.0)
        if cur > 0:  # on unless the unfiltered band is better within its cost
            on = not (n > 0 and 2 * losses > n and (geomean(eq_r) or 1.0) > 1.0)
        else:  # an option only: it adds a filter's cost to the frame
            on = False
            if n > 0 and 2 * wins > n and (geomean(eq_r) or 1.0) < 1.0:
                options.append(
                    f"the {b} band's filter at radius {radius} lowers its MAE by "
                    f"{pct(geomean(eq_r) - 1.0)} against the best unfiltered band within the "
                    f"same cost (better on {wins} of {n} scenes), for "
                    f"{pct(statistics.median(costs))} of the band's cost"
                )
        radii[b] = radius if on else 0
        rows.append(
            [
                b,
                f"{cur}",
                f"{radius}",
                pct(None if not same_r else geomean(same_r) - 1.0),
                pct(None if not eq_r else geomean(eq_r) - 1.0),
                f"{wins} / {losses} of {n}",
                pct(statistics.median(costs) if costs else None),
                f"**{radius if on else 0}**",
            ]
        )
    lines += [
        *md_table(
            [
                "band",
                "current radius",
                "radius tried",
                "band MAE vs unfiltered, same samples",
                "vs best unfiltered within its cost",
                "better / worse",
                "band cost of the filter",
                "chosen radius",
            ],
            rows,
        ),
        "",
        *(f"Option: {o}." for o in options),
        *([""] if options else []),
    ]

    return lines, radii


def _pattern_choice(meta: dict, recs: list[dict], E: str) -> tuple[list[str], str]:
    """Each sample pattern against the current one: the lines, the pattern chosen."""
    d = meta["defaults"]
    lines: list[str] = []
    # 6. Pattern.
    rows, pat_choice, best_ratio = [], d["pattern"], 1.0
    for pat in meta["patterns"]:
        if pat == d["pattern"]:
            continue
        v = versus(recs, E, lambda rec, p=pat: one(rec, "pattern", center=E, value=p))
        rows.append([f"`{pat}`", *_vs_cells(v)])
        if _better(v) and v["ratio"] < best_ratio:
            pat_choice, best_ratio = pat, v["ratio"]
    lines += [
        f"### Sample pattern: `{pat_choice}` (centre `{E}`, current `{d['pattern']}`)",
        "",
        *md_table(["pattern", *VS_HEADER], rows),
        "",
    ]

    return lines, pat_choice


def _resolution_lines(multires: dict, E: str) -> list[str]:
    """Why the band resolutions stay: the multi-resolution verdict of estimator ``E``."""
    lines: list[str] = []
    # 7. Resolution: context from issue 4.
    v4 = multires.get(E)
    lines += [
        "### Band resolutions stay",
        "",
        "Not a quality knob here but a speed one: the table of issue 4 above shows what the "
        "smaller bands cost in error"
        + (f" (the target holds on {v4[0]} of {v4[1]} scenes with `{E}`)." if v4 else "."),
        "",
    ]

    return lines


def _recommended_lines(chosen: dict, d: dict) -> list[str]:
    """The recommended set as the Python that writes it, and whether it is the paper centre."""
    lines: list[str] = []
    # The set.
    bands_txt = []
    for b in BANDS:
        r = chosen["bands"][b]
        changed = [
            f"{k}={r[k]:g}" if isinstance(r[k], float) else f"{k}={r[k]}"
            for k in ("angle", "samples", "filter_radius")
        ]
        bands_txt.append(f"    {b}=dataclasses.replace(DEFAULT_{b.upper()}, {', '.join(changed)}),")
    lines += [
        "### The recommended set",
        "",
        "```python",
        "SSOSettings(",
        f'    estimator="{chosen["estimator"]}",',
        f'    combine="{chosen["combine"]}",',
        f'    pattern="{chosen["pattern"]}",',
        *bands_txt,
        ")",
        "```",
        "",
    ]
    same = (
        chosen["estimator"] == d["estimator"]
        and chosen["pattern"] == d["pattern"]
        and all(
            chosen["bands"][b][k] == d["bands"][b][k]
            for b in BANDS
            for k in ("angle", "samples", "filter_radius")
        )
    )
    lines.append(
        "These are the paper centre's settings: no measured change beats them beyond the noise."
        if same
        else "Where this differs from the paper centre, the rows above say why."
    )
    return lines


def choice_section(result: dict, multires: dict) -> tuple[list[str], dict]:
    """ "Choosing the defaults": each knob judged against the paper centre on the scenes with
    the sweeps; the lines and the recommended settings. ``multires``: per estimator, (scenes
    where the multi-resolution target holds, scenes) (:func:`multires_verdicts`)."""
    meta = result["meta"]
    d = meta["defaults"]
    recs = [r for r in result["scenes"] if r.get("sweeps")]
    if not recs:
        return [], None
    lines = [
        "## Choosing the defaults",
        "",
        "Each knob is judged against the paper centre on the scenes with the sweeps: the "
        "estimator, pattern, limit angles (the three together) and sample counts on the "
        "combined map, what a frame shows; a band's filter on that band's own map, the one it "
        "smooths. An option replaces the current value when its MAE is lower on the geometric "
        "mean over the scenes *and* lower beyond the seed spread on more than half of them; "
        "otherwise the current value stays, and where the two are within the noise the cheaper "
        "one is preferred. The "
        "*better / worse* columns count scenes beyond the spread. *ms change*: median over the "
        "scenes of the relative frame-time change (differences under about 15 % are noise). "
        "One-factor choices can interact; the recommended set is measured as a whole when the "
        "defaults in `settings.py` are changed and this script is run again (the tables above "
        "are then about it).",
        "",
    ]
    est_lines, choice = _estimator_choice(meta, recs)
    E = choice if choice in meta["sweep_estimators"] else d["estimator"]
    angle_lines, angles = _angle_set_choice(meta, recs, E)
    samples_lines, counts = _samples_choice(meta, recs, E)
    filter_lines, radii = _filter_choice(meta, recs, E)
    pattern_lines, pattern = _pattern_choice(meta, recs, E)
    chosen = {
        "bands": {
            b: {"angle": angles[i], "samples": counts[b], "filter_radius": radii[b]}
            for i, b in enumerate(BANDS)
        },
        "estimator": choice,
        "combine": d["combine"],
        "pattern": pattern,
    }
    return [
        *lines,
        *est_lines,
        *_combination_lines(meta, result["scenes"], E),
        *_band_angle_lines(meta, recs, E),
        *angle_lines,
        *samples_lines,
        *_grid_samples_lines(meta, recs, E),
        *filter_lines,
        *pattern_lines,
        *_resolution_lines(multires, E),
        *_recommended_lines(chosen, d),
        *whole_set_lines(result),
    ], chosen


# ----------------------------------------------------------------------------------------------
def _significant(obj, digits: int = JSON_DIGITS):
    """``obj`` with every float rounded to ``digits`` significant digits (the report prints at
    most four decimals of metrics in [0, 1] and one of milliseconds)."""
    if isinstance(obj, float):
        return float(f"{obj:.{digits}g}") if math.isfinite(obj) else obj
    if isinstance(obj, dict):
        return {k: _significant(v, digits) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_significant(v, digits) for v in obj]
    return obj


def main(argv=None) -> int:
    args = parse_args(argv)
    out: Path = args.out
    common.log_to(args.log)
    json_path = out / JSON_NAME
    if args.report_only:
        result = json.loads(json_path.read_text())
        report = write_report(result, out)
        log(f"quality: wrote {report} from {json_path}")
        return 0
    img_dir = out / "img"
    img_dir.mkdir(parents=True, exist_ok=True)
    json_path.parent.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    started = time.perf_counter()
    meta = {
        "command": " ".join(["python benchmarks/quality.py", *(argv or sys.argv[1:])]),
        "date": datetime.datetime.now().isoformat(timespec="minutes"),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, "
        f"Python {platform.python_version()}",
        "gl_renderer": renderer.ctx.info["GL_RENDERER"],
        "git": git_state(),
        "loadavg_start": loadavg(),
        "size": list(args.size),
        "spp": args.spp,
        "rounds": args.rounds,
        "frames": args.frames,
        "samples": list(args.samples),
        "estimators": list(args.estimators),
        "combines": list(args.combines),
        "sweep_estimators": list(args.sweep_estimators),
        "angles": list(args.angles),
        "patterns": list(args.patterns),
        "filter_multipliers": list(args.filter_multipliers),
        "seeds": list(args.seeds),
        "sample_try": list(args.sample_try),
        "angle_sets": None if args.no_angle_sets else ANGLE_SETS,
        "converged_samples": args.converged_samples,
        "alternatives": [
            dict(zip(("label", "spec"), parse_alternative(t), strict=True))
            for t in args.alternative
        ],
        "defaults": describe(paper_centre()),
    }
    log(
        f"quality: scenes {', '.join(args.scenes)} (sweeps on {', '.join(args.sweep_scenes)}); "
        f"{args.size[0]}x{args.size[1]}, reference {args.spp} spp, samples {args.samples}"
    )
    scenes = []
    result = {"meta": meta, "scenes": scenes}

    def save() -> None:
        result["meta"]["seconds"] = time.perf_counter() - started
        # Compact: the raw numbers of nine scenes run to megabytes when indented, and to half
        # as much again with every float's 17 digits.
        compact = json.dumps(_significant(json.loads(to_json(result))), separators=(",", ":"))
        json_path.write_text(compact + "\n")

    for name in args.scenes:
        scenes.append(run_scene(name, args, renderer, img_dir))
        save()  # after every scene
    if not args.no_temporal:
        result["temporal"] = quality_temporal.run(renderer, args, log=log, references=REFERENCES)
        save()
    report = write_report(result, out)
    seconds = time.perf_counter() - started
    log(f"quality: wrote {report}, {json_path} and {img_dir}/quality_* in {seconds:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
