"""The package's layers, read from the source with ``ast`` (docs/architecture.md).

* No import loop among the modules of ``src/obscurances`` or the scripts of ``benchmarks/``:
  every import counts, at module level or inside a function (a lazy import that climbs back up
  is still a loop a reader has to follow).
* argparse belongs to the shell: no module outside ``obscurances.cli`` imports it, and nothing
  but the entry scripts (``__main__``) imports ``obscurances.cli``.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
BENCHMARKS = ROOT / "benchmarks"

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
