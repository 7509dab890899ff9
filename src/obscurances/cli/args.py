"""The flags every scene command shares: the scene, ``--size``, the camera, ``--settings`` and
one flag per setting, and what they make (:func:`settings_from_args`, :func:`scene_and_camera`).

Every setting of :class:`~obscurances.settings.SSOSettings` has a flag, generated from the
dataclass fields (name, default, unit and range come from the field's metadata), so the help
text cannot disagree with the code.
"""

from __future__ import annotations

import argparse
import dataclasses
import re

from ..camera import Camera, check_fov
from ..errors import EXIT_USER_ERROR
from ..framing import UP_AXES, interior_camera, with_up_axis
from ..scene import Scene
from ..settings import BANDS, PRESETS, BandSettings, SSOSettings
from ..settings.fields import _range_text
from ..texture_files import POLICIES as TEXTURE_POLICIES

DEFAULT_SCENE = "default"


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage error on one line and exits 2, like every other error.

    It also reads ``-800,420,60`` as a value rather than an unknown option, so that vectors with
    a negative first component need no ``=``.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[\d.]+(e[-+]?\d+)?,")

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USER_ERROR, f"obscurances: error: {message} (see '{self.prog} --help')\n")


def vec3(text: str) -> tuple[float, float, float]:
    try:
        parts = tuple(float(p) for p in text.split(","))
    except ValueError:
        parts = ()
    if len(parts) != 3:
        raise argparse.ArgumentTypeError(f"'{text}' is not X,Y,Z (three comma-separated numbers)")
    return parts  # type: ignore[return-value]


def size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(p) for p in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not WxH, e.g. 800x600") from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"size {w}x{h} must be at least 1x1")
    return w, h


def _describe(meta: dict, default: object) -> str:
    unit = f" [{meta['unit']}]" if meta.get("unit") else ""
    rng = _range_text(meta) if "lo" in meta else ""
    rng = f", range {rng}" if rng else ""
    return f"{meta['help']}{unit}{rng}; {_default_text(default)}".replace("%", "%%")


def _default_text(default: object) -> str:
    """The default as help text: "unset by default" for None, not "default None"."""
    return "unset by default" if default is None else f"default {default}"


def _add_band_arguments(parser: argparse.ArgumentParser, defaults: SSOSettings) -> None:
    for band in BANDS:
        group = parser.add_argument_group(f"{band}-frequency band")
        bdef = defaults.band(band)
        for f in dataclasses.fields(BandSettings):
            if f.name == "enabled":
                group.add_argument(
                    f"--no-{band}",
                    action="store_true",
                    help=f"disable the {band} band (it counts as fully open)",
                )
                continue
            kind = int if f.type == "int" else float  # counts: samples, resolution, filter_radius
            group.add_argument(
                f"--{band}-{f.name.replace('_', '-')}",
                dest=f"{band}__{f.name}",
                type=kind,
                default=None,
                metavar="N" if kind is int else "X",
                help=_describe(f.metadata, getattr(bdef, f.name)),
            )


def _setting_argument(group, f: dataclasses.Field, default: object) -> None:
    flag = f"--{f.name.replace('_', '-')}"
    meta = f.metadata
    if "choices" in meta:
        group.add_argument(
            flag,
            choices=[m.name.lower() for m in meta["choices"]],
            default=None,
            help=f"{meta['help']}; default {default.name.lower()}",
        )
    elif "vector" in meta:
        group.add_argument(
            flag,
            type=vec3,
            default=None,
            metavar="X,Y,Z",
            help=f"{meta['help']}; default {','.join(f'{v:g}' for v in default)}",
        )
    elif isinstance(default, bool):
        # --x / --no-x: a setting that is on (by default or in a settings file) can be
        # switched off on the command line too.
        group.add_argument(
            flag,
            action=argparse.BooleanOptionalAction,
            default=None,
            # a help that already says when it is on (--temporal: on for sequences, off for a
            # single frame) gets no second, contradicting "default off"
            help=meta["help"]
            if "by default" in meta["help"]
            else f"{meta['help']}; default {'on' if default else 'off'}",
        )
    elif isinstance(default, int):
        group.add_argument(
            flag,
            type=int,
            default=None,
            metavar="N",
            help=_describe(meta, default)
            if "lo" in meta
            else f"{meta['help']}; {_default_text(default)}",
        )
    else:
        group.add_argument(
            flag, type=float, default=None, metavar="X", help=_describe(meta, default)
        )


def add_settings_arguments(parser: argparse.ArgumentParser) -> None:
    """One flag per setting: ``--low-angle``, ``--transfer``, ``--no-bleeding`` …"""
    defaults = SSOSettings()
    _add_band_arguments(parser, defaults)
    group = parser.add_argument_group("method and lighting")
    for f in dataclasses.fields(SSOSettings):
        if f.name not in BANDS:
            _setting_argument(group, f, getattr(defaults, f.name))
    group.add_argument("--no-bleeding", action="store_true", help="grey obscurance (--bleeding 0)")
    group.add_argument("--no-direct", action="store_true", help="no direct light (--direct 0)")


def settings_from_args(
    args: argparse.Namespace, base: SSOSettings | None = None, sequence: bool = False
) -> SSOSettings:
    """The settings the flags ask for, on top of ``base`` (``--settings FILE``) or the defaults.

    ``sequence``: the command shows a sequence of frames (``view``, ``animate``, ``render
    --frames N`` with N > 1), where temporal accumulation is on unless ``--no-temporal`` or a
    settings file says otherwise: docs/quality.md ("Issue 6: temporal accumulation") measured
    it steadier and closer to the reference on most animated frames, while a single frame gains
    nothing from it (its first frame is the still image) and would pay its passes.
    """
    from_file = base is None and getattr(args, "settings", None)
    if base is None and getattr(args, "preset", None):
        base = SSOSettings.preset(args.preset)
    if from_file:
        from ..settings_io import load_settings

        base = load_settings(args.settings, base)
    settings = base or SSOSettings()
    for band in BANDS:
        changes = {}
        for f in dataclasses.fields(BandSettings):
            value = (
                (False if getattr(args, f"no_{band}") else None)
                if f.name == "enabled"
                else getattr(args, f"{band}__{f.name}")
            )
            if value is not None:
                changes[f.name] = value
        if changes:
            settings = settings.replace_band(band, **changes)
    changes = {}
    for f in dataclasses.fields(SSOSettings):
        if f.name not in BANDS and getattr(args, f.name, None) is not None:
            changes[f.name] = getattr(args, f.name)
    if args.no_bleeding:
        changes["bleeding"] = 0.0
    if args.no_direct:
        changes["direct"] = 0.0
    if sequence and base is None and getattr(args, "temporal", None) is None:
        changes["temporal"] = True
    return settings.replace(**changes).validate()


def add_scene_arguments(p: argparse.ArgumentParser) -> None:
    """SCENE_OR_MODEL, ``--size``, the camera, ``--settings`` and every setting's flag."""
    p.add_argument(
        "scene",
        nargs="?",
        default=DEFAULT_SCENE,
        metavar="SCENE_OR_MODEL",
        help="a built-in scene name ('obscurances scenes' lists them) or a model file "
        "(OBJ, PLY, glTF/GLB, STL, OFF); default: the built-in scene '%(default)s'",
    )
    p.add_argument(
        "--size",
        type=size,
        default=(800, 600),
        metavar="WxH",
        help="image size in pixels; default 800x600",
    )
    cam = p.add_argument_group("camera (default: framed from the bounding box)")
    cam.add_argument("--eye", type=vec3, metavar="X,Y,Z", help="camera position, world units")
    cam.add_argument("--target", type=vec3, metavar="X,Y,Z", help="point looked at, world units")
    cam.add_argument("--up", type=vec3, metavar="X,Y,Z", help="up direction; default 0,1,0")
    cam.add_argument(
        "--up-axis",
        choices=UP_AXES,
        default="auto",
        help="the model's up axis, turned to +Y before anything else: auto is what the format "
        "declares (glTF: +Y; OBJ, PLY, STL and OFF declare none: +Y); z for Z-up models such as "
        "Lucy; default auto",
    )
    cam.add_argument(
        "--framing",
        choices=("outside", "inside"),
        default="outside",
        help="the camera when --eye/--target are not given: outside (a three-quarter view of "
        "the bounding box) or inside (for a closed interior such as Sponza or a room: near one "
        "end of its longer side at a quarter of its height, looking along it); default outside",
    )
    p.add_argument(
        "--missing-textures",
        choices=TEXTURE_POLICIES,
        default="error",
        help="a texture the model names that cannot be used (missing, outside the model's "
        "folder, not an image, too large): error, or warn and draw the part untextured; "
        "default error",
    )
    p.add_argument(
        "--settings",
        metavar="FILE.toml",
        help="start from a settings file (as the viewer saves them); flags override it",
    )
    p.add_argument(
        "--preset",
        choices=sorted(PRESETS),
        help="start from named settings: 'paper' is the paper's whole method (its estimator, "
        "bands at full size, no filter, the 4x4 random-number tile, no temporal accumulation); "
        "a settings file and flags change it from there",
    )
    cam.add_argument(
        "--fov",
        type=float,
        default=45.0,
        help="vertical field of view, degrees, range (0, 180); default 45",
    )
    add_settings_arguments(p)


def load_scene_for(args: argparse.Namespace) -> Scene:
    """The scene the flags name (the field of view is checked first: loading may be slow)."""
    from ..loaders import load_scene

    check_fov(args.fov)
    textures = getattr(args, "missing_textures", "error")
    return with_up_axis(load_scene(args.scene, textures), getattr(args, "up_axis", "auto"))


def default_camera(args: argparse.Namespace, scene: Scene) -> Camera:
    """The camera of ``--framing`` (outside: :func:`obscurances.api.frame_camera`)."""
    if getattr(args, "framing", "outside") == "inside":
        return interior_camera(scene.bounds, args.fov)
    from ..api import frame_camera

    return frame_camera(scene, args.size, args.fov)


def camera_from_flags(args: argparse.Namespace, scene: Scene) -> Camera | None:
    """The camera ``--eye``/``--target``/``--up`` ask for (the rest from the framed camera), or
    None when none of them is given."""
    if not (args.eye or args.target or args.up):
        return None
    framed = default_camera(args, scene)
    return Camera(
        args.eye or framed.eye, args.target or framed.target, args.up or framed.up, args.fov
    )


def scene_and_camera(args: argparse.Namespace) -> tuple[Scene, Camera]:
    """The scene and the camera the flags ask for (framed from the bounds by default), with the
    clip planes fitted to the scene."""
    scene = load_scene_for(args)
    camera = camera_from_flags(args, scene) or default_camera(args, scene)
    return scene, camera.with_clip_planes(scene.bounds)
