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
    assert graph.has_edge("tavc_sched.simulation.backends.queueing.engine", "tavc_sched.simulation.backends.queueing.kernel")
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


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            out.add(node.module)
    return out


def test_the_library_never_imports_the_papers_checks():
    # tavc reproduce reaches the toolkit through the tavc_sched.commands entry point.
    offenders = sorted(str(p.relative_to(ROOT.parent)) for p in ROOT.rglob("*.py")
                       if any(m.split(".")[0] == "paper_checks" for m in _imported_modules(p)))
    assert offenders == []


#: The paper's figures and run names that belong in models/ or paper_checks/, not in
#: library code: the circuit values, the 72-s traversal, and run names that are not also
#: a word of the library's vocabulary (a role such as "hand-coded", the key "base" of a
#: sweep file, the "vacancy" of a vacancy prediction).
PAPER_NUMBERS = {2200, 2000.0, 72.0}
PAPER_RUN_NAMES = {"hand-coded-breakdown", "no-vacancy", "base-random", "vacancy-random",
                   "no-vacancy-random", "heterogeneous", "heterogeneous-random", "fast",
                   "slow"}


def _paper_literals(source: str) -> list[tuple[int, object]]:
    """``(line, value)`` of every paper literal in code (docstrings are documentation)."""
    tree = ast.parse(source)
    docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                  if isinstance(n, ast.Module | ast.FunctionDef | ast.AsyncFunctionDef
                                | ast.ClassDef)
                  and n.body and isinstance(n.body[0], ast.Expr)
                  and isinstance(n.body[0].value, ast.Constant)}
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Constant) or id(node) in docstrings:
            continue
        v = node.value
        number = isinstance(v, int | float) and not isinstance(v, bool) and v in PAPER_NUMBERS
        if number or (isinstance(v, str) and v in PAPER_RUN_NAMES):
            found.append((node.lineno, v))
    return found


def test_the_scan_finds_a_paper_literal():
    assert _paper_literals('"""72.0 in a docstring"""\nx = {"fast": 2200}\n') == [
        (2, "fast"), (2, 2200)]


def test_no_paper_literal_in_library_code():
    hits = {str(p.relative_to(ROOT.parent)): found for p in ROOT.rglob("*.py")
            if (found := _paper_literals(p.read_text(encoding="utf-8")))}
    assert hits == {}


def _long_functions(source: str, limit: int) -> list[tuple[str, int]]:
    """Functions longer than ``limit`` lines (docstring included), numba kernels aside:
    a compiled loop reads best whole, beside the loop it implements."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            compiled = any("jit" in ast.unparse(d) for d in node.decorator_list)
            n = node.end_lineno - node.lineno + 1
            if n > limit and not compiled:
                out.append((node.name, n))
    return out


def test_the_length_scan_sees_a_long_function():
    body = "def f():\n" + "    x = 1\n" * 130 + "@_jit\ndef g():\n" + "    x = 1\n" * 130
    assert _long_functions(body, 120) == [("f", 131)]


def test_no_library_function_is_over_120_lines():
    long = {str(p.relative_to(ROOT.parent)): found for p in ROOT.rglob("*.py")
            if (found := _long_functions(p.read_text(encoding="utf-8"), 120))}
    assert long == {}


#: What each part of the package may import (docs/architecture.md, "Layers"): the base
#: modules (``_errors``, ``_io``, ``_json``, ``_outlock``, ``_plot``, ``_provenance``, ``_rng``,
#: ``_text``) import
#: no part; ``model`` is the problem model everything stands on; ``scheduling`` and
#: ``games`` are parts 1 and 3 over it; ``simulation`` (part 2) uses the games for
#: predictions; ``sweeps`` runs simulations; only ``cli`` sees them all.
BASE = {"tavc_sched", "_errors", "_io", "_json", "_outlock", "_plot", "_provenance", "_rng",
        "_text", "models"}
LAYERS = {
    "model": set(),
    "scheduling": {"model"},
    "games": {"model"},
    "simulation": {"model", "games"},
    "sweeps": {"model", "games", "simulation"},
    # The PettingZoo and Gymnasium environments drive the simulation's trial core.
    "envs": {"model", "games", "simulation"},
    "cli": {"model", "scheduling", "games", "simulation", "sweeps"},
}


def _part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "tavc_sched"


def test_each_part_imports_only_the_parts_below_it():
    wrong = sorted(
        (a, b) for a, b in import_graph().edges()
        if _part(a) in LAYERS and _part(b) not in BASE and _part(b) != _part(a)
        and _part(b) not in LAYERS[_part(a)])
    assert wrong == [], "imports across the layers: " + "; ".join(f"{a} -> {b}" for a, b in wrong)
    base = sorted((a, b) for a, b in import_graph().edges()
                  if _part(a) in BASE - {"tavc_sched"} and _part(b) in LAYERS)
    assert base == [], f"base modules importing a part: {base}"


#: The layers inside ``simulation`` (docs/architecture.md), lowest first: each imports
#: only the ones before it. ``theory`` (MVA, the queueing model) stands on the input
#: limits alone; the trial core on the learners; the backends on the trial core; runs of
#: many trials on the backends; experiments on all of them.
SIMULATION_LAYERS = ("_aliases", "_validate", "limits", "theory", "learners", "scenario",
                     "trial", "backends", "batch", "analysis", "experiments", "contracts",
                     "play", "__init__")


def _simulation_group(module: str) -> str | None:
    parts = module.split(".")
    if parts[:2] != ["tavc_sched", "simulation"]:
        return None
    return parts[2] if len(parts) > 2 else "__init__"


def _upward(edges) -> list[tuple[str, str]]:
    rank = {g: i for i, g in enumerate(SIMULATION_LAYERS)}
    return sorted((a, b) for a, b in edges
                  if _simulation_group(a) and _simulation_group(b)
                  and rank[_simulation_group(b)] > rank[_simulation_group(a)])


def test_the_layer_scan_sees_an_upward_import():
    assert _upward([("tavc_sched.simulation.theory.mva", "tavc_sched.simulation.trial.core"),
                    ("tavc_sched.simulation.trial.core", "tavc_sched.simulation.learners")]) == [
        ("tavc_sched.simulation.theory.mva", "tavc_sched.simulation.trial.core")]


def test_simulation_layers_import_downwards():
    graph = import_graph()
    groups = {_simulation_group(m) for m in graph if _simulation_group(m)}
    assert groups <= set(SIMULATION_LAYERS), f"unplaced: {groups - set(SIMULATION_LAYERS)}"
    wrong = _upward(graph.edges())
    assert wrong == [], "upward imports in simulation: " + "; ".join(f"{a} -> {b}" for a, b in wrong)


def test_theory_imports_no_simulation():
    # MVA and the queueing model are closed forms: only the input limits and validation.
    edges = [(a, b) for a, b in import_graph().edges()
             if _simulation_group(a) == "theory"
             and _simulation_group(b) not in (None, "theory", "limits", "_validate")]
    assert edges == []
