"""The estimator registry (``passes.registry``): every estimator of a band is one entry, its own
files (pass, shader, twin, test, sharing a stem) and nothing else.

* every :class:`Estimator` member has an entry and every entry a member;
* an entry's pass lives in ``passes/STEM.py``, its shader is ``shaders/STEM.frag``, its twin is
  ``twins/STEM.py``'s function STEM, and a test compares the GPU with that twin;
* the peers' report (``benchmarks/peers.py``: docs/bench/peer_quality.json) has a row for it
  on each of its nine scenes;
* no module of the package names it outside its own files, the registry, and the settings
  that declare it (its :class:`Estimator` member, the knobs whose ``applies`` list it): the
  renderer draws a band through the registry, by no name.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from obscurances.passes import ESTIMATORS, estimator_entry
from obscurances.settings import Estimator

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "obscurances"
TESTS = ROOT / "tests"
REPORT = ROOT / "docs" / "bench" / "peer_quality.json"
SETTINGS_FILES = {PACKAGE / "settings" / n for n in ("fields.py", "bands.py", "options.py")}
# Older names that stay, each with its reason.
KNOWN = {("paper", PACKAGE / "settings" / "uniforms.py"): "BandConstants' default estimator"}


def test_every_estimator_has_one_entry():
    assert set(ESTIMATORS) == {m.name.lower() for m in Estimator}
    for m in Estimator:
        assert estimator_entry(m).estimator is m
        assert estimator_entry(m.name.lower()) is estimator_entry(m)


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_entry_is_its_own_files(name):
    e = ESTIMATORS[name]
    assert e.pass_class.__module__ == f"obscurances.passes.{e.stem}"
    assert (PACKAGE / "passes" / f"{e.stem}.py").is_file()
    assert e.shader == f"{e.stem}.frag"
    assert (PACKAGE / "shaders" / e.shader).is_file()
    assert e.twin.__name__ == e.stem and e.twin.__module__ == f"obscurances.twins.{e.stem}"
    assert callable(e.defines) and e.source and e.doc


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_entry_has_a_test_against_its_twin(name):
    """A test module calls the twin (``twins.STEM(``), naming the estimator, or is the stem's
    own ``test_STEM.py`` comparing through ``peer_checks.check_against_twin``."""
    e = ESTIMATORS[name]
    own = TESTS / f"test_{e.stem}.py"
    if own.is_file() and "check_against_twin(" in own.read_text(encoding="utf-8"):
        assert f'"{name}"' in own.read_text(encoding="utf-8")
        return
    callers = [
        p
        for p in TESTS.glob("test_*.py")
        if f"twins.{e.stem}(" in (text := p.read_text(encoding="utf-8")) and f'"{name}"' in text
    ]
    assert callers, f"no test compares estimator {name} with twins.{e.stem}"


def test_every_entry_has_a_row_in_the_peers_report():
    data = json.loads(REPORT.read_text(encoding="utf-8"))
    assert len(data["scenes"]) == 9
    for scene, rows in data["scenes"].items():
        ours = {r["estimator"] for r in rows["methods"] if r.get("estimator")}
        assert set(ESTIMATORS) <= ours, f"{scene}: no row for {sorted(set(ESTIMATORS) - ours)}"


def _package_sources():
    return [p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts]


@pytest.mark.parametrize("name", list(ESTIMATORS))
def test_no_module_outside_its_own_files_names_it(name):
    e = ESTIMATORS[name]
    own = {
        PACKAGE / "passes" / f"{e.stem}.py",
        PACKAGE / "twins" / f"{e.stem}.py",
        PACKAGE / "passes" / "registry.py",
        *SETTINGS_FILES,
    }
    member = re.compile(rf"\bEstimator\.{name.upper()}\b")
    cls = re.compile(rf"\b{e.pass_class.__name__}\b")
    shared_class = sum(x.pass_class is e.pass_class for x in ESTIMATORS.values()) > 1
    for path in _package_sources():
        if path in own or (name, path) in KNOWN:
            continue
        text = path.read_text(encoding="utf-8")
        assert not member.search(text), f"{path.relative_to(ROOT)} names Estimator.{name.upper()}"
        if path.name != "__init__.py" and not shared_class:  # a face may export a class
            assert not cls.search(text), f"{path.relative_to(ROOT)} names {e.pass_class.__name__}"


def test_the_renderer_chooses_no_estimator_by_name():
    text = (PACKAGE / "renderer.py").read_text(encoding="utf-8")
    assert not re.search(r"\bEstimator\.[A-Z]", text)
    for name in ESTIMATORS:
        assert f'"{name}"' not in text
