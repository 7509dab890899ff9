"""Which colour-bleeding default: the final image's error against a one-bounce reference.

For each built-in scene, one SSO frame per bleeding variant (``normalize_bleeding`` on and off x
``bleeding`` strengths) is compared with :func:`obscurances.bounce.trace_bounce` (one bounce of
the ambient light within the low band's reach) by :func:`obscurances.bounce.final_error`:
``rmse`` of the linear final image, its ``bias`` (negative: darker than the reference),
``gain_rmse`` (after one least-squares gain: a global darkening left out) and ``hue_rmse``
(chromaticity only: the hues a variant invents). ``traced_model`` is the same for
the ray-traced obscurance reference of that variant (:func:`obscurances.trace.trace_reference`),
the bleeding model without the screen-space estimator. ``reference_noise_rmse``: the bounce
reference's own Monte Carlo error, from two seeds (RMSE of their difference / sqrt 2).

    python benchmarks/bleeding_choice.py            # writes docs/bench/bleeding_choice.json

Small sizes and spp so that it runs in a few minutes on two cores.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import common
import numpy as np
from toolkit import BENCH, provenance, shown, write_json

from obscurances import SSOSettings, render_scene
from obscurances.bounce import final_error, trace_bounce
from obscurances.builtin import make
from obscurances.progress import progress_bar
from obscurances.renderer import Renderer
from obscurances.trace import SceneTracer, trace_reference

# The built-in scenes with colour. The white ones (plane, crease, bump, bigbox) are left out: a
# white occluder sends back all the ambient light, the one-bounce reference is 1 everywhere and
# every bleeding variant draws the same image there.
SCENES = ["default", "wall", "cornell", "city", "slide", "redwall"]
STRENGTHS = [0.0, 0.25, 0.5, 0.75, 1.0]


def variants() -> list[tuple[str, SSOSettings]]:
    out = []
    for normalize in (True, False):
        for b in STRENGTHS:
            if b == 0.0 and not normalize:  # bleeding 0 is grey whatever the normalisation
                continue
            name = f"normalize={'on' if normalize else 'off'},bleeding={b:g}"
            out.append((name, SSOSettings(bleeding=b, normalize_bleeding=normalize)))
    return out


def run_scene(name, size, spp, model_spp, renderer) -> dict:
    scene = make(name)
    tracer = SceneTracer(scene)
    base = SSOSettings()
    maps0 = render_scene(scene, size=size, settings=base, renderer=renderer)
    ref = trace_bounce(scene, maps0, base, spp=spp, seed=1, scene_tracer=tracer)
    ref2 = trace_bounce(scene, maps0, base, spp=spp, seed=2, scene_tracer=tracer)
    d = (ref.final - ref2.final)[ref.mask]
    out = {
        "dmax": ref.dmax,
        "covered_pixels": int(ref.mask.sum()),
        "reference_noise_rmse": float(np.sqrt(np.mean(d.astype(np.float64) ** 2)) / math.sqrt(2)),
        "variants": {},
    }
    for vname, settings in variants():
        maps = render_scene(scene, size=size, settings=settings, renderer=renderer)
        assert np.array_equal(maps.mask, ref.mask)  # lighting knobs do not move the G-buffer
        traced = trace_reference(scene, maps, settings, spp=model_spp, seed=1, scene_tracer=tracer)
        out["variants"][vname] = {
            "sso": final_error(maps.final, ref),
            "traced_model": final_error(traced.maps.final, ref),
        }
    return out


def summarise(scenes: dict) -> dict:
    names = [v for v, _ in variants()]
    mean = {}
    for v in names:
        mean[v] = {
            src: {
                k: float(np.mean([s["variants"][v][src][k] for s in scenes.values()]))
                for k in ("rmse", "bias", "gain_rmse", "hue_rmse")
            }
            for src in ("sso", "traced_model")
        }
    best = {
        f"{src}_{k}": min(names, key=lambda v, src=src, k=k: mean[v][src][k])
        for src in ("sso", "traced_model")
        for k in ("rmse", "gain_rmse", "hue_rmse")
    }
    wins = {
        v: sum(
            1
            for s in scenes.values()
            if min(names, key=lambda x, s=s: s["variants"][x]["sso"]["rmse"]) == v
        )
        for v in names
    }
    return {"mean_over_scenes": mean, "best": best, "sso_rmse_wins_per_variant": wins}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", nargs="+", default=SCENES, help="built-in scenes")
    ap.add_argument("--size", type=common.size, default=(160, 120), help="WxH; default 160x120")
    ap.add_argument("--spp", type=int, default=256, help="bounce reference rays per pixel")
    ap.add_argument("--model-spp", type=int, default=64, help="traced obscurance rays per pixel")
    ap.add_argument("--out", type=Path, default=BENCH / "bleeding_choice.json")
    args = ap.parse_args(argv)
    start = time.perf_counter()
    renderer = Renderer()
    scenes = {}
    bar = progress_bar(len(args.scenes), "scenes", "scene")
    for name in args.scenes:
        scenes[name] = run_scene(name, args.size, args.spp, args.model_spp, renderer)
        bar.update(1)
    bar.close()
    doc = provenance(
        what=__doc__.split("\n\n")[1].replace("\n", " "),
        size=list(args.size),
        bounce_spp=args.spp,
        model_spp=args.model_spp,
        seconds=round(time.perf_counter() - start, 1),
        summary=summarise(scenes),
        scenes=scenes,
    )
    write_json(args.out, doc, indent=2)
    s = doc["summary"]
    print(
        f"{'variant':30} {'sso rmse':>9} {'bias':>8} {'gain':>7} {'hue':>7}   "
        f"{'model rmse':>10} {'gain':>7} {'hue':>7}"
    )
    for v, m in s["mean_over_scenes"].items():
        a, t = m["sso"], m["traced_model"]
        print(
            f"{v:30} {a['rmse']:9.4f} {a['bias']:+8.4f} {a['gain_rmse']:7.4f} "
            f"{a['hue_rmse']:7.4f}   {t['rmse']:10.4f} {t['gain_rmse']:7.4f} {t['hue_rmse']:7.4f}"
        )
    print("best:", json.dumps(s["best"]))
    print(f"{doc['seconds']} s -> {shown(args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
