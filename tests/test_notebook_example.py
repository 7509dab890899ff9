"""examples/notebook.ipynb executed headless (nbclient, a real IPython kernel, no display):
any error in a cell fails, and the cells that display something display it — the panel and the
map as PNG, the viewers as widgets, the comparison as its figure."""

from __future__ import annotations

from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "notebook.ipynb"
# The model it loads when the shared models are beside the repository (else a built-in scene).
MODEL = EXAMPLE.parents[2] / "shared" / "models" / "cornell-box" / "CornellBox-Original.obj"


def _outputs(cell) -> dict[str, object]:
    found: dict[str, object] = {}
    for out in cell.get("outputs", []):
        found.update(out.get("data", {}))
        if out.get("output_type") == "stream":
            found["text"] = str(found.get("text", "")) + out["text"]
    return found


def test_the_example_notebook_runs_headless(monkeypatch):
    nbformat = pytest.importorskip("nbformat", reason="pip install 'obscurances[notebook]'")
    nbclient = pytest.importorskip("nbclient", reason="pip install 'obscurances[notebook]'")
    pytest.importorskip("ipykernel", reason="pip install 'obscurances[notebook]'")
    pytest.importorskip("anywidget", reason="pip install 'obscurances[notebook]'")
    pytest.importorskip("embreex", reason="the reference part needs the 'reference' extra")
    monkeypatch.delenv("DISPLAY", raising=False)  # the kernel inherits no display
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    nb = nbformat.read(EXAMPLE, as_version=4)
    before = sorted(EXAMPLE.parent.iterdir())
    client = nbclient.NotebookClient(
        nb,
        timeout=300,
        kernel_name="python3",
        resources={"metadata": {"path": str(EXAMPLE.parent)}},  # as a user opens it
    )
    client.execute()  # raises CellExecutionError on the first cell that fails
    assert sorted(EXAMPLE.parent.iterdir()) == before, "the example wrote files"

    code = [c for c in nb.cells if c.cell_type == "code"]
    outputs = [_outputs(c) for c in code]
    sources = [c.source for c in code]

    def cell(text: str) -> dict:
        return outputs[next(i for i, s in enumerate(sources) if text in s)]

    assert "image/png" in cell("maps  # the paper's")
    assert "image/png" in cell('maps.show("mid")')
    for viewer in ("viewer = Viewer(", "checked = Viewer("):
        assert "application/vnd.jupyter.widget-view+json" in cell(viewer)
    changed = cell('viewer.set("mid.dmax", 0.2)')
    assert "image/png" in changed and "mid reach 0.2 x diagonal" in changed["text"]
    compared = cell("comparison = compare(")
    assert "image/png" in compared and "MAE" in compared["text"]
    loaded = "CornellBox-Original" if MODEL.exists() else "cornell"
    assert cell("maps  # the paper's")["text"].startswith(loaded)
