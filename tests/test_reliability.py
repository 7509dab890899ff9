"""Nothing lost, nothing leaked, no traceback (issue 14): every bad input of :data:`CASES` is one
:class:`~obscurances.errors.ObscuranceError` line naming the problem and the fix.

:data:`CASES` is the table of docs/reliability.md: ``benchmarks/reliability_doc.py`` runs each
case and writes the message it really gives, so the document cannot drift from the code. The
cases run in-process (their messages are what the CLI prints after ``obscurances: error:``);
interrupts, concurrent writers and memory limits run as real subprocesses further down.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import struct
import subprocess
import sys
import textwrap
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from obscurances import Camera, SSOSettings, compute_obscurances, render_scene
from obscurances.api import check_memory
from obscurances.errors import ObscuranceError
from obscurances.output import check_out

from .conftest import on_terminal

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Case:
    """One bad input: ``run(tmp)`` must raise an ObscuranceError whose text holds ``expect``.

    ``issue`` and ``item`` name the defect it reproduced first (the doc's first column: the
    item titles are ``benchmarks/reliability_doc.py``'s ``ITEMS``)."""

    id: str
    item: int  # the item of the issue it belongs to
    given: str  # what the user gave, as the doc shows it
    run: Callable[[Path], object]
    expect: str
    issue: int = 14  # the issue that filed it (14, 23)


# ---------------------------------------------------------------------------------- inputs
def _gbuffer(**changes) -> dict:
    args = {
        "position": np.full((8, 8, 3), [0.0, 0.0, -1.0]),
        "normal": np.tile([0, 0, 1.0], (8, 8, 1)),
        "albedo": np.full((8, 8, 3), 0.5),
        "projection": Camera((0, 0, 1), (0, 0, 0)).projection(1),
    }
    args.update(changes)
    return args


def _own(**changes) -> Callable[[Path], object]:
    return lambda tmp: compute_obscurances(**_gbuffer(**changes))


def _render(**kwargs) -> Callable[[Path], object]:
    return lambda tmp: render_scene(kwargs.pop("scene", "plane"), **kwargs)


def _file(name: str | bytes, content: bytes | str) -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        path = os.path.join(os.fsencode(tmp), name if isinstance(name, bytes) else name.encode())
        data = content.encode() if isinstance(content, str) else content
        with open(path, "wb") as f:
            f.write(data)
        return Path(os.fsdecode(path))

    return make


def _model(name: str | bytes, content: bytes | str) -> Callable[[Path], object]:
    from obscurances.loaders import load_scene

    return lambda tmp: load_scene(str(_file(name, content)(tmp)))


def _settings_file(text: str) -> Callable[[Path], object]:
    from obscurances.settings_io import load_settings

    return lambda tmp: load_settings(_file("s.toml", text)(tmp))


def png_header(width: int, height: int) -> bytes:
    """A PNG that claims ``width`` x ``height`` RGB pixels in a few dozen bytes (its one row of
    data is all a decoder would find): what a decompression-bomb-sized texture costs to read is
    decided before decoding."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = zlib.crc32(kind + data) & 0xFFFFFFFF
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    idat = zlib.compress(b"\0" * (1 + 3 * width))
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat) + chunk(b"IEND", b"")


def _textured(image_name: str, image: bytes) -> Callable[[Path], object]:
    obj = "mtllib m.mtl\nusemtl t\n" + TRI + "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"

    def run(tmp: Path):
        _file(image_name, image)(tmp)
        _file("m.mtl", f"newmtl t\nmap_Kd {image_name}\n")(tmp)
        return _model("t.obj", obj)(tmp)

    return run


def _mtl_texture(line: str, files: dict[str, bytes]) -> Callable[[Path], object]:
    """An OBJ in ``tmp/model/`` whose material's texture line is ``line`` ("map_Kd x.png"),
    with ``files`` (names relative to tmp) written first."""
    obj = "mtllib m.mtl\nusemtl t\n" + TRI + "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"

    def run(tmp: Path):
        (tmp / "model").mkdir()
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        (tmp / "model" / "m.mtl").write_text(f"newmtl t\n{line}\n")
        (tmp / "model" / "t.obj").write_text(obj)
        from obscurances.loaders import load_scene

        return load_scene(str(tmp / "model" / "t.obj"))

    return run


def _png(width: int = 8, height: int = 8) -> bytes:
    from PIL import Image

    data = io.BytesIO()
    Image.effect_noise((width, height), 64).convert("RGB").save(data, "PNG")
    return data.getvalue()


def _gltf_image(uri: str) -> Callable[[Path], object]:
    """A textured glTF triangle in ``tmp/model/`` whose image is ``uri``."""

    def run(tmp: Path):
        import base64
        import json

        (tmp / "model").mkdir()
        (tmp / "x.png").write_bytes(_png())
        data = np.array([0, 0, 0, 1, 0, 0, 0, 1, 0], np.float32).tobytes()
        data += np.array([0, 0, 1, 0, 0, 1], np.float32).tobytes()
        gltf = {
            "asset": {"version": "2.0"},
            "buffers": [{"uri": "data:application/octet-stream;base64,"
                         + base64.b64encode(data).decode(), "byteLength": 60}],
            "bufferViews": [{"buffer": 0, "byteLength": 36},
                            {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "max": [1, 1, 0], "min": [0, 0, 0]},
                {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}],
            "images": [{"uri": uri}],
            "textures": [{"source": 0}],
            "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1},
                                        "material": 0}]}],
            "nodes": [{"mesh": 0}],
            "scenes": [{"nodes": [0]}],
        }  # fmt: skip
        (tmp / "model" / "m.gltf").write_text(json.dumps(gltf))
        from obscurances.loaders import load_scene

        return load_scene(str(tmp / "model" / "m.gltf"))

    return run


def _linear_depth(tmp: Path):
    """A linear depth buffer (2.7 .. 5.7, as another renderer's view depth) passed as window
    depth, the default depth_kind."""
    depth = np.linspace(2.7, 5.7, 64, dtype=np.float32).reshape(8, 8)
    return compute_obscurances(depth=depth, projection=Camera((0, 0, 1), (0, 0, 0)).projection(1))


def _slope(**changes) -> Callable[[Path], object]:
    """compute_obscurances on an 8x8 slope one unit across (an extent to measure against)."""
    y, x = np.mgrid[0:8, 0:8] / 7.0
    position = np.stack([x - 0.5, y - 0.5, -2.0 - x], axis=-1)
    return _own(position=position, **changes)


def _textured_scene_memory(tmp: Path):
    """check_memory of a tiny frame of a scene holding a 200000x200000 texture (a broadcast
    view: no memory is taken to make it)."""
    from obscurances.scene import MeshPart, Scene

    part = MeshPart(
        np.eye(3), np.array([[0, 1, 2]]), uvs=np.zeros((3, 2)), texture=np.zeros((1, 1, 4))
    )
    part.texture = np.broadcast_to(np.zeros(4, np.uint8), (200_000, 200_000, 4))
    return check_memory((64, 48), scene=Scene([part]))


def _forged_npz(tmp: Path) -> Path:
    """A 500-byte maps.npz whose 'obscurance' declares a (100000, 100000) float32 array."""
    import zipfile

    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        header, {"descr": "<f4", "fortran_order": False, "shape": (100_000, 100_000)}
    )
    with zipfile.ZipFile(tmp / "forged.npz", "w") as archive:
        archive.writestr("obscurance.npy", header.getvalue() + bytes(16))
        archive.writestr("mask.npy", _npy_bytes(np.ones((8, 8), bool)))
    return tmp / "forged.npz"


def _npy_bytes(a: np.ndarray) -> bytes:
    data = io.BytesIO()
    np.save(data, a)
    return data.getvalue()


def _reference(make: Callable[[Path], Path], scene: str | None = None):
    """``view --reference FILE``'s reader (and, with ``scene``, the camera it gives)."""
    from obscurances.loaders import load_scene
    from obscurances.viewer.reference import ReferenceMaps

    def run(tmp: Path):
        reference = ReferenceMaps(make(tmp))
        return reference.camera(load_scene(scene)) if scene else reference

    return run


def _nan_camera(tmp: Path) -> Path:
    view = np.full((4, 4), np.nan)
    return _npz("nan-camera.npz", **_maps(0.5), view=view, projection=np.eye(4))(tmp)


def _compare(a: Callable[[Path], Path], b: Callable[[Path], Path] | None = None):
    from obscurances.compare import compare_maps

    return lambda tmp: compare_maps(a(tmp), (b or a)(tmp))


def _npz(name: str, **arrays) -> Callable[[Path], Path]:
    def make(tmp: Path) -> Path:
        np.savez(tmp / name, **arrays)
        return tmp / name

    return make


def _maps(value: float) -> dict:
    mask = np.ones((8, 8), bool)
    one = np.full((8, 8), value, np.float32)
    rgb = np.full((8, 8, 3), value, np.float32)
    return {"mask": mask, "low": one, "mid": one, "high": one, "obscurance": one,
            "obscurance_rgb": rgb}  # fmt: skip


def _truncated_npz(tmp: Path) -> Path:
    full = _npz("full.npz", **_maps(0.5))(tmp)
    data = full.read_bytes()
    (tmp / "cut.npz").write_bytes(data[: len(data) // 2])
    return tmp / "cut.npz"


def _npy(tmp: Path) -> Path:
    np.save(tmp / "maps.npy", np.zeros((8, 8)))
    return tmp / "maps.npy"


def _tree(root: Path) -> dict[str, bytes | None]:
    """Every path under ``root`` with its bytes (None for a folder or a link): what a failed
    command must leave as it was."""
    found: dict[str, bytes | None] = {}
    for path in sorted(root.rglob("*")):
        plain = path.is_file() and not path.is_symlink()
        found[str(path.relative_to(root))] = path.read_bytes() if plain else None
    return found


def _cli(*argv: str, setup: Callable[[Path], object] | None = None) -> Callable[[Path], object]:
    """Run ``obscurances ARGV`` in-process (``{tmp}`` in an argument is the case's folder), after
    ``setup(tmp)``. Its error comes out as the ObscuranceError the CLI prints after
    'obscurances: error: ' (a usage error of argparse as one too); the case fails if the command
    succeeds or changes any file under the folder (``--out`` exactly as it was)."""
    from obscurances import cli

    def run(tmp: Path):
        # cli.build_parser, not `from obscurances.cli.main import ...`: importing the submodule
        # by name rebinds the package's `main` function to it (cli/__init__.py)
        parser = cli.build_parser()
        commands = sys.modules["obscurances.cli.main"].COMMANDS
        if setup is not None:
            setup(tmp)
        before = _tree(tmp)
        words = [a.replace("{tmp}", str(tmp)) for a in argv]
        try:
            with contextlib.redirect_stderr(io.StringIO()) as usage:
                args = parser.parse_args(words)
        except SystemExit as exc:
            text = usage.getvalue().strip().removeprefix("obscurances: error: ")
            raise ObscuranceError(text or f"exit {exc.code}") from None
        try:
            status = commands[args.command].run(args)
        except ObscuranceError:
            changed = sorted(set(before.items()) ^ set(_tree(tmp).items()))
            assert not changed, f"a failed command changed {changed}"
            raise
        assert status != 0, "the command succeeded"
        return status

    return run


def _process(
    *argv: str,
    setup: Callable[[Path], object] | None = None,
    file_limit: int | None = None,
    timeout: float = 240,
) -> Callable[[Path], object]:
    """Run ``obscurances ARGV`` as a real process in the case's folder (``{tmp}`` in an argument
    is that folder), after ``setup(tmp)``, under a file-size limit of ``file_limit`` bytes when
    given (a full disk: writes fail with EFBIG where ENOSPC would, and an ffmpeg child is
    stopped there). Its one stderr line comes out as the ObscuranceError it printed; the case
    fails unless the exit status is 2, stderr is that one line and no file under the folder
    changed."""

    def limit() -> None:
        if file_limit is not None:
            import resource

            resource.setrlimit(resource.RLIMIT_FSIZE, (file_limit, resource.RLIM_INFINITY))

    def run(tmp: Path):
        if setup is not None:
            setup(tmp)
        before = _tree(tmp)
        words = [a.replace("{tmp}", str(tmp)) for a in argv]
        out = subprocess.run(
            [sys.executable, "-m", "obscurances", *words],
            cwd=tmp, capture_output=True, text=True, timeout=timeout, preexec_fn=limit,
        )  # fmt: skip
        lines = out.stderr.strip().splitlines()
        assert out.returncode == 2, (out.returncode, out.stdout[-500:], out.stderr[-2000:])
        assert len(lines) == 1 and lines[0].startswith("obscurances: error: "), lines[-20:]
        changed = sorted(set(before.items()) ^ set(_tree(tmp).items()))
        assert not changed, f"a failed command changed {[name for name, _ in changed]}"
        raise ObscuranceError(lines[0].removeprefix("obscurances: error: "))

    return run


def _earlier_video(tmp: Path) -> None:
    (tmp / "out").mkdir()
    (tmp / "out" / "anim.mp4").write_bytes(b"an earlier run's video")


TRI = "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
CASES: list[Case] = [
    # item 6: tracebacks for a user's mistake
    Case("toml-deep", 6, "settings file with an array nested 5000 deep",
         _settings_file("x = " + "[" * 5000 + "]" * 5000 + "\n"), "nests arrays or tables"),
    Case("size-memory", 6, "a size whose memory need exceeds what is free",
         lambda tmp: check_memory((200_000, 200_000)), "give a smaller size"),
    Case("compare-truncated", 6, "compare on a truncated .npz",
         _compare(_truncated_npz), "is not a readable .npz"),
    Case("compare-npy", 6, "compare on a .npy file", _compare(_npy), "is not a readable .npz"),
    Case("compare-folder", 6, "compare on a folder", _compare(lambda tmp: tmp), "is a folder"),
    Case("compare-text-map", 6, "compare of a maps.npz whose map holds strings",
         _compare(_npz("s.npz", **{**_maps(0.5), "low": np.full((8, 8), "a")})),
         "is not an image of numbers"),
    Case("compare-1d", 6, "compare of a maps.npz with 1-D arrays",
         _compare(_npz("flat.npz", **{k: v.reshape(-1) for k, v in _maps(0.5).items()})),
         "is not an image of numbers"),
    Case("model-fifo", 6, "a model path that is a named pipe (FIFO)", lambda tmp: _fifo(tmp),
         "is not a regular file"),
    Case("out-too-long", 6, "--out with a 300-character name",
         lambda tmp: check_out(tmp / ("x" * 300)), "File name too long"),
    # item 7: texture memory
    Case("texture-bomb", 7, "a 13000x13000 PNG texture in a few hundred bytes",
         _textured("big.png", png_header(13000, 13000)), "downscale it"),
    # item 8: silently wrong results
    Case("obj-index-0", 8, "OBJ face 'f 0 1 2'", _model("zero.obj", TRI + "f 0 1 2\n"),
         "refers to vertex 0"),
    Case("degenerate", 8, "a mesh whose every triangle has zero area",
         _model("line.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n"), "zero area"),
    Case("coord-1e38", 8, "vertices at 1e38", _model("big.obj", TRI + "v 1e38 0 0\nf 1 2 4\n"),
         "up to 1e+38"),
    Case("coord-1e300", 8, "vertices at 1e300",
         _model("huge.obj", TRI + "v 1e300 0 0\nf 1 2 4\n"), "up to 1e+300"),
    Case("seed-2^32", 8, "seed 4294967303 (2^32 + 7)",
         _render(settings=SSOSettings(seed=2**32 + 7)), "[0, 2^32)"),
    Case("compare-nan", 8, "compare of maps full of NaN",
         _compare(_npz("nan.npz", **_maps(np.nan))), "NaN"),
    # item 9: the Python API's arguments
    Case("api-position-none", 9, "compute_obscurances(position=None)", _own(position=None),
         "position is missing"),
    Case("api-position-scalar", 9, "compute_obscurances(position=1.0)", _own(position=1.0),
         "expected (H, W, 3)"),
    Case("api-position-1d", 9, "compute_obscurances(position=np.zeros(3))",
         _own(position=np.zeros(3)), "expected (H, W, 3)"),
    Case("api-position-1e38", 9, "compute_obscurances(position at z = -1e38)",
         _own(position=np.full((8, 8, 3), [0.0, 0.0, -1e38])), "beyond 1e+15"),
    Case("api-position-text", 9, "compute_obscurances(position='x')", _own(position="x"),
         "not a numeric array"),
    Case("api-settings-type", 9, "render_scene(settings='fast')", _render(settings="fast"),
         "settings is a string but not the JSON of settings"),
    Case("api-settings-dict", 9, "render_scene(settings={'bogus': 1})",
         _render(settings={"bogus": 1}), "unknown setting 'bogus'"),
    Case("api-renderer", 9, "render_scene(renderer='x')", _render(renderer="x"),
         "renderer must be a Renderer"),
    Case("api-camera", 9, "render_scene(camera='front')", _render(camera="front"),
         "camera must be a Camera"),
    Case("api-scene", 9, "render_scene(42)", _render(scene=42), "scene must be a Scene"),
    Case("api-diagonal-text", 9, "compute_obscurances(diagonal='x')", _own(diagonal="x"),
         "diagonal = 'x' is not a number"),
    Case("api-diagonal-0", 9, "compute_obscurances(diagonal=0)", _own(diagonal=0),
         "must be a finite length > 0"),
    Case("api-diagonal-neg", 9, "compute_obscurances(diagonal=-1)", _own(diagonal=-1),
         "must be a finite length > 0"),
    Case("api-diagonal-nan", 9, "compute_obscurances(diagonal=nan)", _own(diagonal=math.nan),
         "must be a finite length > 0"),
    Case("api-diagonal-inf", 9, "compute_obscurances(diagonal=inf)", _own(diagonal=math.inf),
         "must be a finite length > 0"),
    Case("api-seed-text", 9, "SSOSettings(seed='x')", _own(settings=SSOSettings(seed="x")),
         "--seed 'x' is not a whole number"),
    Case("api-seed-float", 9, "SSOSettings(seed=1.5)", _own(settings=SSOSettings(seed=1.5)),
         "--seed 1.5 is not a whole number"),
    Case("api-size-0", 9, "render_scene(size=(0, 0))", _render(size=(0, 0)),
         "whole pixels >= 1"),
    Case("api-size-float", 9, "render_scene(size=(10.5, 5))", _render(size=(10.5, 5)),
         "whole pixels >= 1"),
    Case("api-size-text", 9, "render_scene(size='800x600')", _render(size="800x600"),
         "whole pixels >= 1"),
    # item 10: one line, and the right one
    Case("toml-key-newline", 10, 'settings file with the key "a\\nb\\nc" = 1',
         _settings_file('"a\\nb\\nc" = 1\n'), "unknown setting"),
    Case("toml-huge-string", 10, "settings file with a 1 MB string value",
         _settings_file('transfer = "' + "x" * 1_000_000 + '"\n'), "..."),
    # issue 23, item 1: wrong, with exit 0
    Case("view-size-20000", 1, "view --size 20000x20000 --screenshot s.png",
         _cli("view", "plane", "--size", "20000x20000", "--screenshot", "{tmp}/s.png"),
         "window size 20000x20000 is outside", issue=23),
    Case("view-size-65536x10", 1, "view --size 65536x10 --frames 1",
         _cli("view", "plane", "--size", "65536x10", "--frames", "1"),
         "window size 65536x10 is outside", issue=23),
    Case("api-window-depth-linear", 1,
         "compute_obscurances(depth=D) with D a linear depth (2.7 .. 5.7), depth_kind default",
         _linear_depth, 'pass depth_kind="linear"', issue=23),
    Case("api-diagonal-huge", 1, "compute_obscurances(diagonal=1e30) with relative reaches",
         _slope(diagonal=1e30), "leaves the screen", issue=23),
    Case("scene-scale-1e-15", 1, "a model 1e-15 across (scaled down by 1e-15)",
         _model("tiny.obj", "v 0 0 0\nv 1e-15 0 0\nv 0 1e-15 0\nf 1 2 3\n"),
         "below 1e-12", issue=23),
    Case("api-position-tiny", 1, "compute_obscurances(positions 1e-20 across)",
         _own(position=np.stack([*np.mgrid[0:8, 0:8] * 1e-21, np.full((8, 8), -1e-20)], -1)),
         "below 1e-12", issue=23),
    Case("render-out-empty", 1, "render --out ''", _cli("render", "plane", "--out", ""),
         "--out is empty", issue=23),
    Case("animate-out-empty", 1, "animate --out ''", _cli("animate", "slide", "--out", ""),
         "--out is empty", issue=23),
    Case("texture-missing", 1, "an MTL whose map_Kd names a file that does not exist",
         _mtl_texture("map_Kd gone.png", {}), "texture 'gone.png' does not exist", issue=23),
    Case("texture-corrupt", 1, "an MTL whose map_Kd is not an image",
         _mtl_texture("map_Kd ../model/bad.png", {"model/bad.png": b"\x89PNG\r\n not one"}),
         "is not an image Pillow can read", issue=23),
    Case("texture-truncated", 1, "an MTL whose map_Kd is a PNG cut in half",
         _mtl_texture("map_Kd cut.png", {"model/cut.png": _png(64, 64)[:600]}),
         "is not an image Pillow can read", issue=23),
    Case("texture-outside", 1, "an MTL with map_Kd ../x.png (outside the model's folder)",
         _mtl_texture("map_Kd ../x.png", {"x.png": _png()}), "lies outside the model's folder",
         issue=23),
    Case("texture-bomb-179mpx", 1, "a 14000x14000 PNG texture (over Pillow's bomb bound)",
         _mtl_texture("map_Kd big.png", {"model/big.png": png_header(14000, 14000)}),
         "decompression-bomb bound", issue=23),
    Case("gltf-image-outside", 1, "a glTF whose image is '../x.png'", _gltf_image("../x.png"),
         "texture '../x.png' lies outside the model's folder", issue=23),
    Case("gltf-image-missing", 1, "a glTF whose image file does not exist",
         _gltf_image("gone.png"), "texture 'gone.png' does not exist", issue=23),
    Case("animate-mp4-full-disk", 1, "animate --out anim.mp4 on a full disk",
         _process("animate", "slide", "--out", "out/anim.mp4", "--size", "320x240",
                  "--frames", "60", setup=_earlier_video, file_limit=20_000),
         "the video was left incomplete", issue=23),
    Case("gltf-outside", 10, "glTF whose buffer is '../data.bin'",
         lambda tmp: _gltf_outside(tmp), "refers to a file outside its folder"),
    # issue 23, item 2: tracebacks left
    Case("view-reference-npy", 2, "view --reference maps.npy", _reference(_npy),
         "is not a readable .npz", issue=23),
    Case("view-reference-truncated", 2, "view --reference on a truncated .npz",
         _reference(_truncated_npz), "is not a readable .npz", issue=23),
    Case("view-reference-empty", 2, "view --reference on an empty .npz",
         _reference(_file("empty.npz", b"")), "is not a readable .npz", issue=23),
    Case("view-reference-forged", 2, "view --reference on a 500-byte npz declaring 37 GiB",
         _reference(_forged_npz), "declares shape (100000, 100000)", issue=23),
    Case("compare-forged", 2, "compare on a 500-byte npz declaring (100000, 100000)",
         _compare(_forged_npz), "declares shape (100000, 100000)", issue=23),
    Case("view-reference-nan-camera", 2, "view --reference whose camera matrices are NaN",
         _reference(_nan_camera, "plane"), "camera (view, projection) with NaN", issue=23),
    Case("settings-bogus", 2, "SSOSettings(bogus=1)", lambda tmp: SSOSettings(bogus=1),
         "unknown setting 'bogus'", issue=23),
    Case("band-ultra", 2, "SSOSettings().replace_band('ultra')",
         lambda tmp: SSOSettings().replace_band("ultra"), "unknown band 'ultra'", issue=23),
    Case("band-slicez", 2, "SSOSettings().replace_band('low', slicez=4)",
         lambda tmp: SSOSettings().replace_band("low", slicez=4),
         "unknown setting 'low.slicez'", issue=23),
    # issue 23, item 3: memory and bounds
    Case("api-gbuffer-oversize", 3, "compute_obscurances(position of 200000x200000 pixels)",
         _own(position=np.broadcast_to(np.array([0.0, 0.0, -1.0]), (200_000, 200_000, 3))),
         "image size 200000x200000 is outside", issue=23),
    Case("texture-memory", 3, "a scene holding a 200000x200000 texture, rendered at 64x48",
         _textured_scene_memory, "of it for its textures", issue=23),
    Case("reference-spp-huge", 3, "reference --spp 1000000000",
         _cli("reference", "plane", "--size", "8x8", "--spp", "1000000000", "--out", "{tmp}/r"),
         "must be a whole number in 1..16384", issue=23),
    Case("render-frames-huge", 3, "render --frames 1000000000",
         _cli("render", "plane", "--size", "8x8", "--frames", "1000000000", "--out", "{tmp}/o"),
         "--frames 1000000000 is outside 1..100000", issue=23),
    # issue 23, item 4: misleading messages
    Case("size-negative", 4, "render --size -5x5",
         _cli("render", "plane", "--size", "-5x5", "--out", "{tmp}/o"),
         "size -5x5 must be at least 1x1", issue=23),
    Case("city-negative", 4, "render city:-5", lambda tmp: __import__(
         "obscurances.loaders").loaders.load_scene("city:-5"), "is negative", issue=23),
    Case("eye-1e30", 4, "render --eye 1e30,1,1",
         _cli("render", "plane", "--size", "8x8", "--eye", "1e30,1,1", "--out", "{tmp}/o"),
         "--eye 1e+30,1,1 is 1e+30 from the scene", issue=23),
    Case("glb-empty", 4, "an empty .glb", _model("e.glb", b""), "is empty (0 bytes)",
         issue=23),
    Case("stl-short", 4, "a binary STL declaring 1000 triangles and holding 1",
         _model("s.stl", bytes(80) + (1000).to_bytes(4, "little") + bytes(50)),
         "declares 1,000 triangles but holds 1", issue=23),
    Case("out-dangling-link", 4, "render --out a link to a folder that does not exist",
         _cli("render", "plane", "--size", "8x8", "--out", "{tmp}/o",
              setup=lambda tmp: (tmp / "o").symlink_to(tmp / "gone")),
         "which does not exist", issue=23),
    # issue 23, dataset (H24)
    Case("dataset-full-disk", 2, "dataset on a full disk (a file-size limit of 20000 bytes)",
         _process("dataset", "{tmp}/m.toml", "--out", "{tmp}/out", "--no-ray",
                  setup=lambda tmp: _dataset_manifest(tmp), file_limit=20000),
         "cannot write into", issue=23),
    Case("dataset-full-disk-shards", 2, "dataset --format webdataset on a full disk",
         _process("dataset", "{tmp}/m.toml", "--out", "{tmp}/out", "--no-ray", "--format",
                  "webdataset", setup=lambda tmp: _dataset_manifest(tmp), file_limit=20000),
         "cannot write into", issue=23),
    Case("dataset-address-refused", 5, "dataset --address 127.0.0.1:1 (no cluster there)",
         _cli("dataset", "{tmp}/m.toml", "--out", "{tmp}/out", "--address", "127.0.0.1:1",
              setup=lambda tmp: _dataset_manifest(tmp)),
         "no Ray cluster answers at --address 127.0.0.1:1", issue=23),
]  # fmt: skip


def _fifo(tmp: Path):
    from obscurances.loaders import load_scene

    os.mkfifo(tmp / "pipe.obj")
    return load_scene(str(tmp / "pipe.obj"))


def _gltf_outside(tmp: Path):
    from obscurances.loaders import load_scene

    (tmp / "data.bin").write_bytes(bytes(36))
    (tmp / "sub").mkdir()
    gltf = {
        "asset": {"version": "2.0"},
        "buffers": [{"uri": "../data.bin", "byteLength": 36}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}],
        "scenes": [{"nodes": [0]}],
    }
    gltf["accessors"][0].update({"max": [1, 1, 0], "min": [0, 0, 0]})
    import json

    (tmp / "sub" / "m.gltf").write_text(json.dumps(gltf))
    return load_scene(str(tmp / "sub" / "m.gltf"))


def test_unknown_settings_name_their_key():
    """The SettingsError of an unknown keyword carries the key it blames (issue 23)."""
    from obscurances.errors import SettingsError

    cases = [
        (lambda: SSOSettings(bogus=1), "bogus"),
        (lambda: SSOSettings().replace(seedz=1), "seedz"),
        (lambda: SSOSettings().replace_band("low", slicez=4), "low.slicez"),
    ]
    for make, key in cases:
        with pytest.raises(SettingsError) as caught:
            make()
        assert caught.value.key == key


def run_case(case: Case, tmp: Path) -> str:
    """The one line a case gives (what the CLI prints after 'obscurances: error: ')."""
    try:
        case.run(tmp)
    except ObscuranceError as exc:
        return str(exc)
    raise AssertionError(f"case {case.id} raised nothing")


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_one_clear_line(case, tmp_path):
    message = run_case(case, tmp_path)
    assert case.expect in message
    assert "\n" not in message and "\r" not in message
    assert len(message) <= 480, len(message)
    assert "FilePathResolver" not in message and "Traceback" not in message


# ---------------------------------------------------------------------------------- item 1
LEAK = """
import sys
from obscurances import render_scene, compute_obscurances

def rss_mb():
    for line in open("/proc/self/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024

for i in range(8):
    m = render_scene("plane", size=(64, 48))
    compute_obscurances(m.position, m.normal, m.albedo, m.projection, mask=m.mask)
    if i == 2:
        start = rss_mb()
print(rss_mb() - start)
"""


def test_api_calls_without_renderer_release_their_context():
    """8 pairs of API calls in one process hold memory flat (when each call kept its
    context, RSS grew by megabytes a call: benchmarks/api_memory.py's leak_baseline)."""
    out = subprocess.run(
        [sys.executable, "-c", LEAK], capture_output=True, text=True, timeout=120, check=True
    )
    growth = float(out.stdout.split()[-1])
    assert growth < 30, f"RSS grew {growth:.0f} MB over the last 5 pairs of calls"


def test_settings_may_be_a_dict(renderer):
    maps = render_scene("plane", size=(16, 12), settings={"seed": 3}, renderer=renderer)
    assert maps.obscurance.shape == (12, 16)


# ---------------------------------------------------------------------------------- item 6, 7
def test_memory_check_runs_before_the_render_under_a_limit():
    """``ulimit -v`` of 3 GiB: 8192x8192 is refused at once, not a MemoryError a minute on."""
    code = textwrap.dedent("""
        import resource
        from obscurances import render_scene
        from obscurances.errors import SettingsError
        resource.setrlimit(resource.RLIMIT_AS, (3 << 30, resource.RLIM_INFINITY))
        try:
            render_scene("plane", size=(8192, 8192))
        except SettingsError as exc:
            print("refused:", exc)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "refused: size 8192x8192 needs about" in out.stdout
    assert "address-space limit" in out.stdout


def test_large_textures_are_read_downscaled(tmp_path):
    """PNG and JPEG textures wider than TEXTURE_MAX_SIDE are read at that size at most."""
    from PIL import Image

    from obscurances.loaders import TEXTURE_MAX_SIDE

    for name in ("wide.png", "wide.jpg"):
        Image.new("RGB", (TEXTURE_MAX_SIDE * 2 + 10, 64), (200, 100, 50)).save(tmp_path / name)
        with open(tmp_path / name, "rb") as f:
            scene = _textured(name, f.read())(tmp_path)
        (part,) = scene.parts
        assert max(part.texture.shape[:2]) <= TEXTURE_MAX_SIDE
        assert abs(int(part.texture[..., 0].mean()) - 200) <= 2


def test_non_utf8_model_name_loads(tmp_path):
    """A valid OBJ named with bytes that are not UTF-8 loads (before: 'not a valid OBJ')."""
    if sys.platform == "darwin":
        pytest.skip("macOS file systems refuse names that are not UTF-8")
    scene = _model(b"caf\xe9.obj", TRI + "f 1 2 3\n")(tmp_path)
    assert scene.name == "caf\\xe9.obj" and scene.triangle_count == 1


def _unprivileged(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` (after ``import obscurances``) without the right to enter 0700 folders of
    others: as root, the child drops to the user 'nobody' once Python has started."""
    drop = "import os; os.setgid(65534); os.setuid(65534)\n" if os.geteuid() == 0 else ""
    # Python's own files may lie where 'nobody' cannot read them: import what runs first.
    imports = "obscurances.loaders, obscurances.output, obscurances.compare, obscurances.video"
    imports += ", obscurances.renderer, obscurances.animation, obscurances.cli"
    full = f"import {imports}\nobscurances.cli.build_parser()\n" + drop + textwrap.dedent(code)
    return subprocess.run([sys.executable, "-c", full], capture_output=True, text=True, timeout=60)


def _locked_folder(tmp: Path) -> Path:
    locked = tmp / "locked"
    locked.mkdir()
    (locked / "m.obj").write_text(TRI + "f 1 2 3\n")
    locked.chmod(0o700 if os.geteuid() == 0 else 0o000)
    return locked


def test_unreachable_model_is_one_line(tmp_path):
    """A model under a folder the user may not enter (EACCES): one line, not a traceback."""
    locked = _locked_folder(tmp_path)
    try:
        out = _unprivileged(f"""
            from obscurances.loaders import load_scene
            from obscurances.errors import ModelError
            try:
                load_scene({str(locked / "m.obj")!r})
            except ModelError as exc:
                print("refused:", exc)
        """)
    finally:
        locked.chmod(0o755)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "cannot be reached (permission denied)" in out.stdout


def test_unreachable_out_is_refused_before_any_work(tmp_path):
    """An --out under a folder the user may not enter: refused by check_out, which render and
    reference call before their work (before, the error came after the whole render)."""
    locked = _locked_folder(tmp_path)
    try:
        out = _unprivileged(f"""
            from obscurances.output import check_out
            from obscurances.errors import ObscuranceError
            try:
                check_out({str(locked / "out")!r}, ["final.png"])
            except ObscuranceError as exc:
                print("refused:", exc)
        """)
    finally:
        locked.chmod(0o755)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "refused: cannot reach" in out.stdout and "Permission denied" in out.stdout


# ---------------------------------------------------------------------------------- item 2
def test_an_interrupt_swallowed_inside_trimesh_is_raised_again():
    """trimesh wraps optional imports and parsers in ``except BaseException``; a real SIGINT
    delivered inside such a block comes out of ``interrupts_kept`` as KeyboardInterrupt."""
    import signal

    from obscurances.loaders import interrupts_kept

    with pytest.raises(KeyboardInterrupt), interrupts_kept():
        try:  # what trimesh does around `import embree` and around an MTL's image
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):  # the handler runs between bytecodes
                pass
        except BaseException:
            pass


def test_cli_refuses_bad_flags_before_work(tmp_path):
    """bench --warmup nan; animate --out a.gif where a.gif is a folder (it took PNG frames)."""
    from obscurances.cli import main

    (tmp_path / "a.gif").mkdir()
    assert main(["bench", "plane", "--warmup", "nan", "--frames", "1", "--size", "8x8"]) == 2
    assert main(["animate", "slide", "--out", str(tmp_path / "a.gif"), "--size", "8x8"]) == 2
    assert list((tmp_path / "a.gif").iterdir()) == []


def test_reliability_doc_lists_every_case():
    """docs/reliability.md is written from CASES (benchmarks/reliability_doc.py): rerun it when
    this fails."""
    doc = (ROOT / "docs" / "reliability.md").read_text()
    cells = {c.id: "| " + c.given.replace("|", "\\|").replace("`", "'") + " |" for c in CASES}
    missing = [name for name, cell in cells.items() if cell not in doc]
    assert not missing, f"rerun benchmarks/reliability_doc.py: {missing} are not in the doc"


def test_unreachable_compare_and_animate_paths_are_one_line(tmp_path):
    """compare A.npz B.npz and animate --out under a folder the user may not enter: one line
    each (Path.is_file and is_dir raised PermissionError)."""
    locked = _locked_folder(tmp_path)
    try:
        out = _unprivileged(f"""
            from obscurances.cli import main
            a, b = {str(locked / "a.npz")!r}, {str(locked / "b.npz")!r}
            print("compare", main(["compare", a, b]))
            print("animate", main(["animate", "slide", "--out", {str(locked / "a.gif")!r},
                                   "--frames", "1", "--size", "8x8"]))
        """)
    finally:
        locked.chmod(0o755)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "compare 2" in out.stdout and "animate 2" in out.stdout
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 2 and all("cannot reach" in line for line in lines), lines


def test_missing_textures_warn_is_one_warning_and_an_untextured_part(tmp_path, capsys):
    """``--missing-textures warn``: a texture that cannot be used is one 'obscurances: warning:'
    line naming it, and the render goes on with the part untextured (issue 23; the default is
    the error of the texture-* cases)."""
    from obscurances.cli import main

    model = tmp_path / "model"
    model.mkdir()
    (model / "m.mtl").write_text("newmtl t\nKd 0.5 0.5 0.5\nmap_Kd gone.png\n")
    (model / "t.obj").write_text("mtllib m.mtl\nusemtl t\n" + TRI + "f 1 2 3\n")
    argv = ["render", str(model / "t.obj"), "--size", "16x12", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "texture 'gone.png' does not exist" in capsys.readouterr().err
    assert main([*argv, "--missing-textures", "warn"]) == 0
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("obscurances: warning: "), lines
    assert "texture 'gone.png' does not exist" in lines[0] and "untextured" in lines[0]
    assert (tmp_path / "o" / "maps.npz").is_file()


def _dataset_manifest(tmp: Path) -> None:
    """A one-sample dataset manifest (issue 23's dataset cases, H24): its sample's file is far
    above the full-disk cases' 20000-byte limit (a small one compresses to about that)."""
    (tmp / "m.toml").write_text(
        "spp = 4\nsizes = ['256x192']\nholds = ['gbuffer', 'sso']\n"
        "[[models]]\nbuiltin = 'cornell'\n"
    )


@pytest.mark.parametrize(
    ("command", "shows"),
    [
        (["render", "plane", "--size", "32x24"], ("render: 100%", "step")),
        (["bench", "plane", "--size", "32x24", "--frames", "3", "--warmup", "0"],
         ("bench: 100%", "3/3", "frame")),
    ],
    ids=["render", "bench"],
)  # fmt: skip
def test_a_long_command_shows_a_progress_bar_on_a_terminal_only(tmp_path, command, shows):
    """render and bench draw their tqdm bar on stderr when stderr is a terminal (a pty), and
    nothing when it is a pipe (issue 23: a 6000x6000 render was silent for minutes; a bench of
    many frames on Sponza too)."""

    def out(name: str) -> list[str]:  # bench writes no files
        return ["--out", str(tmp_path / name)] if command[0] == "render" else []

    shown = on_terminal(*command, *out("a"), stream="stderr", timeout=120)
    assert all(word in shown for word in shows), shown[-500:]
    argv = [sys.executable, "-m", "obscurances", *command, *out("b")]
    piped = subprocess.run(argv, capture_output=True, text=True)
    assert piped.returncode == 0 and piped.stderr == ""


def test_error_view_says_when_the_camera_has_left_the_reference(tmp_path):
    """view --reference: once the user orbits away, the error view's numbers give way to a
    line saying the views differ (issue 23: it went on comparing without a word); at the
    reference's own camera they are computed as before."""
    from obscurances.loaders import load_scene
    from obscurances.viewer.reference import ReferenceMaps, _same_view, reference_stats

    traced = Camera((0.3, 0.4, 3.0), (0.0, 0.0, 0.0))
    path = _npz("ref.npz", **_maps(0.5), view=traced.view(), projection=traced.projection(1))
    reference = ReferenceMaps(path(tmp_path))
    again = reference.camera(load_scene("plane"))
    assert _same_view(again.view(), reference.view)
    orbited = Camera((3.0, 0.4, 0.3), (0.0, 0.0, 0.0))
    text = reference_stats(None, reference, reference.size, orbited)
    assert "the camera has left the reference's view" in text
