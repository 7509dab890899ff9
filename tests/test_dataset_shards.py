"""obscurances dataset --format webdataset (issue 24, item 1): tar shards that hold the NPZ
samples' arrays, read by the webdataset package and Ray Data in a process that cannot import
obscurances, held back by a failed sample, resumed after SIGKILL to the bytes of a clean run;
and the files' mode (issue 23). The two-Ray-worker check of the shards is in test_dataset_ray.py,
beside the other Ray tests (one Ray session for them all).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from obscurances.dataset import ARRAY_NAMES, SampleFolder, run_dataset

from .test_dataset import (
    RESUME,
    SMALL,
    digests,
    killed_and_rerun,
    quiet,
    rows,
    unless_sources_change,
    write_manifest,
)

#: Reads shards as a user without obscurances would: the webdataset package, then Ray Data;
#: prints {key: {array: sha256 of its bytes}} from each (obscurances is made unimportable).
FOREIGN_READER = """
import hashlib, json, sys
sys.modules["obscurances"] = None
import numpy as np
shards = sys.argv[1:]

def digest(a):
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest() + str(a.dtype)

import webdataset as wds
seen = {}
for s in wds.WebDataset(shards, shardshuffle=False).decode():
    seen[s["__key__"]] = {k[:-4]: digest(v) for k, v in s.items() if k.endswith(".npy")}
    assert s["json"]["key"] == s["__key__"]
out = {"webdataset": seen}
import logging, ray
ray.init(address="local", num_cpus=1, include_dashboard=False, logging_level=logging.ERROR)
rows = ray.data.read_webdataset(shards, suffixes=lambda s: s.endswith(".npy")).take_all()
ray.shutdown()
out["ray"] = {r["__key__"]: {k[:-4]: digest(np.asarray(r[k])) for k in r if k.endswith(".npy")}
              for r in rows}
print(json.dumps(out))
"""


def array_digests(sample: dict) -> dict[str, str]:
    import hashlib

    return {
        n: hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest() + str(a.dtype)
        for n, a in sample.items()
        if n != "meta"
    }


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """SMALL (12 samples) in one process into an NPZ folder."""
    folder = tmp_path_factory.mktemp("npz")
    manifest = write_manifest(folder, SMALL)
    summary = run_dataset(manifest, folder / "out", engine="process", workers=2, echo=quiet)
    return manifest, folder / "out", summary


@pytest.fixture(scope="module")
def shard_run(tmp_path_factory, small_run):
    """SMALL in one process as WebDataset shards of 5 samples (5, 5 and 2)."""
    manifest, _, _ = small_run
    out = tmp_path_factory.mktemp("shards") / "out"
    summary = run_dataset(
        manifest,
        out,
        engine="process",
        workers=1,
        echo=quiet,
        format="webdataset",
        shard_samples=5,
    )
    return out, summary


def test_shards_hold_the_arrays_of_the_npz_samples_in_manifest_order(small_run, shard_run):
    _, npz, _ = small_run
    out, summary = shard_run
    assert (summary.written, summary.shards, summary.held) == (12, 3, [])
    assert "3 shards written" in summary.line()
    index = rows(out)
    assert [r["key"] for r in index] == [r["key"] for r in rows(npz)]
    shards = list(dict.fromkeys(r["file"] for r in index))
    assert [sum(r["file"] == s for r in index) for s in shards] == [5, 5, 2]
    assert sorted(p.name for p in out.iterdir()) == sorted([".lock", "index.jsonl", *shards])
    import tarfile

    with tarfile.open(out / shards[0]) as tar:
        names = tar.getnames()
        assert {m.mtime for m in tar.getmembers()} == {0}
    first = index[0]["key"]
    assert names[: 1 + len(ARRAY_NAMES)] == [
        f"{first}.json",
        *(f"{first}.{n}.npy" for n in ARRAY_NAMES),
    ]
    read_back = SampleFolder(out, meta=True)
    assert len(read_back) == 12
    for sample, row in zip(read_back, rows(npz), strict=True):
        assert sample["meta"]["key"] == row["key"] and sample["meta"]["format"] == "webdataset"
        with np.load(npz / row["file"]) as z:
            assert list(sample) == [*z.files, "meta"]
            for n in z.files:
                np.testing.assert_array_equal(sample[n], z[n])
    assert set(SampleFolder(out, names=["mask", "ref_low"])[7]) == {"mask", "ref_low"}


def test_shards_are_read_by_webdataset_and_ray_data_without_obscurances(shard_run):
    pytest.importorskip("webdataset", reason="webdataset is not installed (the dataset extra)")
    pytest.importorskip("ray.data", reason="Ray Data is not installed (the dataset extra)")
    out, _ = shard_run
    shards = sorted(str(p) for p in out.glob("shard-*.tar"))
    result = subprocess.run(
        [sys.executable, "-c", FOREIGN_READER, *shards],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    seen = json.loads(result.stdout.strip().splitlines()[-1])
    ours = {s["meta"]["key"]: array_digests(s) for s in SampleFolder(out, meta=True)}
    assert seen["webdataset"] == ours
    assert seen["ray"] == ours


def test_a_shard_waits_for_a_failed_sample_and_the_rest_are_written(tmp_path):
    manifest = write_manifest(
        tmp_path,
        """
        spp = 4
        sizes = ["64x48"]
        holds = ["gbuffer"]
        [[models]]
        builtin = "plane"
        [[models]]
        path = "gone.ply"
        [[views]]
        kind = "orbit"
        count = 2
        """,
    )
    out = tmp_path / "out"
    summary = run_dataset(
        manifest, out, engine="process", echo=quiet, format="webdataset", shard_samples=2
    )
    assert (summary.written, summary.failed, summary.shards) == (2, 2, 1)
    index = rows(out)
    assert summary.held == [index[2]["file"]] and "1 held back" in summary.line()
    assert len(list(out.glob("*.tar"))) == 1 and not list((out / ".staging").iterdir())
    assert len(SampleFolder(out)) == 2


#: RESUME with the bump for the default scene: the default scene's voxel low band (issue 20) was
#: not the same bytes from one run to the next (low_rgb on 5 of 12 samples, 19 Dec): this test
#: is about the shards, not that.
STEADY = RESUME.replace('builtin = "default"', 'builtin = "bump"')


def test_a_killed_shard_run_resumes_to_the_bytes_of_a_clean_run(tmp_path):
    with unless_sources_change():
        clean = tmp_path / "clean"
        manifest = write_manifest(tmp_path, STEADY)
        run_dataset(
            manifest, clean, engine="process", echo=quiet, format="webdataset", shard_samples=5
        )
        killed_and_rerun(tmp_path, layout=("webdataset", 5), text=STEADY)
        assert digests(tmp_path / "out", "*.tar") == digests(clean, "*.tar")
        assert len(digests(clean, "*.tar")) == 5


def test_samples_shards_and_the_index_have_the_mode_render_gives_its_outputs(small_run, shard_run):
    """Issue 23: samples were written mode 0600 (mkstemp's); render's outputs get what open()
    gives, 0666 less the umask."""
    mask = os.umask(0o022)
    os.umask(mask)
    _, npz, _ = small_run
    out, _ = shard_run
    files = [*npz.glob("*.npz"), npz / "index.jsonl", *out.glob("*.tar"), out / "index.jsonl"]
    assert len(files) == 12 + 1 + 3 + 1
    assert {f.stat().st_mode & 0o777 for f in files} == {0o666 & ~mask}
