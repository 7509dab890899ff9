"""The viewer under issue 23's bad inputs, with a real window under Xvfb (the viewer tests'
fixture; tests/test_reliability.py holds the cases that need no window)."""

from __future__ import annotations

from .test_viewer import (
    SIZE,
    display,  # noqa: F401  (the viewer tests' Xvfb fixture)
    replay,
    view,
)


def test_a_scripted_view_whose_frame_failed_exits_2_without_a_screenshot(display, tmp_path):  # noqa: F811
    """view --frames N --screenshot: a frame that failed (here a dropped model that cannot be
    loaded) ends the run with exit 2 and no screenshot (issue 23: the size error of 20000x20000
    printed, then a black screenshot and exit 0)."""
    events = [{"frame": 1, "drop": str(tmp_path / "missing.obj")}]
    shot = tmp_path / "s.png"
    proc = view(
        display, tmp_path, "default", "--size", SIZE, "--frames", "3", "--hide-ui",
        "--replay", replay(tmp_path, events), "--screenshot", str(shot), check=False,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "missing.obj" in proc.stderr.strip().splitlines()[-1]
    assert not shot.exists()
