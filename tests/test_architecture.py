"""The layout's rules (docs/architecture.md), checked by walking the imports with ``ast``.

- The lower floors (core, robot, control, safety, learning, skills, runtime) never import the
  simulator, the backends, the experiments, the report or the command line: measurement in,
  command out.
- No import circles between modules (top-level imports; an import inside a function is lazy and
  cannot form a circle at import time, but it still counts for the floor rule).
- One ``Command`` and one ``RobotState`` (in core), safety constants in safety.
- No module much over 400 lines unless it is listed below with the reason it reads best whole.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "src" / "wmm_assist"
LOWER = ("core", "robot", "control", "safety", "learning", "skills", "runtime")
HIGHER = ("sim", "backends", "experiments", "study", "report", "cli")
#: modules allowed past MAX_LINES, and why (one concept that reads best whole)
LONG_OK: dict[str, str] = {}
MAX_LINES = 420


def _module(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _resolve(module: str, is_pkg: bool, level: int, name: str | None) -> str:
    if not level:
        return name or ""
    base = module.split(".")
    if not is_pkg:
        base = base[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([name] if name else []))


def _imports(path: Path) -> list[tuple[str, bool]]:
    """(imported module, at top level?) for every project import in ``path``."""
    mod = _module(path)
    is_pkg = path.name == "__init__.py"
    tree = ast.parse(path.read_text(), str(path))
    top = set()
    for node in tree.body:
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            continue
        for sub in ast.walk(node) if isinstance(node, ast.Try | ast.If) else [node]:
            top.add(id(sub))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = _resolve(mod, is_pkg, node.level, node.module)
            if not target.startswith("wmm_assist"):
                continue
            for alias in node.names:  # `from pkg import submodule` imports the submodule
                sub = f"{target}.{alias.name}"
                name = sub if _exists(sub) else target
                out.append((name, id(node) in top))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("wmm_assist"):
                    out.append((alias.name, id(node) in top))
    return out


def _exists(module: str) -> bool:
    rel = Path(*module.split(".")[1:])
    return (PKG / rel).with_suffix(".py").exists() or (PKG / rel / "__init__.py").exists()


FILES = sorted(PKG.rglob("*.py"))
GRAPH = {_module(f): _imports(f) for f in FILES}


def _floor(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_the_walk_sees_the_package():
    # a broken walk would pass every rule below vacuously
    assert len(GRAPH) > 60
    assert ("wmm_assist.core.types", True) in GRAPH["wmm_assist.skills.walker.controller"]
    assert ("wmm_assist.sim.scene", True) in GRAPH["wmm_assist.backends.sim.robot"]


@pytest.mark.parametrize("floor", LOWER)
def test_lower_floors_never_import_the_higher_ones(floor):
    bad = [
        f"{mod} imports {target}"
        for mod, imports in GRAPH.items()
        if _floor(mod) == floor
        for target, _ in imports
        if _floor(target) in HIGHER
    ]
    assert not bad, "\n".join(bad)


def test_core_imports_nothing_else_of_the_project():
    bad = [
        f"{mod} imports {t}"
        for mod, imports in GRAPH.items()
        if _floor(mod) == "core"
        for t, _ in imports
        if _floor(t) not in ("core", "")
    ]
    assert not bad, "\n".join(bad)


def test_no_import_circles():
    graph = {m: sorted({t for t, top in imps if top and t in GRAPH}) for m, imps in GRAPH.items()}
    # a package's __init__ importing its own submodules is how packages work, not a circle
    for m in graph:
        graph[m] = [t for t in graph[m] if not t.startswith(m + ".")]
    state: dict[str, int] = {}
    stack: list[str] = []
    circles: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for t in graph[m]:
            if state.get(t) == 1:
                circles.append(" -> ".join([*stack[stack.index(t) :], t]))
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not circles, "\n".join(circles)


def _classes(name: str) -> list[str]:
    found = []
    for f in FILES:
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ClassDef) and node.name == name:
                found.append(_module(f))
    return found


@pytest.mark.parametrize("name", ["Command", "RobotState", "Robot", "WrenchSample"])
def test_one_definition_of_each_shared_type(name):
    assert _classes(name) == ["wmm_assist.core.types"]


def test_safety_constants_live_in_safety():
    where = [
        _module(f)
        for f in FILES
        for node in ast.parse(f.read_text()).body
        if isinstance(node, ast.Assign | ast.AnnAssign)
        and any(
            isinstance(t, ast.Name) and t.id == "EMERGENCY_DECEL"
            for t in (node.targets if isinstance(node, ast.Assign) else [node.target])
        )
    ]
    assert where and all(_floor(m) == "safety" for m in where), where


def test_modules_stay_small():
    long = {
        _module(f): n
        for f in FILES
        if (n := len(f.read_text().splitlines())) > MAX_LINES and _module(f) not in LONG_OK
    }
    assert not long, f"modules over {MAX_LINES} lines (split them, or say why in LONG_OK): {long}"
