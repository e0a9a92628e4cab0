"""The tree's shape: imports run one way through the pipeline's stages, with no cycle.

Every import of the project's own modules is read from the source (function-level ones too) and
checked against the stages — music → env → playing layer → experts and policies → actors →
dataset and evaluation → render and training → benchmark → leaderboard → the CLI — so that a
lower stage never reaches up into a higher one.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("rp1m_bench", "policies")

# Stage of each module, by its longest listed prefix; a module may import only from its own stage
# or lower ones. The package itself (version, warning filters) and the shared helpers (errors,
# config, progress, fan-out, atomic swaps, checkpoints' tensors, precision, numeric paths) sit below everything.
STAGES = {
    "rp1m_bench": 0,
    "rp1m_bench.errors": 0, "rp1m_bench.config": 0, "rp1m_bench.progress": 0, "rp1m_bench.parallel": 0,
    "rp1m_bench.atomic": 0, "rp1m_bench.checkpoint": 0, "rp1m_bench.precision": 0, "rp1m_bench.numerics": 0,
    "rp1m_bench.music": 1,
    "rp1m_bench.env": 2,
    "rp1m_bench.play": 3,
    "rp1m_bench.experts": 4, "policies": 4,
    "rp1m_bench.actors": 5,
    "rp1m_bench.dataset": 6, "rp1m_bench.evaluation": 6,
    "rp1m_bench.render": 7, "rp1m_bench.train": 7,
    "rp1m_bench.benchmark": 8,
    "rp1m_bench.leaderboard": 9,
    "rp1m_bench.demo": 10, "rp1m_bench.cli": 10,
}
# Imports of the project's own modules inside functions, and why each cannot be at the top.
LATE_OK = {
    # importing an actor kind's module only when a spec names it: `none` must not pay for torch
    # and lerobot (tests/test_lerobot_plugin.py checks that making `none` imports no lerobot)
    "rp1m_bench.actors": {"rp1m_bench.actors.expert", "rp1m_bench.actors.specialist",
                          "rp1m_bench.actors.policy", "rp1m_bench.actors.lerobot"},
    # the CLI imports each command's library only when that command runs: `rp1m-bench songs`
    # must not import torch, lerobot and Ray, and `render` sets MUJOCO_GL before mujoco loads
    "rp1m_bench.cli": "*",
}


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


def _imports(name: str, path: Path, modules: dict[str, Path]) -> list[tuple[str, bool]]:
    """Returns (imported project module, inside a function) for each import in the file."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []

    def resolve(target: str | None) -> str | None:
        while target and target not in modules:
            target = target.rpartition(".")[0]
        return target

    def visit(node, late: bool) -> None:
        for child in ast.iter_child_nodes(node):
            nested = late or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef))
            if isinstance(child, ast.Import):
                out.extend((t, late) for a in child.names if (t := resolve(a.name)))
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    parent = package.split(".")[: len(package.split(".")) - child.level + 1]
                    base = ".".join(parent + ([child.module] if child.module else []))
                for alias in child.names:  # `from pkg import module` imports the module
                    target = resolve(f"{base}.{alias.name}") if f"{base}.{alias.name}" in modules else resolve(base)
                    if target:
                        out.append((target, late))
            visit(child, nested)

    visit(ast.parse(path.read_text()), False)
    return [(t, late) for t, late in out if t != name]


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: {t for t, _ in _imports(name, path, modules)} for name, path in modules.items()}


def _stage(name: str) -> int:
    prefix = max((p for p in STAGES if name == p or name.startswith(p + ".")), key=len)
    return STAGES[prefix]


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Returns the strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def connect(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return out


def test_the_walker_sees_function_level_imports_and_cycles():
    """The checks below can fail: a late import is found, and a planted cycle is reported."""
    modules = _modules()
    found = _imports("rp1m_bench.actors", modules["rp1m_bench.actors"], modules)
    assert ("rp1m_bench.actors.lerobot", True) in found
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _stage("rp1m_bench.evaluation.metrics") == 6 and _stage("rp1m_bench.play") == 3


def test_no_import_cycle():
    assert _cycles(_graph()) == []


def test_imports_run_one_way_through_the_stages():
    upward = [f"{src} (stage {_stage(src)}) imports {dst} (stage {_stage(dst)})"
              for src, targets in _graph().items() for dst in sorted(targets) if _stage(dst) > _stage(src)]
    assert upward == []


def test_project_imports_are_at_the_top_of_files_or_say_why_not():
    modules = _modules()
    late = []
    for name, path in modules.items():
        allowed = LATE_OK.get(name, set())
        for target, inside in _imports(name, path, modules):
            if inside and allowed != "*" and target not in allowed:
                late.append(f"{name} imports {target} inside a function")
    assert sorted(set(late)) == []
