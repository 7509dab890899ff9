"""The package's layers, read from the source with ``ast`` (docs/architecture.md).

* Every import follows the layer table of docs/architecture.md (parsed here, so the document is
  the rule): a module imports its own layer and the layers its row names, never another, at
  module level or inside a function; every module of ``src/obscurances`` and ``benchmarks/`` is
  in some row.
* No import loop among the modules of ``src/obscurances`` or the scripts of ``benchmarks/``:
  every import counts, at module level or inside a function (a lazy import that climbs back up
  is still a loop a reader has to follow).
* argparse belongs to the shell: no module outside ``obscurances.cli`` imports it, and nothing
  but the entry scripts (``__main__``) imports ``obscurances.cli``.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
BENCHMARKS = ROOT / "benchmarks"
ARCHITECTURE = ROOT / "docs" / "architecture.md"

# Known loops and shell imports in files their owners are changing now; each entry says who
# removes it. Delete an entry when it is gone (the tests say so).
KNOWN_LOOPS: dict[frozenset[str], str] = {}
KNOWN_ARGPARSE = {}


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path, name: str, modules: set[str] = frozenset()) -> set[str]:
    """Every module ``path`` (module ``name``) imports, relative imports resolved. ``from P
    import m`` counts as importing the submodule P.m where ``modules`` has it, else P."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            for alias in node.names:
                sub = f"{module}.{alias.name}"
                found.add(sub if sub in modules else module)
    return found


def _graph(root: Path, files: list[Path]) -> dict[str, set[str]]:
    names = {_module_name(p, root): p for p in files}
    known = set(names)
    return {
        n: {m for m in _imports(p, n, known) if m in names and m != n} for n, p in names.items()
    }


def _loops(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[frozenset[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(frozenset(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _package_files() -> list[Path]:
    return sorted((SRC / "obscurances").rglob("*.py"))


def test_the_loop_finder_finds_a_loop():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _loops(graph) == [frozenset({"a", "b", "c"})]
    assert _loops({"a": {"b"}, "b": set()}) == []


def test_relative_imports_resolve(tmp_path):
    pkg = tmp_path / "p" / "sub"
    pkg.mkdir(parents=True)
    (pkg / "m.py").write_text("from .. import x\nfrom ..y import z\nfrom . import w\n")
    found = _imports(pkg / "m.py", "p.sub.m", {"p.x", "p.sub.w"})
    assert found == {"p.x", "p.y", "p.sub.w"}


def test_no_import_loop_in_the_package():
    loops = _loops(_graph(SRC, _package_files()))
    assert not loops, "import loops in src/: " + "; ".join(" <-> ".join(sorted(c)) for c in loops)


def test_no_import_loop_in_the_benchmarks():
    loops = _loops(_graph(BENCHMARKS, sorted(BENCHMARKS.glob("*.py"))))
    unknown = [c for c in loops if c not in KNOWN_LOOPS]
    assert not unknown, "import loops in benchmarks/: " + "; ".join(
        " <-> ".join(sorted(c)) for c in unknown
    )


def test_argparse_and_the_cli_stay_in_the_shell():
    wrong = []
    for path in _package_files():
        name = _module_name(path, SRC)
        if name == "obscurances.cli" or name.startswith("obscurances.cli."):
            continue
        imported = _imports(path, name)
        if "argparse" in imported and name not in KNOWN_ARGPARSE:
            wrong.append(f"{name} imports argparse")
        entry = name.endswith("__main__")
        if not entry and any(
            m == "obscurances.cli" or m.startswith("obscurances.cli.") for m in imported
        ):
            wrong.append(f"{name} imports obscurances.cli")
    assert not wrong, "; ".join(wrong) + " (only obscurances.cli may: docs/architecture.md)"


# ----------------------------------------------------------------------------------------------
# The layer table
# ----------------------------------------------------------------------------------------------
def _layer_table(text: str) -> tuple[dict[str, str], dict[str, set[str]]]:
    """docs/architecture.md's "Layers" table: path -> layer (``viewer/`` a package,
    ``api.py`` a module, ``benchmarks/`` the scripts) and layer -> the layers it may import."""
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    paths: dict[str, str] = {}
    allowed: dict[str, set[str]] = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 3 or cells[0] in ("layer", "") or set(cells[0]) <= set("-: "):
            continue
        layer = cells[0]
        allowed[layer] = {w for w in re.split(r"[,\s]+", cells[2]) if w}
        for path in re.findall(r"`([^`]+)`", cells[1]):
            assert path not in paths, f"{path} is in two rows of the layer table"
            paths[path] = layer
    for layer, names in allowed.items():
        allowed[layer] = names & set(allowed)  # "(nothing above)" names no layer
    return paths, allowed


def _path_of(module: str) -> list[str]:
    """The table paths that may hold ``module``, most specific first: ``obscurances.viewer.modes``
    -> ``viewer/modes.py``, ``viewer/``; ``obscurances`` -> ``__init__.py``; a benchmark script
    (no ``obscurances.`` prefix) -> ``benchmarks/``."""
    if module == "obscurances":
        return ["__init__.py"]
    if not module.startswith("obscurances."):
        return ["benchmarks/"]
    parts = module.split(".")[1:]
    out = ["/".join(parts) + ".py", "/".join(parts) + "/"]
    out += ["/".join(parts[:i]) + "/" for i in range(len(parts) - 1, 0, -1)]
    return out


def _layer_of(module: str, paths: dict[str, str]) -> str | None:
    return next((paths[p] for p in _path_of(module) if p in paths), None)


def _edge_error(source: str, target: str, paths, allowed) -> str | None:
    """Why ``source`` may not import ``target`` under the table (None when it may)."""
    a, b = _layer_of(source, paths), _layer_of(target, paths)
    if a is None or b is None:
        return None  # reported by the test that every module is in a row
    if a == b or b in allowed[a]:
        return None
    return f"{source} ({a}) imports {target} ({b}), a layer {a} may not import"


@functools.cache
def _edges() -> list[tuple[str, str]]:
    """Every import edge between modules of the package and of the benchmarks."""
    package = _graph(SRC, _package_files())
    names = set(package)
    edges = [(n, m) for n, targets in package.items() for m in targets]
    for path in sorted(BENCHMARKS.glob("*.py")):
        found = _imports(path, path.stem, names)
        edges += [(path.stem, m) for m in found if m.split(".")[0] == "obscurances"]
    return edges


TABLE = _layer_table(ARCHITECTURE.read_text(encoding="utf-8"))


def test_every_module_is_in_a_layer():
    paths, _ = TABLE
    names = [_module_name(p, SRC) for p in _package_files()]
    missing = [n for n in names if _layer_of(n, paths) is None]
    assert not missing, (
        f"modules in no row of docs/architecture.md's layer table: {', '.join(missing)}"
    )
    stale = [
        p
        for p in paths
        if p != "benchmarks/" and not (SRC / "obscurances" / p.rstrip("/")).exists()
    ]
    assert not stale, f"the layer table names what is not there: {', '.join(stale)}"


def test_imports_go_down_the_layers():
    wrong = sorted({e for s, t in _edges() if (e := _edge_error(s, t, *TABLE))})
    assert not wrong, "imports against docs/architecture.md's layers:\n" + "\n".join(wrong)


# The violations issue 19 found, each as the import edge that would bring it back.
VIOLATIONS = [
    ("obscurances.viewer.modes", "obscurances.output"),  # one colour, from maps.py now
    ("quality_temporal", "obscurances.cli"),  # build_parser, to build an animation
    ("quality_temporal", "obscurances.cli.animate"),  # animation_from_args
    ("readme_assets", "obscurances.cli.args"),  # vec3
    ("obscurances.twins.gbuffer", "obscurances.tracers"),  # the texture sampler
    ("obscurances.output", "obscurances.renderer"),  # Maps (writing a PNG imported moderngl)
    ("obscurances.exr", "obscurances.renderer"),
    ("obscurances.trace", "obscurances.renderer"),
    ("obscurances.bounce", "obscurances.renderer"),
    ("obscurances.passes.gbuffer", "obscurances.twins"),  # the G-buffer's codecs
    ("obscurances.tracers", "obscurances.twins"),
]


@pytest.mark.parametrize(("source", "target"), VIOLATIONS, ids=[f"{s}->{t}" for s, t in VIOLATIONS])
def test_each_known_violation_fails_when_reintroduced(source, target):
    assert _edge_error(source, target, *TABLE), f"{source} -> {target} passes the layer test"
    assert (source, target) not in _edges(), f"{source} -> {target} is back"


def test_imports_inside_functions_count(tmp_path):
    (tmp_path / "m.py").write_text("def f():\n    from obscurances.cli import main\n")
    found = _imports(tmp_path / "m.py", "m")
    assert _edge_error("m", next(iter(found)), *TABLE)


def test_the_table_parser():
    text = (
        "## Layers\n\n| layer | modules | may import | what |\n|---|---|---|---|\n"
        "| top | `a/`, `a/b.py` | low | x |\n| low | `c.py` | (nothing above) | y |\n\n## Next\n"
    )
    paths, allowed = _layer_table(text)
    assert paths == {"a/": "top", "a/b.py": "top", "c.py": "low"}
    assert allowed == {"top": {"low"}, "low": set()}
    assert _path_of("obscurances.a.b") == ["a/b.py", "a/b/", "a/"]
    assert _edge_error("obscurances.c", "obscurances.a.b", paths, allowed)
    assert _edge_error("obscurances.a.b", "obscurances.c", paths, allowed) is None


# ----------------------------------------------------------------------------------------------
# Package faces
# ----------------------------------------------------------------------------------------------
def _packages() -> list[Path]:
    return sorted(p.parent for p in (SRC / "obscurances").rglob("__init__.py"))


def _face_problems(init: Path) -> list[str]:
    """What is wrong with a package's ``__init__``: no docstring, a submodule the docstring does
    not name, no ``__all__``, a private name in it or imported into the face, a listed name the
    face does not bind."""
    tree = ast.parse(init.read_text(encoding="utf-8"))
    where = init.relative_to(SRC).parent.as_posix().replace("/", ".")
    doc = ast.get_docstring(tree) or ""
    problems = [] if doc else [f"{where}: no docstring"]
    subs = sorted(
        p.stem if p.suffix else p.name
        for p in init.parent.iterdir()
        if (p.suffix == ".py" and not p.stem.startswith("_"))
        or (p.is_dir() and (p / "__init__.py").exists())
    )
    if init.parent == SRC / "obscurances":
        subs = []  # the package's own face introduces it; docs/architecture.md maps it
    problems += [
        f"{where}: the docstring does not name its module {s}"
        for s in subs
        if not re.search(rf"(?<![\w]){re.escape(s)}(?![\w])", doc)
    ]
    bound: set[str] = set()
    listed: list[str] | None = None
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            listed = list(ast.literal_eval(node.value))
        elif isinstance(node, ast.ImportFrom):
            for alias in node.names:
                name = alias.asname or alias.name
                bound.add(name)
                if name.startswith("_") and not alias.name.startswith("__"):
                    problems.append(f"{where}: imports the private name {name}")
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
            bound.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            bound.update(t.id for t in targets if isinstance(t, ast.Name))
        elif isinstance(node, ast.If):  # TYPE_CHECKING imports of lazily loaded names
            for sub in ast.walk(node):
                if isinstance(sub, ast.ImportFrom):
                    bound.update(a.asname or a.name for a in sub.names)
    if listed is None:
        return [*problems, f"{where}: no __all__"]
    problems += [f"{where}: __all__ lists the private name {n}" for n in listed if n[0] == "_"]
    lazy = "__getattr__" in bound  # a face that loads its names on first use
    problems += [
        f"{where}: __all__ lists {n}, which the face does not bind"
        for n in listed
        if n not in bound and not lazy
    ]
    return problems


@pytest.mark.parametrize("package", _packages(), ids=lambda p: p.name)
def test_package_faces_export_public_names_with_a_docstring(package):
    problems = _face_problems(package / "__init__.py")
    assert not problems, "; ".join(problems)


def test_the_face_check_finds_a_private_export(tmp_path):
    pkg = tmp_path / "src" / "p"
    pkg.mkdir(parents=True)
    (pkg / "m.py").write_text("")
    (pkg / "__init__.py").write_text('"""Nothing."""\nfrom .m import _x\n__all__ = ["_x", "y"]\n')
    global SRC
    old, SRC = SRC, tmp_path / "src"
    try:
        problems = _face_problems(pkg / "__init__.py")
    finally:
        SRC = old
    assert any("private name _x" in p for p in problems)
    assert any("lists the private name _x" in p for p in problems)
    assert any("does not bind" in p for p in problems)
    assert any("module m" in p for p in problems)


# ----------------------------------------------------------------------------------------------
# The pass tables
# ----------------------------------------------------------------------------------------------
SHADERS = SRC / "obscurances" / "shaders"
TWINS = SRC / "obscurances" / "twins"
_CLASS = re.compile(r"\b([A-Z]\w*Pass)\b")
_SHADER = re.compile(r"\b(\w+)\.(?:vert|geom|frag)\b")


def _code_passes() -> dict[str, str]:
    """Every pass class, by name, with its stem (its module's name): the classes the package's
    face exports whose module has a shader, and the estimators' of the registry."""
    from obscurances import passes

    classes = [getattr(passes, n) for n in passes.__all__]
    classes += [e.pass_class for e in passes.ESTIMATORS.values()]
    out = {}
    for cls in (c for c in classes if isinstance(c, type)):
        stem = cls.__module__.rsplit(".", 1)[1]
        if cls.__name__.endswith("Pass") and any(SHADERS.glob(f"{stem}.*")):
            out[cls.__name__] = stem
    return out


def _doc_passes(text: str) -> dict[str, set[str]]:
    """A document's pass table: each class a row names, with the shader stems of its rows (a
    row: a line naming a ...Pass class and a .vert/.geom/.frag shader, or continuing one)."""
    out: dict[str, set[str]] = {}
    for line in text.splitlines():
        stems = set(_SHADER.findall(line))
        names = _CLASS.findall(line)
        if stems or (names and "glsl" in line):
            for name in names:
                out.setdefault(name, set()).update(stems)
    return out


def test_each_pass_shares_one_stem_with_its_shader_and_twin():
    """One pass = one shader = one class = one NumPy twin, sharing a stem."""
    from obscurances import passes

    found = _code_passes()
    assert {"GBufferPass", "HorizonPass", "VoxelObscurancePass"} <= set(found)
    for name, stem in found.items():
        assert (TWINS / f"{stem}.py").exists(), f"{name}: no twins/{stem}.py"
        cls = getattr(passes, name, None) or next(
            e.pass_class for e in passes.ESTIMATORS.values() if e.pass_class.__name__ == name
        )
        fragment = getattr(cls, "FRAGMENT", "")
        assert not fragment or Path(fragment).stem == stem, f"{name}.FRAGMENT is {fragment}"


@pytest.mark.parametrize(
    "document", ["README.md", "docs/architecture.md", "src/obscurances/passes/__init__.py"]
)
def test_the_pass_tables_say_what_the_code_holds(document):
    code = _code_passes()
    table = _doc_passes((ROOT / document).read_text(encoding="utf-8"))
    assert set(table) == set(code), (
        f"{document}'s pass table: missing {sorted(set(code) - set(table))}, "
        f"not in the code {sorted(set(table) - set(code))}"
    )
    wrong = {n: sorted(table[n]) for n, stem in code.items() if stem not in table[n]}
    assert not wrong, f"{document}: these rows name another shader than the class's stem: {wrong}"
