"""obscurances dataset on a Ray cluster that loses a node mid-run (issue 24, item 2).

A real multi-node cluster on this machine, as Ray's own tests make one
(``ray.cluster_utils.Cluster``: a head and worker nodes, each its own raylet and processes): a
head with no CPU, so that the workers run on the worker nodes, and two worker nodes of one CPU.
One worker node is removed (its raylet and every process on it killed) while the run is making
samples. Every sample must still be written, each once, with the bytes of a clean run.
"""

from __future__ import annotations

import logging
import threading
import time

import pytest

from obscurances.dataset import run_dataset

from .test_dataset import digests, quiet, rows_tolerant, unless_sources_change, write_manifest

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'obscurances[dataset]')")
cluster_utils = pytest.importorskip("ray.cluster_utils")

MANIFEST = """
spp = 24
sizes = ["96x72"]
chunk = 2
holds = ["gbuffer", "sso", "reference"]
[[models]]
builtin = "cornell"
[[models]]
builtin = "bump"
[[views]]
kind = "around"
count = 16
seed = 2
"""
#: Two models × 16 views: enough that both workers are still busy with a chunk when one node
#: goes (with 8 views a quiet machine had finished the lost node's work before its raylet was
#: killed, and the run saw no death: seen once in a fresh-clone CI run).
SAMPLES = 32
#: The head notices a lost node within a few seconds (Ray's defaults take about 30 s).
FAST_HEALTH = {
    "health_check_initial_delay_ms": 0,
    "health_check_period_ms": 500,
    "health_check_failure_threshold": 3,
}


@pytest.fixture
def cluster():
    c = cluster_utils.Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 0, "include_dashboard": False, "_system_config": FAST_HEALTH},
    )
    nodes = [c.add_node(num_cpus=1) for _ in range(2)]
    try:
        ray.init(address=c.address, logging_level=logging.WARNING, log_to_driver=False)
        c.wait_for_nodes(timeout=60)
        yield c, nodes
    finally:
        ray.shutdown()
        c.shutdown()


def test_a_node_lost_mid_run_loses_no_sample_and_writes_none_twice(cluster, tmp_path):
    c, nodes = cluster
    manifest = write_manifest(tmp_path, MANIFEST)
    with unless_sources_change():
        clean = run_dataset(manifest, tmp_path / "clean", engine="process", echo=quiet)
        assert clean.written == SAMPLES
        out, result = tmp_path / "out", {}

        def run() -> None:
            try:
                result["s"] = run_dataset(manifest, out, workers=2, echo=quiet)
            except BaseException as exc:  # shown below
                result["error"] = exc

        thread = threading.Thread(target=run, daemon=True)
        thread.start()
        deadline = time.monotonic() + 120
        while len(rows_tolerant(out) if (out / "index.jsonl").exists() else []) < 3:
            assert time.monotonic() < deadline and thread.is_alive(), "3 samples not in 120 s"
            time.sleep(0.05)
        made_before = len(rows_tolerant(out))
        c.remove_node(nodes[0], allow_graceful=False)
        thread.join(timeout=240)
        assert not thread.is_alive(), "the run did not end within 240 s of losing a node"
        if "error" in result:
            raise result["error"]
        summary = result["s"]
    assert made_before < SAMPLES, "the run ended before the node was removed"
    # Every sample written, once each: `written` counts the driver's writes.
    assert (summary.written, summary.failed, summary.total) == (SAMPLES, 0, SAMPLES)
    assert summary.worker_deaths == 1
    assert digests(out) == digests(tmp_path / "clean")
    index = rows_tolerant(out)
    assert sorted(r["key"] for r in index) == sorted(p.stem for p in out.glob("*.npz"))
    assert len({r["worker"] for r in index}) >= 2
