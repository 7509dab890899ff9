"""A missing optional dependency is one line naming the extra to install, exit 2, nothing written.

Each case runs the real command in a subprocess with one module made unimportable
(``sys.modules[name] = None``, what Python does for a package that is not installed), as a user
with only the core install (or a partial extra) would meet it.
"""

from __future__ import annotations

import subprocess
import sys

import pytest

from obscurances import render_scene
from obscurances.errors import ObscuranceError
from obscurances.extras import require
from obscurances.output import write_outputs

_RUN = (
    "import sys\n"
    "for name in sys.argv[1].split(','):\n"
    "    sys.modules[name] = None\n"
    "from obscurances.cli.main import main\n"
    "sys.exit(main(sys.argv[2:]))\n"
)


@pytest.fixture(scope="module")
def frame_npz(tmp_path_factory, _renderer):
    out = tmp_path_factory.mktemp("frame")
    write_outputs(render_scene("wall", size=(32, 24), renderer=_renderer), out)
    return out / "maps.npz"


CASES = [
    ("skimage", "reference", ["compare", "{npz}", "{npz}"]),
    ("matplotlib", "reference", ["compare", "{npz}", "{npz}", "--out", "{out}"]),
    ("embreex", "reference", ["reference", "wall", "--size", "32x24", "--spp", "1",
                              "--out", "{out}"]),
    ("glfw", "viewer", ["view", "wall", "--frames", "1"]),
    ("imgui_bundle", "viewer", ["view", "wall", "--frames", "1"]),
    ("imageio", "video", ["animate", "wall", "--size", "32x24", "--frames", "2",
                          "--out", "{out}.mp4"]),
]  # fmt: skip


@pytest.mark.parametrize(("blocked", "extra", "argv"), CASES, ids=[c[0] for c in CASES])
def test_missing_module_names_the_extra(blocked, extra, argv, frame_npz, tmp_path):
    out = tmp_path / "out"
    args = [a.format(npz=frame_npz, out=out) for a in argv]
    r = subprocess.run(
        [sys.executable, "-c", _RUN, blocked, *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert r.returncode == 2, r.stderr[-2000:]
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert f"pip install 'obscurances[{extra}]'" in lines[0]
    assert "Traceback" not in r.stderr
    assert not out.exists() and not out.with_suffix(".mp4").exists()


def test_require_names_the_package_and_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "skimage", None)
    monkeypatch.setitem(sys.modules, "skimage.metrics", None)  # imported by an earlier test
    with pytest.raises(ObscuranceError) as info:
        require("skimage.metrics", "reference", "SSIM")
    assert str(info.value) == (
        "SSIM needs scikit-image, which is not installed; "
        "install the 'reference' extra: pip install 'obscurances[reference]'"
    )
    assert require("numpy", "core", "x").__name__ == "numpy"
