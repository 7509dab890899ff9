"""The texture files a model names, checked before trimesh reads them (issue 23).

trimesh reads an OBJ's ``mtllib`` and ``map_Kd`` and a glTF's ``images`` inside ``except
BaseException`` blocks: a texture that is missing, outside the model's folder, not an image, or
over Pillow's decompression-bomb bound becomes an untextured part without a word. Here each
one the file names is looked at first (its header only; the pixels are decoded later, at most
``TEXTURE_MAX_SIDE`` a side), and :func:`unusable_textures` turns what is wrong into a
:class:`~obscurances.errors.ModelError` naming the file and the reason, or, under the "warn"
policy, into one :class:`~obscurances.errors.TextureWarning` each.
"""

from __future__ import annotations

import base64
import binascii
import io
import json
import struct
import urllib.parse
import warnings
from collections.abc import Iterator
from pathlib import Path

from .errors import ModelError, TextureWarning, display

# Kept equal to loaders' (which imports this module): a texture read at most this many pixels a
# side, and refused when its full decode alone would take more than DECODE_BYTES.
MAX_SIDE = 4096
DECODE_BYTES = 256 << 20
#: What a texture that cannot be used is (``--missing-textures``; loaders.load_model).
POLICIES = ("error", "warn")
_WARN_FIX = "or give --missing-textures warn to draw the part untextured"


def unusable_textures(data: bytes, path: Path, ext: str, policy: str) -> set[str] | None:
    """Check the textures (and an OBJ's material library) that the model file ``path`` (its
    bytes ``data``) names. Policy "error": raise the first problem; "warn": warn about each
    and return the names as written in the file (None under "error")."""
    problems = list(_problems(data, path, ext))
    if policy == "error":
        if problems:
            _name, problem, fix = problems[0]
            raise ModelError(problem, f"{fix}, {_WARN_FIX}")
        return None
    for _name, problem, _fix in problems:
        warnings.warn(TextureWarning(f"{problem}; the part is drawn untextured"), stacklevel=2)
    return {name for name, _problem, _fix in problems}


def _problems(data: bytes, path: Path, ext: str) -> Iterator[tuple[str, str, str]]:
    if ext == ".obj":
        refs = _obj_refs(data, path)
    elif ext in (".gltf", ".glb"):
        refs = _gltf_refs(data, ext)
    else:
        return
    folder = path.parent.resolve()
    for kind, name, source in refs:
        where = f"model file '{display(path)}': {kind} '{display(name)}'"
        if isinstance(source, bytes):
            reason = _image_problem(io.BytesIO(source))
        else:
            file = (path.parent / source).resolve()
            if not file.is_relative_to(folder):
                yield name, f"{where} lies outside the model's folder", "move it into that folder"
                continue
            if not file.is_file():
                yield (name, f"{where} does not exist (looked for '{display(file)}')",
                       "put it beside the model or fix the path in the file")  # fmt: skip
                continue
            reason = None if kind == "material library" else _image_problem(file)
        if reason:
            yield name, f"{where} {reason[0]}", reason[1]


def _obj_refs(data: bytes, path: Path) -> list[tuple[str, str, object]]:
    """The material library (the first ``mtllib``, as trimesh reads it) and its ``map_Kd``."""
    text = data.decode("utf-8", "replace").replace("\r\n", "\n").replace("\\\n", "")
    at = text.find("mtllib")
    if at < 0:
        return []
    end = text.find("\n", at)
    mtl = text[at + 6 : end if end >= 0 else len(text)].strip()
    if not mtl:
        return []
    refs: list[tuple[str, str, object]] = [("material library", mtl, mtl)]
    file = (path.parent / mtl).resolve()
    if file.is_relative_to(path.parent.resolve()) and file.is_file():
        for line in file.read_text("utf-8", "replace").splitlines():
            words = line.split()
            if len(words) > 1 and words[0].lower() == "map_kd":
                name = line[line.lower().index("map_kd") + 6 :].strip()
                refs.append(("texture", name, str(Path(mtl).parent / name)))
    return refs


def _gltf_refs(data: bytes, ext: str) -> list[tuple[str, str, object]]:
    """A glTF's images: a file (``uri``), a data URI, or a GLB's own binary chunk."""
    binary = b""
    try:
        if ext == ".glb":
            length = struct.unpack_from("<I", data, 12)[0]
            doc = json.loads(data[20 : 20 + length])
            rest = data[20 + length :]
            if len(rest) >= 8 and rest[4:8] == b"BIN\0":
                binary = rest[8 : 8 + struct.unpack_from("<I", rest)[0]]
        else:
            doc = json.loads(data)
        images, views = doc.get("images") or [], doc.get("bufferViews") or []
    except (ValueError, struct.error, AttributeError, TypeError):
        return []  # not readable as glTF: trimesh's own error says so
    refs: list[tuple[str, str, object]] = []
    for i, image in enumerate(images if isinstance(images, list) else []):
        if not isinstance(image, dict):
            continue
        uri = image.get("uri")
        if isinstance(uri, str) and uri.startswith("data:"):
            try:
                refs.append(("texture", f"image {i} (data URI)", _data_uri(uri)))
            except (ValueError, binascii.Error):
                refs.append(("texture", f"image {i} (data URI)", b""))
        elif isinstance(uri, str):
            refs.append(("texture", uri, urllib.parse.unquote(uri)))
        elif isinstance(image.get("bufferView"), int) and binary:
            view = views[image["bufferView"]] if image["bufferView"] < len(views) else {}
            start = int(view.get("byteOffset", 0))
            refs.append(("texture", f"image {i}", binary[start : start + int(view["byteLength"])]))
    return refs


def _data_uri(uri: str) -> bytes:
    head, _, payload = uri.partition(",")
    return base64.b64decode(payload) if head.endswith(";base64") else payload.encode()


def _image_problem(source) -> tuple[str, str] | None:
    """What makes an image file unusable (its header and chunks only), or None."""
    from PIL import Image

    try:
        with warnings.catch_warnings():  # the size is checked below, against our budget
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(source) as image:
                (w, h), kind, bands = image.size, image.format, len(image.getbands())
                image.verify()  # PNG: every chunk's CRC, to IEND
    except Image.DecompressionBombError as exc:
        return f"is over Pillow's decompression-bomb bound ({exc})", _downscale()
    except Exception as exc:  # Pillow raises anything for a bad file
        text = " ".join(str(exc).split()) or type(exc).__name__
        return f"is not an image Pillow can read ({text[:120]})", "re-export it as PNG or JPEG"
    decoded = w * h * max(bands, 1)
    # JPEG is decoded at 1/2, 1/4 or 1/8 scale straight away (loaders._read_texture)
    if max(w, h) > MAX_SIDE and kind != "JPEG" and decoded > DECODE_BYTES:
        return (
            f"is {w}x{h} pixels ({decoded / 2**20:,.0f} MiB decoded, over the "
            f"{DECODE_BYTES / 2**20:,.0f} MiB budget for one texture)",
            _downscale(),
        )
    return None


def _downscale() -> str:
    return f"downscale it to at most {MAX_SIDE} pixels a side"
