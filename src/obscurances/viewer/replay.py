"""Scripted viewer runs (``view --replay FILE.json``): the file's events, and their playback."""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import ObscuranceError, SettingsError
from ..settings import BANDS, BandSettings, SSOSettings
from .modes import check_mode, view_mode

REPLAY_ACTIONS = (
    "drag",
    "mouse",
    "key",
    "scroll",
    "set",
    "view",
    "drop",
    "resize",
    "screenshot",
    "wait_for",
    "quit",
)


def load_replay(path: str | os.PathLike) -> dict[int, list[dict[str, Any]]]:
    """Read a replay file: a JSON list of events, each ``{"frame": N, ACTION: VALUE}``.

    Events of frame N (1 = the first frame) are applied in file order before that frame is drawn,
    except ``screenshot``, which writes the image of that frame. Actions:

    - ``"drag": {"button": "left"|"middle"|"right", "from": [x, y], "to": [x, y], "steps": 8,
      "mods": ["shift"]}`` - press, move and release (window pixels, y down), as the mouse would.
    - ``"mouse": {"button": ..., "action": "press"|"release"|"move", "pos": [x, y]}``.
    - ``"key": "F12"`` (a tap) or ``{"key": "W", "action": "press"|"release"|"tap"}`` (GLFW key
      names: A-Z, F1-F12, ESCAPE, ...).
    - ``"scroll": 2`` - wheel steps (positive zooms in).
    - ``"set": {"low.enabled": false, "high.samples": 32, "transfer": "linear"}`` - settings.
    - ``"view": "obscurance"`` - the view mode.
    - ``"drop": "model.obj"`` or a list of paths - as if dropped on the window.
    - ``"resize": [w, h]`` - the window size.
    - ``"screenshot": "file.png"`` - what the window shows at the end of this frame.
    - ``"wait_for": "file"`` or ``{"path": "file", "timeout": 30}`` - block until it exists.
    - ``"quit": true``.
    """
    p = Path(path)
    try:
        events = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ObscuranceError(f"replay file '{p}' does not exist", "check the path") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ObscuranceError(
            f"replay file '{p}' is not readable JSON ({exc})", "write it as a JSON list of events"
        ) from None
    if not isinstance(events, list):
        raise ObscuranceError(f"replay file '{p}' is not a JSON list", "write [{...}, ...]")
    out: dict[int, list[dict[str, Any]]] = {}
    for i, ev in enumerate(events):
        where = f"replay file '{p}': event {i}"
        if not isinstance(ev, dict):
            raise ObscuranceError(f"{where} is not an object", 'write {"frame": N, ACTION: VALUE}')
        frame = ev.get("frame")
        if not isinstance(frame, int) or isinstance(frame, bool) or frame < 1:
            raise ObscuranceError(f"{where} has no whole 'frame' >= 1", "give the frame number")
        actions = [k for k in ev if k != "frame"]
        if len(actions) != 1 or actions[0] not in REPLAY_ACTIONS:
            raise ObscuranceError(
                f"{where} must have exactly one action besides 'frame'",
                f"use one of {', '.join(REPLAY_ACTIONS)}",
            )
        out.setdefault(frame, []).append(
            {"action": actions[0], "value": ev[actions[0]], "where": where}
        )
    return out


def set_setting(settings: SSOSettings, key: str, value: Any) -> SSOSettings:
    """``settings`` with one dotted setting changed: ``low.samples``, ``transfer`` …"""
    band, _, name = key.rpartition(".")
    if band:
        if band not in BANDS or name not in {f.name for f in dataclasses.fields(BandSettings)}:
            raise SettingsError(f"unknown setting '{key}'", "use BAND.FIELD, e.g. low.samples")
        return settings.replace_band(band, **{name: value})
    if name not in {f.name for f in dataclasses.fields(SSOSettings)} or name in BANDS:
        raise SettingsError(f"unknown setting '{key}'", "use e.g. transfer or low.samples")
    return settings.replace(**{name: tuple(value) if isinstance(value, list) else value})


def short(exc: BaseException) -> str:
    """An exception's text on one line of at most 300 characters."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 300 else text[:297] + "..."


class Replay:
    """Plays the events of :func:`load_replay` into a running :class:`~.app.Viewer` through the
    same handlers the mouse and keyboard reach."""

    def __init__(self, events: dict[int, list[dict[str, Any]]], glfw: Any):
        self.events, self.glfw = events, glfw

    def apply(self, app: Any, frame: int) -> tuple[bool, list[str]]:
        """Apply frame ``frame``'s events; returns (quit, screenshot paths)."""
        shots: list[str] = []
        for ev in self.events.get(frame, []):
            action, value, where = ev["action"], ev["value"], ev["where"]
            try:
                if action == "quit":
                    return True, shots
                if action == "screenshot":
                    shots.append(str(value))
                else:  # one method per action of REPLAY_ACTIONS: _drag, _mouse, _key ...
                    getattr(self, f"_{action}")(app, value)
            except ObscuranceError as exc:
                raise ObscuranceError(f"{where} ({action}): {exc.problem}", exc.fix) from None
            except (KeyError, TypeError, ValueError, AttributeError) as exc:
                raise ObscuranceError(
                    f"{where} ({action}) is malformed ({short(exc)})",
                    "see obscurances.viewer.load_replay for the format",
                ) from None
        return False, shots

    def _drag(self, app: Any, spec: dict) -> None:
        button = self._button(spec.get("button", "left"))
        mods = self._mods(spec.get("mods", []))
        (x0, y0), (x1, y1) = spec["from"], spec["to"]
        steps = max(1, int(spec.get("steps", 8)))
        app.on_cursor(x0, y0)
        app.on_mouse(button, self.glfw.PRESS, mods)
        for i in range(1, steps + 1):
            t = i / steps
            app.on_cursor(x0 + (x1 - x0) * t, y0 + (y1 - y0) * t)
        app.on_mouse(button, self.glfw.RELEASE, mods)

    def _mouse(self, app: Any, spec: dict) -> None:
        x, y = spec["pos"]
        app.on_cursor(x, y)
        act = spec.get("action", "move")
        if act in ("press", "release"):
            glfw_act = self.glfw.PRESS if act == "press" else self.glfw.RELEASE
            app.on_mouse(
                self._button(spec.get("button", "left")), glfw_act, self._mods(spec.get("mods", []))
            )
        elif act != "move":
            raise ValueError(f"mouse action '{act}' is not press, release or move")

    def _key(self, app: Any, value: Any) -> None:
        spec = value if isinstance(value, dict) else {"key": value}
        key = getattr(self.glfw, f"KEY_{str(spec['key']).upper()}", None)
        if not isinstance(key, int):
            raise ValueError(f"unknown key '{spec['key']}'")
        act = spec.get("action", "tap")
        if act not in ("tap", "press", "release"):
            raise ValueError(f"key action '{act}' is not tap, press or release")
        if act in ("tap", "press"):
            app.on_key(key, self.glfw.PRESS, 0)
        if act in ("tap", "release"):
            app.on_key(key, self.glfw.RELEASE, 0)

    def _scroll(self, app: Any, value: Any) -> None:
        app.on_scroll(float(value))

    def _set(self, app: Any, value: Any) -> None:
        s = app.settings
        for k, v in dict(value).items():
            s = set_setting(s, k, v)
        app.settings = s.validate()

    def _view(self, app: Any, value: Any) -> None:
        app.view_mode = check_mode(view_mode(str(value)), app.reference is not None)

    def _drop(self, app: Any, value: Any) -> None:
        app.pending_drops.extend([value] if isinstance(value, str) else list(value))

    def _resize(self, app: Any, value: Any) -> None:
        w, h = (int(x) for x in value)
        self.glfw.set_window_size(app.window, w, h)

    def _wait_for(self, app: Any, value: Any) -> None:
        spec = value if isinstance(value, dict) else {"path": value}
        path, timeout = Path(spec["path"]), float(spec.get("timeout", 60.0))
        end = time.monotonic() + timeout
        while not path.exists():
            if time.monotonic() > end:
                raise ObscuranceError(
                    f"'{path}' did not appear within {timeout:g} s",
                    "check the script that should create it",
                )
            self.glfw.poll_events()
            time.sleep(0.02)

    def _button(self, name: str) -> int:
        return {
            "left": self.glfw.MOUSE_BUTTON_LEFT,
            "middle": self.glfw.MOUSE_BUTTON_MIDDLE,
            "right": self.glfw.MOUSE_BUTTON_RIGHT,
        }[name]

    def _mods(self, names: Sequence[str]) -> int:
        table = {
            "shift": self.glfw.MOD_SHIFT,
            "control": self.glfw.MOD_CONTROL,
            "alt": self.glfw.MOD_ALT,
        }
        mods = 0
        for n in names:
            mods |= table[n]
        return mods
