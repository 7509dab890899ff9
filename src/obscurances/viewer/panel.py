"""The ImGui panel of every setting (widgets chosen from the settings' field metadata, so a new
setting appears here by itself) and the overlay of frame times and messages."""

from __future__ import annotations

import dataclasses
import enum
import time
from typing import Any

import numpy as np

from ..errors import ObscuranceError
from ..settings import BANDS, PRESETS, BandSettings, SSOSettings, flag_name
from ..settings.fields import _range_text
from ..settings_io import load_settings, save_settings
from .controls import ViewCamera
from .modes import VIEW_MODES

# Knobs whose slider is linear; every other wide range is logarithmic.
_LINEAR_KNOBS = {"angle", "bleeding", "bias"}


#: Pixels kept right of each widget for its label ("min radius px", "filter radius").
LABEL_WIDTH = 104


def panel_label(key: str) -> str:
    """A setting as the panel names it: ``"low.dmax"`` -> ``"low band: dmax"``."""
    band, _, name = key.rpartition(".")
    label = name.replace("_", " ")
    return f"{band} band: {label}" if band else label


def panel_width(window_width: int) -> int:
    """The settings panel's first width: 30 % of the window between 250 and 380 pixels (at
    800x600 it took 380, nearly half the window), never wider than the window."""
    return int(min(max(250, round(0.3 * window_width)), 380, max(window_width - 16, 100)))


def _fmt(v: Any) -> str:
    if isinstance(v, enum.Enum):
        return v.name.lower()
    if isinstance(v, tuple):
        return ", ".join(f"{x:g}" for x in v)
    if isinstance(v, float):
        return f"{v:g}"
    return "unset" if v is None else str(v)


class Panel:
    """Draws the panel and the overlay of a :class:`~.app.Viewer` (``app``) each frame; a change
    goes back through ``app.apply`` (validated) or straight to the app's camera and state."""

    def __init__(self, app: Any, imgui: Any):
        self.app, self.imgui = app, imgui
        self._bleeding_memory = app.settings.bleeding or 1.0

    def _tooltip(self, meta: dict, default: Any, flag: str) -> None:
        lines = [meta.get("help", "")]
        if meta.get("unit"):
            lines.append(f"unit: {meta['unit']}")
        rng = _range_text(meta) if "lo" in meta else ""
        if rng:
            lines.append(f"range: {rng}")
        lines.append(f"default: {_fmt(default)}")
        lines.append(f"flag: {flag}")
        self.imgui.set_item_tooltip("\n".join(lines))

    def _knob(
        self, label: str, name: str, value: Any, meta: dict, hi_default: float = 1.0
    ) -> tuple[bool, Any]:
        """A slider over the field's documented range (logarithmic for wide ranges)."""
        imgui = self.imgui
        lo, hi = meta.get("lo"), meta.get("hi")
        hi = hi if hi is not None else hi_default
        log = name not in _LINEAR_KNOBS and (lo is None or lo <= 0 or hi / lo >= 100)
        lo_eff = lo if lo is not None else 0.0
        if meta.get("lo_open"):
            lo_eff = hi * 1e-3 if log else lo_eff + hi * 1e-3
        flags = imgui.SliderFlags_.always_clamp.value
        if log:
            flags |= (
                imgui.SliderFlags_.logarithmic.value | imgui.SliderFlags_.no_round_to_format.value
            )
        unit = {"degrees": " deg", "pixels": " px", "samples": ""}.get(meta.get("unit", ""), "")
        if isinstance(value, int) and not isinstance(value, bool):
            return imgui.slider_int(label, int(value), int(lo_eff), int(hi), f"%d{unit}", flags)
        return imgui.slider_float(
            label, float(value), float(lo_eff), float(hi), f"%.4g{unit}", flags
        )

    def draw(self) -> None:
        imgui = self.imgui
        w, h = self.app.glfw.get_window_size(self.app.window)
        imgui.set_next_window_pos((8, 8), imgui.Cond_.first_use_ever.value)
        imgui.set_next_window_size(
            (panel_width(w), max(h - 16, 100)), imgui.Cond_.first_use_ever.value
        )
        imgui.set_next_window_bg_alpha(0.88)
        expanded, _ = imgui.begin("SSO settings")
        if expanded:
            imgui.push_item_width(-LABEL_WIDTH)  # widgets leave their labels room at any width
            self._view()
            self._camera()
            for band in BANDS:
                self._band(band)
            self._method()
            self._file()
            if self.app.reference is not None:
                self._reference()
            imgui.pop_item_width()
        imgui.end()

    def _view(self) -> None:
        imgui = self.imgui
        modes = [m for m in VIEW_MODES if self.app.reference is not None or not m.needs_reference]
        keys = [m.key for m in modes]
        idx = keys.index(self.app.view_mode.key) if self.app.view_mode.key in keys else 0
        changed, idx = imgui.combo("view", idx, [f"{m.key}: {m.label}" for m in modes])
        if changed:
            self.app.view_mode = modes[idx]
        imgui.set_item_tooltip(
            "what the window shows (obscurances are shown as factors, "
            "final and albedo sRGB-encoded, like render's PNGs)"
        )
        imgui.push_text_wrap_pos(0.0)  # wrap at the panel's edge, not cut off there
        imgui.text_disabled(
            f"{self.app.scene_name}: {self.app.triangles:,} triangles; "
            "drop a model file here to load it"
        )
        imgui.pop_text_wrap_pos()

    def _camera(self) -> None:
        imgui = self.imgui
        if not imgui.collapsing_header("camera"):
            return
        imgui.text_wrapped(self.app.cam.flags())
        changed, fov = imgui.slider_float("fov", self.app.cam.fov, 5.0, 150.0, "%.1f deg")
        imgui.set_item_tooltip("vertical field of view, degrees\nflag: --fov")
        if changed:
            self.app.cam.fov = fov
        if imgui.button("frame all (F)"):
            self.app.frame_all()
        imgui.same_line()
        if self.app.animation is not None:
            if imgui.button("resume (P)" if self.app.paused else "pause (P)"):
                self.app.paused = not self.app.paused
        imgui.text_disabled(
            "left drag orbit, middle/shift drag pan, wheel zoom,\n"
            "right button + WASD/QE fly, F12 screenshot + maps,\n"
            "F5 reload shaders, H hide panel, Esc quit"
        )

    def _band(self, band: str) -> None:
        imgui = self.imgui
        b = self.app.settings.band(band)
        default = self.app.defaults.band(band)
        imgui.set_next_item_open(band == "low", imgui.Cond_.first_use_ever.value)
        if not imgui.collapsing_header(f"{band}-frequency band"):
            return
        changes: dict[str, Any] = {}
        for f in dataclasses.fields(BandSettings):
            label = f"{f.name.replace('_', ' ')}##{band}"
            value = getattr(b, f.name)
            if f.name == "enabled":
                changed, v = imgui.checkbox(f"enabled##{band}", value)
                self._tooltip(f.metadata, default.enabled, f"--no-{band}")
            elif f.name == "dmax_abs":
                diag = self.app.scene.diagonal
                changed, on = imgui.checkbox(f"absolute reach##{band}", value is not None)
                self._tooltip(f.metadata, None, flag_name(band, f.name))
                v = value
                if changed:
                    v = b.reach(diag) if on else None
                if v is not None:
                    meta = {**f.metadata, "lo": diag * 1e-4, "lo_open": False, "hi": diag * 10.0}
                    c2, v = self._knob(label, f.name, float(v), meta)
                    self._tooltip(f.metadata, None, flag_name(band, f.name))
                    changed = changed or c2
            else:
                imgui.begin_disabled(f.name == "dmax" and b.dmax_abs is not None)
                changed, v = self._knob(label, f.name, value, f.metadata)
                imgui.end_disabled()
                self._tooltip(f.metadata, getattr(default, f.name), flag_name(band, f.name))
            if changed:
                changes[f.name] = v
        if changes:
            self.app.apply(self.app.settings.replace_band(band, **changes))
        imgui.text_disabled(f"reach {b.reach(self.app.scene.diagonal):.4g} world units")

    def _method(self) -> None:
        """Every non-band setting, in declaration order, with a widget chosen by its type."""
        imgui = self.imgui
        s, d = self.app.settings, self.app.defaults
        imgui.set_next_item_open(True, imgui.Cond_.first_use_ever.value)
        if not imgui.collapsing_header("method and lighting"):
            return
        changes: dict[str, Any] = {}
        for f in dataclasses.fields(SSOSettings):
            if f.name in BANDS:
                continue
            name, meta, value = f.name, f.metadata, getattr(s, f.name)
            label = name.replace("_", " ")
            flag = flag_name("", name)
            if name == "bleeding":  # an on/off switch that remembers the strength
                changed, on = imgui.checkbox("colour bleeding", value > 0)
                imgui.set_item_tooltip("off: grey obscurance (bleeding 0)\nflag: --no-bleeding")
                if changed:
                    if value > 0:
                        self._bleeding_memory = value
                    changes[name] = self._bleeding_memory if on else 0.0
                imgui.begin_disabled(value <= 0)
                changed, v = self._knob("strength", name, value, meta)
                imgui.end_disabled()
            elif "choices" in meta:
                items = [m.name.lower() for m in meta["choices"]]
                changed, idx = imgui.combo(label, items.index(value.name.lower()), items)
                v = meta["choices"][items[idx].upper()]
            elif isinstance(value, bool):
                changed, v = imgui.checkbox(label, value)
            elif "vector" in meta and ("colou" in meta["help"] or "color" in name):
                flags = imgui.ColorEditFlags_.float.value
                changed, col = imgui.color_edit3(label, list(value), flags)
                v = tuple(float(x) for x in col)
            elif "vector" in meta:
                changed, vec = imgui.drag_float3(label, list(value), 0.01, -1.0, 1.0)
                v = tuple(float(x) for x in vec)
                changed = changed and float(np.linalg.norm(v)) > 1e-6
            elif isinstance(value, int):
                changed, v = imgui.input_int(label, value)
                v = max(0, v)
            elif "lo" in meta:
                changed, v = self._knob(label, name, value, meta)
            else:
                continue
            self._tooltip(meta, getattr(d, name), flag)
            if changed:
                changes[name] = v
        if changes:
            self.app.apply(s.replace(**changes))

    def _file(self) -> None:
        imgui = self.imgui
        imgui.separator_text("settings file")
        _, self.app.settings_path = imgui.input_text("##path", self.app.settings_path)
        imgui.set_item_tooltip("a TOML file: 'render --settings FILE' reads it")
        if imgui.button("save"):
            try:
                save_settings(self.app.settings, self.app.settings_path)
                self.app.note(f"saved {self.app.settings_path}")
            except ObscuranceError as exc:
                self.app.fail(str(exc))
        imgui.same_line()
        if imgui.button("load"):
            try:
                self.app.settings = load_settings(self.app.settings_path)
                self.app.note(f"loaded {self.app.settings_path}")
            except ObscuranceError as exc:
                self.app.fail(str(exc))
        imgui.same_line()
        if imgui.button("reset to defaults"):
            self.app.settings = SSOSettings()
            self.app.note("settings reset to defaults", 2.0)
        for name in PRESETS:  # named settings, as --preset NAME
            if name == "default":
                continue
            imgui.same_line()
            if imgui.button(f"preset {name}"):
                self.app.settings = SSOSettings.preset(name)
                self.app.note(f"settings of preset '{name}' (--preset {name})", 2.0)
            imgui.set_item_tooltip(f'flag: --preset {name}; TOML: preset = "{name}"')

    def _reference(self) -> None:
        imgui = self.imgui
        ref = self.app.reference
        imgui.separator_text("reference")
        imgui.text_wrapped(
            f"{ref.path.name}: {ref.size[0]}x{ref.size[1]}. Only valid for the "
            "camera and image size it was traced from: use the buttons below, "
            "and do not move the camera while comparing."
        )
        if ref.view is not None and imgui.button("use reference camera"):
            cam = ref.camera(self.app.scene)
            if cam is not None:
                self.app.cam = ViewCamera(cam)
        imgui.same_line()
        if imgui.button("match window size"):
            self.app.glfw.set_window_size(self.app.window, *ref.size)
        changed, g = imgui.slider_float(
            "error gain",
            self.app.error_gain,
            1.0,
            50.0,
            "%.1f",
            imgui.SliderFlags_.logarithmic.value,
        )
        imgui.set_item_tooltip("the error view saturates at |SSO - reference| = 1 / gain")
        if changed:
            self.app.error_gain = g
        if self.app.view_mode.needs_reference:
            imgui.text_wrapped(self.app.ref_stats)

    def overlay(self) -> None:
        imgui = self.imgui
        w, _ = self.app.glfw.get_window_size(self.app.window)
        imgui.set_next_window_pos((w - 8, 8), imgui.Cond_.always.value, (1.0, 0.0))
        imgui.set_next_window_bg_alpha(0.6)
        flags = (
            imgui.WindowFlags_.no_decoration.value
            | imgui.WindowFlags_.always_auto_resize.value
            | imgui.WindowFlags_.no_focus_on_appearing.value
            | imgui.WindowFlags_.no_nav.value
            | imgui.WindowFlags_.no_move.value
        )
        imgui.begin("##overlay", None, flags)
        wall = np.mean(self.app.wall_ms) if self.app.wall_ms else 0.0
        fps = 1000.0 / wall if wall > 0 else 0.0
        total = self.app.frame_ms[-1] if self.app.frame_ms else 0.0
        fw, fh = self.app.fb_size
        imgui.text(f"{fps:.1f} fps   SSO frame {total:.1f} ms")
        items = [f"{k:<9s}{v:6.1f} ms" for k, v in self.app.pass_ms.items()]
        for i in range(0, len(items), 2):
            imgui.text("   ".join(items[i : i + 2]))
        if self.app.frame_ms:
            imgui.plot_lines(
                "##ms",
                np.asarray(self.app.frame_ms, np.float32),
                0,
                "ms per frame",
                0.0,
                max(self.app.frame_ms) * 1.2,
                (260, 40),
            )
        imgui.text(f"{self.app.triangles:,} triangles   {fw}x{fh}")
        imgui.text_disabled(self.app.ctx.info["GL_RENDERER"][:40])
        if self.app.animation is not None and self.app.paused:
            imgui.text("animation paused (P)")
        if self.app.status and time.monotonic() < self.app.status_until:
            imgui.text_colored((0.6, 1.0, 0.6, 1.0), self.app.status)
        if self.app.error:
            imgui.push_text_wrap_pos(360)
            imgui.text_colored((1.0, 0.45, 0.4, 1.0), self.app.error)
            imgui.pop_text_wrap_pos()
            if imgui.small_button("dismiss"):
                self.app.error = ""
        imgui.end()
