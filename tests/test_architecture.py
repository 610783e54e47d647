"""The package's imports run one way: no import circle, hidden or not (issue 19).

Every import of a ``tavc_sched`` module by another counts, at the top of a module or
inside a function (a function-local import is how a circle hides); imports under
``if TYPE_CHECKING:`` do not run and do not count.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1] / "tavc_sched"


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.update(id(n) for sub in node.body for n in ast.walk(sub))
    return skip


def import_graph() -> nx.DiGraph:
    """Module -> the package's modules it imports (edges), from the source."""
    modules = {_module(p): p for p in ROOT.rglob("*.py")}
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        skip = _type_checking_nodes(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join([*up, *([node.module] if node.module else [])])
                targets = [base, *(f"{base}.{a.name}" for a in node.names)]
            else:
                continue
            graph.add_edges_from((name, t) for t in targets if t in modules and t != name)
    return graph


def test_the_graph_sees_imports_inside_functions():
    # The check is only worth something if it sees the hidden kind.
    graph = import_graph()
    assert graph.has_edge("tavc_sched.simulation.engine", "tavc_sched.simulation.engine_kernel")
    assert graph.has_edge("tavc_sched.model.io", "tavc_sched.model.problem")


def test_no_import_circle():
    graph = import_graph()
    circles = [sorted(c) for c in nx.strongly_connected_components(graph) if len(c) > 1]
    assert circles == [], "import circles: " + "; ".join(" <-> ".join(c) for c in circles)


def test_one_toml_reader():
    # Every TOML file is read by model.kinds.read_toml, so a missing file, a directory,
    # non-UTF-8 bytes and a syntax error get the same error naming the file everywhere.
    readers = sorted(str(p.relative_to(ROOT.parent)) for p in ROOT.rglob("*.py")
                     if "tomllib" in p.read_text(encoding="utf-8"))
    assert readers == ["tavc_sched/model/kinds.py"]
