"""The house has no circles: the import graph of sim_core/ and cockpit/ (every import, those
inside functions included, read with ast) has no cycle. A function-level import that closes a
circle hides it from Python at load time, not from the structure. Nor does a module reach into
another's private helpers."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("sim_core", "cockpit")


def modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def imports_of(name: str, path: Path, known: set[str]) -> set[str]:
    """The project modules ``name`` imports, anywhere in its body."""
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name in known:
                    found.add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                sub = f"{source}.{alias.name}"
                if sub in known:
                    found.add(sub)  # from package import module
                elif source in known:
                    found.add(source)
    found.discard(name)
    return found


def graph() -> dict[str, set[str]]:
    mods = modules()
    known = set(mods)
    return {name: imports_of(name, path, known) for name, path in mods.items()}


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, on_stack, stack, out = {}, {}, set(), [], []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(g[v]):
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
                out.append(sorted(component))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def test_the_graph_is_read():
    g = graph()
    # a function-level import and a from-package import are both seen
    assert "sim_core.batch" in g["sim_core.studies.sweep"]
    assert "sim_core.variables" in g["sim_core.batch"]
    assert len(g) > 50


def test_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle_in_sim_core_and_cockpit():
    found = cycles(graph())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_low_level_modules_stay_low():
    """The cockpit's session does not reach into the batch runner; the fan knows no scenarios."""
    g = graph()
    assert "sim_core.batch" not in g["cockpit.session"]
    assert not {"sim_core.prepare", "sim_core.scenario"} & g["sim_core.digital.fan"]


def private_imports(root=ROOT, folders=("sim_core", "cockpit", "benchmarks", "tools")) -> list[str]:
    """Every ``from PROJECT_MODULE import _name`` in the project's code: a module reaching into
    another's private helper (what the benchmarks did with the sweep's ``_fly_chunk``)."""
    out = []
    for folder in folders:
        for path in sorted((root / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
                if isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] in PACKAGES:
                    out += [f"{path.relative_to(root)}: {node.module}.{a.name}" for a in node.names
                            if a.name.startswith("_") and not a.name.startswith("__")]
    return out


def test_no_module_imports_another_modules_private_name(tmp_path):
    assert private_imports() == []
    # the check sees one
    (tmp_path / "sim_core").mkdir()
    (tmp_path / "sim_core" / "x.py").write_text("from sim_core.studies.sweep import _fly_chunk\n")
    assert private_imports(tmp_path, ("sim_core",)) == ["sim_core/x.py: sim_core.studies.sweep._fly_chunk"]
