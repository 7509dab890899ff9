"""obscurances.dataset: manifest validation, views, keys, determinism, resume after a kill,
broken models, the reader and the command.

Real parts: the GL renderer, Embree and real subprocesses killed with SIGKILL. Samples are small
(64x48, 8 rays per pixel) so the file runs in seconds. Its neighbours: test_dataset_ray.py (real
Ray, a local session of 2 CPUs), test_dataset_cluster.py (a multi-node cluster that loses a
node), test_dataset_shards.py (WebDataset shards), test_dataset_exit.py (Ray's processes and when
Ray is started).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from obscurances import SSOSettings
from obscurances.api import render_scene
from obscurances.dataset import ARRAY_NAMES, ManifestError, SampleFolder, read, run_dataset
from obscurances.dataset.keys import code_version
from obscurances.dataset.manifest import load_manifest, parse_manifest
from obscurances.dataset.plan import plan_samples
from obscurances.dataset.views import camera_for
from obscurances.errors import ObscuranceError
from obscurances.trace import trace_reference

BUNNY = Path(__file__).resolve().parents[1] / ".." / "shared" / "models" / "stanford-bunny"
SMALL = """
spp = 8
sizes = ["64x48"]
chunk = 3
holds = ["gbuffer", "sso", "reference", "heightfield"]

[[models]]
builtin = "cornell"

[[models]]
builtin = "bump"

[[views]]
kind = "orbit"
count = 2

[[views]]
kind = "around"
count = 1
seed = 5

[settings]
default = {}
sqrt = { transfer = "sqrt", low = { dmax = 0.3 } }
"""


def write_manifest(folder: Path, text: str, name: str = "m.toml") -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def digests(folder: Path, pattern: str = "*.npz") -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob(pattern))}


def rows(folder: Path) -> list[dict]:
    return [json.loads(line) for line in (folder / "index.jsonl").read_text().splitlines()]


def quiet(text: str) -> None:
    pass


def fresh_code_version() -> str:
    code_version.cache_clear()
    return code_version()


@contextlib.contextmanager
def unless_sources_change():
    """A failure becomes a skip when the package's sources changed while the test ran (a tree
    that others edit): the sample keys and the Ray workers' code version change with them. The
    driver's code version is computed afresh first, as the workers compute theirs."""
    before = fresh_code_version()
    try:
        yield
    except (AssertionError, ObscuranceError):
        if fresh_code_version() != before:
            pytest.skip("the package's sources changed while the test ran (and the keys)")
        raise


# ----------------------------------------------------------------------------------------------
# The manifest
# ----------------------------------------------------------------------------------------------
BAD = [
    ("colour = 1\n[[models]]\nbuiltin = 'plane'", "colour: is not a known field"),
    ("spp = 0\n[[models]]\nbuiltin = 'plane'", "spp: 0 is not a whole number >= 1"),
    ("sizes = ['64by48']\n[[models]]\nbuiltin = 'plane'", "sizes[0]: '64by48' is not a size"),
    ("spp = 8", "models: missing"),
    ("[[models]]\nbuiltin = 'plane'\npath = 'x.obj'", "models[0]: has builtin and path"),
    ("[[models]]\nbuiltin = 'nowhere'", "models[0].builtin: 'nowhere' is not a built-in scene"),
    ("[[models]]\nglob = 'nothing/*.ply'", "models[0].glob: 'nothing/*.ply' matches no file"),
    ("[[models]]\nbuiltin = 'plane'\nframes = 3", "models[0].frames: applies to animations only"),
    ("[[models]]\nanimation = 'slide'\nframes = 0", "models[0].frames: 0 is neither"),
    ("[[models]]\nbuiltin = 'plane'\n[[views]]\nkind = 'spiral'", "views[0].kind: 'spiral'"),
    ("[[models]]\nbuiltin = 'plane'\n[[views]]\nkind = 'camera'", "views[0].eye: missing"),
    (
        "[[models]]\nbuiltin = 'plane'\n[[views]]\nkind = 'orbit'\ncount = 0",
        "views[0].count: 0 is not a whole number >= 1",
    ),
    (
        "[[models]]\nbuiltin = 'plane'\n[[views]]\nkind = 'around'\ndistance = [2, 1]",
        "views[0].distance: low 2 is above high 1",
    ),
    ("holds = ['gbuffer', 'depth']\n[[models]]\nbuiltin = 'plane'", "holds[1]: 'depth' is not"),
    (
        "[[models]]\nbuiltin = 'plane'\n[settings]\nwide = { low = { angle = 200 } }",
        "settings.wide: ",
    ),
    ("[[models]]\nbuiltin = 'plane'\n[settings]\nmine = 'no.toml'", "settings.mine: settings file"),
    ("[[models]\nbuiltin = 'plane'", "is not valid TOML"),
]


@pytest.mark.parametrize(("text", "expected"), BAD, ids=[e for _, e in BAD])
def test_manifest_errors_name_the_field_on_one_line(tmp_path, text, expected):
    path = write_manifest(tmp_path, text)
    with pytest.raises(ManifestError) as err:
        load_manifest(path)
    message = str(err.value)
    assert expected in message
    assert str(path) in message
    assert "\n" not in message


def test_manifest_defaults_globs_and_animation_frames(tmp_path):
    (tmp_path / "models").mkdir()
    for name in ("b.ply", "a.ply"):
        (tmp_path / "models" / name).write_text("ply\n")
    m = load_manifest(
        write_manifest(
            tmp_path,
            """
            [[models]]
            glob = "models/*.ply"
            [[models]]
            animation = "slide"
            frames = 4
            [[models]]
            animation = "default"
            frames = [0.0, 1.5]
            """,
        )
    )
    assert [s.name for s in m.models] == ["a.ply", "b.ply", "slide", "default"]
    assert m.models[0].path == str((tmp_path / "models" / "a.ply").resolve())
    assert m.models[2].frames == tuple({"index": k, "of": 4} for k in range(4))
    assert m.models[3].frames == ({"t": 0.0}, {"t": 1.5})
    assert m.sizes == ((320, 240),) and m.spp == 64 and list(m.settings) == ["default"]
    assert m.settings["default"] == SSOSettings()
    assert [v["kind"] for v in m.views] == ["framed"]
    assert m.holds[-2:] == ("view", "projection") and "ref_obscurance" in m.holds


def test_settings_variants_from_inline_tables_and_files(tmp_path):
    from obscurances.settings_io import save_settings

    mine = SSOSettings().replace(bleeding=0.25)
    save_settings(mine, tmp_path / "mine.toml")
    m = parse_manifest(
        {
            "models": [{"builtin": "plane"}],
            "settings": {"a": {"transfer": "sqrt", "low": {"dmax": 0.3}}, "b": "mine.toml"},
        },
        tmp_path / "m.toml",
    )
    assert m.settings["a"].transfer.name == "SQRT" and m.settings["a"].low.dmax == 0.3
    assert m.settings["b"] == mine


# ----------------------------------------------------------------------------------------------
# Views and keys
# ----------------------------------------------------------------------------------------------
def test_views_are_functions_of_their_spec_and_the_bounds():
    bounds = np.array([[-1.0, 0.0, -2.0], [1.0, 2.0, 2.0]])
    m4 = parse_manifest(
        {"models": [{"builtin": "plane"}], "views": [{"kind": "around", "count": 4, "seed": 7}]},
        Path("m.toml"),
    )
    m8 = parse_manifest(
        {"models": [{"builtin": "plane"}], "views": [{"kind": "around", "count": 8, "seed": 7}]},
        Path("m.toml"),
    )
    cams4 = [camera_for(v, bounds, (64, 48)) for v in m4.views]
    cams8 = [camera_for(v, bounds, (64, 48)) for v in m8.views]
    assert cams4 == cams8[:4]  # a random view does not depend on how many there are
    assert len({c.eye for c in cams8}) == 8
    orbit = parse_manifest(
        {"models": [{"builtin": "plane"}], "views": [{"kind": "orbit", "count": 4}]},
        Path("m.toml"),
    ).views
    eyes = np.array([camera_for(v, bounds, (64, 48)).eye for v in orbit])
    radii = np.linalg.norm(eyes - bounds.mean(axis=0), axis=1)
    np.testing.assert_allclose(radii, radii[0])  # one circle, four azimuths
    assert len({tuple(np.round(e, 6)) for e in eyes}) == 4
    inside = parse_manifest(
        {"models": [{"builtin": "plane"}], "views": [{"kind": "inside", "count": 6}]},
        Path("m.toml"),
    ).views
    for v in inside:
        eye = np.array(camera_for(v, bounds, (64, 48)).eye)
        assert (eye >= bounds[0]).all() and (eye <= bounds[1]).all()


def test_keys_change_with_every_input(tmp_path):
    m = load_manifest(write_manifest(tmp_path, SMALL))
    keys = [p.key for p in plan_samples(m)]
    assert len(keys) == len(set(keys)) == 2 * 3 * 1 * 2  # models x views x sizes x settings
    assert keys == [p.key for p in plan_samples(m)]
    more = load_manifest(write_manifest(tmp_path, SMALL.replace("spp = 8", "spp = 9"), "n.toml"))
    assert not set(keys) & {p.key for p in plan_samples(more)}


# ----------------------------------------------------------------------------------------------
# Running, in this process
# ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """One in-process run of SMALL (12 samples), shared by the tests below."""
    folder = tmp_path_factory.mktemp("small")
    manifest = write_manifest(folder, SMALL)
    summary = run_dataset(manifest, folder / "out", engine="process", workers=2, echo=quiet)
    return manifest, folder / "out", summary


def test_samples_hold_what_the_manifest_asks_as_float32(small_run):
    _, out, summary = small_run
    assert (summary.written, summary.failed, summary.skipped, summary.total) == (12, 0, 0, 12)
    assert summary.engine == "process" and summary.rays_per_second
    index = rows(out)
    assert len(index) == 12 and {r["status"] for r in index} == {"ok"}
    occluded = 0
    for row in index:
        with np.load(out / row["file"]) as z:
            assert list(z.files) == list(ARRAY_NAMES)
            assert all(z[n].dtype == np.float32 for n in z.files)
            assert z["position"].shape == (48, 64, 3) and z["mask"].shape == (48, 64)
            assert z["mask"].any() and set(np.unique(z["mask"])) <= {0.0, 1.0}
            for n in ("ref_obscurance", "hf_obscurance", "obscurance"):
                assert 0.0 <= z[n].min() and z[n].max() <= 1.0
            front = row["view"]["kind"] == "orbit" and row["view"]["index"] == 0
            if row["model"] == "cornell" and front:  # into the open box: the walls occlude
                assert z["ref_obscurance"][z["mask"] > 0].mean() < 0.9
                occluded += 1
            assert row["rays"] == 2 * 8 * int(np.count_nonzero(z["mask"]))  # scene + heights
        assert row["code_version"] == code_version() and row["spp"] == 8
    assert occluded == 2  # both settings variants


def test_a_sample_is_what_render_and_reference_give_for_its_camera(small_run, renderer):
    """The worker reuses one renderer and one BVH across views: its samples must equal a
    fresh render and trace of the same camera, settings and seed."""
    _, out, _ = small_run
    row = next(r for r in rows(out) if r["model"] == "bump" and r["settings_name"] == "sqrt")
    from obscurances.camera import Camera
    from obscurances.loaders import load_scene

    scene = load_scene("bump")
    c = row["camera"]
    camera = Camera(c["eye"], c["target"], c["up"], c["fov"], c["near"], c["far"])
    settings = SSOSettings.from_dict(row["settings"])
    maps = render_scene(scene, size=(64, 48), camera=camera, settings=settings, renderer=renderer)
    ref = trace_reference(scene, maps, settings, spp=8, seed=row["seeds"]["rays"], threads=1)
    with np.load(out / row["file"]) as z:
        np.testing.assert_array_equal(z["obscurance"], maps.obscurance)
        np.testing.assert_array_equal(z["position"], maps.position)
        np.testing.assert_array_equal(z["ref_obscurance_rgb"], ref.maps.obscurance_rgb)
        np.testing.assert_array_equal(z["view"], maps.view)


def test_same_manifest_same_bytes_and_a_rerun_writes_nothing(small_run, tmp_path):
    manifest, out, _ = small_run
    again = run_dataset(manifest, tmp_path / "again", engine="process", workers=1, echo=quiet)
    assert again.written == 12
    assert digests(tmp_path / "again") == digests(out)
    before = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "again").glob("*.npz")}
    rerun = run_dataset(manifest, tmp_path / "again", engine="process", echo=quiet)
    assert (rerun.written, rerun.skipped, rerun.failed) == (0, 12, 0)
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "again").glob("*.npz")} == before
    index = rows(tmp_path / "again")
    assert len(index) == 12 and {r["status"] for r in index} == {"skipped"}
    assert all(r["timings"]["total_s"] > 0 for r in index)  # the first run's rows carried over


def test_two_manifests_into_one_folder_keep_both_in_the_index(tmp_path):
    text = "spp = 4\nsizes = ['64x48']\n[[models]]\nbuiltin = '{}'"
    one = write_manifest(tmp_path, text.format("plane"))
    two = write_manifest(tmp_path, text.format("bump"), "2.toml")
    run_dataset(one, tmp_path / "out", engine="process", echo=quiet)
    run_dataset(two, tmp_path / "out", engine="process", echo=quiet)
    assert [r["model"] for r in rows(tmp_path / "out")] == ["bump", "plane"]
    assert len(list(read(tmp_path / "out"))) == 2


def test_the_reader_yields_dicts_of_arrays(small_run):
    _, out, _ = small_run
    samples = list(read(out))
    assert len(samples) == 12
    assert set(samples[0]) == set(ARRAY_NAMES)
    folder = SampleFolder(out, names=["albedo", "ref_obscurance"], meta=True)
    assert len(folder) == 12
    s = folder[3]
    assert set(s) == {"albedo", "ref_obscurance", "meta"}
    assert s["albedo"].shape == (48, 64, 3) and s["meta"]["status"] == "ok"
    with np.load(out / s["meta"]["file"]) as z:
        np.testing.assert_array_equal(z["ref_obscurance"], s["ref_obscurance"])
    with pytest.raises(Exception, match="has no array depth"):
        SampleFolder(out, names=["depth"])[0]


def test_a_broken_model_fails_its_samples_and_the_rest_go_on(tmp_path):
    (tmp_path / "broken.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vert")
    manifest = write_manifest(
        tmp_path,
        """
        spp = 8
        sizes = ["64x48"]
        holds = ["gbuffer", "reference"]
        [[models]]
        path = "broken.ply"
        [[models]]
        path = "missing.obj"
        [[models]]
        builtin = "plane"
        [[views]]
        kind = "orbit"
        count = 2
        """,
    )
    summary = run_dataset(manifest, tmp_path / "out", engine="process", echo=quiet)
    assert (summary.written, summary.failed) == (2, 4)
    assert set(summary.failures) == {"broken.ply", "missing.obj"}
    assert "could not be read" in summary.failures["broken.ply"]
    assert "does not exist" in summary.failures["missing.obj"]
    status = {(r["model"], r["status"]) for r in rows(tmp_path / "out")}
    assert status == {("broken.ply", "failed"), ("missing.obj", "failed"), ("plane", "ok")}
    assert len(list((tmp_path / "out").glob("*.npz"))) == 2


def test_an_animation_gives_a_sample_per_frame(tmp_path):
    manifest = write_manifest(
        tmp_path,
        """
        spp = 4
        sizes = ["64x48"]
        holds = ["gbuffer", "reference"]
        [[models]]
        animation = "slide"
        frames = [0.0, 1.0]
        [[models]]
        builtin = "slide"
        """,
    )
    summary = run_dataset(manifest, tmp_path / "out", engine="process", echo=quiet)
    assert summary.written == 3
    index = rows(tmp_path / "out")
    assert [r["t"] for r in index] == [0.0, 1.0, None]  # the still scene is not the animation
    a, b = (np.load(tmp_path / "out" / r["file"]) for r in index[:2])
    assert not np.array_equal(a["position"], b["position"])  # the box moved
    np.testing.assert_array_equal(a["view"], b["view"])  # the camera did not


def test_without_ray_the_samples_run_in_this_process_and_it_says_so(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    manifest = write_manifest(tmp_path, "spp = 4\nsizes = ['64x48']\n[[models]]\nbuiltin = 'plane'")
    said: list[str] = []
    summary = run_dataset(manifest, tmp_path / "out", echo=said.append)
    assert (summary.engine, summary.written) == ("process", 1)
    assert len(said) == 1 and "Ray is not installed" in said[0] and "in this process" in said[0]
    with pytest.raises(ObscuranceError, match=r"--address \(a Ray cluster\) needs ray, which is"):
        run_dataset(manifest, tmp_path / "other", address="auto", echo=said.append)
    assert not (tmp_path / "other").exists()


def test_one_run_at_a_time_into_a_folder(tmp_path):
    from obscurances.dataset.store import prepare_folder

    manifest = write_manifest(tmp_path, "spp = 4\nsizes = ['64x48']\n[[models]]\nbuiltin = 'plane'")
    folder, lock = prepare_folder(tmp_path / "out")  # as a run in progress holds it
    try:
        with pytest.raises(ObscuranceError, match="another 'obscurances dataset' run is writing"):
            run_dataset(manifest, folder, engine="process", echo=quiet)
    finally:
        lock.close()
    assert run_dataset(manifest, folder, engine="process", echo=quiet).written == 1


# ----------------------------------------------------------------------------------------------
# Killed mid-run: a real subprocess, SIGKILL
# ----------------------------------------------------------------------------------------------
RESUME = """
spp = 32
sizes = ["96x72"]
chunk = 4
holds = ["gbuffer", "sso", "reference"]
[[models]]
builtin = "cornell"
[[models]]
builtin = "default"
[[views]]
kind = "around"
count = 12
seed = 1
"""


def test_a_killed_run_keeps_whole_samples_and_the_rerun_writes_only_the_missing(tmp_path):
    with unless_sources_change():
        killed_and_rerun(tmp_path)


def killed_and_rerun(
    tmp_path: Path, layout: tuple[str, int] = ("npz", 64), text: str = RESUME
) -> None:
    """``text`` (a manifest of 24 samples) in a subprocess, SIGKILLed after its third sample;
    then the rerun. ``layout``: the format and the samples per shard."""
    manifest = write_manifest(tmp_path, text)
    out = tmp_path / "out"
    code = (
        "from obscurances.dataset import run_dataset; "
        f"run_dataset({str(manifest)!r}, {str(out)!r}, engine='process', workers=1, "
        f"format={layout[0]!r}, shard_samples={layout[1]})"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while len(made_files(out)) < 3 and proc.poll() is None:
            assert time.monotonic() < deadline, "no sample written in 120 s"
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the run ended before it was killed"
    files = made_files(out)
    done = {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in files}
    keys = made_keys(files)  # whole files only: each opens and holds whole arrays
    assert 3 <= len(keys) < 24
    appended = [r["key"] for r in rows_tolerant(out) if r["status"] == "ok"]
    assert set(appended) <= set(keys) and len(appended) >= len(keys) - 1

    summary = run_dataset(
        manifest,
        out,
        engine="process",
        workers=1,
        echo=quiet,
        format=layout[0],
        shard_samples=layout[1],
    )
    assert summary.skipped == len(keys)
    assert summary.written == 24 - len(keys) and summary.failed == 0
    assert len(made_keys(made_files(out))) == 24
    kept = {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in done if p.exists()}
    assert kept == {p: done[p] for p in done if p.suffix == ".tar" or p.parent == out}
    assert not [p for p in out.rglob("*") if p.name.endswith(".tmp")]
    assert not (out / ".staging").exists() or not any((out / ".staging").iterdir())
    index = rows(out)
    assert len(index) == 24 and {r["status"] for r in index} == {"ok", "skipped"}


def made_files(out: Path) -> list[Path]:
    """The sample files and shards of a folder, staged samples included."""
    return [*out.glob("*.npz"), *out.glob(".staging/*.npz"), *out.glob("shard-*.tar")]


def made_keys(files: list[Path]) -> set[str]:
    """The keys of the samples in ``files``, each checked whole (a zip that tests clean, a tar
    whose every array loads)."""
    import tarfile

    keys = set()
    for path in files:
        if path.suffix == ".npz":
            with zipfile.ZipFile(path) as z:
                assert z.testzip() is None
            with np.load(path) as z:
                assert z["ref_obscurance"].shape == (72, 96)
            keys.add(path.stem)
        else:
            with tarfile.open(path) as tar:
                for m in tar.getmembers():
                    if m.name.endswith(".ref_obscurance.npy"):
                        a = np.load(io.BytesIO(tar.extractfile(m).read()))
                        assert a.shape == (72, 96)
                        keys.add(m.name.split(".")[0])
    return keys


def rows_tolerant(folder: Path) -> list[dict]:
    out = []
    for line in (folder / "index.jsonl").read_text().splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:  # the line being written when the kill came
            pass
    return out


# ----------------------------------------------------------------------------------------------
# The command
# ----------------------------------------------------------------------------------------------
def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "obscurances", "dataset", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_the_command_reports_a_bad_manifest_on_one_line(tmp_path):
    manifest = write_manifest(tmp_path, "[[models]]\nbuiltin = 'plane'\n[[views]]\nkind = 'x'")
    result = run_cli(str(manifest), "--out", str(tmp_path / "out"))
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "views[0].kind" in result.stderr
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


def test_the_command_runs_in_one_process_and_prints_the_summary(tmp_path):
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
        """,
    )
    result = run_cli(str(manifest), "--out", str(tmp_path / "out"), "--no-ray")
    assert result.returncode == 1, result.stderr
    assert "1 written, 1 failed, 0 skipped of 2 samples" in result.stdout
    assert "failed: gone.ply: model file" in result.stdout
