"""Running a manifest: the samples not yet written, on Ray or in this process.

On Ray (``engine="ray"``, or ``"auto"`` when Ray is importable) there is one actor per worker,
each a :class:`~obscurances.dataset.worker.SampleWorker` with one CPU; a driver thread per actor
takes chunks (one model and frame, up to ``chunk`` samples) from a shared pool, preferring the
model its worker has loaded, so a worker keeps its GL context for the run and reads a model and
builds its Embree BVH once, not once per view. ``ray.init`` is local
(``num_cpus=workers``) unless ``address`` names a cluster; a Ray session already started in this
process is used as it is. Without Ray the same chunks run one after another in this process.

Either way the driver alone writes files: a worker returns a sample's bytes and the driver
writes them atomically and appends the index row, so a cluster needs no shared folder.
"""

from __future__ import annotations

import logging
import os
import socket
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ObscuranceError
from ..progress import progress_bar
from .driving import ChunkPool, LocalWorker, NoRoom, RayWorker, drive, first_sentence
from .layouts import LAYOUTS
from .manifest import Manifest, load_manifest
from .plan import Planned, chunks, plan_samples
from .reaper import start_reaper, stop_reaper
from .store import IndexAppender, prepare_folder, read_index, remove_if_empty, rewrite_index
from .worker import SampleWorker

ENGINES = ("auto", "ray", "process")
#: Below this many rays (at most: every pixel of every sample left, spp rays per reference),
#: ``engine="auto"`` runs in this process rather than start Ray: where starting Ray's processes
#: and one GL context per worker costs more than a second worker saves. Measured by
#: benchmarks/dataset_scaling.py (docs/dataset.md, "Measured scaling").
RAY_MIN_RAYS = 160_000_000  # the crossing docs/dataset.md gives, rounded up
ADDRESS_TIMEOUT_S = 3.0  # a cluster's head answers a TCP connection at once when it is there


@dataclass
class Summary:
    """What a run did. ``rays_per_second`` is per worker (its rays over its tracing time)."""

    out: Path
    engine: str
    workers: int
    total: int
    written: int = 0
    failed: int = 0
    skipped: int = 0
    seconds: float = 0.0
    rays_per_second: dict[str, float] = field(default_factory=dict)
    failures: dict[str, str] = field(default_factory=dict)  # model -> first reason
    worker_deaths: int = 0  # workers that died (a lost node, a kill): others made their samples
    shards: int = 0  # shards written by this run (webdataset)
    held: list[str] = field(default_factory=list)  # shards waiting on a failed sample

    @property
    def samples_per_minute(self) -> float:
        return 60.0 * self.written / self.seconds if self.seconds > 0 else 0.0

    def line(self) -> str:
        rates = ", ".join(f"{r / 1e6:.2f}" for r in self.rays_per_second.values()) or "-"
        shards = f"; {self.shards} shards written" if self.shards else ""
        if self.worker_deaths:
            shards += f"; {self.worker_deaths} workers lost, their samples made by others"
        if self.held:
            shards += f", {len(self.held)} held back by failed samples (a rerun retries them)"
        return (
            f"{self.written} written, {self.failed} failed, {self.skipped} skipped of "
            f"{self.total} samples in {self.seconds:.1f} s ({self.samples_per_minute:.1f} per "
            f"minute, {self.engine}, {self.workers} worker{'s' * (self.workers != 1)}; M rays/s "
            f"per worker: {rates}{shards}) -> {self.out}/"
        )


def run_dataset(
    manifest: str | os.PathLike | Manifest,
    out: str | os.PathLike,
    workers: int | None = None,
    address: str | None = None,
    progress: bool = True,
    engine: str = "auto",
    threads: int | None = None,
    echo: Callable[[str], None] | None = None,
    format: str = "npz",
    shard_samples: int = 64,
) -> Summary:
    """Make every sample of ``manifest`` not yet in ``out``; see docs/dataset.md.

    workers : Ray actors (default: this machine's CPUs, or the cluster's with ``address``); in
        one process, the tracing threads. threads : tracing threads per Ray worker (default 1).
    engine : "auto" (Ray when importable), "ray" or "process". echo : one-line notices
        (default: stderr). format : "npz" (a file a sample) or "webdataset" (tar shards of
        ``shard_samples`` samples); see :mod:`obscurances.dataset.layouts`.
    """
    echo = echo or (lambda text: print(text, file=sys.stderr))
    if engine not in ENGINES:
        raise ObscuranceError(f"engine '{engine}' is not one of {', '.join(ENGINES)}", None)
    if format not in LAYOUTS:
        raise ObscuranceError(
            f"--format {format} is not one of {', '.join(LAYOUTS)}", "give one of those"
        )
    counts = (("workers", workers), ("threads", threads), ("shard-samples", shard_samples))
    for name, value in counts:
        bad = isinstance(value, bool) or not isinstance(value, int) or value < 1
        if value is not None and bad:
            raise ObscuranceError(f"--{name} {value} must be at least 1", "give a positive count")
    m = manifest if isinstance(manifest, Manifest) else load_manifest(manifest)
    ray = _import_ray(engine, address)  # before --out is touched: a mistake leaves it as it was
    _check_address(address)
    existed = Path(out).exists()
    folder, lock = prepare_folder(out)
    try:
        layout = LAYOUTS[format](folder, plan_samples(m), shard_samples)
        return _run(m, layout, ray, workers, address, progress, engine, threads, echo)
    except OSError as exc:  # a full disk, a folder gone read-only: the finished samples stay
        raise ObscuranceError(
            f"cannot write into '{folder}' ({exc.strerror or exc})",
            "free space on its disk (or give another --out) and rerun: whole samples are kept",
        ) from None
    finally:
        lock.close()
        if not existed:
            remove_if_empty(folder)


def _run(m, layout, ray, workers, address, progress, engine, threads, echo) -> Summary:
    folder, plan = layout.folder, layout.plan
    for p in plan:
        p.row.update(layout.row_fields(p))
    todo, rows, others = _resume(plan, layout)
    if ray is None and engine == "auto":
        echo(
            "obscurances dataset: Ray is not installed (pip install 'obscurances[dataset]'); "
            f"running the {len(todo)} samples in this process"
        )
    work = sum(_rays(p) for p in todo)
    if ray is not None and engine == "auto" and not address and not ray.is_initialized():
        if 0 < work < RAY_MIN_RAYS:  # starting Ray would cost more than it saves
            echo(
                f"obscurances dataset: {len(todo)} samples ({work / 1e6:.0f} M rays at most) are "
                f"fewer than starting Ray pays for ({RAY_MIN_RAYS / 1e6:.0f} M, "
                "docs/dataset.md); running them in this process (engine='ray' insists)"
            )
            ray = None
    kind = "ray" if ray is not None else "process"
    n = workers or (None if ray is not None else os.cpu_count() or 1)
    summary = Summary(folder, kind, n or 0, len(plan), skipped=len(plan) - len(todo))
    bar = progress_bar(len(todo), "samples", "sample", enabled=progress)
    sink = _Sink(layout, rows, summary, bar)
    start = time.perf_counter()
    try:
        groups = chunks(todo, m.chunk)
        if not groups:  # every sample is written already: no workers to start
            pass
        elif ray is not None:
            summary.workers = _run_ray(ray, groups, workers, address, threads or 1, sink)
        else:
            drive(LocalWorker(SampleWorker(threads=n)), ChunkPool(groups), sink, threading.Event())
    finally:
        summary.seconds = time.perf_counter() - start
        sink.close()
        summary.held = layout.finish()
        summary.shards = layout.shards_written
        rewrite_index(folder, [rows[p.key] for p in plan if p.key in rows] + others)
    summary.rays_per_second = sink.rates()
    return summary


def _resume(plan: list[Planned], layout) -> tuple[list[Planned], dict[str, dict], list]:
    """Samples not made yet; the rows of those already made (status skipped, keeping what the
    earlier run recorded of them); and the rows of written samples that are not this manifest's
    (another manifest run into the same folder), which the index keeps."""
    folder = layout.folder
    previous = {r["key"]: r for r in read_index(folder)}
    planned = {p.key for p in plan}
    others = [
        r
        for k, r in previous.items()
        if k not in planned
        and r.get("status") in ("ok", "skipped")
        and LAYOUTS[r.get("format", "npz")].in_place(folder, r)
    ]
    todo, rows = [], {}
    for p in plan:
        if layout.made(p.key):
            prev = previous.get(p.key)
            row = dict(prev) if prev and prev.get("status") in ("ok", "skipped") else dict(p.row)
            row.update(status="skipped", reason="already written", **layout.row_fields(p))
            rows[p.key] = row
        else:
            todo.append(p)
    return todo, rows, others


def _rays(p: Planned) -> int:
    """The most rays a sample can trace: every pixel, ``spp`` rays, once per reference kept."""
    traces = sum(any(h.startswith(k) for h in p.job["holds"]) for k in ("ref_", "hf_"))
    return p.job["size"][0] * p.job["size"][1] * p.job["spp"] * traces


def _check_address(address: str | None) -> None:
    """A HOST:PORT that no one answers is refused in seconds (``ray.init`` would retry for
    minutes, printing warnings). 'auto' and ray:// addresses are left to Ray."""
    if not address or address == "auto" or "://" in address:
        return
    host, _, port = address.rpartition(":")
    try:
        where = (host or "127.0.0.1", int(port))
        socket.create_connection(where, timeout=ADDRESS_TIMEOUT_S).close()
    except ValueError:
        raise ObscuranceError(
            f"--address {address} is not HOST:PORT", "give e.g. 10.0.0.5:6379, or auto"
        ) from None
    except OSError as exc:
        raise ObscuranceError(
            f"no Ray cluster answers at --address {address} ({exc.strerror or exc})",
            "start one there with 'ray start --head --port=PORT', or give its head's HOST:PORT",
        ) from None


def _import_ray(engine: str, address: str | None):
    if engine == "process":
        if address:
            raise ObscuranceError("--address needs Ray, not the one-process engine", None)
        return None
    if engine == "ray" or address:
        from ..extras import require

        return require("ray", "dataset", "--address (a Ray cluster)" if address else "engine ray")
    try:
        import ray
    except ImportError:
        return None
    return ray


class _Sink:
    """Where results go: the sample file, the index row, the bar and the counts (thread-safe)."""

    def __init__(self, layout, rows: dict, summary: Summary, bar):
        self.layout, self.rows, self.summary, self.bar = layout, rows, summary, bar
        self.index = IndexAppender(layout.folder)
        self.lock = threading.Lock()
        self.traced: dict[str, list[float]] = {}  # worker -> [rays, seconds]
        self.closed = False

    def deliver(self, planned: Planned, fields: dict, data: bytes | None) -> None:
        with self.lock:
            if self.closed:  # an interrupted run: a Ray thread finishing after the end
                return
            if data is not None:
                self.layout.put(planned, data)
                self.summary.written += 1
                t = self.traced.setdefault(fields["worker"], [0.0, 0.0])
                t[0] += fields.get("rays", 0)
                t[1] += fields.get("trace_seconds", 0.0)
            else:
                self.summary.failed += 1
                self.summary.failures.setdefault(planned.row["model"], fields["reason"])
            row = {**planned.row, **fields}
            self.rows[planned.key] = row
            self.index.append(row)
            self.bar.update(1)

    def note_death(self) -> None:
        with self.lock:
            self.summary.worker_deaths += 1

    def rates(self) -> dict[str, float]:
        return {w: r / s for w, (r, s) in self.traced.items() if s > 0}

    def close(self) -> None:
        with self.lock:
            self.closed = True
            self.bar.close()
            self.index.close()


def _run_ray(ray, groups, workers: int | None, address: str | None, threads: int, sink) -> int:
    """Run ``groups`` on Ray actors; returns the number of workers."""
    own = not ray.is_initialized()
    reaper = None
    if own:
        try:
            ray.init(
                address=address,
                num_cpus=None if address else (workers or os.cpu_count() or 1),
                include_dashboard=False,
                log_to_driver=False,
                logging_level=logging.WARNING,
            )
        except ConnectionError as exc:  # --address auto with no cluster running
            raise ObscuranceError(
                f"no Ray cluster to join at --address {address} ({first_sentence(exc)})",
                "start one with 'ray start --head', or leave --address out for a local one",
            ) from None
        reaper = start_reaper() if not address else None  # a local instance: ours to stop
    try:
        n = workers or max(1, int(ray.cluster_resources().get("CPU", 1)) // threads)
        n = min(n, len(groups))  # a worker without a chunk would only start and stop
        actor_class = ray.remote(SampleWorker).options(num_cpus=threads)
        pool, stop, failed_models, errors = ChunkPool(groups), threading.Event(), {}, []

        def one_worker() -> None:
            try:
                drive(RayWorker(ray, actor_class, threads), pool, sink, stop, failed_models)
            except NoRoom:  # no CPU for it in START_TIMEOUT_S: the others take the chunks
                pass
            except BaseException as exc:  # shown to the main thread, which raises it
                errors.append(exc)
                stop.set()

        drivers = [threading.Thread(target=one_worker, daemon=True) for _ in range(n)]
        for t in drivers:
            t.start()
        try:
            for t in drivers:
                while t.is_alive():
                    t.join(timeout=0.2)  # short waits: Ctrl-C reaches the main thread
        except BaseException:
            stop.set()
            raise
        if errors:
            raise errors[0]
        lost = "no worker was left to make it (the cluster lost its nodes); a rerun makes it"
        for p in pool.drain():
            sink.deliver(p, {"status": "failed", "reason": lost}, None)
        return n
    finally:
        if own:
            ray.shutdown()
            stop_reaper(reaper)
