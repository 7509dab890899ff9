"""How close SSO gets to the ray-traced reference, against samples and against time.

    python benchmarks/quality.py [--size 400x300] [--scenes default,wall,sponza] [--quick]
                                 [--spp 256] [--samples 4,8,16,32,64] [--out docs]

For every scene (built-in: default, wall, city, cornell; from the shared models folder when it
exists: sponza, sibenik, breakfast-room, cornell-box, bunny) the SSO G-buffer is rendered once and
traced once at ``--spp`` rays per pixel (:func:`obscurances.trace.trace_reference`; the traced
bands depend on neither the estimator nor the sample count, and each combination mode only
recombines them). Then every estimator × combination mode × samples-per-band configuration is
rendered, timed (median wall-clock frame of ``--frames`` frames with ``Renderer.render(timing=
True)``, after a warm-up frame) and compared with :func:`obscurances.compare.compare_maps` (MAE,
RMSE, SSIM, bias over the covered pixels). Two more numbers per scene bound what is reachable:

* reference noise: the RMSE of the reference itself, from a second trace at spp / 4 with another
  seed (RMSE² between them = σ²/(spp/4) + σ²/spp, so the reference's RMSE is that / √5);
* height field: the traced obscurance against the depth buffer only (what a perfect screen-space
  method could know) compared with the scene reference: the visibility error no screen-space
  method avoids.

Writes ``<out>/quality.md`` (tables, plots, a gallery), ``<out>/quality.json`` (every raw number)
and the images under ``<out>/img/quality/``. Nothing in the report is typed by hand.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from obscurances import Camera, Renderer, SSOSettings
from obscurances.api import frame_camera
from obscurances.compare import compare_maps, to_json, write_figures
from obscurances.loaders import load_scene
from obscurances.settings import BANDS
from obscurances.trace import combine_bands, trace_reference

ROOT = Path(__file__).resolve().parents[1]
BUILTIN = ("default", "wall", "city", "cornell")
# Model scenes: (path under the models folder, camera or None for auto-framing). The closed
# interiors get a camera inside (auto-framing would see the roof): Sponza's is the README's.
MODELS: dict[str, tuple[str, Camera | None]] = {
    "sponza": ("crytek-sponza/sponza.glb", Camera((1150, 180, -60), (-800, 420, 60), fov=60)),
    "sibenik": ("sibenik/sibenik.glb", Camera((-18, -10, 0), (10, -9, 0), fov=60)),
    "breakfast-room": ("breakfast-room/breakfast-room.glb", Camera((0, 2, 9), (0, 1.5, 0), fov=60)),
    "cornell-box": ("cornell-box/CornellBox-Original.obj", None),
    "bunny": ("stanford-bunny/bun_zipper.ply", None),
}
ESTIMATORS = ("paper", "hemisphere")
COMBINES = ("product", "min", "mean")
SAMPLES = (4, 8, 16, 32, 64)
METRIC_MAPS = ("low", "mid", "high", "obscurance", "obscurance_rgb")
GALLERY = ("paper", "product", 16)  # the configuration shown in the gallery (nearest samples)


def _size(text: str) -> tuple[int, int]:
    w, h = (int(p) for p in text.lower().split("x"))
    return w, h


def _ints(text: str) -> tuple[int, ...]:
    return tuple(int(p) for p in text.split(",") if p)


def _words(text: str) -> tuple[str, ...]:
    return tuple(p.strip() for p in text.split(",") if p.strip())


def _default_models() -> Path:
    for cand in (ROOT.parent / "shared" / "models", Path("/work/shared/models")):
        if cand.is_dir():
            return cand
    return ROOT.parent / "shared" / "models"


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", type=_size, default=None, help="WxH; default 400x300 (quick 200x150)")
    p.add_argument("--scenes", type=_words, default=None, help="comma list; default all found")
    p.add_argument("--models", type=Path, default=_default_models(), help="shared models folder")
    p.add_argument("--estimators", type=_words, default=ESTIMATORS)
    p.add_argument("--combines", type=_words, default=COMBINES)
    p.add_argument("--samples", type=_ints, default=None, help="per band; default 4,8,16,32,64")
    p.add_argument("--spp", type=int, default=None, help="reference rays per pixel; default 256")
    p.add_argument("--frames", type=int, default=None, help="timed frames per config; default 5")
    p.add_argument("--threads", type=int, default=2, help="tracing threads; default 2")
    p.add_argument("--no-heightfield", action="store_true", help="skip the height-field trace")
    p.add_argument("--no-noise", action="store_true", help="skip the reference-noise trace")
    p.add_argument(
        "--quick",
        action="store_true",
        help="small check: 200x150, spp 64, samples 4,16,64, 2 frames (explicit flags win)",
    )
    p.add_argument("--out", type=Path, default=ROOT / "docs", help="report folder; default docs/")
    a = p.parse_args(argv)
    quick = {"size": (200, 150), "spp": 64, "samples": (4, 16, 64), "frames": 2}
    full = {"size": (400, 300), "spp": 256, "samples": SAMPLES, "frames": 5}
    for key, value in (quick if a.quick else full).items():
        if getattr(a, key) is None:
            setattr(a, key, value)
    if a.scenes is None:
        a.scenes = BUILTIN + tuple(m for m, (f, _) in MODELS.items() if (a.models / f).is_file())
    return a


def log(text: str) -> None:
    print(text, flush=True)


# ----------------------------------------------------------------------------------------------
def load(name: str, models: Path, size: tuple[int, int]):
    if name in MODELS:
        rel, camera = MODELS[name]
        path = models / rel
        if not path.is_file():
            raise SystemExit(f"quality.py: model '{name}' not found at {path} (see --models)")
        scene = load_scene(str(path))
    else:
        scene, camera = load_scene(name), None
    camera = (camera or frame_camera(scene, size)).with_clip_planes(scene.bounds)
    return scene, camera


def settings_for(base: SSOSettings, estimator: str, combine: str, samples: int) -> SSOSettings:
    s = base.replace(estimator=estimator, combine=combine)
    for b in BANDS:
        s = s.replace_band(b, samples=int(samples))
    return s.validate()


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


def time_frames(renderer: Renderer, camera, settings, size, frames: int) -> tuple[float, dict]:
    renderer.render(camera, settings, size, timing=True)  # warm-up: compiles this config
    totals, passes = [], {}
    for _ in range(frames):
        renderer.render(camera, settings, size, timing=True)
        totals.append(sum(renderer.timings_ms.values()))
        for k, v in renderer.timings_ms.items():
            passes.setdefault(k, []).append(v)
    return statistics.median(totals), {k: statistics.median(v) for k, v in passes.items()}


def run_scene(name: str, args, renderer: Renderer, img_dir: Path) -> dict:
    size = args.size
    t0 = time.perf_counter()
    scene, camera = load(name, args.models, size)
    renderer.set_scene(scene)
    base = SSOSettings().validate()
    renderer.render(camera, base, size)
    gmaps = renderer.read_maps(base)
    coverage = float(gmaps.mask.mean())
    log(
        f"[{name}] {scene.triangle_count:,} triangles, coverage {coverage:.0%}; tracing the "
        f"reference at {args.spp} spp ..."
    )
    ref = trace_reference(scene, gmaps, base, spp=args.spp, seed=1, threads=args.threads)
    log(
        f"[{name}]   {ref.rays:,} rays in {ref.seconds:.1f} s = "
        f"{ref.rays_per_second / 1e6:.2f} M rays/s"
    )
    ref_arrays = ref.arrays()
    refs = {c: reference_for(ref_arrays, base, c) for c in args.combines}
    record = {
        "scene": name,
        "triangles": scene.triangle_count,
        "coverage": coverage,
        "camera": {"eye": camera.eye, "target": camera.target, "fov": camera.fov},
        "settings": json.loads(base.resolved(scene.diagonal).to_json()),
        "reference": {
            "spp": ref.spp,
            "rays": ref.rays,
            "seconds": ref.seconds,
            "build_seconds": ref.build_seconds,
            "rays_per_second": ref.rays_per_second,
        },
        "runs": [],
    }
    if not args.no_noise:
        low_spp = max(1, args.spp // 4)
        noisy = trace_reference(scene, gmaps, base, spp=low_spp, seed=2, threads=args.threads)
        m = compare_maps(noisy.arrays(), ref_arrays)
        # RMSE(noisy − ref)² = σ²/low + σ²/spp, so the reference's σ/√spp = RMSE / √(1 + spp/low).
        factor = 1.0 / np.sqrt(1.0 + args.spp / low_spp)
        record["reference"]["noise_rmse"] = {k: m[k]["rmse"] * factor for k in METRIC_MAPS}
        log(
            f"[{name}]   reference noise (RMSE of obscurance) "
            f"{record['reference']['noise_rmse']['obscurance']:.4f}"
        )
    if not args.no_heightfield:
        hf = trace_reference(
            scene, gmaps, base, spp=args.spp, seed=1, heightfield=True, threads=args.threads
        )
        record["heightfield"] = {
            "triangles": hf.triangles,
            "seconds": hf.seconds,
            "metrics": compare_maps(hf.arrays(), refs.get("product", ref_arrays)),
        }
        log(
            f"[{name}]   height field vs scene: obscurance RMSE "
            f"{record['heightfield']['metrics']['obscurance']['rmse']:.4f}"
        )

    configs = [(e, c, n) for e in args.estimators for c in args.combines for n in args.samples]
    want = (
        GALLERY[0] if GALLERY[0] in args.estimators else args.estimators[0],
        GALLERY[1] if GALLERY[1] in args.combines else args.combines[0],
        min(args.samples, key=lambda n: abs(n - GALLERY[2])),
    )
    for i, (est, comb, n) in enumerate(configs, 1):
        s = settings_for(base, est, comb, n)
        ms, passes = time_frames(renderer, camera, s, size, args.frames)
        maps = renderer.read_maps(s)
        metrics = compare_maps(maps, refs[comb])
        record["runs"].append(
            {
                "estimator": est,
                "combine": comb,
                "samples": n,
                "frame_ms": ms,
                "pass_ms": passes,
                "metrics": metrics,
            }
        )
        o = metrics["obscurance"]
        log(
            f"[{name}] {i}/{len(configs)} {est:10s} {comb:7s} {n:3d} samples: {ms:7.1f} ms, "
            f"MAE {o['mae']:.4f} RMSE {o['rmse']:.4f} SSIM {o['ssim']:.3f} "
            f"bias {o['bias']:+.4f}"
        )
        if (est, comb, n) == want:
            paths = write_figures(
                maps,
                refs[comb],
                img_dir / name,
                names=("obscurance", "obscurance_rgb"),
                labels=(f"SSO {est}/{comb}/{n}", f"reference {args.spp} spp"),
            )
            record["gallery"] = [str(p.relative_to(args.out)) for p in paths]
    record["plot"] = str(plot_scene(record, img_dir).relative_to(args.out))
    record["seconds"] = time.perf_counter() - t0
    return record


# ----------------------------------------------------------------------------------------------
def plot_scene(record: dict, img_dir: Path) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    ax_n, ax_t = fig.subplots(1, 2)
    styles = {"product": "-", "min": "--", "mean": ":"}
    colors = {"paper": "tab:blue", "hemisphere": "tab:orange"}
    groups: dict[tuple[str, str], list[dict]] = {}
    for run in record["runs"]:
        groups.setdefault((run["estimator"], run["combine"]), []).append(run)
    for (est, comb), runs in groups.items():
        runs = sorted(runs, key=lambda r: r["samples"])
        x = [r["samples"] for r in runs]
        t = [r["frame_ms"] for r in runs]
        y = [r["metrics"]["obscurance"]["rmse"] for r in runs]
        kw = {"color": colors.get(est), "linestyle": styles.get(comb, "-"), "marker": "o"}
        ax_n.plot(x, y, label=f"{est}, {comb}", **kw)
        ax_t.plot(t, y, label=f"{est}, {comb}", **kw)
    for ax in (ax_n, ax_t):
        noise = record["reference"].get("noise_rmse", {}).get("obscurance")
        if noise is not None:
            ax.axhline(noise, color="gray", linewidth=0.8, label="reference noise")
        hf = record.get("heightfield")
        if hf:
            rmse = hf["metrics"]["obscurance"]["rmse"]
            ax.axhline(rmse, color="black", linewidth=0.8, linestyle="-.", label="height field")
        ax.set_ylabel("RMSE of the combined obscurance")
        ax.grid(True, alpha=0.3)
    ax_n.set_xscale("log", base=2)
    ax_n.set_xlabel("samples per pixel per band")
    ax_t.set_xlabel("frame time, ms (median)")
    ax_n.set_title(f"{record['scene']}: error vs samples")
    ax_t.set_title(f"{record['scene']}: error vs time")
    ax_t.legend(fontsize=8)
    img_dir.mkdir(parents=True, exist_ok=True)
    path = img_dir / f"{record['scene']}_error.png"
    fig.savefig(path)
    return path


def _f(x, digits=4) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def write_report(result: dict, out: Path) -> Path:
    meta = result["meta"]
    lines = [
        "# Quality: SSO against a ray-traced reference",
        "",
        f"Generated by `{meta['command']}` on {meta['date']} ({meta['machine']}; GL: "
        f"{meta['gl_renderer']}). Image size {meta['size'][0]}x{meta['size'][1]}, reference "
        f"{meta['spp']} rays per pixel, frame times the median of {meta['frames']} frames. Raw "
        "numbers: [quality.json](quality.json).",
        "",
        "**Reference** (`obscurances.trace`): at every covered pixel of the SSO G-buffer, "
        "cosine-weighted rays over the flat normal's hemisphere against the whole scene (Embree), "
        "nearest hit d, per band W = mean of ρ(d/d_max) (1 for no hit within d_max) and colour "
        "bleeding as the SSO pass defines it; the combined map applies the same combination mode "
        "to the traced bands. **Metrics** (`obscurances.compare`): over covered pixels; bias = "
        "mean(SSO − reference), positive = SSO too bright; SSIM over the image with the "
        "background equal in both, averaged over covered pixels. *Reference noise* is the "
        "reference's own RMSE (no configuration can measurably beat it); *height field* is the "
        "error of a perfect screen-space method (rays traced against the depth buffer only).",
        "",
        "## Summary",
        "",
        "| scene | triangles | best configuration (lowest RMSE) | RMSE | ms | "
        "paper/product/16 RMSE | ms | height field RMSE | reference noise |",
        "|---|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for rec in result["scenes"]:
        best = min(rec["runs"], key=lambda r: r["metrics"]["obscurance"]["rmse"])
        base = [
            r
            for r in rec["runs"]
            if (r["estimator"], r["combine"]) == ("paper", "product") and r["samples"] == 16
        ]
        b = base[0] if base else None
        b_ms = "–" if b is None else f"{b['frame_ms']:.1f}"
        hf = rec.get("heightfield", {}).get("metrics", {}).get("obscurance", {}).get("rmse")
        noise = rec["reference"].get("noise_rmse", {}).get("obscurance")
        lines.append(
            f"| {rec['scene']} | {rec['triangles']:,} | {best['estimator']}, {best['combine']}, "
            f"{best['samples']} | {_f(best['metrics']['obscurance']['rmse'])} | "
            f"{best['frame_ms']:.1f} | {_f(b and b['metrics']['obscurance']['rmse'])} | "
            f"{b_ms} | {_f(hf)} | {_f(noise)} |"
        )
    for rec in result["scenes"]:
        r = rec["reference"]
        lines += [
            "",
            f"## {rec['scene']}",
            "",
            f"{rec['triangles']:,} triangles, {rec['coverage']:.0%} of the pixels covered. "
            f"Reference: {r['rays']:,} rays in {r['seconds']:.1f} s "
            f"({r['rays_per_second'] / 1e6:.2f} M rays/s, BVH {r['build_seconds']:.2f} s).",
        ]
        if "heightfield" in rec:
            m = rec["heightfield"]["metrics"]["obscurance"]
            lines.append(
                f"Height-field reference ({rec['heightfield']['triangles']:,} G-buffer triangles) "
                f"vs scene reference, combined obscurance: MAE {_f(m['mae'])}, RMSE "
                f"{_f(m['rmse'])}, SSIM {_f(m['ssim'], 3)}, bias {m['bias']:+.4f}."
            )
        if "noise_rmse" in r:
            lines.append(f"Reference noise (RMSE): {_f(r['noise_rmse']['obscurance'])}.")
        lines += [
            "",
            "| estimator | combine | samples | ms | MAE | RMSE | SSIM | bias | low RMSE | "
            "mid RMSE | high RMSE | bleeding RMSE |",
            "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for run in rec["runs"]:
            m = run["metrics"]
            o = m["obscurance"]
            lines.append(
                f"| {run['estimator']} | {run['combine']} | {run['samples']} | "
                f"{run['frame_ms']:.1f} | {_f(o['mae'])} | {_f(o['rmse'])} | {_f(o['ssim'], 3)} "
                f"| {o['bias']:+.4f} | {_f(m['low']['rmse'])} | {_f(m['mid']['rmse'])} | "
                f"{_f(m['high']['rmse'])} | {_f(m['obscurance_rgb']['rmse'])} |"
            )
        lines += ["", f"![{rec['scene']} error]({rec['plot']})", ""]
        for path in rec.get("gallery", []):
            lines.append(f"![{rec['scene']} gallery]({path})")
    path = out / "quality.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def main(argv=None) -> int:
    args = parse_args(argv)
    out: Path = args.out
    img_dir = out / "img" / "quality"
    img_dir.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    started = time.perf_counter()
    meta = {
        "command": " ".join(["python benchmarks/quality.py", *(argv or sys.argv[1:])]),
        "date": datetime.datetime.now().isoformat(timespec="minutes"),
        "machine": f"{platform.machine()}, {os.cpu_count()} CPUs, "
        f"Python {platform.python_version()}",
        "gl_renderer": renderer.ctx.info["GL_RENDERER"],
        "size": list(args.size),
        "spp": args.spp,
        "frames": args.frames,
        "samples": list(args.samples),
        "estimators": list(args.estimators),
        "combines": list(args.combines),
    }
    log(
        f"quality: scenes {', '.join(args.scenes)}; {args.size[0]}x{args.size[1]}, "
        f"reference {args.spp} spp, samples {args.samples}"
    )
    scenes = []
    for name in args.scenes:
        scenes.append(run_scene(name, args, renderer, img_dir))
        result = {"meta": {**meta, "seconds": time.perf_counter() - started}, "scenes": scenes}
        (out / "quality.json").write_text(to_json(result) + "\n")  # after every scene
    report = write_report(result, out)
    log(
        f"quality: wrote {report}, {out / 'quality.json'} and {img_dir}/ in "
        f"{time.perf_counter() - started:.0f} s"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
