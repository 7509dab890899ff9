"""Estimators against both references, per band and combined, at measured frame cost (issue 11).

    python benchmarks/estimators.py [--size 400x300] [--spp 256] [--scenes default,sponza]
                                    [--models ../shared/models] [--cache DIR] [--rounds 3]

For each scene of the quality report (the built-in scenes and the models found under
``--models``): the SSO G-buffer at ``--size``, traced once against the scene and once against the
height field (``trace_reference(heightfield=True)``: what one layer of depth can know), each
with ``--spp`` rays (cached in ``--cache``); every configuration below rendered on it; MAE, SSIM
and bias of each band and of the combined map against both references; the frame time of each
configuration, interleaved with the others round by round on the same machine; two pattern
measures of the single frame (the spectral peak at the 4x4 tile's frequency, and the fraction of
isolated outlier pixels). Writes docs/bench/estimators.json, the gallery images, and the section
between the ``estimators`` markers of docs/quality.md.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from PIL import Image

from obscurances import Renderer, SSOSettings
from obscurances.compare import map_metrics
from obscurances.parsing import parse_size
from obscurances.settings import BANDS
from obscurances.trace import trace_reference

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import BUILTIN, MODELS, MODELS_DIR, REFERENCE_CACHE, load
from toolkit import ROOT, fmt, interleaved_frames, log, machine, md_table

MAPS = (*BANDS, "obscurance", "obscurance_rgb")
BEGIN, END = "<!-- estimators:begin -->", "<!-- estimators:end -->"
# Issue 11's bars: the high and mid bands against the height field (MAE, SSIM).
BARS = {"high": (0.04, 0.85), "mid": (0.06, 0.80)}
TILE = 4  # the rotation tile of the paper's pattern (settings.ROTATION_TILE)


def facae27() -> SSOSettings:
    """The default of facae27 as a configuration (issue 20's baseline): every band from the
    depth buffer, the mid band one slice of 6 steps at half size."""
    return SSOSettings(low_source="screen").replace_band("mid", steps=6, resolution=2)


FACAE27 = "facae27 default (screen low band)"


def configs() -> dict[str, SSOSettings]:
    """The configurations compared. ``before`` is the default of f9b8da4 (the paper's estimator
    with the bands at 1/4, 1/2, 1 size and filtered 3, 2, 0), which the new one must beat;
    ``facae27`` the default before the low band came from the scene (issue 20)."""
    paper = SSOSettings.preset("paper")
    before = paper
    for b, (k, r) in zip(BANDS, ((4, 3), (2, 2), (1, 0)), strict=True):
        before = before.replace_band(b, resolution=k, filter_radius=r)
    new = SSOSettings()
    return {
        "before (paper, f9b8da4 default)": before,
        "hemisphere": before.replace(estimator="hemisphere"),
        "preset paper": paper,
        FACAE27: facae27(),
        "facae27, low band from voxels 128": facae27().replace(low_source="voxels", voxel_near=0.0),
        "horizon (default)": new,
        "default, low band from the screen": new.replace(low_source="screen"),
        "default, near field from the screen (voxel-near 0.1)": new.replace(voxel_near=0.1),
        "default, mid at half size 1x6": new.replace_band("mid", steps=6, resolution=2),
        "default, mid 1x3": new.replace_band("mid", steps=3),
        "horizon thickness 1000": new.replace(thickness=1000.0),
    }


# ---------------------------------------------------------------------------------- references
def references(
    name,
    scene,
    maps,
    spp: int,
    cache: Path,
    settings: SSOSettings | None = None,
    keep: tuple[str, ...] = MAPS,
    file: str = "{name}-{kind}-{spp}-{key}.npz",
) -> dict[str, dict[str, np.ndarray]]:
    """The scene and height-field traces of ``maps``'s G-buffer with ``settings`` (default
    ``SSOSettings()``: the reaches, transfer and bleeding the traces depend on), cached in
    ``cache`` by their inputs under ``file``: per kind, ``keep``'s maps and the boolean "mask".
    voxels.py, learned.py and peers.py (its own ``file``, two maps) trace through it too."""
    base = settings or SSOSettings()
    key = hashlib.sha256(
        json.dumps([name, maps.position.shape, spp, base.to_dict()], sort_keys=True).encode()
        + maps.position.tobytes()
    ).hexdigest()[:16]
    cache.mkdir(parents=True, exist_ok=True)
    out = {}
    for kind, hf in (("scene", False), ("heightfield", True)):
        f = cache / file.format(name=name, kind=kind, spp=spp, key=key)
        if not f.exists():
            t0 = time.perf_counter()
            ref = trace_reference(scene, maps, base, spp=spp, heightfield=hf).maps.arrays()
            np.savez(f, **{k: ref[k] for k in (*keep, "mask")})
            log(
                f"{name}: {kind} traced ({base.transfer.name.lower()}), {spp} spp, "
                f"{time.perf_counter() - t0:.0f} s"
            )
        with np.load(f) as z:
            out[kind] = {k: z[k] for k in keep}
            out[kind]["mask"] = z["mask"].astype(bool)
    return out


# ---------------------------------------------------------------------------------- measures
def tile_peak(o: np.ndarray, mask: np.ndarray) -> float:
    """Power of the single frame's fine grain at the 4x4 tile's frequencies over the median
    power at the same radius: about 1 for grain without a period, far above for a regular dot
    pattern. The grain is the map less its 9x9 masked mean, so that the image's own content
    (edges, gradients) does not count."""
    from scipy.ndimage import uniform_filter

    m = mask.astype(np.float64)
    local = uniform_filter(np.where(mask, o, 0.0), 9) / np.maximum(uniform_filter(m, 9), 1e-9)
    a = np.where(mask, o - local, 0.0)
    p = np.abs(np.fft.fft2(a)) ** 2
    h, w = a.shape
    fy, fx = np.meshgrid(np.fft.fftfreq(h), np.fft.fftfreq(w), indexing="ij")
    r = np.hypot(fx, fy)
    at = [(round(f1 * h) % h, round(f2 * w) % w) for f1, f2 in ((0, 0.25), (0.25, 0), (0.25, 0.25))]
    peak = max(p[i, j] for i, j in at)
    ring = (np.abs(r - 0.25) < 0.03) | (np.abs(r - 0.3536) < 0.03)
    return float(peak / max(np.median(p[ring]), 1e-30))


def outliers(o: np.ndarray, mask: np.ndarray, step: float = 0.1) -> float:
    """Fraction of covered pixels (with their 3x3 neighbourhood covered) more than ``step``
    from the median of their eight neighbours: isolated dots."""
    h, w = o.shape
    inner = mask[1:-1, 1:-1].copy()
    nb = []
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dy or dx:
                nb.append(o[1 + dy : h - 1 + dy, 1 + dx : w - 1 + dx])
                inner &= mask[1 + dy : h - 1 + dy, 1 + dx : w - 1 + dx]
    med = np.median(np.stack(nb), axis=0)
    off = np.abs(o[1:-1, 1:-1] - med) > step
    return float(off[inner].mean()) if inner.any() else 0.0


def measure(maps: dict, refs: dict) -> dict:
    mask = refs["scene"]["mask"].astype(bool)
    out: dict = {}
    for kind, ref in refs.items():
        out[kind] = {}
        for m in MAPS:
            mm = map_metrics(maps[m], ref[m], mask)
            out[kind][m] = {k: mm[k] for k in ("mae", "ssim", "bias")}
    out["tile_peak"] = tile_peak(maps["obscurance"], mask)
    out["outliers"] = outliers(maps["obscurance"], mask)
    return out


def frame_times(renderer, camera, size, settings: dict[str, SSOSettings], rounds: int) -> dict:
    """Median frame milliseconds per configuration, interleaved (``toolkit.interleaved_frames``,
    through obscurances.timing): per round every configuration draws one untimed frame, then
    two timed ones (render + finish, the application's frame). A static scene's voxel grid is
    made by the first frame of the first round, so the timed frames are its steady state."""
    return interleaved_frames(renderer, camera, settings, size, rounds)


def gallery(name: str, sso: dict, refs: dict, img_dir: Path) -> str:
    """SSO default | height field | scene reference | signed error against the scene."""
    mask = refs["scene"]["mask"].astype(bool)
    grey = np.float32(0.35)  # background: a value no map has
    cells = []
    for a in (sso["obscurance"], refs["heightfield"]["obscurance"], refs["scene"]["obscurance"]):
        cells.append(np.where(mask, a, grey))
    err = sso["obscurance"] - refs["scene"]["obscurance"]
    cells.append(np.where(mask, np.clip(0.5 + 2.5 * err, 0, 1), grey))
    img = np.concatenate(cells, axis=1)
    path = img_dir / f"estimators_{name}.png"
    Image.fromarray((np.clip(img, 0, 1) * 255 + 0.5).astype(np.uint8)).save(path, optimize=True)
    return f"{img_dir.name}/{path.name}"  # relative to the report


# ---------------------------------------------------------------------------------- report


def _machine(m: dict) -> str:
    return f"{m.get('cpus', '?')} CPUs, {m.get('platform', '?')}, Python {m.get('python', '?')}"


def short_of_the_bars(result: dict, new: str, old: str) -> list[str]:
    """Where the default misses a bar: the configuration of this run that comes closest, and
    its cost."""
    out = []
    for scene, rec in result["scenes"].items():
        cfgs = rec["configs"]
        for b, (mae_bar, ssim_bar) in BARS.items():
            n = cfgs[new]["heightfield"][b]
            if n["mae"] <= mae_bar and (n["ssim"] or 0) >= ssim_bar:
                continue
            best = max(cfgs, key=lambda k: cfgs[k]["heightfield"][b]["ssim"] or 0)
            bb = cfgs[best]["heightfield"][b]
            cost = rec["frame_ms"][best] / rec["frame_ms"][old]
            out.append(
                f"- {scene}, {b} band: the default {fmt(n['mae'], 3)} / {fmt(n['ssim'], 2)} "
                f"(bar {mae_bar} / {ssim_bar}); closest here: *{best}*, {fmt(bb['mae'], 3)} / "
                f"{fmt(bb['ssim'], 2)} at {cost:.2f}x the f9b8da4 frame."
            )
        n, o = cfgs[new]["scene"]["obscurance"]["mae"], cfgs[old]["scene"]["obscurance"]["mae"]
        if n >= o:
            out.append(
                f"- {scene}, combined against the scene: {fmt(n, 3)}, not below {fmt(o, 3)}."
            )
    if not out:
        return ["Every bar is met on every scene."]
    return ["What the default does not reach (MAE / SSIM against the height field):", "", *out]


# Issue 20's bars against facae27's default: the mid band against the height field (SSIM), the
# combined map no worse than the better of facae27's screen and voxel low bands, the frame.
MID_SSIM_BAR, COST_BAR_20 = 0.80, 1.25
VOXELS_128 = "facae27, low band from voxels 128"


def issue20_bars(result: dict, new: str) -> list[str]:
    """Per scene: the default's combined map against the scene beside the better of facae27's
    two low sources, its mid band against the height field, and its frame against facae27's."""
    rows, ratios = [], []
    for scene, rec in result["scenes"].items():
        c = rec["configs"]
        n = c[new]["scene"]["obscurance"]
        best = min(c[k]["scene"]["obscurance"]["mae"] for k in (FACAE27, VOXELS_128))
        mid = c[new]["heightfield"]["mid"]["ssim"] or 0.0
        ratio = rec["frame_ms"][new] / rec["frame_ms"][FACAE27]
        ratios.append(ratio)
        rows.append(
            [
                scene,
                f"{fmt(n['mae'], 3)} / {fmt(n['ssim'], 2)}",
                f"{fmt(best, 3)} {'✓' if n['mae'] <= best else '✗'}",
                f"{mid:.2f} {'✓' if mid >= MID_SSIM_BAR else '✗'}",
                f"{ratio:.2f}x",
            ]
        )
    lines = [
        "### The bars of issue 20 (the default against facae27's, interleaved in one run)",
        "",
        *md_table(
            "scene | combined vs scene MAE / SSIM | better of facae27 screen and voxels 128 "
            "| mid vs height field SSIM (bar 0.80) | frame vs facae27",
            rows,
        ),
        "",
        f"Median frame over the scenes at {result['size']}: **{statistics.median(ratios):.2f}x** "
        f"facae27's default (bar {COST_BAR_20}x).",
    ]
    cost = result.get("cost")
    if cost and FACAE27 in cost["frame_ms"]:
        r = cost["frame_ms"][new] / cost["frame_ms"][FACAE27]
        lines.append(
            f"On {cost['scene']} at {cost['size']} (the cost bar's scene): the default "
            f"{cost['frame_ms'][new]:.1f} ms against facae27's "
            f"{cost['frame_ms'][FACAE27]:.1f} ms, **{r:.2f}x** (bar {COST_BAR_20}x)."
        )
    return lines


BLEEDING_JSON = ROOT / "docs" / "bench" / "bleeding_choice.json"


def bleeding_section() -> list[str]:
    """The colour-bleeding choice, from benchmarks/bleeding_choice.py's JSON."""
    if not BLEEDING_JSON.exists():
        return []
    d = json.loads(BLEEDING_JSON.read_text())
    mean = d["summary"]["mean_over_scenes"]
    best = d["summary"]["best"]["sso_gain_rmse"]
    lines = [
        "### Colour bleeding against one bounce of light",
        "",
        f"Written by `{d['command'].strip()}` ({d['size'][0]}x{d['size'][1]}, one-bounce "
        f"reference of {d['bounce_spp']} rays per pixel, `obscurances.bounce`): the final "
        "image of each variant against one bounce of the ambient light within the low band's "
        "reach, mean over the coloured built-in scenes. *gain*: RMSE after one least-squares "
        "gain (the obscurance's own darkening left out, so the column judges the bleeding "
        "model); *hue*: chromaticity error only; *traced*: the same for the ray-traced "
        "obscurance reference of that variant (the model without the screen-space estimator).",
        "",
        "| variant | RMSE | bias | gain | hue | traced RMSE | traced gain |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for v, m in mean.items():
        a, t = m["sso"], m["traced_model"]
        mark = " **(default)**" if v == best else ""
        lines.append(
            f"| {v}{mark} | {a['rmse']:.4f} | {a['bias']:+.4f} | {a['gain_rmse']:.4f} | "
            f"{a['hue_rmse']:.4f} | {t['rmse']:.4f} | {t['gain_rmse']:.4f} |"
        )
    lines += ["", f"The default is the variant of lowest *gain*: {best}.", ""]
    return lines


def every_configuration(result: dict, names: list[str], old: str) -> list[str]:
    """Per scene, every configuration's frame, cost and errors, and its gallery image."""
    lines = ["", "### Every configuration, per scene", ""]
    head = (
        "| configuration | ms | cost | low hf | mid hf | high hf | combined hf (SSIM) "
        "| combined scene (SSIM) | bias scene | tile peak | dots |"
    )
    for scene, rec in result["scenes"].items():
        lines += [
            f"**{scene}** (MAE; hf = against the height field)",
            "",
            head,
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for k in names:
            c = rec["configs"][k]
            hf, sc = c["heightfield"], c["scene"]
            ms, cost = rec["frame_ms"][k], rec["frame_ms"][k] / rec["frame_ms"][old]
            lines.append(
                f"| {k} | {ms:.0f} | {cost:.2f}x"
                f" | {fmt(hf['low']['mae'], 3)} | {fmt(hf['mid']['mae'], 3)}"
                f" | {fmt(hf['high']['mae'], 3)}"
                f" | {fmt(hf['obscurance']['mae'], 3)} ({fmt(hf['obscurance']['ssim'], 2)})"
                f" | {fmt(sc['obscurance']['mae'], 3)} ({fmt(sc['obscurance']['ssim'], 2)})"
                f" | {sc['obscurance']['bias']:+.3f} | {c['tile_peak']:.1f}"
                f" | {100 * c['outliers']:.2f} % |"
            )
        hfo = rec["heightfield_vs_scene"]
        lines += [
            "",
            f"Height field against the scene: combined MAE {fmt(hfo['mae'], 3)}, SSIM "
            f"{fmt(hfo['ssim'], 2)}, bias {hfo['bias']:+.3f} (the one-layer bound).",
            "",
            f"![{scene}: SSO default | height field | scene reference | error]({rec['gallery']})",
            "",
        ]
    return lines


def report(result: dict) -> list[str]:
    names = list(result["configs"])
    new, old = "horizon (default)", "before (paper, f9b8da4 default)"
    lines = [
        BEGIN,
        "## Estimators against both references",
        "",
        f"Written by `python benchmarks/estimators.py` on {_machine(result['machine'])} "
        f"({result['date']}): {result['size']} pixels, references of {result['spp']} rays per "
        "pixel traced against the scene (the truth) and against the height field (what one "
        "layer of depth can know). Frame times are medians of frames drawn interleaved with "
        "every other configuration on the same machine; *cost* is the ratio to the f9b8da4 "
        "default on the same scene. *tile peak*: power at the 4x4 tile's frequency over the "
        "median power at that radius (about 1: no period); *dots*: fraction of covered pixels "
        "more than 0.1 from the median of their 8 neighbours.",
        "",
        "### The bars of issue 11 on every scene (the default against the f9b8da4 default)",
        "",
        "| scene | high vs height field MAE / SSIM | mid vs height field MAE / SSIM "
        "| combined vs scene MAE (before) | SSIM (before) | cost |",
        "|---|---|---|---|---|---:|",
    ]
    for scene, rec in result["scenes"].items():
        n, o = rec["configs"][new], rec["configs"][old]
        cells = [scene]
        for b in ("high", "mid"):
            mae, ssim = n["heightfield"][b]["mae"], n["heightfield"][b]["ssim"]
            ok = mae <= BARS[b][0] and (ssim or 0) >= BARS[b][1]
            cells.append(f"{fmt(mae, 3)} / {fmt(ssim, 2)} {'✓' if ok else '✗'}")
        nm, om = n["scene"]["obscurance"]["mae"], o["scene"]["obscurance"]["mae"]
        cells.append(f"{fmt(nm, 3)} ({fmt(om, 3)}) {'✓' if nm < om else '✗'}")
        cells.append(
            f"{fmt(n['scene']['obscurance']['ssim'], 2)}"
            f" ({fmt(o['scene']['obscurance']['ssim'], 2)})"
        )
        cells.append(f"{rec['frame_ms'][new] / rec['frame_ms'][old]:.2f}x")
        lines.append("| " + " | ".join(cells) + " |")
    cost = result.get("cost")
    if cost:
        ok = "within" if cost["ratio"] <= COST_BAR else "over"
        lines += [
            "",
            f"Frame cost on {cost['scene']} at {cost['size']} (the bar's measurement, "
            f"{cost['rounds']} interleaved rounds, {cost['date']}, load average at the start "
            f"{cost['machine'].get('loadavg_start', ['?'])[0]}): the default "
            f"{cost['frame_ms']['horizon (default)']:.1f} ms against "
            f"{cost['frame_ms']['before (paper, f9b8da4 default)']:.1f} ms, "
            f"**{cost['ratio']:.2f}x**, {ok} the {COST_BAR}x bar.",
        ]
    lines += ["", *issue20_bars(result, new), "", *short_of_the_bars(result, new, old)]
    lines += ["", *bleeding_section()]
    lines += every_configuration(result, names, old)
    lines.append(END)
    return lines


def write_doc(result: dict, doc: Path) -> None:
    text = doc.read_text() if doc.exists() else ""
    block = "\n".join(report(result)) + "\n"
    if BEGIN in text and END in text:
        text = text[: text.index(BEGIN)] + block + text[text.index(END) + len(END) + 1 :]
    elif "\n## " in text:  # first time: before the paper estimator's sections (quality.py)
        i = text.index("\n## ") + 1
        text = text[:i] + block + "\n" + text[i:]
    else:
        text = text.rstrip("\n") + "\n\n" + block
    doc.write_text(text)


# ---------------------------------------------------------------------------------- main
COST_BAR = 1.5  # issue 11: the default's frame at most 1.5 x the f9b8da4 default's


def frame_cost(args) -> dict:
    """The default's frame against the f9b8da4 default's on ``--cost-scene`` at
    ``--cost-size``, interleaved over ``--cost-rounds`` rounds on this machine."""
    size = parse_size(args.cost_size)
    scene, camera = load(args.cost_scene, args.models, size)
    renderer = Renderer()
    renderer.set_scene(scene)
    cfg = configs()
    names = ("before (paper, f9b8da4 default)", FACAE27, "horizon (default)")
    pair = {k: cfg[k].validate() for k in names}
    ms = frame_times(renderer, camera, size, pair, args.cost_rounds)
    renderer.release()
    before, new = ms["before (paper, f9b8da4 default)"], ms["horizon (default)"]
    return {
        "scene": args.cost_scene,
        "size": args.cost_size,
        "rounds": args.cost_rounds,
        "machine": machine(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "frame_ms": ms,
        "ratio": new / before,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="400x300")
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--scenes", default=",".join((*BUILTIN, *MODELS)))
    ap.add_argument("--models", type=Path, default=MODELS_DIR)  # $OBSCURANCES_MODELS
    ap.add_argument("--cache", type=Path, default=REFERENCE_CACHE)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", type=Path, default=ROOT / "docs" / "bench" / "estimators.json")
    ap.add_argument("--doc", type=Path, default=ROOT / "docs" / "quality.md")
    ap.add_argument("--cost-scene", default="sponza", help="the frame-cost bar's scene")
    ap.add_argument("--cost-size", default="800x600")
    ap.add_argument("--cost-rounds", type=int, default=8)
    ap.add_argument(
        "--cost-only",
        action="store_true",
        help="time the cost bar alone (on a quiet machine) into the existing JSON and rewrite "
        "the section",
    )
    args = ap.parse_args(argv)
    if args.cost_only:
        result = json.loads(args.json.read_text())
        result["cost"] = frame_cost(args)
        args.json.write_text(json.dumps(result, indent=1, sort_keys=True))
        write_doc(result, args.doc)
        print(f"cost {result['cost']['ratio']:.2f}x; wrote {args.json} and {args.doc}")
        return 0
    size = parse_size(args.size)
    args.cache.mkdir(parents=True, exist_ok=True)
    img_dir = args.doc.parent / "img"  # beside the report it belongs to
    img_dir.mkdir(parents=True, exist_ok=True)
    renderer = Renderer()
    cfg = {k: s.validate() for k, s in configs().items()}
    result = {
        "size": args.size,
        "spp": args.spp,
        "machine": machine(),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "configs": {k: s.to_dict() for k, s in cfg.items()},
        "scenes": {},
    }
    for name in args.scenes.split(","):
        if name in MODELS and not (args.models / MODELS[name][0]).is_file():
            print(f"  {name}: skipped, model not under {args.models}")
            continue
        scene, camera = load(name, args.models, size)
        renderer.set_scene(scene)
        renderer.render(camera, cfg["horizon (default)"], size)
        refs = references(
            name, scene, renderer.read_maps(cfg["horizon (default)"]), args.spp, args.cache
        )
        rec = {"configs": {}}
        for k, s in cfg.items():
            renderer.render(camera, s, size)
            maps = renderer.read_maps(s).arrays()
            rec["configs"][k] = measure(maps, refs)
            if k == "horizon (default)":
                rec["gallery"] = gallery(name, maps, refs, img_dir)
        mask = refs["scene"]["mask"].astype(bool)
        hv = map_metrics(refs["heightfield"]["obscurance"], refs["scene"]["obscurance"], mask)
        rec["heightfield_vs_scene"] = {k: hv[k] for k in ("mae", "ssim", "bias")}
        rec["frame_ms"] = frame_times(renderer, camera, size, cfg, args.rounds)
        result["scenes"][name] = rec
        n = rec["configs"]["horizon (default)"]["scene"]["obscurance"]["mae"]
        o = rec["configs"]["before (paper, f9b8da4 default)"]["scene"]["obscurance"]["mae"]
        print(f"{name}: combined MAE against the scene {o:.3f} -> {n:.3f}", flush=True)
    result["cost"] = frame_cost(args)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=1, sort_keys=True))
    write_doc(result, args.doc)
    print(f"wrote {args.json} and {args.doc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
