"""benchmarks/toolkit.py, the report machinery the benchmark scripts share: sections between
markers leave the rest of a document as it was, the JSON writer agrees with
:func:`obscurances.compare.to_json`, the camera table's flags give the command line's camera,
the report's equal-time rule reads an analytic cost line, and the interleaved timing gives every
configuration its own passes on a real renderer."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import toolkit
from quality_record import at_cost

from obscurances import Camera, SSOSettings
from obscurances.builtin import make
from obscurances.compare import to_json

DOC = "# Title\n\nkept before\n\n<!-- x:begin -->\nold\n<!-- x:end -->\nkept after\n\n## Next\n"


def test_write_section_replaces_only_its_own_lines(tmp_path):
    doc = tmp_path / "doc.md"
    doc.write_text(DOC)
    toolkit.write_section(doc, "x", ["new", "lines"])  # the older ":begin" spelling, kept
    assert doc.read_text() == DOC.replace("old", "new\nlines")
    toolkit.write_section(doc, "y", "placed", before="## Next")
    text = doc.read_text()
    assert text.index("<!-- y:start -->\nplaced\n<!-- y:end -->") < text.index("## Next")
    assert toolkit.read_section(doc, "y") == "<!-- y:start -->\nplaced\n<!-- y:end -->"
    toolkit.write_section(doc, "y", "again")
    assert doc.read_text().count("y:start") == 1 and "placed" not in doc.read_text()
    assert toolkit.read_section(doc, "absent") is None


def test_md_table_header_as_one_string_and_alignment():
    lines = toolkit.md_table("scene | ms", [["wall", 1.5], ["city", 12]])
    assert lines == ["| scene | ms |", "| --- | ---: |", "| wall | 1.5 |", "| city | 12 |"]
    assert toolkit.md_table(["a", "b"], [], "ll")[1] == "| --- | --- |"


def test_write_json_agrees_with_compare_to_json(tmp_path):
    record = {
        "psnr": float("inf"),
        "low": -float("inf"),
        "nan": float("nan"),
        "mae": np.float32(0.125),
        "n": np.int64(3),
        "pair": (1, 2.5),
    }
    path = toolkit.write_json(tmp_path / "sub" / "r.json", record, indent=2)
    assert path.read_text() == to_json(record) + "\n"
    assert toolkit.plain({"a": np.arange(3) / 2}) == {"a": [0.0, 0.5, 1.0]}
    assert path.read_text().endswith("}\n") and not (tmp_path / "sub" / "r.json.tmp").exists()
    compact = toolkit.write_json(tmp_path / "c.json", {"x": 0.123456789}, indent=None, digits=3)
    assert compact.read_text() == '{"x":0.123}\n'


def test_camera_table_flags_give_the_command_lines_camera():
    from obscurances.cli.args import vec3

    view = toolkit.CAMERAS["sponza"]
    flags = dict(zip(view.flags()[::2], view.flags()[1::2], strict=True))
    assert flags == {"--eye": "1150,180,-60", "--target": "-800,420,60", "--fov": "60"}
    parsed = Camera(vec3(flags["--eye"]), vec3(flags["--target"]), fov=float(flags["--fov"]))
    assert view.camera() == parsed


def test_at_cost_reads_a_linear_cost_where_it_meets_the_target():
    # cost = 2 + 3 x, MAE = 1 / x: the target 11 is met at x = 3, between the runs at 2 and 4.
    curve = [(x, {"ms": 2.0 + 3.0 * x, "mae": 1.0 / x}) for x in (1.0, 2.0, 4.0)]
    eq = at_cost(curve, lambda r: r["ms"], 11.0, lambda r: {"mae": r["mae"]})
    assert eq["x"] == pytest.approx(3.0) and not eq["beyond"]
    assert eq["fit"] == pytest.approx([2.0, 3.0])
    assert eq["interp"]["mae"] == pytest.approx(0.375)  # halfway between 1/2 and 1/4
    assert eq["budget"] == pytest.approx({"mae": 0.375, "multiplier": 3.0})
    # Where more samples raise the error, the budget is the best run within the time.
    rising = [(x, {"ms": 2.0 + 3.0 * x, "mae": x / 10}) for x in (1.0, 2.0, 4.0)]
    eq = at_cost(rising, lambda r: r["ms"], 11.0, lambda r: {"mae": r["mae"]})
    assert eq["budget"] == pytest.approx({"mae": 0.1, "multiplier": 1.0})
    # Beyond the largest run: read there, and said so.
    eq = at_cost(curve, lambda r: r["ms"], 100.0, lambda r: {"mae": r["mae"]})
    assert eq["beyond"] and eq["x_used"] == 4.0 and eq["interp"]["mae"] == pytest.approx(0.25)


def test_interleaved_times_each_configuration_with_its_own_passes(renderer):
    renderer.set_scene(make("plane"))
    camera = Camera((0, 2, 3), (0, 0, 0))
    filtered = SSOSettings().replace_band("low", filter_radius=2).validate()
    unfiltered = SSOSettings().replace_band("low", filter_radius=0).validate()
    groups = {"low_ms": ("low", "low_filter")}
    timed = toolkit.interleaved(renderer, camera, [filtered, unfiltered], (64, 48), 2, 3, groups)
    assert [len(t["frame_ms_all"]) for t in timed] == [6, 6]
    assert "low_filter" in timed[0]["pass_ms"] and "low_filter" not in timed[1]["pass_ms"]
    for t in timed:
        assert t["frame_ms_min"] == min(t["frame_ms_all"]) <= t["frame_ms"]
        assert 0 < t["low_ms_min"] <= t["low_ms"] <= t["frame_ms"]
    frames = toolkit.interleaved_frames(
        renderer, camera, {"a": filtered, "b": unfiltered}, (64, 48), 2
    )
    assert set(frames) == {"a", "b"} and all(ms > 0 for ms in frames.values())
