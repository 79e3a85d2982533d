"""The import graph of the project's packages: no cycle, and robotics uses approxkit's public API.

Every import statement counts, wherever it stands (module level, inside a function, under
``if TYPE_CHECKING``): a lazy import that closes a circle still ties the modules together.
An edge goes from a module to each project module it names (``from a.b import c`` names
``a.b.c`` when that is a module, else ``a.b``).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("energy", "approxkit", "robotics")
#: the approxkit modules robotics may import: the toolkit, the explorer, the CLI's command API,
#: lazy package exports
APPROXKIT_PUBLIC = {"approxkit", "approxkit.explore", "approxkit.cli", "approxkit.lazy"}


def module_files() -> dict[str, Path]:
    files = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            files[name] = path
    return files


def imports(name: str, path: Path, known: set[str]) -> set[str]:
    """The project modules that module ``name`` (file ``path``) imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            for alias in node.names:
                child = f"{base}.{alias.name}"
                found.add(child if child in known else base)
    return {m for m in found if m in known and m != name}


def graph() -> dict[str, set[str]]:
    files = module_files()
    known = set(files)
    return {name: imports(name, path, known) for name, path in files.items()}


def cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(edges[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return found


def test_the_checker_finds_a_cycle_and_resolves_imports(tmp_path):
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(edges) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
    source = tmp_path / "mod.py"
    source.write_text("def f():\n    from pkg import sub, name\n    import pkg.other\n"
                      "from . import sibling\nfrom .sub import x\n")
    known = {"pkg", "pkg.sub", "pkg.other", "pkg.sibling", "pkg.mod"}
    assert imports("pkg.mod", source, known) == {"pkg", "pkg.sub", "pkg.other", "pkg.sibling"}


@pytest.mark.parametrize("package", PACKAGES)
def test_no_import_cycle(package):
    inside = [c for c in cycles(graph()) if any(m.split(".")[0] == package for m in c)]
    assert not inside, "import cycles: " + "; ".join(" <-> ".join(c) for c in inside)


def test_layers_and_robotics_uses_approxkit_public_api_only():
    bad = []
    for module, targets in graph().items():
        top = module.split(".")[0]
        for target in targets:
            target_top = target.split(".")[0]
            if top == "energy" and target_top != "energy":
                bad.append(f"{module} -> {target} (energy imports neither of the others)")
            elif top == "approxkit" and target_top == "robotics":
                bad.append(f"{module} -> {target} (approxkit does not know robotics)")
            elif top == "robotics" and target_top == "approxkit" and target not in APPROXKIT_PUBLIC:
                bad.append(f"{module} -> {target} (not approxkit's public API)")
            elif top == "robotics" and target_top == "energy" and target != "energy":
                bad.append(f"{module} -> {target} (not energy's public API)")
    assert not bad, "\n".join(bad)
