"""The layout stays layered: small modules, no import cycle, no upward import, cheap imports.

Every ``import``/``from ... import`` node of every module of planner/ and robots/ counts,
also those inside functions (they run too, only later); an import of a name from a
package counts as an import of that submodule when it is one. Imports under
``if TYPE_CHECKING:`` never run, so they are left out of the cycle check (a type-only
back reference is harmless) but still count for the layer order: even a type must not
come from a higher layer. import-linter (``make test``/``make lint``) checks the same
layer order from pyproject.toml; this test also covers the line limit and cycles.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("planner", "robots")
MAX_LINES = 400
# Lowest first; a module may import only from its own layer or lower ones. Modules of one
# entry with several prefixes (dynamics, geometry) are independent: none imports another.
LAYERS = (
    ("planner.exceptions",),
    ("planner._checks", "planner._files"),
    ("robots",),
    ("planner.model",),
    ("planner.io",),
    ("planner.dynamics", "planner.geometry"),
    ("planner.nlp",),
    ("planner.solvers",),
    ("planner.viz",),
    ("planner.cli",),
)


def module_files() -> dict[str, Path]:
    """Every module of the packages, by dotted name (a package by its own name)."""
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


MODULES = module_files()


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    """ids of the import nodes under ``if TYPE_CHECKING:``."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for child in node.body:
                out.update(id(n) for n in ast.walk(child))
    return out


def _resolve(name: str) -> str | None:
    """The module of the packages that ``name`` is, or is inside of; None outside them."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def imports(module: str) -> list[tuple[str, bool]]:
    """(imported module, type-checking only) for every import node anywhere in ``module``."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(), str(path))
    typing_only = _type_checking_nodes(tree)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            names = [f"{base}.{alias.name}" for alias in node.names]
        for name in names:
            target = _resolve(name)
            if target is not None and target != module:
                out.append((target, id(node) in typing_only))
    return out


def layer_of(module: str) -> tuple[int, str] | None:
    """(layer index, the prefix it matched) of a module; None for the roots (planner, __main__)."""
    for index, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            if module == prefix or module.startswith(prefix + "."):
                return index, prefix
    return None


def test_every_module_is_under_the_line_limit():
    long = {m: n for m, p in MODULES.items() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"modules over {MAX_LINES} lines: {long}"


def test_no_import_cycle_between_modules():
    graph = {m: sorted({t for t, typing in imports(m) if not typing}) for m in MODULES}
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        path.append(node)
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                cycle = [*path[path.index(nxt) :], nxt]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        path.pop()
        state[node] = 2

    for module in graph:
        if module not in state:
            visit(module)


def test_no_upward_import():
    bad = []
    for module in MODULES:
        here = layer_of(module)
        if here is None:
            continue  # planner/__init__ and __main__ sit on top
        for target, _ in imports(module):
            there = layer_of(target)
            if there is None or there[0] > here[0] or (there[0] == here[0] and there[1] != here[1]):
                bad.append(f"{module} -> {target}")
    assert not bad, "imports against the layer order: " + "; ".join(sorted(set(bad)))


def test_every_module_has_a_layer():
    assert [m for m in MODULES if layer_of(m) is None] == ["planner", "planner.__main__"]


def test_import_robots_and_planner_stay_light():
    code = (
        "import sys, robots, planner; robots.load('two-link'); "
        "heavy = ('scipy.optimize', 'matplotlib', 'meshcat', 'playwright'); "
        "print([m for m in heavy if m in sys.modules])"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_the_default_solve_imports_no_scipy_optimize_and_reads_no_mesh():
    # scipy.optimize (0.7 s) is for the other methods; the meshes (ur5: 1 s) for replay and collisions.
    code = (
        "import sys, robots, planner; r = robots.load('ur5'); "
        "p = planner.Problem(r, [0, -1.2, 1, -1.4, -1.5, 0], [0.6, -1, 0.8, -1.2, -1.3, 0.3], tf=2.0); "
        "res = planner.solve(p); "
        "print(res.success, 'scipy.optimize' in sys.modules, sorted(r._geometries))"
    )
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True False []"


def test_public_names_load_lazily():
    import planner

    for name in planner.__all__:
        assert getattr(planner, name) is not None
    with pytest.raises(AttributeError):
        _ = planner.no_such_name
