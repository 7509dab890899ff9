"""How `obscurances dataset` scales from 1 to 2 local Ray workers (issue 16), and from how much
work starting Ray pays at all (issue 23).

**Scaling.** One manifest: five built-in scenes and the Stanford bunny
(../shared/models/stanford-bunny), 8 views each (an orbit of 4 and 4 random views around the
model), 320x240, the G-buffer, the SSO maps and the scene reference at 128 rays per pixel: 48
samples, in chunks of 2. It runs into a fresh folder with 1 worker and then with 2, in one local
Ray session of 2 CPUs started once (``ray.init`` is in neither time; each run's time includes
starting its workers: processes, GL contexts, shader compilation; a small untimed run warms the
caches first), and checks that the two folders hold the same bytes. ``--rounds N`` repeats the
pair and reports the median per count.

**Threshold.** The same scenes, 1, 4 and 12 samples (the first of the manifest's views), each run
as the command runs it, whole: in this process (``engine="process"``, two tracing threads) and on
a local Ray of 2 workers started for it (``ray.init`` and ``ray.shutdown`` included), the two
interleaved size by size. A line through each engine's seconds against the rays planned (every
pixel, ``spp`` rays per reference) gives where they cross: the rays below which one process is
faster, ``RAY_MIN_RAYS`` of src/obscurances/dataset/run.py.

    python benchmarks/dataset_scaling.py [--only scaling|threshold]   # 5-8 minutes, idle

writes docs/bench/dataset_scaling.json (a part not run keeps its earlier record) and the
``dataset-scaling`` and ``dataset-threshold`` sections of docs/dataset.md (``--no-doc`` leaves the
document alone, ``--doc-only`` rewrites it from the JSON). Ratios are meaningful only on a
machine nothing else uses: the record keeps the load average before and after.
"""

from __future__ import annotations

import argparse
import hashlib
import logging
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

from toolkit import (
    BENCH,
    MODELS,
    ROOT,
    finished,
    log,
    md_table,
    provenance,
    read_json,
    write_json,
    write_section,
)

JSON_OUT = BENCH / "dataset_scaling.json"
DOC = ROOT / "docs" / "dataset.md"
BUNNY = MODELS / "stanford-bunny" / "bun_zipper.ply"
BUILTINS = ("cornell", "default", "wall", "slide", "city")
THRESHOLD_SAMPLES = (2, 6, 12)  # 1, 3 and 6 models of 2 orbit views


def manifest_text(size: str, spp: int, views: int = 4, around: bool = True) -> str:
    models = "".join(f'[[models]]\nbuiltin = "{b}"\n\n' for b in BUILTINS)
    models += f'[[models]]\npath = "{BUNNY.resolve().as_posix()}"\n\n'
    return (
        f'spp = {spp}\nsizes = ["{size}"]\nchunk = 2\nholds = ["gbuffer", "sso", "reference"]\n\n'
        + models
        + f'[[views]]\nkind = "orbit"\ncount = {views}\nelevation = 25.0\n\n'
        + (f'[[views]]\nkind = "around"\ncount = {views}\nseed = 16\n' if around else "")
    )


def digests(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in folder.glob("*.npz")}


def one_run(manifest, folder: Path, workers: int, engine: str = "ray") -> dict:
    from obscurances.dataset import run_dataset

    start = time.perf_counter()
    s = run_dataset(manifest, folder, workers=workers, progress=False, engine=engine)
    wall = time.perf_counter() - start
    if s.failed or s.written != s.total:
        raise SystemExit(f"run with {workers} workers: {s.line()}; failures {s.failures}")
    return {
        "engine": engine,
        "workers": s.workers,
        "samples": s.written,
        "seconds": round(s.seconds, 2),
        "wall_seconds": round(wall, 2),
        "samples_per_minute": round(s.samples_per_minute, 2),
        "rays_per_second_per_worker": [round(r) for r in s.rays_per_second.values()],
    }


def measure_scaling(args: argparse.Namespace, work: Path) -> dict:
    import ray

    manifest = work / "manifest.toml"
    manifest.write_text(manifest_text(args.size, args.spp))
    start = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    init_s = round(time.perf_counter() - start, 2)
    try:
        # Untimed: a small run first, so that neither timed run pays alone for what the first
        # one would (Mesa's on-disk shader cache, the model file and bytecode in the page cache).
        warm = work / "warm.toml"
        warm.write_text(manifest_text("64x48", 4, views=1))
        one_run(warm, work / "out-warm", 2)
        runs, first = [], None
        for r in range(args.rounds):
            for workers in (1, 2):
                folder = work / f"out-{workers}-{r}"
                run = one_run(manifest, folder, workers)
                digest = digests(folder)
                run["identical_to_first"] = first is None or digest == first
                first = first or digest
                runs.append(run)
                log(f"{workers} worker(s): {run['samples']} samples in {run['seconds']:.1f} s")
                shutil.rmtree(folder)  # its digests are kept
    finally:
        ray.shutdown()
    per = {
        w: statistics.median(r["samples_per_minute"] for r in runs if r["workers"] == w)
        for w in (1, 2)
    }
    return {
        "manifest": {
            "models": [*BUILTINS, "stanford-bunny/bun_zipper.ply"],
            "views_per_model": 8,
            "size": args.size,
            "spp": args.spp,
            "holds": ["gbuffer", "sso", "reference"],
            "samples": runs[0]["samples"],
        },
        "ray_init_seconds": init_s,
        "rounds": args.rounds,
        "runs": runs,
        "samples_per_minute_median": {str(w): round(v, 2) for w, v in per.items()},
        "speedup_2_over_1": round(per[2] / per[1], 3),
        "byte_identical": all(r["identical_to_first"] for r in runs),
    }


def fit(points: list[tuple[float, float]]) -> tuple[float, float]:
    """Least-squares line (intercept seconds, seconds per ray) through (rays, seconds)."""
    n = len(points)
    mx = sum(x for x, _ in points) / n
    my = sum(y for _, y in points) / n
    sxx = sum((x - mx) ** 2 for x, _ in points)
    slope = sum((x - mx) * (y - my) for x, y in points) / sxx
    return my - slope * mx, slope


def measure_threshold(args: argparse.Namespace, work: Path) -> dict:
    from obscurances.dataset import load_manifest
    from obscurances.dataset.plan import plan_samples
    from obscurances.dataset.run import _rays

    full = work / "threshold.toml"
    full.write_text(manifest_text(args.size, args.spp, views=2, around=False))
    manifest = load_manifest(full)
    plan = plan_samples(manifest)
    runs = []
    for count in THRESHOLD_SAMPLES:
        rays = sum(_rays(p) for p in plan[:count])
        for engine in ("process", "ray"):
            run = one_run(_first(manifest, count), work / f"t-{engine}-{count}", 2, engine)
            runs.append({**run, "planned_rays": rays})
            log(f"{count} samples, {engine}: {run['wall_seconds']:.1f} s")
    lines = {
        e: fit([(r["planned_rays"], r["wall_seconds"]) for r in runs if r["engine"] == e])
        for e in ("process", "ray")
    }
    (a_p, b_p), (a_r, b_r) = lines["process"], lines["ray"]
    cross = (a_r - a_p) / (b_p - b_r) if b_p > b_r else None
    return {
        "size": args.size,
        "spp": args.spp,
        "runs": runs,
        "lines": {e: {"seconds": a, "seconds_per_M_rays": b * 1e6} for e, (a, b) in lines.items()},
        "crossing_rays": cross,
    }


def _first(manifest, count: int):
    """``manifest`` cut to its first ``count`` samples: the models it needs, one view each."""
    import dataclasses

    per_model = len(manifest.views) * len(manifest.sizes) * len(manifest.settings)
    models = -(-count // per_model)
    return dataclasses.replace(manifest, models=manifest.models[:models])


def section_scaling(r: dict) -> list[str]:
    m, mach = r["manifest"], r["machine"]
    lines = [
        "<!-- Generated by benchmarks/dataset_scaling.py from docs/bench/dataset_scaling.json; "
        "do not edit by hand. -->",
        "",
        f"{m['samples']} samples ({len(m['models'])} models x {m['views_per_model']} views, "
        f"{m['size']}, {m['spp']} rays per pixel, {' + '.join(m['holds'])}), one local Ray "
        f"session of 2 CPUs, {mach['cpus']} CPUs on the machine, load average "
        f"{mach['loadavg_start']} before and {mach.get('loadavg_end', r.get('loadavg_end'))} "
        "after; git "
        f"{r['git'].get('head', '?')[:10]}.",
        "",
    ]
    rows = [
        [x["workers"], x["samples"], f"{x['seconds']:.1f}", f"{x['samples_per_minute']:.1f}",
         ", ".join(f"{v / 1e6:.2f}" for v in x["rays_per_second_per_worker"])]
        for x in r["runs"]
    ]  # fmt: skip
    header = ["workers", "samples", "seconds", "samples per minute", "M rays/s per worker"]
    lines += md_table(header, rows, align="rrrrl")
    busy = (mach["loadavg_start"] or [0])[0] > 0.5
    lines += [
        "",
        f"2 workers over 1: **{r['speedup_2_over_1']:.2f}x** (medians over {r['rounds']} "
        f"round(s); issue 16 asks for at least 1.7x: "
        f"{'met' if r['speedup_2_over_1'] >= 1.7 else 'not met'}); samples byte-identical "
        f"across the runs: **{'yes' if r['byte_identical'] else 'NO'}**. A run's seconds "
        "include starting its workers (processes, GL contexts, shaders), not `ray.init`."
        + (" The machine was not idle (load average above 0.5 at the start)." if busy else ""),
    ]
    return lines


def section_threshold(r: dict) -> list[str]:
    mach = r["machine"]
    rows = [
        [x["samples"], f"{x['planned_rays'] / 1e6:.0f}", x["engine"], f"{x['wall_seconds']:.1f}"]
        for x in r["runs"]
    ]
    ln = r["lines"]
    cross = r["crossing_rays"]
    lines = [
        "<!-- Generated by benchmarks/dataset_scaling.py from docs/bench/dataset_scaling.json; "
        "do not edit by hand. -->",
        "",
        f"Whole runs at {r['size']}, {r['spp']} rays per pixel, the engines interleaved, ray.init "
        f"and shutdown included for Ray (2 workers); load average {mach['loadavg_start']} "
        f"before and {mach['loadavg_end']} after; git {r['git'].get('head', '?')[:10]}.",
        "",
        *md_table(["samples", "M rays planned", "engine", "seconds"], rows, align="rrlr"),
        "",
        f"Lines through them: one process {ln['process']['seconds']:.1f} s + "
        f"{ln['process']['seconds_per_M_rays']:.3f} s per M rays, Ray "
        f"{ln['ray']['seconds']:.1f} s + {ln['ray']['seconds_per_M_rays']:.3f} s per M rays; "
        + (
            f"they cross at **{cross / 1e6:.0f} M rays**, below which the auto engine runs in "
            "its process (`RAY_MIN_RAYS`, the crossing rounded up)."
            if cross
            else "Ray was not faster per ray here: no crossing."
        ),
    ]
    return lines


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", default="320x240", help="image size; default 320x240")
    p.add_argument("--spp", type=int, default=128, help="rays per pixel; default 128")
    p.add_argument("--rounds", type=int, default=1, help="(1, 2) pairs to run; default 1")
    p.add_argument("--only", choices=("scaling", "threshold"), help="run one part")
    p.add_argument("--no-doc", action="store_true", help="leave docs/dataset.md alone")
    p.add_argument("--doc-only", action="store_true", help="rewrite the doc from the JSON")
    args = p.parse_args()
    record = read_json(JSON_OUT) if JSON_OUT.exists() else {}
    if record and "scaling" not in record and "threshold" not in record:
        record = {"scaling": record}  # the record of the scaling part alone (before issue 23)
    if not args.doc_only:
        if not BUNNY.exists():
            raise SystemExit(f"{BUNNY} is not here: the benchmark needs the shared models")
        work = Path(tempfile.mkdtemp(prefix="dataset-scaling-"))
        try:
            for part, run in (("scaling", measure_scaling), ("threshold", measure_threshold)):
                if args.only in (None, part):
                    head = provenance()
                    record[part] = finished({**head, **run(args, work)})
        finally:
            shutil.rmtree(work, ignore_errors=True)
        write_json(JSON_OUT, record)
        log(f"wrote {JSON_OUT.relative_to(ROOT)}")
    if not args.no_doc:
        for part, section in (("scaling", section_scaling), ("threshold", section_threshold)):
            if part in record:
                write_section(DOC, f"dataset-{part}", section(record[part]))
        log(f"wrote the measured sections of {DOC.relative_to(ROOT)}")
    return 0 if record.get("scaling", {}).get("byte_identical", True) else 1


if __name__ == "__main__":
    sys.exit(main())
