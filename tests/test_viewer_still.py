"""The viewer does not redraw a still view (issue 21): the frames a real window (Xvfb) renders,
counted, and what it shows on a frame it did not render compared with an offscreen render.

A frame is drawn from the renderer, the scene and its generation, the camera's matrices, the
settings and the size (``Viewer._still_key``); when none of them changed since the last drawn
frame, the maps are the same and the window shows them again. With temporal accumulation a still
view goes on drawing until its history holds ``temporal_frames`` frames. Tolerance of the window
against the offscreen render: that of tests/test_viewer.py (its module docstring).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from obscurances.camera import Camera
from obscurances.loaders import load_scene
from obscurances.output import images
from obscurances.settings import SSOSettings

from .test_viewer import H, W, _env, assert_matches, camera_of, display, offscreen, png

__all__ = ["display"]  # the Xvfb fixture, shared with tests/test_viewer.py

SCRIPT = """
import json, sys
from obscurances.camera import Camera
from obscurances.loaders import load_scene
from obscurances.renderer import Renderer
from obscurances.settings import SSOSettings
from obscurances.viewer import Viewer, load_replay

drawn = []
render = Renderer.render
def counted(self, *args, **kwargs):
    drawn.append(v._frame_no)
    return render(self, *args, **kwargs)
Renderer.render = counted
settings = SSOSettings(**json.loads(sys.argv[1]))
v = Viewer(load_scene('cornell'), Camera((2.5, 2.0, 6.0), (0.0, 0.8, 0.0), fov=50.0), settings,
           size=({W}, {H}), frames=int(sys.argv[2]), screenshot='last.png', hide_ui=True,
           replay=load_replay('replay.json'))
try:
    v.run()
finally:
    v.close()
print('drawn:', json.dumps(drawn))
"""


def run_viewer(display, tmp_path: Path, settings: dict, frames: int, events: list[dict]):
    (tmp_path / "replay.json").write_text(json.dumps(events))
    script = SCRIPT.replace("{W}", str(W)).replace("{H}", str(H))
    proc = subprocess.run(
        [sys.executable, "-c", script, json.dumps(settings), str(frames)],
        cwd=tmp_path,
        env=_env(display),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    line = next(x for x in proc.stdout.splitlines() if x.startswith("drawn: "))
    return json.loads(line[len("drawn: ") :]), proc.stdout


def test_a_still_view_is_drawn_once_and_any_change_redraws(display, tmp_path, renderer):
    """Frames 1 (the first), 3 (a setting), 5 (the camera: a scroll) and 7 (the size) are
    drawn; the others show the last drawn frame, and the window's last image, from a frame not
    drawn, is the offscreen render at the final camera and settings."""
    events = [
        {"frame": 3, "set": {"bleeding": 0.6}},
        {"frame": 5, "scroll": 1},
        {"frame": 7, "resize": [W - 16, H - 12]},
        {"frame": 8, "resize": [W, H]},
    ]
    drawn, stdout = run_viewer(display, tmp_path, {"temporal": False}, 10, events)
    assert drawn == [1, 3, 5, 7, 8]
    cam = camera_of(stdout)
    camera = Camera(tuple(cam["eye"]), tuple(cam["target"]), tuple(cam["up"]), fov=cam["fov"])
    expected = offscreen(
        renderer, load_scene("cornell"), camera, settings=SSOSettings(bleeding=0.6)
    )
    assert_matches("viewer_still_last", png(tmp_path / "last.png"), images(expected)["final"])


def test_a_still_view_accumulates_its_history_then_stops(display, tmp_path):
    """With temporal accumulation and temporal_frames = 3, a still view draws frames 1 to 3
    (the history's length reaches 3), then no more; a setting changed at frame 6 starts a new
    history, drawn for three frames again."""
    settings = {"temporal": True, "temporal_frames": 3}
    events = [{"frame": 6, "set": {"bleeding": 0.6}}]
    drawn, _ = run_viewer(display, tmp_path, settings, 10, events)
    assert drawn == [1, 2, 3, 6, 7, 8]
