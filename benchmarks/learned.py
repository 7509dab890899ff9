"""The learned estimator (issue 24): its training, and its score against both references.

    python benchmarks/learned.py train [--data DIR] [--steps 600] [--seed 24]
    python benchmarks/learned.py score [--size 400x300] [--spp 256] [--scenes ...] [--quick]

``train`` makes the dataset of benchmarks/learned/train.toml (``obscurances dataset``, in this
process, into --data: default a folder of the system's temporary folder, resumed if there),
trains the network of :mod:`obscurances.dataset.learned` on it with torch on the CPU (minibatches of
--batch random --crop-pixel crops, Adam with a cosine schedule, L1 over covered pixels against
``ref_obscurance``, seed ``--seed``), and writes src/obscurances/dataset/learned_weights.json and
docs/bench/learned_train.json.
Every tenth sample of the plan is held out for the validation loss.

``score`` renders each scene of the quality report (the built-ins and the models found under
``--models``) with its camera; traces the scene and height-field references (cached in
--cache, the estimators' cache and key); scores the analytic estimators (the default horizon
estimator, the same with twice the slices per band, the paper's preset) and the learned one (the
default's maps, then the network on the read-back maps) against both; times the analytic frames
interleaved (toolkit.interleaved_frames) and the learned post-process (read-back and network,
obscurance.timing.wall_ms) on the same renderer; and writes docs/bench/learned.json and the
``learned`` section of docs/quality.md.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import BUILTIN, MODELS, MODELS_DIR, REFERENCE_CACHE, load, size, words
from toolkit import (
    BENCH,
    ROOT,
    finished,
    fmt,
    interleaved_frames,
    log,
    md_table,
    provenance,
    write_json,
    write_section,
)

from obscurances import Renderer, SSOSettings
from obscurances.compare import map_metrics
from obscurances.dataset.learned import (
    FEATURES,
    WEIGHTS,
    features,
    learned_obscurance,
    load_weights,
)
from obscurances.settings import BANDS

MANIFEST = Path(__file__).resolve().parent / "learned" / "train.toml"
DATA = Path(tempfile.gettempdir()) / "obscurances-learned-data"
DOC = ROOT / "docs" / "quality.md"
HOLD_OUT = 10  # every tenth sample of the plan is the validation set


# ---------------------------------------------------------------------------------- training
def network(torch):
    """The torch twin of obscurances.dataset.learned.forward: 8 -> 8 (3x3) -> 8 (3x3, dilation
    2) -> 1. The last layer starts at zero, so training starts from SSO's own combination."""
    n = len(FEATURES)
    net = torch.nn.Sequential(
        torch.nn.Conv2d(n, 8, 3, padding=1),
        torch.nn.ReLU(),
        torch.nn.Conv2d(8, 8, 3, padding=2, dilation=2),
        torch.nn.ReLU(),
        torch.nn.Conv2d(8, 1, 1),
    )
    torch.nn.init.zeros_(net[4].weight)
    torch.nn.init.zeros_(net[4].bias)
    return net


def tensors(torch, samples: list[dict]):
    x = np.stack([features(s) for s in samples]).transpose(0, 3, 1, 2)
    y = np.stack([s["ref_obscurance"] for s in samples])[:, None]
    return torch.from_numpy(np.ascontiguousarray(x)), torch.from_numpy(y)


def crops(torch, x, y, count: int, side: int, gen):
    """``count`` random ``side`` x ``side`` crops of random training images (one minibatch)."""
    n, _, h, w = x.shape
    i = torch.randint(n, (count,), generator=gen)
    r = torch.randint(h - side + 1, (count,), generator=gen)
    c = torch.randint(w - side + 1, (count,), generator=gen)
    xb = torch.stack([x[a, :, b : b + side, d : d + side] for a, b, d in zip(i, r, c, strict=True)])
    yb = torch.stack([y[a, :, b : b + side, d : d + side] for a, b, d in zip(i, r, c, strict=True)])
    return xb, yb


def masked_l1(torch, net, x, y):
    pred = torch.clamp(x[:, :1] + net(x), 0.0, 1.0)
    m = x[:, -1:]
    return ((pred - y).abs() * m).sum() / m.sum()


def train(a: argparse.Namespace) -> int:
    import torch

    from obscurances.dataset import SampleFolder, run_dataset

    t0 = time.perf_counter()
    summary = run_dataset(MANIFEST, a.data, engine="process", workers=2, progress=False)
    log(summary.line())
    if summary.failed:
        raise SystemExit(f"{summary.failed} training samples failed: {summary.failures}")
    names = ["mask", "normal", *FEATURES[:4], "ref_obscurance"]
    folder = SampleFolder(a.data, names=names, meta=True)
    plan_keys = [r["key"] for r in folder.rows]
    samples = [folder[i] for i in range(len(folder))]
    val = [s for i, s in enumerate(samples) if i % HOLD_OUT == HOLD_OUT - 1]
    fit = [s for i, s in enumerate(samples) if i % HOLD_OUT != HOLD_OUT - 1]
    torch.manual_seed(a.seed)
    torch.set_num_threads(2)
    (x, y), (xv, yv) = tensors(torch, fit), tensors(torch, val)
    net = network(torch)
    opt = torch.optim.Adam(net.parameters(), lr=a.lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, a.steps)
    gen = torch.Generator().manual_seed(a.seed)
    curve = []
    with torch.no_grad():
        start = (float(masked_l1(torch, net, x, y)), float(masked_l1(torch, net, xv, yv)))
    for step in range(a.steps):
        xb, yb = crops(torch, x, y, a.batch, a.crop, gen)
        loss = masked_l1(torch, net, xb, yb)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if step % 100 == 0 or step == a.steps - 1:
            with torch.no_grad():
                fit_loss, val_loss = masked_l1(torch, net, x, y), masked_l1(torch, net, xv, yv)
            curve.append([step, float(fit_loss), float(val_loss)])
            log(f"step {step}: fit {curve[-1][1]:.4f}, held out {curve[-1][2]:.4f}")
    layers = [
        {
            "weight": m.weight.detach().numpy().tolist(),
            "bias": m.bias.detach().numpy().tolist(),
            "dilation": m.dilation[0],
        }
        for m in net
        if isinstance(m, torch.nn.Conv2d)
    ]
    made = {
        "command": f"python benchmarks/learned.py train --steps {a.steps} --batch {a.batch} "
        f"--crop {a.crop} --lr {a.lr} --seed {a.seed}",
        "manifest": MANIFEST.relative_to(ROOT).as_posix(),
        "samples": {"fit": len(fit), "validation": len(val)},
        "torch": torch.__version__,
    }
    WEIGHTS.write_text(json.dumps({"made": made, "features": list(FEATURES), "layers": layers}))
    load_weights.cache_clear()
    record = provenance(
        **made,
        seconds=round(time.perf_counter() - t0, 1),
        params=sum(p.numel() for p in net.parameters()),
        weights_bytes=WEIGHTS.stat().st_size,
        loss_before={"fit": start[0], "validation": start[1]},
        curve=curve,
        keys=plan_keys,
    )
    write_json(BENCH / "learned_train.json", finished(record))
    log(f"weights -> {WEIGHTS.relative_to(ROOT)} ({WEIGHTS.stat().st_size} bytes)")
    return 0


# ---------------------------------------------------------------------------------- scoring
def references(name, scene, maps, spp: int, cache: Path) -> dict[str, dict[str, np.ndarray]]:
    """The scene and height-field traces of ``maps``'s G-buffer, cached by the key and in the
    files of benchmarks/estimators.py (the two scripts share their traces)."""
    from obscurances.trace import trace_reference

    base = SSOSettings()
    key = hashlib.sha256(
        json.dumps([name, maps.position.shape, spp, base.to_dict()], sort_keys=True).encode()
        + maps.position.tobytes()
    ).hexdigest()[:16]
    out = {}
    cache.mkdir(parents=True, exist_ok=True)
    for kind, hf in (("scene", False), ("heightfield", True)):
        f = cache / f"{name}-{kind}-{spp}-{key}.npz"
        if not f.exists():
            ref = trace_reference(scene, maps, base, spp=spp, heightfield=hf).maps
            np.savez(f, **ref.arrays())
            log(f"{name}: {kind} traced, {spp} spp")
        with np.load(f) as z:
            out[kind] = {"obscurance": z["obscurance"], "mask": z["mask"]}
    return out


def configs() -> dict[str, SSOSettings]:
    """The analytic estimators scored beside the learned one (which post-processes the
    default's maps)."""
    default = SSOSettings()

    def times(k: int) -> SSOSettings:
        s = default
        for b in BANDS:
            s = s.replace_band(b, slices=k * getattr(default, b).slices)
        return s

    return {
        "horizon (default)": default,
        "horizon, 2x slices": times(2),
        "horizon, 4x slices": times(4),  # about the learned one's cost: the equal-time rival
        "paper preset": SSOSettings.preset("paper"),
    }


def score_scene(renderer, name: str, a: argparse.Namespace) -> dict:
    from obscurances.timing import wall_ms

    scene, camera = load(name, a.models, a.size)
    renderer.set_scene(scene)
    cfgs = configs()
    out: dict = {"configs": {}}
    maps = {}
    for label, s in cfgs.items():
        renderer.render(camera, s, a.size)
        maps[label] = renderer.read_maps(s)
    refs = references(name, scene, maps["horizon (default)"], a.spp, a.cache)
    mask = refs["scene"]["mask"].astype(bool)
    predicted = {k: m.obscurance for k, m in maps.items()}
    predicted["learned"] = learned_obscurance(maps["horizon (default)"])
    for label, o in predicted.items():
        out["configs"][label] = {
            kind: {k: map_metrics(o, ref["obscurance"], mask)[k] for k in ("mae", "ssim", "bias")}
            for kind, ref in refs.items()
        }
    ms = interleaved_frames(renderer, camera, cfgs, a.size, a.rounds)
    default = cfgs["horizon (default)"]

    def post() -> None:
        learned_obscurance(renderer.read_maps(default))

    renderer.render(camera, default, a.size)
    post()  # warm: the first read-back allocates
    post_ms = statistics.median(wall_ms(post) for _ in range(5))
    out["frame_ms"] = {**ms, "learned": ms["horizon (default)"] + post_ms}
    out["post_ms"] = post_ms
    return out


def score(a: argparse.Namespace) -> int:
    renderer = Renderer()
    result = provenance(
        size=list(a.size),
        spp=a.spp,
        rounds=a.rounds,
        weights=load_weights_made(),
        training_scenes=training_scenes(),
        scenes={},
    )
    for name in a.scenes:
        log(f"{name} ...")
        result["scenes"][name] = score_scene(renderer, name, a)
    write_json(BENCH / "learned.json", finished(result))
    write_section(DOC, "learned", report(result), before=None)
    log("docs/bench/learned.json, docs/quality.md (learned section)")
    return 0


def load_weights_made() -> dict:
    data = json.loads(WEIGHTS.read_text())
    params = sum(np.asarray(layer["weight"]).size + len(layer["bias"]) for layer in data["layers"])
    return {**data["made"], "params": int(params), "bytes": WEIGHTS.stat().st_size}


def training_scenes() -> list[str]:
    """The scenes of the report that the training manifest holds (other views of them)."""
    from obscurances.dataset import load_manifest

    held = {m.builtin or Path(m.path).name for m in load_manifest(MANIFEST).models}
    files = {n: Path(f).name for n, (f, _) in MODELS.items()}
    return [n for n in (*BUILTIN, *MODELS) if n in held or files.get(n) in held]


def _mean(xs) -> float:
    return float(np.mean(list(xs)))


def report(r: dict) -> list[str]:
    """The learned section of docs/quality.md, from learned.json (and learned_train.json)."""
    w, scenes, trained = r["weights"], r["scenes"], set(r["training_scenes"])
    labels = list(next(iter(scenes.values()))["configs"])
    t = json.loads((BENCH / "learned_train.json").read_text())
    last = t["curve"][-1]
    lines = [
        "## A learned estimator",
        "",
        "<!-- Generated by benchmarks/learned.py score from docs/bench/learned.json; do not edit "
        "by hand. -->",
        "",
        "A small convolutional network (`obscurances.dataset.learned`, in the spirit of NNAO and "
        "Deep Shading) post-processes the default's read-back maps: from SSO's three bands, their "
        "combination, the normal and the mask to a corrected combined obscurance. "
        f"{w['params']} parameters, {w['bytes']} bytes of JSON "
        "(src/obscurances/dataset/learned_weights.json), trained on the CPU by "
        f"`{w['command']}` on {w['manifest']} ({w['samples']['fit']} samples; "
        f"{w['samples']['validation']} held out) in {t['seconds']:.0f} s: L1 against "
        f"`ref_obscurance` {t['loss_before']['fit']:.4f} -> {last[1]:.4f} (fit), "
        f"{t['loss_before']['validation']:.4f} -> {last[2]:.4f} (held out). "
        f"Scored at {r['size'][0]}x{r['size'][1]} with {r['spp']}-ray references, "
        f"{r['machine'].get('cpus', '?')} CPUs, Mesa llvmpipe, load average "
        f"{r['machine']['loadavg_start']} before and {r['machine'].get('loadavg_end')} after; "
        f"git {r['git'].get('head', '?')[:10]}. Scenes marked * are in the training data (other "
        "views of them); the others were never seen. The learned estimator predicts the "
        "combined map only: its bands are the default's.",
        "",
    ]
    for kind, title in (("scene", "the scene trace"), ("heightfield", "the height field")):
        lines += [f"Combined obscurance, MAE against {title} (lowest in bold):", ""]
        rows = []
        for name, sc in scenes.items():
            maes = {k: sc["configs"][k][kind]["mae"] for k in labels}
            best = min(maes.values())
            cells = [f"**{fmt(v, 3)}**" if v == best else fmt(v, 3) for v in maes.values()]
            rows.append([name + (" *" if name in trained else ""), *cells])
        means = [
            fmt(_mean(sc["configs"][k][kind]["mae"] for sc in scenes.values()), 3) for k in labels
        ]
        rows.append(["mean", *means])
        lines += [*md_table(["scene", *labels], rows), ""]
    ms = {k: _mean(sc["frame_ms"][k] for sc in scenes.values()) for k in labels}
    ssim = {
        k: _mean(sc["configs"][k]["scene"]["ssim"] or 0 for sc in scenes.values()) for k in labels
    }
    lines += [
        "Cost (mean over the scenes of the frame's milliseconds; the learned one: the "
        "default's frame, then reading the maps back and the network in NumPy) and mean "
        "SSIM against the scene trace:",
        "",
    ]
    cost = [[k, f"{ms[k]:.1f}", fmt(ssim[k], 3)] for k in labels]
    lines += [*md_table(["estimator", "frame ms", "SSIM (scene)"], cost), ""]
    lines += [*verdict(scenes, trained, ms), ""]
    return lines


def verdict(scenes: dict, trained: set, ms: dict) -> list[str]:
    """Whether the learned estimator beats the analytic ones, and where, said from the data."""
    out = []
    said = []
    for kind, title in (("scene", "the scene trace"), ("heightfield", "the height field")):
        wins = {
            n
            for n, sc in scenes.items()
            if sc["configs"]["learned"][kind]["mae"]
            < min(v[kind]["mae"] for k, v in sc["configs"].items() if k != "learned")
        }
        seen = [n for n in scenes if n in trained]
        unseen = [n for n in scenes if n not in trained]
        said.append(
            f"against {title} it has a lower MAE than every analytic estimator on "
            f"{len(wins & set(seen))} of the {len(seen)} training scenes and on "
            f"{len(wins & set(unseen))} of the {len(unseen)} unseen ones"
            f" ({', '.join(sorted(wins & set(unseen))) or 'none'})"
        )
    out.append(
        f"**Plainly:** {said[0]}; {said[1]}. It costs "
        f"{ms['learned'] / ms['horizon (default)']:.1f}x the default's frame: reading the maps "
        "back and the network in NumPy cost more than the frame (a shader with the weights "
        "baked in, as NNAO runs, is not built), so at equal time the analytic estimator with "
        "more slices is the rival. Per rival:"
    )
    for kind, title in (("scene", "the scene trace"), ("heightfield", "the height field")):
        for rival in ("horizon (default)", "horizon, 2x slices", "horizon, 4x slices"):
            won = [
                n
                for n, sc in scenes.items()
                if sc["configs"]["learned"][kind]["mae"] < sc["configs"][rival][kind]["mae"]
            ]
            unseen = [n for n in won if n not in trained]
            total_unseen = sum(n not in trained for n in scenes)
            out.append(
                f"- Against {title}, the learned estimator has a lower MAE than *{rival}* "
                f"({ms[rival]:.1f} ms against its {ms['learned']:.1f} ms) on {len(won)} of "
                f"{len(scenes)} scenes ({', '.join(won) or 'none'}); on {len(unseen)} of the "
                f"{total_unseen} scenes it never saw."
            )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="make the training data and the weights")
    t.add_argument("--data", type=Path, default=DATA, help="the training dataset's folder")
    t.add_argument("--steps", type=int, default=2000, help="Adam steps (minibatches of crops)")
    t.add_argument("--batch", type=int, default=16, help="crops per minibatch")
    t.add_argument("--crop", type=int, default=64, help="a crop's side in pixels")
    t.add_argument("--lr", type=float, default=0.01, help="Adam's first learning rate")
    t.add_argument("--seed", type=int, default=24)
    s = sub.add_parser("score", help="score the weights on the report's scenes")
    s.add_argument("--size", type=size, default=None, help="WxH; default 400x300 (quick 200x150)")
    s.add_argument("--spp", type=int, default=None, help="reference rays; default 256 (quick 64)")
    s.add_argument("--scenes", type=words, default=None, help="default: all found")
    s.add_argument("--models", type=Path, default=MODELS_DIR)
    s.add_argument("--cache", type=Path, default=REFERENCE_CACHE)
    s.add_argument("--rounds", type=int, default=3, help="timing rounds")
    s.add_argument("--quick", action="store_true", help="200x150, 64 rays")
    s.add_argument("--report-only", action="store_true", help="the section from learned.json")
    a = ap.parse_args(argv)
    if a.command == "train":
        return train(a)
    if a.report_only:
        write_section(DOC, "learned", report(json.loads((BENCH / "learned.json").read_text())))
        return 0
    a.size = a.size or ((200, 150) if a.quick else (400, 300))
    a.spp = a.spp or (64 if a.quick else 256)
    if a.scenes is None:
        a.scenes = (*BUILTIN, *(n for n, (f, _) in MODELS.items() if (a.models / f).is_file()))
    return score(a)


if __name__ == "__main__":
    sys.exit(main())
