"""Model files and scene specs to :class:`~obscurances.scene.Scene`.

:func:`load_model` reads OBJ (+MTL), PLY, glTF/GLB, STL and OFF through trimesh and converts every
triangle geometry to one :class:`~obscurances.scene.MeshPart` in world space (glTF node transforms
applied). :func:`load_scene` also accepts a built-in scene name such as ``city:400k``.

Colour conversions (MeshPart colours are linear):

- OBJ/MTL ``Kd`` is used as linear, exactly as written (trimesh keeps the parsed floats in
  ``material.kwargs["kd"]``; its ``diffuse`` is the same rounded to 8 bits). A textured material
  without ``Kd`` gets white and an untextured one 0.8 grey, not trimesh's default 0.4. The 2x2 grey
  image trimesh invents for uvs without a material is dropped.
- glTF ``baseColorFactor`` is linear by the glTF spec; trimesh stores it as uint8, so /255.
- Vertex colours: 8-bit colours from PLY, OFF and OBJ are sRGB and decoded; glTF ``COLOR_0`` is
  linear by spec and only rescaled.
- Textures stay sRGB uint8 RGBA (row 0 = top of the image). trimesh already returns uvs with the
  origin at the image's bottom-left for both OBJ and glTF (it flips glTF's v on load).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import signal
import threading
import warnings
from pathlib import Path

import numpy as np

from . import builtin
from .color import srgb_to_linear
from .errors import ModelError, Terminated, TextureWarning, display, raise_terminated
from .model_bytes import check_model_bytes
from .scene import MeshPart, Scene
from .texture_files import DECODE_BYTES, MAX_SIDE, unusable_textures
from .texture_files import POLICIES as TEXTURE_POLICIES

# Coordinates beyond this are refused: the shaders square distances in 32-bit floats, which
# overflow above 3.4e38, i.e. for distances above 1.8e19; 1e15 leaves room for sums of squares
# and for the projection's products.
MAX_COORDINATE = 1e15
# ... and a scene smaller than this (its bounding-box diagonal, world units) is refused at the
# other end: scaled copies of cornell and default render as at scale 1 down to a diagonal of
# about 5e-14 and drift beyond (benchmarks/reliability_bounds.py, docs/bench/
# reliability_bounds.json, scale: mean |error| over one 8-bit step below that); 1e-12 keeps a
# margin. docs/algorithm.md states the rule.
MIN_DIAGONAL = 1e-12
# Textures are read at most TEXTURE_MAX_SIDE pixels a side (64 MiB as RGBA; GL 4.5 guarantees
# 16384), and a texture whose full decode would take more than TEXTURE_DECODE_BYTES is refused
# before it is decoded (PNG cannot be decoded at a lower resolution; JPEG is, through Pillow's
# draft mode): texture_files checks the files' headers against both before trimesh reads them.
TEXTURE_MAX_SIDE = MAX_SIDE
TEXTURE_DECODE_BYTES = DECODE_BYTES

SUPPORTED_EXTENSIONS = (".obj", ".ply", ".glb", ".gltf", ".stl", ".off")

_FORMAT_NAMES = {
    ".obj": "OBJ",
    ".ply": "PLY",
    ".glb": "glTF binary",
    ".gltf": "glTF",
    ".stl": "STL",
    ".off": "OFF",
}


def load_model(path: str | os.PathLike, textures: str = "error") -> Scene:
    """Read a model file into a validated :class:`Scene` named after the file.

    One MeshPart per trimesh geometry (one per material for OBJ, per glTF primitive and node
    instance), positions (V, 3) float32 in the file's units; points and lines are dropped.
    Raises :class:`ModelError` for a missing file, a directory, an unsupported extension, a file
    trimesh cannot parse, a file without triangles, or non-finite vertices.

    ``textures`` (one of :data:`TEXTURE_POLICIES`): a texture the file names that cannot be
    used (missing, outside the model's folder, not a readable image, too large) is a
    ModelError naming it and why ("error"), or a :class:`~obscurances.errors.TextureWarning`
    and an untextured part ("warn"); trimesh alone drops such textures without a word.
    """
    if textures not in TEXTURE_POLICIES:
        raise ModelError(
            f"textures = {textures!r} is not a texture policy",
            f"use one of {', '.join(TEXTURE_POLICIES)}",
        )
    p = Path(path)
    label = display(p.name or str(p))
    ext = p.suffix.lower()
    _check_reachable(p)
    if not p.exists():
        raise ModelError(
            f"model file '{display(p)}' does not exist",
            "check the path, or run 'obscurances scenes' for the built-in scenes",
        )
    if p.is_dir():
        raise ModelError(
            f"model path '{display(p)}' is a directory, not a file",
            f"pass the model file inside it ({_extension_list()})",
        )
    if not p.is_file():  # a FIFO or a device would block or never end
        raise ModelError(
            f"model path '{display(p)}' is not a regular file", "pass the model file itself"
        )
    if ext not in SUPPORTED_EXTENSIONS:
        raise ModelError(
            f"model file '{display(p)}' has an unsupported format '{display(ext) or '(none)'}'",
            f"convert it to one of {_extension_list()}",
        )
    fmt = _FORMAT_NAMES[ext]
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise ModelError(
            f"cannot read model file '{display(p)}' ({exc.strerror or exc})",
            "check that the file and its folders are readable by you",
        ) from None
    if not data.strip():
        raise ModelError(
            f"model file '{display(p)}' is empty ({len(data)} bytes): it contains no triangles",
            f"pass a {fmt} file with a triangle mesh, or re-export it",
        )
    check_model_bytes(data, p, ext)
    unusable = unusable_textures(data, p, ext, textures)
    try:
        with interrupts_kept():
            import trimesh  # here, not at the top: built-in scenes do not pay for importing it
            from PIL import Image
            from trimesh.resolvers import FilePathResolver

            # From the bytes, with a resolver for the files beside it (MTL, textures, glTF
            # buffers) named by the printable name: trimesh hashes the name as UTF-8 and fails
            # on file names that are not. process=False: no vertex merging or reordering, so
            # colours, uvs and normals stay aligned.
            with warnings.catch_warnings():  # textures' sizes are checked in _read_texture
                warnings.simplefilter("ignore", Image.DecompressionBombWarning)
                tm_scene = trimesh.load_scene(
                    io.BytesIO(data),
                    file_type=ext[1:],
                    process=False,
                    resolver=FilePathResolver(os.path.join(p.parent, label)),
                )
            parts = _scene_parts(tm_scene, ext in (".glb", ".gltf"), p, unusable)
    except ModelError:
        raise
    except Exception as exc:  # trimesh raises anything from ValueError to KeyError/struct.error
        raise _read_error(exc, p, fmt) from None
    if not parts:
        raise ModelError(
            f"model file '{display(p)}' contains no triangles",
            f"pass a {fmt} file with a triangle mesh (empty or points/lines-only files, and files "
            "that are not really this format, read as no triangles)",
        )
    return check_geometry(Scene(parts, name=label).validate())


def _read_error(exc: Exception, p: Path, fmt: str) -> ModelError:
    if "allow_anywhere" in str(exc):  # trimesh's resolver refusing a path outside the folder
        return ModelError(
            f"model file '{display(p)}' refers to a file outside its folder "
            f"({_short(str(exc).split(' escapes')[0])})",
            "move the files it uses into the model's folder (or below it)",
        )
    return ModelError(
        f"model file '{display(p)}' could not be read as {fmt} ({_short(exc)})",
        f"check that it is a valid {fmt} file, or re-export it",
    )


@contextlib.contextmanager
def interrupts_kept():
    """Run a block in which a Ctrl-C (or a SIGTERM the CLI turns into
    :class:`~obscurances.errors.Terminated`) cannot be lost: trimesh catches ``BaseException``
    around its optional imports and inside its parsers (MTL, textures), which swallows an
    interrupt raised there. The signal is recorded and raised again afterwards."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signals reach the main thread only
        return
    previous = {signal.SIGINT: signal.getsignal(signal.SIGINT)}
    if signal.getsignal(signal.SIGTERM) is raise_terminated:  # the CLI's (by default, or under
        previous[signal.SIGTERM] = raise_terminated  # another program's handler, not ours)
    if previous[signal.SIGINT] is None:
        yield  # a handler Python did not install, which it could not put back
        return
    pending: list[int] = []

    def interrupt() -> BaseException:
        return Terminated() if signal.SIGTERM in pending else KeyboardInterrupt()

    def handler(signum, frame):
        pending.append(signum)
        if previous[signum] is not signal.SIG_IGN:
            raise interrupt()

    for signum in previous:
        signal.signal(signum, handler)
    try:
        yield
    except BaseException:
        if pending:
            raise interrupt() from None
        raise
    finally:
        for signum, old in previous.items():
            signal.signal(signum, old)
    if pending:
        raise interrupt()


def _check_reachable(p: Path) -> None:
    """A path that cannot be looked at (a folder on the way without search permission) is an
    error of its own, not 'does not exist' or a traceback from ``exists()``."""
    try:
        os.stat(p)
    except FileNotFoundError:
        return
    except PermissionError:
        raise ModelError(
            f"model file '{display(p)}' cannot be reached (permission denied)",
            "check the permissions of the file and of the folders above it",
        ) from None
    except OSError:
        return  # reported by the checks that follow


def check_geometry(scene: Scene) -> Scene:
    """Refuse geometry that would render blank without a word: coordinates too large for the
    GPU's 32-bit floats, or no triangle with an area."""
    total = 0.0
    for part in scene.parts:
        pos = part.positions.astype(np.float64)
        tri = pos[part.faces]
        cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        total += float(np.linalg.norm(cross, axis=1).sum())
    lo, hi = scene.bounds
    if max(np.abs(lo).max(), np.abs(hi).max()) > MAX_COORDINATE:
        raise ModelError(
            f"model '{scene.name}' has vertex coordinates up to "
            f"{max(np.abs(lo).max(), np.abs(hi).max()):.3g}, beyond {MAX_COORDINATE:g}",
            "scale the model down (32-bit floats on the GPU square distances and overflow)",
        )
    if not total > 0.0:
        raise ModelError(
            f"every triangle of model '{scene.name}' has zero area (collinear or repeated "
            "vertices)",
            "check the face indices (OBJ counts from 1) or re-export the model",
        )
    diagonal = float(np.linalg.norm(np.subtract(hi, lo, dtype=np.float64)))
    if diagonal < MIN_DIAGONAL:
        raise ModelError(
            f"model '{scene.name}' is {diagonal:.3g} across (its bounding box's diagonal), "
            f"below {MIN_DIAGONAL:g}",
            "scale the model up (the GPU's 32-bit floats lose its depth and reaches that small)",
        )
    return scene


def load_scene(spec: str, textures: str = "error") -> Scene:
    """A built-in scene (``name`` or ``name:target``, e.g. ``city:400k``, ``city:1.6m``,
    ``city:100000``) or else a model file path. Built-in names take precedence over files.
    ``textures``: what a model's unusable texture is (:func:`load_model`)."""
    name, sep, target = str(spec).partition(":")
    if name in builtin.SCENES:
        return builtin.make(name, _parse_triangles(target, spec) if sep else None)
    p = Path(spec)
    _check_reachable(p)
    if not p.exists() and p.suffix.lower() not in SUPPORTED_EXTENSIONS:
        raise ModelError(
            f"'{spec}' is not a built-in scene name and not an existing model file",
            f"use one of the built-in scenes ({', '.join(builtin.names())}) or the path of a "
            f"{_extension_list()} file",
        )
    return load_model(p, textures)


# --------------------------------------------------------------------------- internals
def _extension_list() -> str:
    return ", ".join(SUPPORTED_EXTENSIONS)


def _short(exc: BaseException) -> str:
    """One-line, bounded description of an exception for an error message."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 120 else text[:117] + "..."


def _parse_triangles(text: str, spec: str) -> int:
    """'400k' → 400000, '1.6m' → 1600000, '100000' → 100000."""
    m = re.fullmatch(r"\s*(\d+(?:\.\d*)?|\.\d+)\s*([kKmM]?)\s*", text)
    if not m and re.fullmatch(r"\s*-\s*(\d+(?:\.\d*)?|\.\d+)\s*[kKmM]?\s*", text):
        raise ModelError(
            f"triangle target '{text}' in scene '{spec}' is negative",
            "give a count of at least 1, like 'city:400k' or 'city:100000'",
        )
    if not m:
        raise ModelError(
            f"triangle target '{text}' in scene '{spec}' is not a number",
            "write it like 'city:400k', 'city:1.6m' or 'city:100000'",
        )
    scale = {"": 1, "k": 1_000, "m": 1_000_000}[m.group(2).lower()]
    return round(float(m.group(1)) * scale)


def _scene_parts(
    tm_scene, linear_vertex_colors: bool, path: Path, unusable: set[str] | None
) -> list[MeshPart]:
    """MeshParts of every triangle geometry instance in a trimesh Scene, in world space."""
    import trimesh

    parts = []
    for node in tm_scene.graph.nodes_geometry:
        transform, geom_name = tm_scene.graph[node]
        mesh = tm_scene.geometry.get(geom_name)
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            continue  # points, lines and empty meshes are not drawn
        transform = np.asarray(transform, np.float64)
        parts.append(_mesh_part(mesh, transform, geom_name, linear_vertex_colors, path, unusable))
    return parts


def _mesh_part(
    mesh,
    transform: np.ndarray,
    name: str,
    linear_vertex_colors: bool,
    path: Path,
    unusable: set[str] | None,
) -> MeshPart:
    """One trimesh geometry instance placed by ``transform`` (4, 4); named after its material."""
    positions = np.asarray(mesh.vertices, np.float64)
    faces = np.asarray(mesh.faces, np.int64)
    # Normals only when the file had them; trimesh itself checks its cache like this.
    normals = (
        np.asarray(mesh.vertex_normals, np.float64) if "vertex_normals" in mesh._cache else None
    )
    if not np.allclose(transform, np.eye(4)):
        m3 = transform[:3, :3]
        positions = positions @ m3.T + transform[:3, 3]
        if normals is not None:
            normals = normals @ np.linalg.inv(m3)  # (M^-T n) for row vectors
            length = np.linalg.norm(normals, axis=1, keepdims=True)
            normals = np.where(length > 0, normals / np.maximum(length, 1e-30), normals)
        if np.linalg.det(m3) < 0:  # a mirroring transform turns the winding inside out
            faces = faces[:, ::-1]
    used = positions[np.unique(faces)] if faces.size else positions[:0]
    with np.errstate(all="ignore"):  # checked in float64, before float32 would overflow
        big = float(np.abs(used).max(initial=0.0)) if np.isfinite(used).all() else np.inf
    if not big <= MAX_COORDINATE:
        raise ModelError(
            f"model file '{display(path)}' has vertex coordinates "
            + ("that are NaN or infinite" if big == np.inf else f"up to {big:.3g}")
            + f" (beyond {MAX_COORDINATE:g})",
            "scale or repair the model (the GPU's 32-bit floats square distances and overflow)",
        )

    base_color = np.full(3, 0.8)
    colors = uvs = texture = None
    visual = mesh.visual
    kind = getattr(visual, "kind", None)
    if kind == "texture" and getattr(visual, "material", None) is not None:
        base_color, texture = _material(visual.material, path, unusable)
        attributes = getattr(visual, "vertex_attributes", None) or {}
        raw = attributes["color"] if "color" in attributes else None
        if raw is not None and len(raw) == len(positions):  # glTF COLOR_0 next to a material
            colors = _unit_colors(np.asarray(raw))[:, :3]
        if texture is not None and visual.uv is not None and len(visual.uv) == len(positions):
            uvs = np.asarray(visual.uv, np.float64)
        else:
            texture = None
    elif kind in ("vertex", "face"):
        rgb = np.asarray(visual.vertex_colors if kind == "vertex" else visual.face_colors)[:, :3]
        rgb = rgb.astype(np.float32) / 255.0
        rgb = rgb if linear_vertex_colors else srgb_to_linear(rgb)
        if np.ptp(rgb, axis=0).max() == 0.0:  # one colour for everything: a plain material
            base_color = rgb[0]
        else:
            base_color = np.ones(3)
            if kind == "vertex":
                colors = rgb
            else:  # face colours: give every face its own three vertices
                corner = faces.reshape(-1)
                positions = positions[corner]
                normals = None if normals is None else normals[corner]
                faces = np.arange(len(corner)).reshape(-1, 3)
                colors = np.repeat(rgb, 3, axis=0)
    if colors is not None and np.allclose(colors, 1.0):
        colors = None
    return MeshPart(
        positions=positions,
        faces=faces,
        base_color=base_color,
        colors=colors,
        uvs=uvs,
        texture=texture,
        normals=normals,
        name=str(getattr(getattr(visual, "material", None), "name", None) or name),
    )


def _material(
    material, path: Path, unusable: set[str] | None
) -> tuple[np.ndarray, np.ndarray | None]:
    """(linear base colour (3,), sRGB RGBA uint8 texture or None) of a trimesh material.
    ``unusable``: the textures already warned about (None: every problem is an error)."""
    from trimesh.visual.material import PBRMaterial

    if isinstance(material, PBRMaterial):
        image = material.baseColorTexture
        factor = material.baseColorFactor  # uint8 RGBA, linear by the glTF spec; None = white
        color = np.ones(3) if factor is None else np.asarray(factor, np.float64)[:3] / 255.0
    else:  # SimpleMaterial (OBJ/MTL)
        image = getattr(material, "image", None)
        if image is not None and image.format is None and "file_path" not in image.info:
            # trimesh's placeholder for uvs without a material: a generated 2x2 grey (100) image
            image = None
        kd = (getattr(material, "kwargs", None) or {}).get("kd")
        if kd is not None:
            kd = np.atleast_1d(np.asarray(kd, np.float64))
            color = np.broadcast_to(kd[:3] if kd.size >= 3 else kd[:1], 3)
        elif image is not None:
            color = np.ones(3)  # map_Kd without Kd: show the texture as it is
        else:
            color = np.full(3, 0.8)  # no Kd: MeshPart's default, not trimesh's 0.4 grey
    texture = None
    if image is not None and _image_name(image) not in (unusable or ()):
        try:
            texture = _read_texture(image, path)
        except ModelError as exc:
            if unusable is None:
                raise
            warnings.warn(TextureWarning(f"{exc}; the part is drawn untextured"), stacklevel=1)
    return np.clip(color, 0.0, 1.0), texture


def _image_name(image) -> str:
    return str(image.info.get("file_path") or getattr(image, "filename", "") or "a texture")


def _read_texture(image, path: Path) -> np.ndarray:
    """A PIL image (not decoded yet: trimesh opens them lazily) as RGBA uint8, at most
    :data:`TEXTURE_MAX_SIDE` a side; refused before decoding when that alone would take more
    than :data:`TEXTURE_DECODE_BYTES`."""
    try:
        return _decoded_texture(image, path)
    except (OSError, ValueError, SyntaxError) as exc:  # Pillow: truncated or corrupt data
        raise ModelError(
            f"model file '{display(path)}': texture '{display(_image_name(image))}' cannot be "
            f"decoded ({_short(exc)})",
            "re-export the image, or give --missing-textures warn to draw it untextured",
        ) from None


def _decoded_texture(image, path: Path) -> np.ndarray:
    from PIL import Image

    w, h = image.size
    if max(w, h) > TEXTURE_MAX_SIDE:
        if image.format == "JPEG":  # decoded at 1/2, 1/4 or 1/8 scale straight away
            image.draft("RGB", (TEXTURE_MAX_SIDE, TEXTURE_MAX_SIDE))
        decoded = image.size[0] * image.size[1] * max(len(image.getbands()), 1)
        if decoded > TEXTURE_DECODE_BYTES:
            name = _image_name(image)
            raise ModelError(
                f"model file '{display(path)}': texture '{display(str(name))}' is {w}x{h} "
                f"pixels ({decoded / 2**20:,.0f} MiB decoded, over the "
                f"{TEXTURE_DECODE_BYTES / 2**20:,.0f} MiB budget for one texture)",
                f"downscale it to at most {TEXTURE_MAX_SIDE} pixels a side",
            )
        with warnings.catch_warnings():  # the size is checked above: not a decompression bomb
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            image.thumbnail((TEXTURE_MAX_SIDE, TEXTURE_MAX_SIDE), Image.Resampling.BOX)
    return np.asarray(image.convert("RGBA"))


def _unit_colors(raw: np.ndarray) -> np.ndarray:
    """glTF vertex colours to float in [0, 1]: float as is, normalised integers rescaled."""
    if raw.dtype.kind in "ui":
        return raw.astype(np.float64) / float(np.iinfo(raw.dtype).max)
    return np.clip(raw.astype(np.float64), 0.0, 1.0)
