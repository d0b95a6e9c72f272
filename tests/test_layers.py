"""The layers of the package, checked on its import graph (imports inside functions count too).

- `core/` (the foundations), `learners/` and `envs/` import nothing of marskit but `errors` (and their
  own package);
- `data/` never reaches `representation`, `learners` or `finetune`; `artifacts/` reaches no model,
  environment or dataset code;
- no module imports the package root or the CLI, and no two modules import each other in a cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "marskit"
ONLY_ERRORS = ("marskit.learners", "marskit.envs", "marskit.core")
NEVER_REACHES = {
    "marskit.data": ("marskit.representation", "marskit.learners", "marskit.finetune"),
    "marskit.artifacts": (
        "marskit.representation",
        "marskit.learners",
        "marskit.finetune",
        "marskit.envs",
        "marskit.data",
    ),
}


def module_name(file: Path, root: Path) -> str:
    parts = [root.name, *file.relative_to(root).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(root: Path) -> dict[str, set[str]]:
    """module -> the modules (or packages) it imports, by name; only the package's own."""
    files = {module_name(f, root): f for f in root.rglob("*.py")}
    top = root.name
    graph: dict[str, set[str]] = {}
    for name, file in files.items():
        edges: set[str] = set()
        for node in ast.walk(ast.parse(file.read_text())):
            if isinstance(node, ast.Import):
                edges |= {a.name for a in node.names if a.name.split(".")[0] in (top, "marskit_cli")}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                if node.module.split(".")[0] not in (top, "marskit_cli"):
                    continue
                for alias in node.names:
                    sub = f"{node.module}.{alias.name}"
                    edges.add(sub if sub in files else node.module)
        graph[name] = edges - {name}
    return graph


def reachable(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for target in graph.get(todo.pop(), ()):
            if target not in seen:
                seen.add(target)
                todo.append(target)
    return seen


def within(name: str, package: str) -> bool:
    return name == package or name.startswith(package + ".")


def violations(root: Path) -> list[str]:
    graph, top = import_graph(root), root.name
    found = []
    for module, edges in sorted(graph.items()):
        for package in ONLY_ERRORS:
            pkg = package.replace("marskit", top, 1)
            if within(module, pkg):
                bad = sorted(e for e in edges if not within(e, pkg) and e != f"{top}.errors")
                found += [f"{module} imports {e} (only {top}.errors is allowed)" for e in bad]
        for package, forbidden in NEVER_REACHES.items():
            if within(module, package.replace("marskit", top, 1)):
                reach = reachable(graph, module)
                for target in forbidden:
                    target = target.replace("marskit", top, 1)
                    found += [f"{module} reaches {r}" for r in sorted(reach) if within(r, target)]
        if module not in (top, f"{top}.__main__"):
            found += [f"{module} imports the package root" for e in edges if e == top]
            found += [f"{module} imports the CLI" for e in edges if within(e, "marskit_cli")]
    for module in sorted(graph):
        cycle = [e for e in graph[module] if module in reachable(graph, e)]
        found += [f"import cycle through {module} and {e}" for e in sorted(cycle)]
    return found


def test_the_package_keeps_its_layers() -> None:
    assert violations(ROOT) == []


def _tree(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "marskit"
    for name, text in {"__init__.py": "", "errors.py": "", **files}.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.parent / "__init__.py").touch()
        path.write_text(text)
    return root


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        (
            {"envs/a.py": "from marskit.core.runs import Run\n", "runs.py": ""},
            "envs.a imports marskit.core.runs",
        ),
        ({"learners/a.py": "def f():\n    from marskit.representation import m\n"}, "imports marskit.repr"),
        (
            {"data/a.py": "import marskit.bridge\n", "bridge.py": "from marskit.finetune import p\n"},
            "marskit.data.a reaches marskit.finetune",
        ),
        ({"artifacts/m.py": "from marskit.representation import model\n"}, "reaches marskit.representation"),
        ({"artifacts/m.py": "from marskit import __version__\n"}, "artifacts.m imports the package root"),
        ({"a.py": "from marskit.b import x\n", "b.py": "from marskit.a import y\n"}, "import cycle through"),
    ],
)
def test_each_rule_catches_its_violation(tmp_path: Path, files: dict[str, str], expected: str) -> None:
    """The checker fails on each kind of violation the package once had (here in a tiny tree)."""
    assert any(expected in v for v in violations(_tree(tmp_path, files)))
