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

Timing: every configuration of a scene interleaved round by round (:func:`common.time_configs`
through :func:`toolkit.interleaved`); the cost comparisons use each pass's fastest frame.
Per scene also the reference's own noise (a second trace at spp / 4) and the height field (the
depth buffer traced: the error no screen-space method avoids). Then
``benchmarks/quality_temporal.py``'s measurements (``--no-temporal`` skips them), reusing the
references traced here, into ``result["temporal"]``.

Writes ``<out>/quality.md``, ``<out>/bench/quality.json`` (every raw number) and the images
``<out>/img/quality_*.png``; ``--report-only`` rewrites the report and plots from the JSON.
``quality_record.py`` reads the record, ``quality_report.py`` writes the report with
``quality_choice.py``'s "Choosing the defaults".
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import common
import numpy as np
import quality_temporal
from common import (
    CONVERGED_SAMPLES,
    ROOT,
    all_bands,
    describe,
    load,
    paper_centre,
)
from quality_record import FILTER_TRY, METRIC_MAPS
from quality_report import write_report
from toolkit import loadavg, log, log_to, palette_png, read_json, write_json

from obscurances import Renderer, SSOSettings
from obscurances.compare import compare_maps, write_figures
from obscurances.settings import BANDS, Pattern
from obscurances.settings.fields import Kind, specs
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
NOISE_MAPS = ("low", "mid", "high", "obscurance")
JSON_NAME = Path("bench") / "quality.json"
JSON_DIGITS = 6  # significant digits of the raw record's floats
# Each scene's traced reference (mask and combined maps), kept for quality_temporal.run: the
# same camera and G-buffer of the same defaults, so it need not trace them again.
REFERENCES: dict[str, dict] = {}


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    words, ints, floats = common.words, common.ints, common.floats
    common.add_run_arguments(p, "comma list; default all found")
    p.add_argument("--sweep-scenes", type=words, help="scenes with sweeps; default all --scenes")
    p.add_argument("--estimators", type=words, default=ESTIMATORS, help="grid estimators")
    p.add_argument("--combines", type=words, default=COMBINES, help="grid combination modes")
    p.add_argument("--samples", type=ints, default=None, help="grid; default 4,8,16,32,64")
    p.add_argument("--sweep-estimators", type=words, default=ESTIMATORS, help="sweeps' centres")
    p.add_argument("--angles", type=floats, default=ANGLES, help="limit angles (deg) per band")
    p.add_argument("--patterns", type=words, default=PATTERNS)
    p.add_argument("--filter-multipliers", type=floats, default=FILTER_MULTIPLIERS)
    p.add_argument("--seeds", type=ints, default=SEEDS, help="extra seeds of the centre")
    p.add_argument("--sample-try", type=ints, default=SAMPLE_TRY, help="one band's samples")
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
    p.add_argument("--no-heightfield", action="store_true", help="skip the height-field trace")
    p.add_argument("--no-noise", action="store_true", help="skip the reference-noise trace")
    p.add_argument(
        "--quick",
        action="store_true",
        help="small check: 200x150, spp 64, samples "
        "4,16,64, 1 round of 1 frame, temporal's quick set (explicit flags win)",
    )
    p.add_argument("--no-temporal", action="store_true", help="skip quality_temporal.py's part")
    p.add_argument("--out", type=Path, default=ROOT / "docs", help="report folder; default docs/")
    p.add_argument("--log", type=Path, default=None, help="also append progress to this file")
    p.add_argument("--report-only", action="store_true", help="rewrite from the JSON record")
    a = common.run_defaults(p.parse_args(argv), {"samples": SAMPLES}, {"samples": (4, 16, 64)})
    a.sweep_scenes = a.scenes if a.sweep_scenes is None else a.sweep_scenes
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


# A text value as the kind its field declares (settings/fields.py) takes it.
_FROM_TEXT = {Kind.SWITCH: lambda t: t.lower() in ("1", "true", "yes", "on"), Kind.COUNT: int,
              Kind.NUMBER: float, Kind.CHOICE: str}  # fmt: skip


def apply_changes(base: SSOSettings, spec: str) -> SSOSettings:
    """``base`` with ``spec`` ('mid.angle=65,estimator=hemisphere') applied, each value typed
    by its field's declared kind."""
    s = base
    for item in spec.split(","):
        key, sep, value = (t.strip() for t in item.partition("="))
        band, _, name = key.rpartition(".")
        kind = {f.name: f.kind for f in specs(s.band(band) if band else s)}.get(name)
        if not sep or kind not in _FROM_TEXT:
            raise SystemExit(
                f"quality.py: '{item}' in --alternative is not FIELD=VALUE of a switch, count, "
                "number or choice (BAND.FIELD for a band's)"
            )
        try:
            change = {name: _FROM_TEXT[kind](value)}
        except ValueError:
            raise SystemExit(
                f"quality.py: '{value}' in --alternative is not a {kind.name.lower()}"
            ) from None
        s = s.replace_band(band, **change) if band else s.replace(**change)
    return s.validate()


def grid_settings(base: SSOSettings, estimator: str, combine: str, samples: int) -> SSOSettings:
    return all_bands(base.replace(estimator=estimator, combine=combine), samples=int(samples))


class _Configs:
    """Configurations by settings, each rendered once with every study it serves."""

    def __init__(self) -> None:
        self.by_key: dict[str, Config] = {}

    def add(self, s: SSOSettings, label: str, study: str, /, timed: bool = True, **tag) -> None:
        """Configuration ``s`` in ``study``, tagged with ``tag`` (what the report finds it by;
        ``label`` too: an ``--alternative`` is found by its label)."""
        s = s.validate()
        key = s.to_json()
        if key not in self.by_key:
            self.by_key[key] = Config(s, label, [], timed)
        self.by_key[key].studies.append({"study": study, **tag})
        self.by_key[key].timed |= timed


def _grid_studies(add, base: SSOSettings, args) -> None:
    """The grid (estimator x combination x samples), the centre and the ``--alternative``s."""
    for est in args.estimators:
        for comb in args.combines:
            for n in args.samples:
                s = grid_settings(base, est, comb, n)
                add(s, f"{est}/{comb}/{n}", "grid", estimator=est, combine=comb, samples=int(n))
    d = base.estimator.name.lower()
    add(base, f"{d} centre", "centre", center=d)
    for text in args.alternative:
        label, spec = parse_alternative(text)
        add(apply_changes(base, spec), label, "alternative", label=label, spec=spec)


def _noise_studies(add, c: SSOSettings, est: str, args) -> None:
    """Around centre ``c``: the seeds, the band resolutions, the filters against more samples
    and the converged limit (every filter off)."""
    add(c, f"{est} centre", "centre", center=est)
    add(c, f"{est} centre", "seed", center=est, value=c.seed)
    for seed in args.seeds:
        add(c.replace(seed=seed), f"{est} seed {seed}", "seed", center=est, value=seed)
    off = all_bands(c, filter_radius=0)
    add(off, f"{est} filters off", "resolution", center=est, value="multi")
    full = all_bands(off, resolution=1)
    add(full, f"{est} filters off, full size", "resolution", center=est, value="full")
    add(c, f"{est} centre", "filter", center=est, value="on")
    for m in args.filter_multipliers:
        s = off
        for b in BANDS:
            if c.band(b).filter_radius > 0:
                s = s.replace_band(b, samples=min(256, round(c.band(b).samples * m)))
        add(s, f"{est} filters off, samples x{m:g}", "filter", center=est, value=m)
    for b in BANDS:  # a band whose filter is off by default, with one
        if c.band(b).filter_radius == 0:
            s = c.replace_band(b, filter_radius=FILTER_TRY)
            add(
                s,
                f"{est} {b} filter {FILTER_TRY}",
                "filter_band",
                center=est,
                band=b,
                value=FILTER_TRY,
            )
    n = int(args.converged_samples)
    label = f"{est} filters off, {n} samples"
    add(all_bands(off, samples=n), label, "converged", timed=False, center=est, value=n)


def _knob_studies(add, c: SSOSettings, est: str, args) -> None:
    """Around centre ``c``: each sample pattern and each band's limit angle."""
    for pat in args.patterns:
        add(c.replace(pattern=pat), f"{est} pattern {pat}", "pattern", center=est, value=pat)
    for b in BANDS:
        for a in sorted({*args.angles, c.band(b).angle}):
            s = c.replace_band(b, angle=float(a))
            add(s, f"{est} {b} angle {a:g}", "angle", center=est, band=b, value=float(a))


def _sample_studies(add, c: SSOSettings, est: str, args) -> None:
    """Each band's sample count alone, at the centre's seed and the extra seeds (those
    untimed): a sample count moves the error by about as much as the seed does, so the rule
    reads seed means."""
    for b in BANDS:
        for n in sorted({*args.sample_try, c.band(b).samples}):
            for seed in (c.seed, *args.seeds):
                s = c.replace_band(b, samples=int(n)).replace(seed=seed)
                tag = {"center": est, "band": b, "value": int(n), "seed": seed}
                add(s, f"{est} {b} samples {n}, seed {seed}", "samples", seed == c.seed, **tag)


def _angle_set_studies(add, c: SSOSettings, est: str) -> None:
    """The three limit angles together, every combination of ANGLE_SETS (untimed)."""
    grids = [sorted({*ANGLE_SETS[b], c.band(b).angle}) for b in BANDS]
    for angles in itertools.product(*grids):
        s = c
        for b, a in zip(BANDS, angles, strict=True):
            s = s.replace_band(b, angle=float(a))
        label = f"{est} angles " + "/".join(f"{a:g}" for a in angles)
        add(s, label, "angleset", timed=False, center=est, angles=[float(a) for a in angles])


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
            palette_png(dst)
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


# The flags the record keeps, as the report reads them.
RUN = "size spp rounds frames samples estimators combines sweep_estimators angles patterns".split()
RUN += ["filter_multipliers", "seeds", "sample_try"]


def main(argv=None) -> int:
    args = parse_args(argv)
    out: Path = args.out
    log_to(args.log)
    json_path = out / JSON_NAME
    if args.report_only:
        result = read_json(json_path)
        report = write_report(result, out)
        log(f"quality: wrote {report} from {json_path}")
        return 0
    img_dir = out / "img"
    img_dir.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    started = time.perf_counter()
    meta = {
        **common.record_head(renderer),
        **{k: list(v) if isinstance(v, tuple) else v for k, v in vars(args).items() if k in RUN},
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
        # as much again with every float's 17 digits (the report prints at most four decimals
        # of metrics in [0, 1] and one of milliseconds).
        write_json(json_path, result, indent=None, digits=JSON_DIGITS)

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
