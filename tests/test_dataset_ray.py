"""obscurances dataset on real Ray (a local session of 2 CPUs, one for the module): 1 or 2 workers
give the bytes of one process, NPZ files and WebDataset shards alike; a worker SIGKILLed
mid-run loses no sample; a real model beside a broken one. A cluster that loses a node is
test_dataset_cluster.py.
"""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest

from obscurances.dataset import run_dataset
from obscurances.errors import ObscuranceError

from .test_dataset import (
    BUNNY,
    RESUME,
    SMALL,
    digests,
    quiet,
    rows,
    rows_tolerant,
    unless_sources_change,
    write_manifest,
)


@pytest.fixture(scope="module")
def ray_session():
    ray = pytest.importorskip(
        "ray", reason="Ray is not installed (pip install 'obscurances[dataset]')"
    )
    import logging

    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING)
    yield ray
    ray.shutdown()


def test_one_or_two_ray_workers_give_the_bytes_of_one_process(ray_session, tmp_path):
    manifest = write_manifest(tmp_path, SMALL)
    with unless_sources_change():
        run_dataset(manifest, tmp_path / "process", engine="process", echo=quiet)
        for workers in (1, 2):
            summary = run_dataset(manifest, tmp_path / f"ray{workers}", workers=workers, echo=quiet)
            assert (summary.engine, summary.workers, summary.written) == ("ray", workers, 12)
            # Which actors get chunks is Ray's scheduling: on a fast run one may take them all
            # (CI saw it once); the bytes must not depend on it.
            assert 1 <= len(summary.rays_per_second) <= workers
            assert digests(tmp_path / f"ray{workers}") == digests(tmp_path / "process")


def test_two_ray_workers_give_the_shards_of_one_process(ray_session, tmp_path):
    manifest = write_manifest(tmp_path, SMALL)
    shards = {"format": "webdataset", "shard_samples": 5, "echo": quiet}
    with unless_sources_change():
        run_dataset(manifest, tmp_path / "process", engine="process", workers=1, **shards)
        summary = run_dataset(manifest, tmp_path / "ray2", workers=2, **shards)
        assert (summary.engine, summary.written, summary.shards) == ("ray", 12, 3)
        assert digests(tmp_path / "ray2", "*.tar") == digests(tmp_path / "process", "*.tar")


def test_a_ray_worker_killed_mid_run_loses_no_sample(ray_session, tmp_path):
    """SIGKILL to the worker's process: a new worker makes the samples the dead one had not
    returned (the one it was making included), each written once, and the rerun has nothing to
    make."""
    import threading

    manifest = write_manifest(tmp_path, RESUME.replace("count = 12", "count = 6"))
    out = tmp_path / "out"
    result: dict = {}

    def run() -> None:
        try:
            result["s"] = run_dataset(manifest, out, workers=1, echo=quiet)
        except ObscuranceError as exc:
            result["error"] = exc

    with unless_sources_change():
        thread = threading.Thread(target=run)
        thread.start()
        killed_worker(out, thread, result)
        rerun = run_dataset(manifest, out, workers=1, echo=quiet)
        assert (rerun.written, rerun.skipped, rerun.failed) == (0, 12, 0)


def killed_worker(out: Path, thread, result: dict) -> None:
    deadline = time.monotonic() + 120
    while not (out / "index.jsonl").exists() or not (out / "index.jsonl").read_text():
        assert time.monotonic() < deadline and thread.is_alive(), "no sample in 120 s"
        time.sleep(0.02)
    os.kill(int(rows_tolerant(out)[0]["worker"].rsplit(":", 1)[1]), signal.SIGKILL)
    thread.join(timeout=300)
    if "error" in result:
        raise result["error"]
    summary = result["s"]
    assert (summary.written, summary.failed, summary.worker_deaths) == (12, 0, 1)
    assert "1 workers lost" in summary.line()
    assert len({r["worker"] for r in rows(out)}) == 2  # the killed one and its successor


@pytest.mark.skipif(not BUNNY.is_dir(), reason="../shared/models/stanford-bunny is not here")
def test_a_real_model_on_ray_with_a_broken_one_beside_it(ray_session, tmp_path):
    manifest = write_manifest(
        tmp_path,
        f"""
        spp = 8
        sizes = ["64x48"]
        holds = ["gbuffer", "reference"]
        [[models]]
        path = "{(BUNNY / "bun_zipper.ply").as_posix()}"
        [[models]]
        path = "{(BUNNY / "no_such_bunny.ply").as_posix()}"
        [[views]]
        kind = "around"
        count = 3
        """,
    )
    with unless_sources_change():
        summary = run_dataset(manifest, tmp_path / "out", workers=2, echo=quiet)
    assert (summary.written, summary.failed) == (3, 3)
    assert list(summary.failures) == ["no_such_bunny.ply"]
    ok = [r for r in rows(tmp_path / "out") if r["status"] == "ok"]
    assert {r["model_id"][:7] for r in ok} == {"sha256:"} and ok[0]["triangles"] > 60000
