"""How `obscurances dataset` scales from 1 to 2 local Ray workers (issue 16).

One manifest: five built-in scenes and the Stanford bunny (../shared/models/stanford-bunny), 8
views each (an orbit of 4 and 4 random views around the model), 320x240, the G-buffer, the SSO
maps and the scene reference at 128 rays per pixel: 48 samples, in chunks of 2 (so that the two
workers end within a sample or two of each other). It runs into a fresh folder with 1 worker and
then with 2, in one local Ray session of 2 CPUs started once (so ``ray.init`` is in neither time;
each run's time includes starting its workers: processes, GL contexts, shader compilation; a
small untimed run warms the caches first), prints samples per minute for each and checks that
the two folders hold the same bytes. ``--rounds N`` repeats the pair (1, 2, 1, 2, ...) and
reports the median per count.

    python benchmarks/dataset_scaling.py            # about 3-4 minutes on an idle 2-core machine

writes docs/bench/dataset_scaling.json and the "Measured scaling" section of docs/dataset.md
(between its markers; ``--no-doc`` leaves the document alone, ``--doc-only`` rewrites it from the
JSON). A scaling number is meaningful only on a machine that nothing else is using: the JSON
records the load average before and after.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _provenance import ROOT, git_state, loadavg, machine

JSON_OUT = ROOT / "docs" / "bench" / "dataset_scaling.json"
DOC = ROOT / "docs" / "dataset.md"
MARKERS = ("<!-- dataset-scaling:start -->", "<!-- dataset-scaling:end -->")
BUNNY = ROOT / ".." / "shared" / "models" / "stanford-bunny" / "bun_zipper.ply"
BUILTINS = ("cornell", "default", "wall", "slide", "city")


def manifest_text(size: str, spp: int) -> str:
    models = "".join(f'[[models]]\nbuiltin = "{b}"\n\n' for b in BUILTINS)
    models += f'[[models]]\npath = "{BUNNY.resolve().as_posix()}"\n\n'
    return (
        f'spp = {spp}\nsizes = ["{size}"]\nchunk = 2\nholds = ["gbuffer", "sso", "reference"]\n\n'
        + models
        + '[[views]]\nkind = "orbit"\ncount = 4\nelevation = 25.0\n\n'
        + '[[views]]\nkind = "around"\ncount = 4\nseed = 16\n'
    )


def digests(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.glob("*.npz")}


def one_run(manifest: Path, folder: Path, workers: int) -> tuple[dict, dict[str, str]]:
    from obscurances.dataset import run_dataset

    start = time.perf_counter()
    s = run_dataset(manifest, folder, workers=workers, progress=False, engine="ray")
    wall = time.perf_counter() - start
    if s.failed or s.written != s.total:
        raise SystemExit(f"run with {workers} workers: {s.line()}; failures {s.failures}")
    return {
        "workers": s.workers,
        "samples": s.written,
        "seconds": round(s.seconds, 2),
        "wall_seconds": round(wall, 2),
        "samples_per_minute": round(s.samples_per_minute, 2),
        "rays_per_second_per_worker": [round(r) for r in s.rays_per_second.values()],
    }, digests(folder)


def measure(args: argparse.Namespace) -> dict:
    import ray

    if not BUNNY.exists():
        raise SystemExit(f"{BUNNY} is not here: the benchmark needs the shared models")
    work = Path(tempfile.mkdtemp(prefix="dataset-scaling-"))
    try:
        manifest = work / "manifest.toml"
        manifest.write_text(manifest_text(args.size, args.spp))
        info = {"machine": machine(), "git": git_state()}
        load = info["machine"]["loadavg_start"]
        if load and load[0] > 0.5:
            print(f"warning: load average {load[0]:.2f} at the start: the machine is not idle")
        start = time.perf_counter()
        ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
        info["ray_init_seconds"] = round(time.perf_counter() - start, 2)
        # Untimed: a small run first, so that neither timed run pays alone for what the first
        # one would (Mesa's on-disk shader cache, the model file and bytecode in the page cache).
        warm = work / "warm.toml"
        warm.write_text(manifest_text("64x48", 4).replace("count = 4", "count = 1"))
        one_run(warm, work / "out-warm", 2)
        runs, first = [], None
        for r in range(args.rounds):
            for workers in (1, 2):
                folder = work / f"out-{workers}-{r}"
                run, digest = one_run(manifest, folder, workers)
                run["identical_to_first"] = first is None or digest == first
                first = first or digest
                runs.append(run)
                print(
                    f"{workers} worker{'s' * (workers > 1)}: {run['samples']} samples in "
                    f"{run['seconds']:.1f} s = {run['samples_per_minute']:.1f} per minute"
                    + ("" if run["identical_to_first"] else "  (BYTES DIFFER)"),
                    flush=True,
                )
                shutil.rmtree(folder)  # its digests are kept
        ray.shutdown()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    per = {
        w: statistics.median(r["samples_per_minute"] for r in runs if r["workers"] == w)
        for w in (1, 2)
    }
    result = {
        "what": "obscurances dataset, one manifest, 1 then 2 local Ray workers (one CPU each)",
        "manifest": {
            "models": [*BUILTINS, "stanford-bunny/bun_zipper.ply"],
            "views_per_model": 8,
            "size": args.size,
            "spp": args.spp,
            "holds": ["gbuffer", "sso", "reference"],
            "samples": runs[0]["samples"],
        },
        "rounds": args.rounds,
        "runs": runs,
        "samples_per_minute_median": {str(w): round(v, 2) for w, v in per.items()},
        "speedup_2_over_1": round(per[2] / per[1], 3),
        "byte_identical": all(r["identical_to_first"] for r in runs),
        **info,
        "loadavg_end": loadavg(),
    }
    print(
        f"2 workers / 1 worker: {result['speedup_2_over_1']:.2f}x; samples byte-identical: "
        f"{result['byte_identical']}; load average {info['machine']['loadavg_start']} -> "
        f"{result['loadavg_end']}"
    )
    return result


def doc_section(r: dict) -> str:
    m = r["manifest"]
    lines = [
        MARKERS[0],
        "<!-- Generated by benchmarks/dataset_scaling.py from docs/bench/dataset_scaling.json; "
        "do not edit by hand. -->",
        "",
        f"{m['samples']} samples ({len(m['models'])} models x {m['views_per_model']} views, "
        f"{m['size']}, {m['spp']} rays per pixel, {' + '.join(m['holds'])}), one local Ray "
        f"session of 2 CPUs, {r['machine']['cpus']} CPUs on the machine, load average "
        f"{r['machine']['loadavg_start']} before and {r['loadavg_end']} after; git "
        f"{r['git'].get('head', '?')[:10]}.",
        "",
        "| workers | samples | seconds | samples per minute | M rays/s per worker |",
        "|---:|---:|---:|---:|---|",
    ]
    for run in r["runs"]:
        rates = ", ".join(f"{x / 1e6:.2f}" for x in run["rays_per_second_per_worker"])
        lines.append(
            f"| {run['workers']} | {run['samples']} | {run['seconds']:.1f} | "
            f"{run['samples_per_minute']:.1f} | {rates} |"
        )
    lines += [
        "",
        f"2 workers over 1: **{r['speedup_2_over_1']:.2f}x** (medians over {r['rounds']} "
        f"round{'s' * (r['rounds'] > 1)}; issue 16 asks for at least 1.7x: "
        f"{'met' if r['speedup_2_over_1'] >= 1.7 else 'not met'}); samples byte-identical "
        f"across the runs: **{'yes' if r['byte_identical'] else 'NO'}**. A run's seconds "
        "include starting its workers (processes, GL contexts, shaders), not `ray.init`."
        + (
            " The machine was not idle (load average above 0.5 at the start): this ratio "
            "measures the other load as much as the scaling."
            if (r["machine"]["loadavg_start"] or [0])[0] > 0.5
            else ""
        ),
        MARKERS[1],
    ]
    return "\n".join(lines)


def write_doc(result: dict) -> None:
    text = DOC.read_text()
    a, b = (text.index(m) for m in MARKERS)
    DOC.write_text(text[:a] + doc_section(result) + text[b + len(MARKERS[1]) :])
    print(f"wrote the measured-scaling section of {DOC.relative_to(ROOT)}")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", default="320x240", help="image size; default 320x240")
    p.add_argument("--spp", type=int, default=128, help="rays per pixel; default 128")
    p.add_argument("--rounds", type=int, default=1, help="(1, 2) pairs to run; default 1")
    p.add_argument("--no-doc", action="store_true", help="leave docs/dataset.md alone")
    p.add_argument("--doc-only", action="store_true", help="rewrite the doc from the JSON")
    p.add_argument("--json", type=Path, default=JSON_OUT, help=f"default {JSON_OUT}")
    args = p.parse_args()
    if args.doc_only:
        write_doc(json.loads(args.json.read_text()))
        return 0
    result = measure(args)
    args.json.parent.mkdir(parents=True, exist_ok=True)
    args.json.write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {args.json}")
    if not args.no_doc:
        write_doc(result)
    return 0 if result["byte_identical"] else 1


if __name__ == "__main__":
    sys.exit(main())
