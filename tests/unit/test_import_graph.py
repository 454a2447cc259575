"""The import graph of armstone, read from the source with ``ast``: imports inside functions and under
``if TYPE_CHECKING:`` count as much as those at the top of a module.

- no cycle among ``armstone.*`` modules;
- the engine (``armstone.pipeline``) and the domain packages never import ``armstone.stages``;
- no module of ``armstone.stages`` imports a stage module (one the registry lists): what stages
  share lives in the domain. The config helpers beside a stage (``stages/task_config.py``) serve
  that one stage only.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from armstone.stages import STAGE_MODULES

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "armstone"
#: Top-level modules that wire the engine to the stages (the command line).
WIRING = {"armstone.cli", "armstone.cli_views", "armstone.__main__"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The armstone modules ``name`` imports anywhere in its file (resolved to the deepest module)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            subs = [f"{module}.{a.name}" for a in node.names if f"{module}.{a.name}" in modules]
            targets.update(subs)
            # the package itself too, even for its submodules: ``from p import m`` runs p's
            # ``__init__`` and asks p for ``m`` first (p's module ``__getattr__``, if any, answers)
            targets.add(module)
    own = _ancestors(name)
    found = set()
    for t in targets:
        while t and t not in modules:
            t = t.rpartition(".")[0]
        if t and t != name:
            found.add(t)
            # importing a.b.c runs a's and a.b's ``__init__``: those the importer is not inside
            found.update(a for a in _ancestors(t) if a in modules and a not in own)
    return found


def _ancestors(name: str) -> list[str]:
    """``a.b.c`` -> ``["a", "a.b"]``."""
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_the_graph_is_read(graph: dict[str, set[str]]) -> None:
    # the reader sees imports inside functions: stages load their domain code in ``run``
    assert "armstone.plan.smoothing" in graph["armstone.stages.smooth"]
    assert "armstone.task.volume" in graph["armstone.task.footprint"]


def test_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles(graph: dict[str, set[str]]) -> None:
    assert _cycles(graph) == []


def test_engine_and_domain_never_import_the_stages(graph: dict[str, set[str]]) -> None:
    bad = sorted(
        f"{m} -> {d}"
        for m, deps in graph.items()
        if m not in WIRING and not m.startswith("armstone.stages")
        for d in deps
        if d == "armstone.stages" or d.startswith("armstone.stages.")
    )
    assert bad == []


def test_domain_never_imports_the_engine(graph: dict[str, set[str]]) -> None:
    engine_side = ("armstone.pipeline", "armstone.stages")
    bad = sorted(
        f"{m} -> {d}"
        for m, deps in graph.items()
        if m not in WIRING and m != "armstone" and not m.startswith(engine_side)
        for d in deps
        if d.startswith(engine_side)
    )
    assert bad == []


def test_no_stage_module_imports_another(graph: dict[str, set[str]]) -> None:
    stage_modules = set(STAGE_MODULES.values())
    stage_side = {m for m in graph if m.startswith("armstone.stages.")}
    bad = sorted(f"{m} -> {d}" for m in stage_side for d in graph[m] if d in stage_modules)
    assert bad == []
    # a config helper beside the stages serves one stage only
    helpers = stage_side - stage_modules
    users = {h: sorted(m for m in stage_side if h in graph[m]) for h in helpers}
    assert {h: u for h, u in users.items() if len(u) > 1} == {}
