"""The flags every scene command shares: the scene, ``--size``, the camera, ``--settings`` and
one flag per setting, and what they make (:func:`settings_from_args`, :func:`scene_and_camera`).

Every setting of :class:`~obscurances.settings.SSOSettings` has a flag, generated from the
dataclass fields (name, default, unit and range come from the field's metadata), so the help
text cannot disagree with the code.
"""

from __future__ import annotations

import argparse
import re
import sys

import numpy as np

from ..camera import Camera, check_fov
from ..errors import EXIT_USER_ERROR, ObscuranceError, SettingsError
from ..framing import UP_AXES, interior_camera, with_up_axis
from ..parsing import ValueTextError, parse_size, parse_vec3
from ..scene import Scene
from ..settings import BANDS, PRESETS, SSOSettings, flag_name
from ..settings.fields import Kind, SettingSpec, specs
from ..settings.options import band_method, knobs
from ..texture_files import POLICIES as TEXTURE_POLICIES

DEFAULT_SCENE = "default"


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage error on one line and exits 2, like every other error.

    It also reads ``-800,420,60`` as a value rather than an unknown option, so that vectors with
    a negative first component need no ``=``.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # ... and -5x5 as a (wrong) size, which size() then names, not "expected one argument"
        self._negative_number_matcher = re.compile(
            r"^-\d+$|^-\d*\.\d+$|^-[\d.]+(e[-+]?\d+)?,|^-\d+[xX]-?\d+$"
        )

    def parse_known_args(self, args=None, namespace=None):
        """As argparse's; with ``--help`` among the arguments, the knobs it lists are those of
        the estimator they name (:func:`add_settings_arguments`)."""
        argv = list(sys.argv[1:] if args is None else args)
        if getattr(self, "_knobs", None) and ("-h" in argv or "--help" in argv):
            self._help_context = _help_settings(self, argv)
        return super().parse_known_args(args, namespace)

    def format_help(self) -> str:
        if getattr(self, "_knobs", None):
            context = getattr(self, "_help_context", None)
            _show_knobs_in_use(self, context or self.get_default("_settings_type")())
        return super().format_help()

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_USER_ERROR, f"obscurances: error: {message} (see '{self.prog} --help')\n")


def vec3(text: str) -> tuple[float, float, float]:
    """``--eye X,Y,Z``: :func:`obscurances.parsing.parse_vec3`, its error as argparse's."""
    try:
        return parse_vec3(text)
    except ValueTextError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def size(text: str) -> tuple[int, int]:
    """``--size WxH``: :func:`obscurances.parsing.parse_size`, its error as argparse's."""
    try:
        return parse_size(text)
    except ValueTextError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _flag_help(spec: SettingSpec, default: object) -> str:
    return spec.describe(default).replace("%", "%%")


def _add_setting_flag(group, spec: SettingSpec, prefix: str, default: object) -> list:
    """The flags of one declared setting: ``--low-angle X``, ``--transfer NAME``,
    ``--temporal/--no-temporal``, and its off flag where it declares one (``--no-low``);
    returns their argparse actions."""
    dest = f"{prefix}__{spec.name}" if prefix else spec.name
    actions = []
    if spec.off_flag:
        actions.append(
            group.add_argument(
                spec.off_flag.format(prefix=prefix),
                dest=f"{dest}__off",
                action="store_true",
                help=spec.off_help.format(prefix=prefix),
            )
        )
        if spec.kind is Kind.SWITCH:  # a switch with an off flag has that flag alone
            return actions
    flag = flag_name(prefix, spec.name)
    if spec.kind is Kind.SWITCH:
        # --x / --no-x: a setting that is on (by default or in a settings file) can be
        # switched off on the command line too.
        kwargs = {"action": argparse.BooleanOptionalAction}
    else:
        kwargs = _FLAG_KINDS[spec.kind](spec)
    help_text = _flag_help(spec, default)
    return [*actions, group.add_argument(flag, dest=dest, default=None, help=help_text, **kwargs)]


# How each kind of setting reads from the command line.
_FLAG_KINDS = {
    Kind.COUNT: lambda spec: {"type": int, "metavar": "N"},
    Kind.NUMBER: lambda spec: {"type": float, "metavar": "X"},
    Kind.CHOICE: lambda spec: {"choices": [m.name.lower() for m in spec.choices]},
    Kind.COLOUR: lambda spec: {"type": vec3, "metavar": "R,G,B"},
    Kind.DIRECTION: lambda spec: {"type": vec3, "metavar": "X,Y,Z"},
}


def add_settings_arguments(
    parser: argparse.ArgumentParser, settings_type: type[SSOSettings] = SSOSettings
) -> None:
    """One flag per declared setting (``--low-angle``, ``--transfer``, ``--no-bleeding`` ...),
    a group per band and one for the method and lighting. Every flag is accepted whatever the
    estimator; ``--help`` (a :class:`Parser`'s) lists the knobs of the estimator in use: that of
    the ``--estimator``, ``--low-source`` and ``--preset`` given with it, else the defaults'
    (:func:`~obscurances.settings.options.knobs`)."""
    defaults = settings_type()
    found = []
    for band in [*BANDS, ""]:
        current = defaults.band(band) if band else defaults
        title = f"{band}-frequency band" if band else "method and lighting"
        group = parser.add_argument_group(title)
        for spec in specs(current):
            for action in _add_setting_flag(group, spec, band, getattr(current, spec.name)):
                found.append((action, band, spec.name, action.help))
        found.append((group, band, "", title))
    parser.set_defaults(_settings_type=settings_type)
    parser._knobs = found  # type: ignore[attr-defined]  (read by Parser.format_help)


def _help_settings(parser: argparse.ArgumentParser, argv: list[str]) -> SSOSettings:
    """The settings ``--help`` describes: the defaults, with the ``--preset``, ``--estimator``
    and ``--low-source`` that ``argv`` gives (a wrong one is the parse's to report: help never
    fails on it)."""
    given = {}
    for i, word in enumerate(argv):
        name, eq, value = word.partition("=")
        if name in ("--preset", "--estimator", "--low-source"):
            if not eq and i + 1 < len(argv):
                value = argv[i + 1]
            given[name[2:].replace("-", "_")] = value
    settings_type = parser.get_default("_settings_type") or SSOSettings
    try:
        base = settings_type.preset(given.pop("preset")) if "preset" in given else settings_type()
        return base.replace(**given)
    except (ObscuranceError, TypeError, ValueError):
        return settings_type()


def _show_knobs_in_use(parser: argparse.ArgumentParser, settings: SSOSettings) -> None:
    """Hide from ``--help`` the flags of knobs that ``settings``' methods do not read; each
    band's group title names the method drawing it."""
    shown = {(b, s.name) for b in BANDS for s in knobs(settings, b)}
    shown |= {("", s.name) for s in knobs(settings)}
    for item, band, name, text in parser._knobs:  # type: ignore[attr-defined]
        if name:
            item.help = text if (band, name) in shown else argparse.SUPPRESS
        elif band:  # a band's group: its title names its method
            method = band_method(settings, band).name.lower()
            item.title = f"{text} ({method}; --estimator NAME --help lists another's knobs)"


def settings_from_args(
    args: argparse.Namespace, base: SSOSettings | None = None, sequence: bool = False
) -> SSOSettings:
    """The settings the flags ask for, on top of ``base`` (``--settings FILE``) or the defaults.

    ``sequence``: the command shows a sequence of frames (``view``, ``animate``, ``render
    --frames N`` with N > 1): a setting that declares a ``sequence_default`` (temporal
    accumulation) takes it unless a flag, a settings file or a preset gives it.
    """
    from_file = base is None and getattr(args, "settings", None)
    if base is None and getattr(args, "preset", None):
        base = SSOSettings.preset(args.preset)
    if from_file:
        from ..settings_io import load_settings

        base = load_settings(args.settings, base)
    settings = base or SSOSettings()
    for band in BANDS:
        changes = _flag_changes(args, settings.band(band), band)
        if changes:
            settings = settings.replace_band(band, **changes)
    changes = _flag_changes(args, settings, "")
    if sequence and base is None:
        for spec in specs(settings):
            if spec.sequence_default is not None and spec.name not in changes:
                changes[spec.name] = spec.sequence_default
    return settings.replace(**changes).validate()


def _flag_changes(args: argparse.Namespace, current, prefix: str) -> dict:
    """The declared settings of ``current`` (a band's or the whole) that the flags give."""
    changes = {}
    for spec in specs(current):
        dest = f"{prefix}__{spec.name}" if prefix else spec.name
        if getattr(args, f"{dest}__off", False):
            changes[spec.name] = False if spec.kind is Kind.SWITCH else 0.0
        elif getattr(args, dest, None) is not None:
            changes[spec.name] = getattr(args, dest)
    return changes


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
    try:
        return scene, camera.with_clip_planes(scene.bounds)
    except SettingsError:
        if not (args.eye or args.target):
            raise
        # near and far fitted around the scene became one number: the camera is so far from
        # the scene, for its size, that 64-bit floats cannot part them (--eye 1e30,1,1)
        lo, hi = scene.bounds
        dist = float(np.linalg.norm(np.subtract(camera.eye, (lo + hi) / 2)))
        raise SettingsError(
            f"--eye {','.join(f'{v:g}' for v in camera.eye)} is {dist:.3g} from the scene, "
            f"{dist / max(float(np.linalg.norm(hi - lo)), 1e-300):.3g} times its size: too far "
            "to fit near and far planes around it",
            "put the camera nearer the scene (or leave --eye out to frame it)",
        ) from None
