"""The ImGui panel of the settings (each drawn by the widget its declaration names,
:class:`~obscurances.settings.fields.SettingSpec`, so a new setting appears here by itself; each
band shows the knobs of the method drawing it) and the overlay of frame times and messages."""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from ..errors import ObscuranceError
from ..settings import BANDS, PRESETS, SSOSettings, flag_name
from ..settings.fields import LENGTH_SPAN, Kind, SettingSpec, Widget
from ..settings.options import band_method, knobs
from ..settings_io import load_settings, save_settings
from .controls import ViewCamera
from .modes import VIEW_MODES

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


def panel_rows(settings: SSOSettings, band: str | None = None) -> list[tuple[str, SettingSpec]]:
    """The rows a section of the panel draws, in order: ``(label, spec)`` for each setting of
    :func:`~obscurances.settings.options.knobs` (a band's knobs for the method drawing it, or
    the method and lighting settings in use); ``spec.widget`` says how the row is drawn."""
    return [(spec.name.replace("_", " "), spec) for spec in knobs(settings, band)]


def setting_flag(spec: SettingSpec, prefix: str) -> str:
    """The flag a tooltip names: the off flag of a switch that has one (``--no-low``)."""
    if spec.off_flag and spec.kind is Kind.SWITCH:
        return spec.off_flag.format(prefix=prefix)
    return flag_name(prefix, spec.name)


# A unit as a slider's suffix ("" for one that only repeats the knob's name).
_UNIT_SUFFIX = {"degrees": " deg", "pixels": " px"}


class Panel:
    """Draws the panel and the overlay of a :class:`~.app.Viewer` (``app``) each frame; a change
    goes back through ``app.apply`` (validated) or straight to the app's camera and state."""

    def __init__(self, app: Any, imgui: Any):
        self.app, self.imgui = app, imgui
        self._memory: dict[str, Any] = {}  # a strength's last value while switched off
        self._reach = 0.0  # the band being drawn's reach, where its length widget starts

    def _tooltip(self, spec: SettingSpec, default: Any, flag: str) -> None:
        lines = [spec.help]
        if spec.unit:
            lines.append(f"unit: {spec.unit}")
        if spec.range_text():
            lines.append(f"range: {spec.range_text()}")
        lines.append(f"default: {spec.value_text(default)}")
        if spec.applies_text():
            lines.append(f"read by: {spec.applies_text()}")
        lines.append(f"flag: {flag}")
        self.imgui.set_item_tooltip("\n".join(lines))

    def _slider(
        self, label: str, spec: SettingSpec, value: Any, lo: float, hi: float, log: bool
    ) -> tuple[bool, Any]:
        """A slider over [lo, hi] (logarithmic when ``log``), whole numbers for a count."""
        imgui = self.imgui
        lo_eff = lo
        if spec.lo_open:
            lo_eff = hi * 1e-3 if log else lo + hi * 1e-3
        flags = imgui.SliderFlags_.always_clamp.value
        if log:
            flags |= (
                imgui.SliderFlags_.logarithmic.value | imgui.SliderFlags_.no_round_to_format.value
            )
        unit = _UNIT_SUFFIX.get(spec.unit, "")
        if spec.kind is Kind.COUNT:
            return imgui.slider_int(label, int(value), int(lo_eff), int(hi), f"%d{unit}", flags)
        return imgui.slider_float(
            label, float(value), float(lo_eff), float(hi), f"%.4g{unit}", flags
        )

    def _widget(self, label: str, spec: SettingSpec, value: Any, key: str) -> tuple[bool, Any]:
        """One setting's widget, as its declaration names it; ``key`` keeps its memory."""
        imgui, w = self.imgui, spec.widget
        lo = spec.lo if spec.lo is not None else 0.0
        if w is Widget.CHECKBOX:
            return imgui.checkbox(label, value)
        if w in (Widget.SLIDER, Widget.LOG_SLIDER):
            return self._slider(label, spec, value, lo, spec.hi, w is Widget.LOG_SLIDER)
        if w is Widget.INPUT:
            changed, v = imgui.input_int(label, int(value))
            return changed, int(min(max(v, lo), (spec.hi or 2**31) - (1 if spec.hi_open else 0)))
        if w is Widget.COMBO:
            items = [m.name.lower() for m in spec.choices]
            changed, idx = imgui.combo(label, items.index(value.name.lower()), items)
            return changed, spec.choices[items[idx].upper()]
        if w is Widget.COLOUR:
            changed, col = imgui.color_edit3(label, list(value), imgui.ColorEditFlags_.float.value)
            return changed, tuple(float(x) for x in col)
        if w is Widget.DIRECTION:
            changed, vec = imgui.drag_float3(label, list(value), 0.01, -1.0, 1.0)
            v = tuple(float(x) for x in vec)
            return changed and float(np.linalg.norm(v)) > 1e-6, v
        if w is Widget.STRENGTH:  # a switch that remembers the strength, and the strength
            changed, on = imgui.checkbox(f"{label} on", value > 0)
            if value > 0:
                self._memory[key] = value
            v = (self._memory.get(key) or spec.default or 1.0) if on else 0.0
            imgui.begin_disabled(value <= 0)
            c2, strength = self._slider(label, spec, value, lo, spec.hi, False)
            imgui.end_disabled()
            return changed or c2, v if changed else strength
        return self._length(label, spec, value)

    def _length(self, label: str, spec: SettingSpec, value: Any) -> tuple[bool, Any]:
        """An optional length in world units: a switch, and a slider over LENGTH_SPAN scene
        diagonals (starting at the band's reach when switched on)."""
        diag = self.app.scene.diagonal
        changed, on = self.imgui.checkbox(f"set {label}", value is not None)
        if changed:
            return True, (self._reach if on else None)
        if value is None:
            return False, None
        lo, hi = LENGTH_SPAN[0] * diag, LENGTH_SPAN[1] * diag
        return self._slider(label, dataclasses.replace(spec, lo_open=False), value, lo, hi, True)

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
        method = band_method(self.app.settings, band).name.lower()
        imgui.set_next_item_open(band == "low", imgui.Cond_.first_use_ever.value)
        if not imgui.collapsing_header(f"{band}-frequency band ({method})###{band}"):
            return
        self._reach = b.reach(self.app.scene.diagonal)
        changes = self._rows(b, self.app.defaults.band(band), band)
        if changes:
            self.app.apply(self.app.settings.replace_band(band, **changes))
        imgui.text_disabled(f"reach {self._reach:.4g} world units")

    def _method(self) -> None:
        """The method and lighting settings in use, in declaration order."""
        imgui = self.imgui
        imgui.set_next_item_open(True, imgui.Cond_.first_use_ever.value)
        if not imgui.collapsing_header("method and lighting"):
            return
        changes = self._rows(self.app.settings, self.app.defaults, "")
        if changes:
            self.app.apply(self.app.settings.replace(**changes))

    def _rows(self, current: Any, defaults: Any, band: str) -> dict[str, Any]:
        """Draws the rows of :func:`panel_rows` for ``current`` (a band's settings or the
        whole); returns the changed values."""
        changes: dict[str, Any] = {}
        for label, spec in panel_rows(self.app.settings, band or None):
            value = getattr(current, spec.name)
            overridden = (
                bool(spec.overridden_by) and getattr(current, spec.overridden_by) is not None
            )
            self.imgui.begin_disabled(overridden)
            changed, v = self._widget(f"{label}##{band}", spec, value, f"{band}.{spec.name}")
            self.imgui.end_disabled()
            self._tooltip(spec, getattr(defaults, spec.name), setting_flag(spec, band))
            if changed:
                changes[spec.name] = v
        return changes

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
