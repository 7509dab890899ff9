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

from PIL import Image
from toolkit import BENCH, CAMERAS, MODELS, ROOT, md_table, shown_command, write_json, write_section

from obscurances import Camera, render_scene
from obscurances.maps import factor8, figure3, panel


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
    cmd = "obscurances animate default --size 320x240 --frames 60 --fps 20 --temporal".split()
    cmd += ["--out", str(path)]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    print(f"wrote {path.relative_to(ROOT)} ({' '.join(cmd)})")


def bench(scene: str, extra: list[str], frames: int) -> dict:
    cmd = ["obscurances", "bench", scene, "--size", "800x600", "--frames", str(frames), "--json"]
    cmd += extra
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    result = json.loads(out)
    result["command"] = shown_command(cmd)
    return result


def table(results: list[dict]) -> list[str]:
    """The README's bench table: per scene its passes (those that ran), their sum, the frame."""
    passes = [
        p
        for p in results[0]["pass_ms_median"]
        if max(r["pass_ms_median"].get(p, 0.0) for r in results) >= 0.5
    ]  # skip passes that are off
    rows = [
        [r["scene"], f"{r['triangles']:,}", *(f"{r['pass_ms_median'][p]:.1f}" for p in passes)]
        + [f"{r[k]:.1f}" for k in ("pass_sum_ms_median", "frame_ms_median", "fps")]
        for r in results
    ]
    renderer = sorted({r["gl_renderer"] for r in results})
    return [
        *md_table(["scene", "triangles", *passes, "passes' sum", "frame ms", "fps"], rows),
        "",
        f"Medians of {results[0]['frames']} frames at 800×600 in milliseconds, "
        f"on {', '.join(renderer)} ({results[0]['timing']}). Produced by "
        "`python benchmarks/readme_assets.py`; the commands and raw JSON are in "
        "`docs/bench/`.",
    ]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=30)
    ap.add_argument("--models", type=Path, default=MODELS)
    ap.add_argument("--no-images", action="store_true")
    args = ap.parse_args()

    sponza = args.models / "crytek-sponza" / "sponza.glb"
    if not args.no_images:
        panel_image("default", ROOT / "docs/img/panel_default.png")
        if sponza.exists():
            camera = CAMERAS["sponza"].camera()
            panel_image(str(sponza), ROOT / "docs/img/panel_sponza.png", camera)
        filter_pair(ROOT / "docs/img/filter_pair.png")
        animation_gif(ROOT / "docs/img/animation.gif")

    results = [bench("default", [], args.frames)]
    if sponza.exists():
        results.append(bench(str(sponza), CAMERAS["sponza"].flags(), args.frames))
        results[-1]["scene"] = "crytek-sponza"
    for r in results:
        write_json(BENCH / f"{r['scene']}_800x600.json", r, indent=2)
    write_section(ROOT / "README.md", "bench", table(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
