"""Model loading: formats, colour conventions, uv orientation, transforms and bad input."""

from __future__ import annotations

import io
import json
import struct
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image

from obscurances.color import srgb_to_linear
from obscurances.errors import ModelError
from obscurances.loaders import SUPPORTED_EXTENSIONS, load_model, load_scene

MODELS = Path(__file__).resolve().parents[2] / "shared" / "models"  # ../shared/models

# 2x2 texture, row 0 = top: top-left red, top-right green, bottom-left blue, bottom-right white.
TEX = np.array(
    [[[255, 0, 0, 255], [0, 255, 0, 255]], [[0, 0, 255, 255], [255, 255, 255, 255]]], np.uint8
)
BLUE = [0, 0, 255, 255]
TRI = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]  # counter-clockwise seen from +Z


def _png_bytes(image: np.ndarray) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(image).save(buf, "PNG")
    return buf.getvalue()


def _write_glb(
    path: Path,
    positions,
    faces,
    *,
    factor=(1, 1, 1, 1),
    uv=None,
    png=None,
    normals=None,
    colors=None,
    node=None,
) -> Path:
    """A minimal one-mesh glTF 2.0 binary, written by hand (independent of trimesh's exporter).

    ``uv`` is in glTF's convention (origin at the image's top-left); ``node`` holds extra node
    properties such as ``translation``, ``rotation`` or ``scale``.
    """
    blobs: list[bytes] = []
    views, accessors = [], []

    def view(data: bytes) -> int:
        offset = sum(len(b) for b in blobs)
        blobs.append(data + b"\0" * (-len(data) % 4))
        views.append({"buffer": 0, "byteOffset": offset, "byteLength": len(data)})
        return len(views) - 1

    def accessor(values, kind: str, component: int, dtype) -> int:
        a = np.asarray(values, dtype)
        entry = {"bufferView": view(a.tobytes()), "componentType": component, "type": kind}
        entry["count"] = len(a) if a.ndim > 1 else a.size
        if kind == "VEC3" and dtype == np.float32:
            entry["min"], entry["max"] = a.min(0).tolist(), a.max(0).tolist()
        accessors.append(entry)
        return len(accessors) - 1

    attributes = {"POSITION": accessor(positions, "VEC3", 5126, np.float32)}
    if uv is not None:
        attributes["TEXCOORD_0"] = accessor(uv, "VEC2", 5126, np.float32)
    if normals is not None:
        attributes["NORMAL"] = accessor(normals, "VEC3", 5126, np.float32)
    if colors is not None:
        attributes["COLOR_0"] = accessor(colors, "VEC4", 5126, np.float32)
    indices = accessor(np.asarray(faces).reshape(-1), "SCALAR", 5125, np.uint32)
    pbr: dict = {"baseColorFactor": list(factor)}
    doc: dict = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "node0", **(node or {})}],
        "meshes": [{"primitives": [{"attributes": attributes, "indices": indices, "material": 0}]}],
        "materials": [{"name": "mat", "pbrMetallicRoughness": pbr}],
    }
    if png is not None:
        doc["images"] = [{"bufferView": view(png), "mimeType": "image/png"}]
        doc["textures"] = [{"source": 0}]
        pbr["baseColorTexture"] = {"index": 0}
    binary = b"".join(blobs)
    doc.update(accessors=accessors, bufferViews=views, buffers=[{"byteLength": len(binary)}])
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    path.write_bytes(
        struct.pack("<III", 0x46546C67, 2, total)
        + struct.pack("<II", len(text), 0x4E4F534A)
        + text
        + struct.pack("<II", len(binary), 0x004E4942)
        + binary
    )
    return path


def _face_normals(part) -> np.ndarray:
    p = part.positions.astype(np.float64)
    f = part.faces.astype(np.int64)
    n = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


# --------------------------------------------------------------------------- OBJ
def test_obj_mtl_kd_colours_are_linear_and_exact(tmp_path):
    (tmp_path / "m.mtl").write_text("newmtl red\nKd 0.63 0.065 0.05\nnewmtl grey\nKd 0.5 0.5 0.5\n")
    (tmp_path / "m.obj").write_text(
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\n"
        "usemtl red\nf 1 2 3\nf 1 3 4\nusemtl grey\nf 5 6 7\n"
    )
    scene = load_model(tmp_path / "m.obj")
    assert scene.name == "m.obj"
    assert scene.triangle_count == 3
    parts = {p.name: p for p in scene.parts}
    assert set(parts) == {"red", "grey"}
    np.testing.assert_allclose(parts["red"].base_color, [0.63, 0.065, 0.05], atol=1e-6)
    np.testing.assert_allclose(parts["grey"].base_color, [0.5, 0.5, 0.5], atol=1e-6)
    assert parts["red"].triangle_count == 2
    assert parts["red"].normals is None  # the file has no vn
    assert parts["red"].texture is None and parts["red"].uvs is None


def test_obj_texture_uv_origin_is_bottom_left(tmp_path):
    (tmp_path / "tex.png").write_bytes(_png_bytes(TEX))
    (tmp_path / "t.mtl").write_text("newmtl tex\nKd 1 1 1\nmap_Kd tex.png\n")
    (tmp_path / "t.obj").write_text(
        "mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
        "vn 0 0 1\nusemtl tex\nf 1/1/1 2/2/1 3/3/1\n"
    )
    (part,) = load_model(tmp_path / "t.obj").parts
    assert part.texture.shape == (2, 2, 4) and part.texture.dtype == np.uint8
    np.testing.assert_array_equal(part.texture, TEX)  # row 0 stays the top of the image
    corner = int(np.argmin(np.abs(part.uvs).sum(axis=1)))
    np.testing.assert_allclose(part.uvs[corner], [0, 0])
    np.testing.assert_allclose(part.positions[corner], [0, 0, 0])  # vt 1 belongs to v 1
    # uv (0, 0) is the bottom-left corner, i.e. the last row, first column of the array.
    np.testing.assert_array_equal(part.texture[-1, 0], BLUE)
    np.testing.assert_allclose(part.base_color, [1, 1, 1])
    np.testing.assert_allclose(part.normals, [[0, 0, 1]] * 3)  # vn kept


def test_obj_texture_without_kd_is_white_and_no_material_is_default(tmp_path):
    (tmp_path / "tex.png").write_bytes(_png_bytes(TEX))
    (tmp_path / "a.mtl").write_text("newmtl a\nmap_Kd tex.png\n")
    (tmp_path / "a.obj").write_text(
        "mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nusemtl a\nf 1/1 2/2 3/3\n"
    )
    (part,) = load_model(tmp_path / "a.obj").parts
    np.testing.assert_allclose(part.base_color, [1, 1, 1])
    assert part.texture is not None
    # uvs but no material: trimesh invents a grey 2x2 image, which must not darken the model.
    (tmp_path / "b.obj").write_text(
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nf 1/1 2/2 3/3\n"
    )
    (part,) = load_model(tmp_path / "b.obj").parts
    assert part.texture is None and part.uvs is None
    np.testing.assert_allclose(part.base_color, [0.8, 0.8, 0.8])


# --------------------------------------------------------------------------- PLY / STL / OFF
def test_ply_vertex_colours_are_decoded_from_srgb(tmp_path):
    colors = np.array([[255, 128, 0, 255], [0, 255, 64, 255], [10, 20, 200, 255]], np.uint8)
    mesh = trimesh.Trimesh(TRI, [[0, 1, 2]], vertex_colors=colors, process=False)
    (tmp_path / "c.ply").write_bytes(mesh.export(file_type="ply"))
    (part,) = load_model(tmp_path / "c.ply").parts
    assert part.triangle_count == 1
    np.testing.assert_allclose(part.base_color, [1, 1, 1])
    np.testing.assert_allclose(part.colors, srgb_to_linear(colors[:, :3] / 255.0), atol=1e-6)
    np.testing.assert_allclose(part.colors[0], [1.0, 0.2158605, 0.0], atol=1e-5)


def test_ply_uniform_colour_becomes_base_colour_and_face_colours_unroll(tmp_path):
    mesh = trimesh.Trimesh(
        TRI, [[0, 1, 2]], vertex_colors=[[128, 128, 128, 255]] * 3, process=False
    )
    (tmp_path / "u.ply").write_bytes(mesh.export(file_type="ply"))
    (part,) = load_model(tmp_path / "u.ply").parts
    assert part.colors is None
    np.testing.assert_allclose(part.base_color, srgb_to_linear(np.full(3, 128 / 255)), atol=1e-6)

    quad = trimesh.Trimesh(
        [*TRI, [0.0, 1.0, 0.0]],
        [[0, 1, 2], [0, 2, 3]],
        face_colors=[[255, 0, 0, 255], [0, 0, 255, 255]],
        process=False,
    )
    (tmp_path / "f.ply").write_bytes(quad.export(file_type="ply"))
    (part,) = load_model(tmp_path / "f.ply").parts
    assert part.triangle_count == 2 and part.positions.shape == (6, 3)
    np.testing.assert_allclose(part.colors[:3], [[1, 0, 0]] * 3)
    np.testing.assert_allclose(part.colors[3:], [[0, 0, 1]] * 3)


def test_ply_normals_are_kept(tmp_path):
    mesh = trimesh.Trimesh(TRI, [[0, 1, 2]], vertex_normals=[[0, 0, 1]] * 3, process=False)
    (tmp_path / "n.ply").write_bytes(mesh.export(file_type="ply", vertex_normal=True))
    (part,) = load_model(tmp_path / "n.ply").parts
    np.testing.assert_allclose(part.normals, [[0, 0, 1]] * 3)


@pytest.mark.parametrize("ext", ["stl", "off"])
def test_stl_and_off(tmp_path, ext):
    box = trimesh.creation.box(extents=(2, 1, 1))
    path = tmp_path / f"box.{ext}"
    box.export(path)
    scene = load_model(path)
    assert scene.triangle_count == 12
    np.testing.assert_allclose(scene.bounds, [[-1, -0.5, -0.5], [1, 0.5, 0.5]], atol=1e-6)
    np.testing.assert_allclose(scene.parts[0].base_color, [0.8, 0.8, 0.8])


def test_extension_is_case_insensitive(tmp_path):
    path = tmp_path / "BOX.STL"
    trimesh.creation.box().export(path, file_type="stl")
    assert load_model(path).triangle_count == 12


# --------------------------------------------------------------------------- glTF
def test_glb_base_colour_factor_is_linear_and_node_translation_applied(tmp_path):
    path = _write_glb(
        tmp_path / "f.glb",
        TRI,
        [[0, 1, 2]],
        factor=(0.5, 0.25, 1.0, 1.0),
        node={"translation": [10.0, 0.0, -2.0]},
    )
    scene = load_model(path)
    (part,) = scene.parts
    assert scene.triangle_count == 1
    # trimesh keeps the factor as uint8, so 1/255 precision, and no sRGB decoding.
    np.testing.assert_allclose(part.base_color, [0.5, 0.25, 1.0], atol=1 / 255)
    np.testing.assert_allclose(scene.bounds, [[10, 0, -2], [11, 1, -2]], atol=1e-6)
    assert part.texture is None and part.colors is None


def test_glb_rotation_and_mirror_transform_normals_and_winding(tmp_path):
    s = np.sqrt(0.5)  # quaternion (x, y, z, w) for +90° about +Y: +Z turns into +X
    path = _write_glb(
        tmp_path / "r.glb",
        TRI,
        [[0, 1, 2]],
        normals=[[0, 0, 1]] * 3,
        node={"rotation": [0.0, s, 0.0, s]},
    )
    (part,) = load_model(path).parts
    np.testing.assert_allclose(part.normals, [[1, 0, 0]] * 3, atol=1e-6)
    np.testing.assert_allclose(_face_normals(part), [[1, 0, 0]], atol=1e-6)

    path = _write_glb(
        tmp_path / "m.glb",
        TRI,
        [[0, 1, 2]],
        normals=[[0, 0, 1]] * 3,
        node={"scale": [1.0, 1.0, -1.0]},
    )
    (part,) = load_model(path).parts
    np.testing.assert_allclose(part.normals, [[0, 0, -1]] * 3, atol=1e-6)
    # A mirror flips the triangle; the loader re-winds it to stay counter-clockwise.
    np.testing.assert_allclose(_face_normals(part), [[0, 0, -1]], atol=1e-6)


def test_glb_texture_uv_is_flipped_to_bottom_left(tmp_path):
    # glTF uv (0, 1) is the image's bottom-left corner (glTF's origin is the top-left).
    path = _write_glb(
        tmp_path / "t.glb",
        TRI,
        [[0, 1, 2]],
        factor=(0.5, 0.5, 0.5, 1.0),
        uv=[[0, 1], [1, 1], [1, 0]],
        png=_png_bytes(TEX),
    )
    (part,) = load_model(path).parts
    np.testing.assert_array_equal(part.texture, TEX)
    np.testing.assert_allclose(part.uvs, [[0, 0], [1, 0], [1, 1]], atol=1e-6)
    np.testing.assert_allclose(part.positions[0], [0, 0, 0])
    np.testing.assert_array_equal(part.texture[-1, 0], BLUE)  # uv (0, 0) → bottom-left pixel
    np.testing.assert_allclose(part.base_color, [0.5, 0.5, 0.5], atol=1 / 255)


def test_glb_vertex_colours_are_linear(tmp_path):
    colors = [[1.0, 0.5, 0.25, 1.0], [0.2, 0.4, 0.6, 1.0], [0.0, 0.0, 1.0, 1.0]]
    (part,) = load_model(_write_glb(tmp_path / "c.glb", TRI, [[0, 1, 2]], colors=colors)).parts
    np.testing.assert_allclose(part.colors, np.array(colors)[:, :3], atol=1e-6)


def test_gltf_with_external_buffer(tmp_path):
    mesh = trimesh.creation.box()
    for name, data in trimesh.Scene(mesh).export(file_type="gltf").items():
        (tmp_path / name).write_bytes(data)
    assert load_model(tmp_path / "model.gltf").triangle_count == 12


# --------------------------------------------------------------------------- bad input
def _assert_one_line(err: pytest.ExceptionInfo, *substrings: str) -> None:
    message = str(err.value)
    assert "\n" not in message
    for s in substrings:
        assert s in message, (s, message)


def test_missing_file(tmp_path):
    with pytest.raises(ModelError) as err:
        load_model(tmp_path / "nope.obj")
    _assert_one_line(err, "nope.obj", "does not exist", "obscurances scenes")


def test_directory(tmp_path):
    with pytest.raises(ModelError) as err:
        load_model(tmp_path)
    _assert_one_line(err, "is a directory", ".obj")


def test_unknown_extension(tmp_path):
    path = tmp_path / "model.fbx"
    path.write_bytes(b"whatever")
    with pytest.raises(ModelError) as err:
        load_model(path)
    _assert_one_line(err, "unsupported format '.fbx'", *SUPPORTED_EXTENSIONS)


@pytest.mark.parametrize(("ext", "fragment"), [("ply", "read as PLY"), ("glb", "read as glTF")])
def test_corrupt_binary(tmp_path, ext, fragment):
    path = tmp_path / f"bad.{ext}"
    path.write_bytes(np.random.default_rng(0).integers(0, 256, 300, dtype=np.uint8).tobytes())
    with pytest.raises(ModelError) as err:
        load_model(path)
    _assert_one_line(err, "bad." + ext, fragment, "valid")


def test_corrupt_obj_reads_as_no_triangles(tmp_path):
    # The OBJ parser skips lines it does not understand, so garbage reads as an empty model.
    path = tmp_path / "bad.obj"
    path.write_bytes(np.random.default_rng(0).integers(0, 256, 300, dtype=np.uint8).tobytes())
    with pytest.raises(ModelError) as err:
        load_model(path)
    _assert_one_line(err, "bad.obj", "no triangles")


def test_truncated_glb(tmp_path):
    path = _write_glb(tmp_path / "t.glb", TRI, [[0, 1, 2]])
    path.write_bytes(path.read_bytes()[:-20])
    with pytest.raises(ModelError) as err:
        load_model(path)
    _assert_one_line(err, "t.glb", "could not be read")


def test_points_only_obj_has_no_triangles(tmp_path):
    path = tmp_path / "points.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
    with pytest.raises(ModelError) as err:
        load_model(path)
    _assert_one_line(err, "points.obj", "no triangles")


def test_nan_vertices(tmp_path):
    path = tmp_path / "nan.obj"
    path.write_text("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(ModelError) as err:
        load_model(path)
    _assert_one_line(err, "nan.obj", "NaN")


# --------------------------------------------------------------------------- load_scene
def test_load_scene_builtin_and_targets():
    assert load_scene("cornell").name == "cornell"
    for spec, target in (("city:100k", 100_000), ("city:0.1M", 100_000), ("city:100000", 100_000)):
        assert abs(load_scene(spec).triangle_count - target) <= 0.1 * target


def test_load_scene_file(tmp_path):
    path = tmp_path / "box.stl"
    trimesh.creation.box().export(path)
    assert load_scene(str(path)).triangle_count == 12


def test_load_scene_unknown_name():
    with pytest.raises(ModelError) as err:
        load_scene("no-such-scene")
    _assert_one_line(err, "not a built-in scene", "file", "cornell")


def test_load_scene_bad_target():
    with pytest.raises(ModelError) as err:
        load_scene("city:lots")
    _assert_one_line(err, "'lots'", "not a number", "city:400k")
    with pytest.raises(ModelError) as err:
        load_scene("city:10")
    _assert_one_line(err, "city", "10")


def test_load_scene_missing_model_file(tmp_path):
    with pytest.raises(ModelError) as err:
        load_scene(str(tmp_path / "gone.glb"))
    _assert_one_line(err, "gone.glb", "does not exist")


# --------------------------------------------------------------------------- real models
@pytest.mark.parametrize(
    ("relpath", "triangles"),
    [("cornell-box/CornellBox-Original.obj", 36), ("crytek-sponza/sponza.glb", 262_267)],
)
def test_real_models(relpath, triangles):
    path = MODELS / relpath
    if not path.exists():
        pytest.skip(f"{path} is not present (shared models are not part of the repository)")
    scene = load_model(path)
    assert scene.triangle_count == triangles
    if "cornell" in relpath:
        (left,) = (p for p in scene.parts if p.name == "leftWall")
        r, g, b = left.base_color
        assert r > 3 * g and r > 3 * b
        np.testing.assert_allclose(left.base_color, [0.63, 0.065, 0.05], atol=1e-6)
    else:
        assert len(scene.parts) == 26
        assert all(p.normals is not None for p in scene.parts)
