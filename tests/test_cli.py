"""The ``obscurances`` command line: output contract, bench JSON, flags, and user errors.

Commands whose exit code and stderr matter run as real subprocesses (``python -m obscurances``);
the rest call :func:`obscurances.cli.main` in-process. Images are small (llvmpipe is slow).
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from obscurances import builtin
from obscurances.cli import main
from obscurances.errors import EXIT_USER_ERROR, ObscuranceError
from obscurances.output import write_outputs
from obscurances.renderer import PASS_NAMES, Maps
from obscurances.settings import LowSource, SSOSettings

# The passes the default settings run: filters only where a band's radius is not 0, the history
# blend only with temporal accumulation on.
_D = SSOSettings()
DEFAULT_PASSES = tuple(
    p
    for p in PASS_NAMES
    if not (p.endswith("_filter") and _D.band(p[: -len("_filter")]).filter_radius == 0)
    and not (p.endswith("_temporal") and not _D.temporal)
    and not (p == "low_near" and _D.voxel_near == 0)
    and not (p == "voxelize" and _D.low_source == LowSource.SCREEN)
)

W, H = 96, 72
SIZE = f"{W}x{H}"
PNGS = ("final", "obscurance", "low", "mid", "high", "bleeding", "panel")
OUTPUT_FILES = {f"{n}.png" for n in PNGS} | {"maps.npz", "maps.exr"}
BANDS = ("low", "mid", "high")
BENCH_KEYS = (
    "pass_ms_median",
    "pass_sum_ms_median",
    "frame_ms_median",
    "fps",
    "gl_renderer",
    "triangles",
    "size",
    "timing",
)

# glvnd reads EGL vendors only from this list: a missing file means no EGL driver at all.
NO_EGL_ENV = {"__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent/egl.json"}


def run_cli(
    *args: str, cwd: Path | None = None, env: dict[str, str] | None = None, timeout: float = 120
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "obscurances", *args],
        cwd=cwd,
        env={**os.environ, **(env or {})},
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` (relative), with file contents; folders map to None."""
    return {
        str(p.relative_to(root)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(root.rglob("*"))
    }


# ------------------------------------------------------------------------------ render contract
@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory):
    """One ``render default`` run as a subprocess: (completed process, out folder)."""
    out = tmp_path_factory.mktemp("render") / "out"
    proc = run_cli("render", "default", "--size", SIZE, "--seed", "3", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return proc, out


@pytest.fixture(scope="module")
def npz(rendered) -> dict[str, np.ndarray]:
    with np.load(rendered[1] / "maps.npz") as z:  # no allow_pickle: settings is plain unicode
        return {k: z[k] for k in z.files}


def test_render_writes_exactly_the_output_files(rendered):
    proc, out = rendered
    assert {p.name for p in out.iterdir()} == OUTPUT_FILES
    assert proc.stderr == ""


@pytest.mark.parametrize("stem", [n for n in PNGS if n != "panel"])
def test_png_size_is_the_requested_size(rendered, stem):
    with Image.open(rendered[1] / f"{stem}.png") as im:
        assert im.size == (W, H)


def test_panel_is_larger_than_one_tile(rendered):
    with Image.open(rendered[1] / "panel.png") as im:
        assert im.width > W and im.height > H


def test_obscurance_png_is_the_map_times_255(rendered, npz):
    with Image.open(rendered[1] / "obscurance.png") as im:
        png = np.asarray(im)
    assert png.shape == (H, W, 3)
    mask = npz["mask"]
    expected = np.round(np.clip(npz["obscurance"], 0, 1) * 255)
    assert np.abs(png[mask].astype(np.int32) - expected[mask][:, None]).max() <= 1
    assert (png[~mask] == (204, 217, 237)).all()  # the maps' background, no map value


@pytest.mark.parametrize(
    ("key", "shape", "dtype"),
    [
        ("position", (H, W, 3), np.float32),
        ("normal", (H, W, 3), np.float32),
        ("albedo", (H, W, 3), np.float32),
        ("mask", (H, W), np.bool_),
        ("low", (H, W), np.float32),
        ("mid", (H, W), np.float32),
        ("high", (H, W), np.float32),
        ("obscurance", (H, W), np.float32),
        ("obscurance_rgb", (H, W, 3), np.float32),
        ("final", (H, W, 3), np.float32),
        ("view", (4, 4), np.float32),
        ("projection", (4, 4), np.float32),
    ],
)
def test_maps_npz_array_shapes_and_dtypes(npz, key, shape, dtype):
    assert npz[key].shape == shape
    assert npz[key].dtype == dtype
    assert np.isfinite(npz[key]).all() or dtype is np.bool_


def test_maps_npz_normals_are_unit_length_on_the_mask(npz):
    mask = npz["mask"]
    assert mask.any() and (~mask).any()  # the default view shows both surface and background
    length = np.linalg.norm(npz["normal"][mask], axis=-1)
    assert np.abs(length - 1.0).max() < 1e-2


@pytest.mark.parametrize("key", ["low", "mid", "high", "obscurance"])
def test_obscurance_maps_are_in_unit_range_and_open_on_background(npz, key):
    m = npz[key]
    assert m.min() >= 0.0 and m.max() <= 1.0
    assert np.all(m[~npz["mask"]] == 1.0)


def test_default_scene_is_actually_obscured(npz):
    assert npz["obscurance"][npz["mask"]].min() < 0.9


def test_settings_json_has_absolute_reaches(npz):
    settings = json.loads(str(npz["settings"]))
    for band in BANDS:
        dmax_abs = settings[band]["dmax_abs"]
        assert isinstance(dmax_abs, (int, float)) and not isinstance(dmax_abs, bool)
        assert math.isfinite(dmax_abs) and dmax_abs > 0
    assert settings["seed"] == 3


def test_summary_line_names_model_triangles_size_and_pass_times(rendered):
    proc, _ = rendered
    lines = proc.stdout.splitlines()
    assert len(lines) == 1
    line = lines[0]
    triangles = builtin.make("default").triangle_count
    assert line.startswith("default: ")
    assert f"{triangles:,} triangles" in line
    assert SIZE in line
    for name in DEFAULT_PASSES:
        assert re.search(rf"\b{name} \d+(\.\d+)?\b", line), (name, line)
    assert "temporal" not in line  # passes that are off are not timed


# ------------------------------------------------------------------------------ bench and scenes
def test_bench_json():
    proc = run_cli("bench", "plane", "--size", "64x48", "--frames", "3", "--warmup", "0", "--json")
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)
    assert set(BENCH_KEYS) <= result.keys(), sorted(result)
    assert set(result["pass_ms_median"]) == set(DEFAULT_PASSES)
    assert all(v >= 0 for v in result["pass_ms_median"].values())
    assert result["frame_ms_median"] > 0 and result["fps"] > 0
    assert result["fps"] == pytest.approx(1000 / result["frame_ms_median"], rel=1e-3)
    assert result["pass_sum_ms_median"] > 0  # the laps' frames are timed apart from the frames
    assert isinstance(result["gl_renderer"], str) and result["gl_renderer"]
    assert result["triangles"] == builtin.make("plane").triangle_count
    assert result["size"] == [64, 48]
    assert isinstance(result["timing"], str) and result["timing"]


def test_bench_timers():
    # auto: wall clock on llvmpipe (its timer queries do not time the rasterisation); gpu: GL
    # timer queries per pass and around each frame, the path a GPU is measured by.
    for timer, expected in (("auto", "wall"), ("gpu", "gpu")):
        proc = run_cli(
            "bench",
            "plane",
            "--size",
            "64x48",
            "--frames",
            "2",
            "--warmup",
            "0",
            "--json",
            "--timer",
            timer,
        )
        assert proc.returncode == 0, proc.stderr
        result = json.loads(proc.stdout)
        assert result["timer"] == expected
        assert set(result["pass_ms_median"]) == set(DEFAULT_PASSES)
        assert all(v >= 0 for v in result["pass_ms_median"].values())
        assert ("frame_gpu_ms_median" in result) == (expected == "gpu")
    assert result["frame_gpu_ms_median"] > 0 and result["gpu_fps"] > 0


def test_scenes_lists_the_builtin_scenes():
    proc = run_cli("scenes")
    assert proc.returncode == 0, proc.stderr
    listed = {line.split()[0] for line in proc.stdout.splitlines() if line.strip()}
    assert {"default", "wall", "city", "cornell"} <= listed


# ------------------------------------------------------------------------------ flags -> settings
def test_flags_map_to_settings(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main([
        "render", "plane", "--size", "48x36", "--out", str(out),
        "--low-angle", "30", "--no-bleeding", "--transfer", "linear",
        "--estimator", "hemisphere", "--combine", "min", "--seed", "7",
        "--high-dmax-abs", "0.5", "--mid-samples", "5", "--no-direct",
    ])  # fmt: skip
    assert rc == 0, capsys.readouterr().err
    with np.load(out / "maps.npz") as z:
        s = json.loads(str(z["settings"]))
    assert s["low"]["angle"] == 30
    assert s["bleeding"] == 0
    assert s["direct"] == 0
    assert s["transfer"] == "linear"
    assert s["estimator"] == "hemisphere"
    assert s["combine"] == "min"
    assert s["seed"] == 7
    assert s["high"]["dmax_abs"] == pytest.approx(0.5)
    assert s["mid"]["samples"] == 5
    assert s["low"]["dmax_abs"] > 0 and s["mid"]["dmax_abs"] > 0  # resolved from dmax


@pytest.mark.parametrize(
    ("flags", "temporal"),
    [
        ((), False),  # one frame: its first accumulated frame is the still image
        (("--frames", "3"), True),  # a sequence accumulates by default
        (("--frames", "3", "--no-temporal"), False),
        (("--temporal",), True),
    ],
)
def test_sequences_accumulate_unless_told_not_to(tmp_path, capsys, flags, temporal):
    out = tmp_path / "out"
    rc = main(["render", "plane", "--size", "48x36", "--out", str(out), *flags])
    assert rc == 0, capsys.readouterr().err
    with np.load(out / "maps.npz") as z:
        assert json.loads(str(z["settings"]))["temporal"] is temporal


def test_disabled_band_is_recorded_and_fully_open(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["render", "crease", "--size", "48x36", "--no-mid", "--out", str(out)]) == 0
    capsys.readouterr()
    with np.load(out / "maps.npz") as z:
        assert json.loads(str(z["settings"]))["mid"]["enabled"] is False
        assert np.all(z["mid"] == 1.0)


# ------------------------------------------------------------------------------ bad input
_RNG_BYTES = np.random.default_rng(20100).bytes(1024)  # fixed seed: the same "corrupt" files
_PLY_HEADER = (
    b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\n"
    b"property float y\nproperty float z\nelement face 50\n"
    b"property list uchar int vertex_indices\nend_header\n"
)
_GLB_MAGIC = b"glTF\x02\x00\x00\x00\x00\x04\x00\x00"  # valid header, length 1024

# Written into every bad-input case's working folder.
MODEL_FILES = {
    "model.xyz": b"v 0 0 0\n",
    "bad.ply": _RNG_BYTES,
    "body.ply": _PLY_HEADER + _RNG_BYTES[:300],
    "bad.glb": _RNG_BYTES,
    "magic.glb": _GLB_MAGIC + _RNG_BYTES[:1012],
    # truncated: the fourth vertex line is lost, the faces still point at it
    "cut.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n",
    # truncated in the middle of the vertex list: no faces left
    "cutv.obj": b"v 0 0 0\nv 1 0 0\nv 0 1",
    "verts.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\n",
    "empty.obj": b"",
    "nan.obj": b"v nan 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n",
}

# (id, argv after 'obscurances', words the one stderr line must contain)
BAD = [
    ("missing-model", ["render", "missing.obj"], ["missing.obj", "does not exist"]),
    ("unknown-extension", ["render", "model.xyz"], ["model.xyz", ".xyz"]),
    ("corrupt-ply", ["render", "bad.ply"], ["bad.ply", "PLY"]),
    ("corrupt-ply-body", ["render", "body.ply"], ["body.ply", "PLY"]),
    ("corrupt-glb", ["render", "bad.glb"], ["bad.glb", "glTF"]),
    ("corrupt-glb-after-magic", ["render", "magic.glb"], ["magic.glb", "glTF"]),
    ("truncated-obj-faces-past-vertices", ["render", "cut.obj"], ["cut.obj", "OBJ"]),
    ("truncated-obj-in-vertex-list", ["render", "cutv.obj"], ["cutv.obj", "no triangles"]),
    ("obj-only-vertices", ["render", "verts.obj"], ["verts.obj", "no triangles"]),
    ("empty-obj", ["render", "empty.obj"], ["empty.obj", "no triangles"]),
    ("nan-vertex", ["render", "nan.obj"], ["nan.obj", "NaN"]),
    ("size-zero", ["render", "plane", "--size", "0x600"], ["--size", "0x600"]),
    ("size-above-gl-limit", ["render", "plane", "--size", "100000x100"], ["100000x100"]),
    ("low-dmax-zero", ["render", "plane", "--low-dmax", "0"], ["--low-dmax"]),
    ("low-dmax-negative", ["render", "plane", "--low-dmax", "-1"], ["--low-dmax"]),
    ("high-angle-zero", ["render", "plane", "--high-angle", "0"], ["--high-angle"]),
    ("high-angle-95", ["render", "plane", "--high-angle", "95"], ["--high-angle"]),
    ("mid-samples-zero", ["render", "plane", "--mid-samples", "0"], ["--mid-samples"]),
    ("fov-zero", ["render", "plane", "--fov", "0"], ["--fov"]),
    ("fov-nan", ["render", "plane", "--fov", "nan"], ["--fov"]),
    ("bench-frames-zero", ["bench", "plane", "--frames", "0"], ["--frames"]),
    ("no-egl", ["render", "plane"], ["OpenGL", "EGL", "install"]),
]
CASE_ENV = {"no-egl": NO_EGL_ENV}


def _bad_params():
    for case_id, argv, words in BAD:
        states = ("no-out",) if argv[0] == "bench" else ("out-absent", "out-existing")
        for state in states:
            env = CASE_ENV.get(case_id)
            yield pytest.param(argv, words, env, state, id=f"{case_id}-{state}")


@pytest.mark.parametrize(("argv", "words", "env", "out_state"), list(_bad_params()))
def test_bad_input_is_one_line_exit_2_and_no_files(tmp_path, argv, words, env, out_state):
    for name, data in MODEL_FILES.items():
        (tmp_path / name).write_bytes(data)
    args = list(argv)
    if argv[0] == "render":
        if "--size" not in args:
            args += ["--size", SIZE]
        args += ["--out", "out"]
    if out_state == "out-existing":
        (tmp_path / "out").mkdir()
        (tmp_path / "out" / "notes.txt").write_text("unrelated\n")
    before = tree(tmp_path)

    proc = run_cli(*args, cwd=tmp_path, env=env)

    assert proc.returncode == EXIT_USER_ERROR, (proc.returncode, proc.stderr)
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    line = lines[0]
    assert line.strip() and proc.stderr.endswith("\n")
    assert "Traceback" not in line and "usage:" not in line
    for word in words:
        assert word in line, (word, line)
    assert proc.stdout == ""
    # No outputs, no temporary folder, no 'out' created; an existing out keeps only its file.
    assert tree(tmp_path) == before


def test_no_egl_env_really_disables_egl():
    """The environment used by the 'no-egl' case makes moderngl's EGL context fail here."""
    code = "import moderngl; moderngl.create_context(standalone=True, backend='egl')"
    proc = subprocess.run(
        [sys.executable, "-c", code],
        env={**os.environ, **NO_EGL_ENV},
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode != 0
    ok = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0, ok.stderr  # and without it, EGL works


def test_out_that_is_a_file_is_refused(tmp_path):
    target = tmp_path / "out"
    target.write_text("not a folder\n")
    proc = run_cli("render", "plane", "--size", "32x24", "--out", "out", cwd=tmp_path)
    assert proc.returncode == EXIT_USER_ERROR
    assert len(proc.stderr.splitlines()) == 1 and "--out" in proc.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    assert target.read_text() == "not a folder\n"


# ------------------------------------------------------------------------------ all or nothing
def _failing_replace(monkeypatch, fail_at: int) -> None:
    """Make the ``fail_at``-th os.replace (1-based) raise ENOSPC, as a full disk would."""
    real = os.replace
    calls = {"n": 0}

    def replace(src, dst, *a, **kw):
        calls["n"] += 1
        if calls["n"] == fail_at:
            raise OSError(28, "No space left on device")
        return real(src, dst, *a, **kw)

    monkeypatch.setattr(os, "replace", replace)


def test_failed_write_restores_the_previous_run(tmp_path, monkeypatch, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "final.png").write_bytes(b"previous run")
    (out / "notes.txt").write_text("unrelated\n")
    before = tree(tmp_path)
    _failing_replace(monkeypatch, fail_at=4)  # after the first new files have moved in

    rc = main(["render", "plane", "--size", "32x24", "--out", str(out)])

    err = capsys.readouterr().err
    assert rc == EXIT_USER_ERROR
    assert len(err.splitlines()) == 1 and "cannot write" in err
    assert tree(tmp_path) == before


def test_failed_write_removes_the_folders_it_created(tmp_path, monkeypatch, rendered):
    with np.load(rendered[1] / "maps.npz") as z:
        maps = Maps(**{k: z[k] for k in z.files if k != "settings"}, settings=str(z["settings"]))
    _failing_replace(monkeypatch, fail_at=2)
    with pytest.raises(ObscuranceError, match="cannot write"):
        write_outputs(maps, tmp_path / "a" / "b" / "out")
    assert list(tmp_path.iterdir()) == []
