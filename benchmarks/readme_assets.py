"""Regenerate the README's images and its bench table (nothing in them is typed by hand).

    python benchmarks/readme_assets.py [--frames 30] [--models ../shared/models]

Writes docs/img/panel_default.png, docs/img/panel_sponza.png (when the shared models are there),
docs/img/filter_pair.png, docs/img/animation.gif,
docs/bench/*.json (the raw `obscurances bench --json` output) and rewrites the README between
the markers ``<!-- bench:start -->`` and ``<!-- bench:end -->``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from _provenance import shown_command
from PIL import Image

from obscurances import Camera, render_scene
from obscurances.cli.args import vec3
from obscurances.output import figure3

ROOT = Path(__file__).resolve().parents[1]
# An interior view down Crytek Sponza's atrium (the model is closed: auto-framing sees the roof).
SPONZA_CAMERA = ["--eye", "1150,180,-60", "--target", "-800,420,60", "--fov", "60"]


def _camera_from_flags(flags: list[str]) -> Camera:
    """The camera that ``flags`` (``--eye``, ``--target``, ``--fov``) give the command line."""
    vec = dict(zip(flags[::2], flags[1::2], strict=True))
    return Camera(vec3(vec["--eye"]), vec3(vec["--target"]), fov=float(vec["--fov"]))


def panel_image(scene: str, path: Path, camera: Camera | None = None, width: int = 1200) -> None:
    maps = render_scene(scene, size=(800, 600), camera=camera)
    img = Image.fromarray(figure3(maps))
    img = img.resize((width, round(img.height * width / img.width)), Image.Resampling.LANCZOS)
    path.parent.mkdir(parents=True, exist_ok=True)
    img.save(path, optimize=True)
    print(f"wrote {path.relative_to(ROOT)}")


def filter_pair(path: Path) -> None:
    """The combined obscurance of the default scene without and with the per-band filters."""
    from obscurances import SSOSettings
    from obscurances.output import factor8, panel

    off = SSOSettings()
    for b in ("low", "mid", "high"):
        off = off.replace_band(b, filter_radius=0)
    maps_off = render_scene("default", size=(800, 600), settings=off)
    maps_on = render_scene("default", size=(800, 600))
    img = panel(
        [
            ("filters off", factor8(maps_off.obscurance)),
            ("per-band filters (defaults)", factor8(maps_on.obscurance)),
        ],
        columns=2,
        max_width=1200,
    )
    Image.fromarray(img).save(path, optimize=True)
    print(f"wrote {path.relative_to(ROOT)}")


def animation_gif(path: Path) -> None:
    cmd = [
        "obscurances",
        "animate",
        "default",
        "--size",
        "320x240",
        "--frames",
        "60",
        "--fps",
        "20",
        "--temporal",
        "--out",
        str(path),
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    print(f"wrote {path.relative_to(ROOT)} ({' '.join(cmd)})")


def bench(scene: str, extra: list[str], frames: int) -> dict:
    cmd = [
        "obscurances",
        "bench",
        scene,
        "--size",
        "800x600",
        "--frames",
        str(frames),
        "--json",
        *extra,
    ]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    result = json.loads(out)
    result["command"] = shown_command(cmd)
    return result


def table(results: list[dict]) -> str:
    passes = [
        p
        for p in results[0]["pass_ms_median"]
        if max(r["pass_ms_median"].get(p, 0.0) for r in results) >= 0.5
    ]  # skip passes that are off
    head = "| scene | triangles | " + " | ".join(passes) + " | passes' sum | frame ms | fps |"
    rows = [head, "|" + "---|" * (len(passes) + 5)]
    for r in results:
        cells = [f"{r['pass_ms_median'][p]:.1f}" for p in passes]
        rows.append(
            f"| {r['scene']} | {r['triangles']:,} | "
            + " | ".join(cells)
            + f" | {r['pass_sum_ms_median']:.1f} | {r['frame_ms_median']:.1f} | {r['fps']:.1f} |"
        )
    renderer = sorted({r["gl_renderer"] for r in results})
    rows.append("")
    rows.append(
        f"Medians of {results[0]['frames']} frames at 800×600 in milliseconds, "
        f"on {', '.join(renderer)} ({results[0]['timing']}). Produced by "
        "`python benchmarks/readme_assets.py`; the commands and raw JSON are in "
        "`docs/bench/`."
    )
    return "\n".join(rows)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--models", type=Path, default=ROOT.parent / "shared" / "models")
    ap.add_argument("--no-images", action="store_true")
    args = ap.parse_args()

    sponza = args.models / "crytek-sponza" / "sponza.glb"
    if not args.no_images:
        panel_image("default", ROOT / "docs/img/panel_default.png")
        if sponza.exists():
            panel_image(
                str(sponza), ROOT / "docs/img/panel_sponza.png", _camera_from_flags(SPONZA_CAMERA)
            )
        filter_pair(ROOT / "docs/img/filter_pair.png")
        animation_gif(ROOT / "docs/img/animation.gif")

    results = [bench("default", [], args.frames)]
    if sponza.exists():
        results.append(bench(str(sponza), SPONZA_CAMERA, args.frames))
        results[-1]["scene"] = "crytek-sponza"
    for r in results:
        (ROOT / "docs/bench" / f"{r['scene']}_800x600.json").write_text(json.dumps(r, indent=2))

    readme = ROOT / "README.md"
    text = readme.read_text()
    start, end = "<!-- bench:start -->", "<!-- bench:end -->"
    i, j = text.index(start) + len(start), text.index(end)
    readme.write_text(text[:i] + "\n" + table(results) + "\n" + text[j:])
    print(f"updated {readme.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
