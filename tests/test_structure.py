"""The package's structure: data flows one way, and no module imports itself back.

Every ``import`` and ``from ... import`` of every module of ``stewart_pin`` is read with
:mod:`ast` (those inside functions too, and those under ``TYPE_CHECKING``), resolved to the
module it names, and checked against the order of the stages:

``errors``, ``columns``, ``defaults``, ``data_files``, ``memo`` (shared by all) -> ``model`` -> ``control`` ->
``simulation`` -> ``analysis`` -> ``studies`` -> ``outputs`` -> ``montecarlo`` -> ``robustness`` -> ``cli``.

A module may import from its own stage or an earlier one, never a later one; and the graph of
modules has no cycle.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "stewart_pin"
STAGES = ["errors", "columns", "defaults", "data_files", "memo", "model", "control", "simulation", "analysis",
          "studies", "outputs", "montecarlo", "robustness", "cli"]
"""The stages in the order data flows through them (top-level modules and subpackages)."""
ROOT_ONLY = {"stewart_pin", "stewart_pin.__init__", "stewart_pin.__main__", "stewart_pin._kernel"}
"""The package itself (its lazy public names, ``__version__``), ``python -m`` and the compiled
extension: outside the stages."""


def _modules() -> dict[str, tuple[Path, bool]]:
    modules = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        if is_package:
            parts = parts[:-1]
        modules[".".join(parts)] = (path, is_package)
    return modules


MODULES = _modules()


def _imports(name: str, path: Path, is_package: bool) -> set[str]:
    """The modules of the package that ``name`` imports, anywhere in its source."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[:len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.add(sub if sub in MODULES or sub == "stewart_pin._kernel" else target)
        elif isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
    return {m for m in found if m == "stewart_pin" or m.startswith("stewart_pin.")} - {name}


GRAPH = {name: _imports(name, *where) for name, where in MODULES.items()}


def stage(module: str) -> int | None:
    """The index of ``module``'s stage in :data:`STAGES`, None for :data:`ROOT_ONLY`."""
    if module in ROOT_ONLY:
        return None
    return STAGES.index(module.split(".")[1])


def test_every_module_belongs_to_a_stage():
    for name in MODULES:
        if name not in ROOT_ONLY:
            assert name.split(".")[1] in STAGES, name


@pytest.mark.parametrize("name", sorted(GRAPH))
def test_no_module_imports_a_later_stage(name):
    mine = stage(name)
    if mine is None:
        return
    later = [m for m in GRAPH[name] if (s := stage(m)) is not None and s > mine]
    assert not later, f"{name} imports the later stage(s) {sorted(later)}"


def test_the_import_graph_has_no_cycle():
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(GRAPH.get(node, ())):
            if state.get(nxt) == 1:
                cycle = path[path.index(nxt):] + [nxt] if nxt in path else [node, nxt]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if nxt in GRAPH and state.get(nxt) is None:
                visit(nxt, path + [nxt])
        state[node] = 2

    for node in sorted(GRAPH):
        if state.get(node) is None:
            visit(node, [node])


def test_a_cycle_is_found_where_there_is_one(monkeypatch):
    """The cycle check itself, on a graph with a known cycle."""
    monkeypatch.setitem(GRAPH, "stewart_pin.model.parameters",
                        GRAPH["stewart_pin.model.parameters"] | {"stewart_pin.model.geometry"})
    assert "stewart_pin.model.parameters" in GRAPH["stewart_pin.model.geometry"]
    with pytest.raises(AssertionError, match="import cycle"):
        test_the_import_graph_has_no_cycle()


def test_python_dash_m_runs_the_command_line():
    proc = subprocess.run([sys.executable, "-m", "stewart_pin", "--help"], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: stewart-pin")
