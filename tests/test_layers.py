"""The package's layers and the size of its rooms (docs/architecture.md, "Layers").

Every import of the package is read from the source (module level and inside functions,
``import_module`` / ``find_spec`` / ``resources.files`` of a literal name too): the core
(``pvcosim/``) never imports the services, the deployment data or the FMU sources (they build
on it), and no two modules of the core import each other, however indirectly. No module is
over 800 lines and no function over 80 lines of code (blank lines, comments and the
docstring not counted), so that each reads as one thing.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Where each subpackage of ``pvcosim`` lives in the checkout (pyproject.toml's package-dir).
FOLDERS = {
    "pvcosim": ROOT / "pvcosim",
    "pvcosim.services": ROOT / "services",
    "pvcosim.deploy": ROOT / "deploy",
    "pvcosim.fmus": ROOT / "fmus",
}
#: What is not the core: it may use the core, never the reverse.
OUTER = ("pvcosim.services", "pvcosim.deploy", "pvcosim.fmus")

MAX_MODULE_LINES = 800
MAX_FUNCTION_CODE_LINES = 80
#: Modules that are tables of data rather than code, exempt from the module size.
DATA_TABLES: dict[str, str] = {}

#: Calls that import (or find) a module named by a string.
_IMPORTING_CALLS = {"import_module", "find_spec", "files", "__import__"}


def _modules() -> dict[str, Path]:
    out = {}
    for package, folder in FOLDERS.items():
        for path in sorted(folder.rglob("*.py")):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join([package, *parts])] = path
    return out


MODULES = _modules()


def _known(name: str) -> str | None:
    """The longest prefix of a dotted name that is a module of the package."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports_of(module: str) -> list[tuple[str, int]]:
    """``(module imported, line)`` of every import of the package's modules in ``module``."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(), str(path))
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names if a.name.startswith("pvcosim")]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package
                for _ in range(node.level - 1):
                    up = up.rpartition(".")[0]
                base = f"{up}.{base}" if base else up
            if base.startswith("pvcosim"):
                for a in node.names:  # a submodule, or a name of the module
                    full = f"{base}.{a.name}"
                    out.append((full if full in MODULES else base, node.lineno))
        elif isinstance(node, ast.Call):
            f = node.func
            called = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
            if called in _IMPORTING_CALLS and node.args:
                arg = node.args[0]
                if isinstance(arg, ast.Constant) and str(arg.value).startswith("pvcosim"):
                    out.append((str(arg.value), node.lineno))
    return sorted({(_known(name) or name, line) for name, line in out})


def is_core(module: str) -> bool:
    return not any(module == o or module.startswith(o + ".") for o in OUTER)


def test_the_package_is_read_whole():
    """The walk sees the core and the outer folders (guards the test itself)."""
    assert {"pvcosim.bus.lockstep", "pvcosim.services.grid.service"} <= set(MODULES)
    assert any(m == "pvcosim.interfaces" for m, _ in imports_of("pvcosim.plan"))
    # an import inside a function counts
    lazy = [m for m, _ in imports_of("pvcosim.houses.energyplus.idf")]
    assert "pvcosim.resources" in lazy


def test_the_core_never_imports_the_services_the_deployment_or_the_fmu_sources():
    bad = [
        f"{MODULES[m].relative_to(ROOT)}:{line} imports {target}"
        for m in MODULES
        if is_core(m)
        for target, line in imports_of(m)
        if not is_core(target)
    ]
    assert not bad, "the core imports what builds on it:\n" + "\n".join(bad)


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm,
    iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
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
    return found


def core_graph() -> dict[str, set[str]]:
    return {
        m: {t for t, _ in imports_of(m) if is_core(t) and t != m} for m in MODULES if is_core(m)
    }


def test_cycles_are_found():
    """The cycle finder finds a circle of three and leaves a chain alone."""
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_no_import_cycle_among_the_core_modules():
    cycles = _cycles(core_graph())
    text = []
    graph = core_graph()
    for c in cycles:
        edges = [f"  {a} -> {b}" for a in c for b in sorted(graph[a]) if b in c]
        text.append(f"{len(c)} modules import each other:\n" + "\n".join(edges))
    assert not cycles, "\n".join(text)


def _code_lines(source_lines: list[str], node: ast.AST) -> int:
    body = getattr(node, "body", [])
    doc: set[int] = set()
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        if isinstance(body[0].value.value, str):
            doc = set(range(body[0].lineno, body[0].end_lineno + 1))
    n = 0
    for number in range(node.lineno, node.end_lineno + 1):
        text = source_lines[number - 1].strip()
        if text and not text.startswith("#") and number not in doc:
            n += 1
    return n


@pytest.mark.parametrize("module", sorted(MODULES))
def test_every_room_is_one_room(module):
    path = MODULES[module]
    source = path.read_text()
    lines = source.splitlines()
    problems = []
    if len(lines) > MAX_MODULE_LINES and module not in DATA_TABLES:
        problems.append(f"{len(lines)} lines (at most {MAX_MODULE_LINES})")
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            n = _code_lines(lines, node)
            if n > MAX_FUNCTION_CODE_LINES:
                problems.append(f"{node.name} (line {node.lineno}) has {n} lines of code")
    assert not problems, f"{path.relative_to(ROOT)}: " + "; ".join(problems)


def test_code_lines_are_counted_without_docstring_comments_and_blanks():
    source = 'def f():\n    """Doc.\n\n    More."""\n    # note\n\n    x = 1\n    return x\n'
    node = ast.parse(source).body[0]
    assert _code_lines(source.splitlines(), node) == 3
