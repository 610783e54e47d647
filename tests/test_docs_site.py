"""The documentation site's plan (docs/api_plan.py, docs/gen_pages.py) without building
it: the strict build and the browser check run in CI (.ci/run), with the docs extra."""

import importlib
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parent.parent / "docs"
sys.path.insert(0, str(DOCS))
api_plan = importlib.import_module("api_plan")


@pytest.mark.parametrize("package", api_plan.PACKAGES)
def test_every_name_of_a_package_is_planned(package):
    module = importlib.import_module(f"tavc_sched.{package}")
    planned = api_plan.exported_names()
    for name in getattr(module, "__all__", ()):
        assert f"tavc_sched.{package}.{name}" in planned, name


def test_a_lazily_exported_name_is_documented_where_it_is_defined():
    # tavc_sched.simulation exports run_trials through __getattr__, which griffe (reading
    # source) cannot follow: the reference must point at the module that defines it.
    assert (api_plan.target("tavc_sched.simulation", "run_trials")
            == "tavc_sched.simulation.batch.runner.run_trials")
    # A constant has no __module__: found as the value of a submodule's name.
    assert (api_plan.target("tavc_sched.simulation.experiments", "RUNS")
            == "tavc_sched.simulation.experiments.running.RUNS")


def test_private_modules_and_old_alias_paths_are_not_pages():
    modules = api_plan.public_modules("simulation")
    assert "tavc_sched.simulation.batch.runner" in modules
    assert not [m for m in modules if any(p.startswith("_") for p in m.split("."))]
    assert "tavc_sched.simulation.engine" not in modules  # an alias of the old layout


def test_every_guide_is_in_the_navigation():
    text = (DOCS / "gen_pages.py").read_text(encoding="utf-8")
    guides = {p.name for p in DOCS.glob("*.md")} - {"index.md", "tutorial.md"}
    missing = [g for g in sorted(guides) if f'"{g}"' not in text]
    assert not missing, f"guides not in gen_pages.GUIDES: {missing}"


def test_docstring_roles_and_tables_become_markdown():
    pytest.importorskip("griffe")  # the docs extra
    roles = importlib.import_module("griffe_roles")
    assert roles.plain("see :func:`~.batch.runner.run_trials`, :mod:`.spec`") == (
        "see `run_trials`, `spec`")
    # A simple table's cells with a bar (R||ΣwC) must not split a Markdown row.
    table = "=====  ====\nclass  note\n=====  ====\nR||wC  a|b\n=====  ====\n"
    assert roles.simple_tables(table).splitlines()[:3] == [
        "| class | note |", "|---|---|", "| R\\|\\|wC | a\\|b |"]


def _roles():
    pytest.importorskip("griffe")  # the docs extra
    return importlib.import_module("griffe_roles")


def test_a_role_becomes_an_autorefs_reference_with_sphinx_text():
    roles = _roles()
    assert roles.split_target("~.batch.runner.run_trials") == (
        "run_trials", "batch.runner.run_trials", True)
    assert roles.split_target(".spec") == ("spec", "spec", True)
    assert roles.split_target("Game") == ("Game", "Game", False)
    assert roles.split_target("the runner <~.runner.run_trials>")[0] == "the runner"
    asked = []

    def resolve(role, name, dotted):
        asked.append((role, name, dotted))
        return None if name.startswith("numpy") else f"pkg.{name}"

    text = roles.references(
        ":func:`~.runner.run_trials`, :class:`Game` and :class:`numpy.ndarray`", resolve)
    assert text == ("[`run_trials`][pkg.runner.run_trials], [`Game`][pkg.Game] and "
                    "`numpy.ndarray`")
    assert asked[0] == ("func", "runner.run_trials", True)


def test_a_doctest_outside_an_examples_section_becomes_a_code_block():
    roles = _roles()
    doc = "Summary.\n\n>>> 1 + 1\n2\n\nMore text."
    assert roles.doctest_blocks(doc).split("\n") == [
        "Summary.", "", "```pycon", ">>> 1 + 1", "2", "```", "", "More text."]
    # The numpy parser makes an Examples section's doctest code itself: left alone.
    examples = "Summary.\n\nExamples\n--------\n>>> 1 + 1\n2"
    assert roles.doctest_blocks(examples) == examples
    # ... as is one already fenced, and one after another section than Examples.
    fenced = "```python\n>>> 1\n```"
    assert roles.doctest_blocks(fenced) == fenced
    notes = "Notes\n-----\n    >>> 1\n    1"
    assert roles.doctest_blocks(notes).split("\n")[2:] == [
        "", "    ```pycon", "    >>> 1", "    1", "    ```"]


#: A small package for the resolver: a target written bare, relative (with dots), via
#: an import, as a method of the class, or outside the project.
PKG = {
    "__init__.py": '"""The package."""\nfrom pkg.core.game import Game\n__all__ = ["Game"]\n',
    "core/__init__.py": '"""Core."""\n',
    "core/game.py": (
        '"""Games."""\n__all__ = ["Game", "solve"]\n'
        "class Game:\n"
        '    """A game; see :meth:`payoff` and :attr:`cells`."""\n'
        "    cells = 1\n"
        '    def payoff(self):\n        """The payoff."""\n'
        '    def _private(self):\n        """Hidden."""\n'
        'def solve():\n    """Solve a :class:`Game`; see :func:`_helper`."""\n'
        'def _helper():\n    """A helper."""\n'),
    "batch/__init__.py": '"""Batch."""\n',
    "batch/runner.py": (
        '"""Runner."""\nimport numpy as np\nfrom pkg.core.game import Game as G\n'
        'def run_trials():\n    """Run."""\n'),
}


def _resolved(tmp_package):
    roles = _roles()
    resolver = roles.Resolver(tmp_package)
    runner = tmp_package["batch.runner"]
    game = tmp_package["core.game"]
    return roles, resolver, runner, game


def test_relative_targets_resolve_against_the_docstring_s_module_and_imports():
    griffe = pytest.importorskip("griffe")
    with griffe.temporary_visited_package("pkg", PKG) as pkg:
        roles, resolver, runner, game = _resolved(pkg)
        run = runner["run_trials"]
        # An import of the module: `G` is pkg.core.game.Game.
        assert resolver.resolve(run, "G") == "pkg.core.game.Game"
        # A bare name of the module, and a full path through the package's re-export.
        assert resolver.resolve(run, "run_trials") == "pkg.batch.runner.run_trials"
        assert resolver.resolve(run, "pkg.Game") == "pkg.core.game.Game"
        # A leading dot (Sphinx: any object whose path ends so), from another package.
        assert resolver.resolve(game["solve"], "runner.run_trials", True) == (
            "pkg.batch.runner.run_trials")
        assert resolver.resolve(game["solve"], "game.Game.payoff", True) == (
            "pkg.core.game.Game.payoff")
        # A method named from its class's docstring.
        assert resolver.resolve(game["Game"], "payoff") == "pkg.core.game.Game.payoff"
        # Another project's name: no target (inline code), imported or written in full.
        assert resolver.resolve(run, "np.ndarray") is None
        assert resolver.resolve(run, "numpy.random.Generator") is None
        assert resolver.resolve(run, "ValueError") is None
        # Found nowhere: a target in the module, which the strict build fails on.
        assert resolver.resolve(run, "no_such_thing") == "pkg.batch.runner.no_such_thing"


def test_a_reference_links_only_to_what_the_api_reference_renders():
    griffe = pytest.importorskip("griffe")
    with griffe.temporary_visited_package("pkg", PKG) as pkg:
        roles, resolver, runner, game = _resolved(pkg)
        shown = roles.documented(resolver, {"pkg": ["Game"], "pkg.core.game": ["Game", "solve"],
                                            "pkg.batch.runner": None})
        assert {"pkg.core.game.Game", "pkg.core.game.Game.payoff",
                "pkg.batch.runner.run_trials"} <= shown
        assert "pkg.core.game._helper" not in shown
        assert "pkg.core.game.Game._private" not in shown
        link = lambda path: roles.reference("x", path, resolver, shown)  # noqa: E731
        assert link("pkg.core.game.Game.payoff") == "[`x`][pkg.core.game.Game.payoff]"
        # A private helper has no entry: inline code; an attribute without a docstring
        # links to its class's entry.
        assert link("pkg.core.game._helper") == "`x`"
        assert link("pkg.core.game.Game.cells") == "[`x`][pkg.core.game.Game]"
        assert link(None) == "`x`"
        # A target found nowhere stays a reference (the build fails on it).
        assert link("pkg.core.game.nothing") == "[`x`][pkg.core.game.nothing]"


def test_every_role_of_the_rendered_docstrings_resolves():
    """What the strict build would fail on, without MkDocs: a role in a docstring the
    reference renders that names no object of the project nor of another one."""
    griffe = pytest.importorskip("griffe")
    roles = _roles()
    package = griffe.load("tavc_sched", docstring_parser="numpy", resolve_aliases=False)
    exports, modules = roles.api_plan()
    resolver = roles.Resolver(package, exports)
    shown = roles.documented(resolver, modules)
    broken, links = [], 0
    stack = [package]
    while stack:
        obj = stack.pop()
        stack += [m for m in obj.members.values() if not m.is_alias]
        if obj.docstring is None or obj.path not in shown:
            continue
        for match in roles.ROLE.finditer(obj.docstring.value):
            _, name, dotted = roles.split_target(match.group(2))
            path = resolver.resolve(obj, name, dotted)
            if path is not None and resolver.at(path) is None:
                broken.append(f"{obj.path}: {match.group(0)}")
            links += path is not None
    assert not broken, broken
    assert links > 300  # the docstrings cross-reference a lot: most become links


def test_the_site_s_hooks_and_extensions_are_configured():
    config = (DOCS.parent / "mkdocs.yml").read_text(encoding="utf-8")
    for script in sorted(DOCS.glob("*.py")):  # scripts, not pages of the site
        assert f"/{script.name}" in config, f"{script.name} not in exclude_docs"
    assert "- docs/site_hooks.py" in config
    assert "docs/griffe_roles.py:SphinxRoles" in config


def test_notebook_prompts_and_copy_buttons_are_kept_out_of_the_search():
    pytest.importorskip("mkdocs")  # the docs extra
    hooks = importlib.import_module("site_hooks")
    cell = ('<div class="jp-InputPrompt jp-InputArea-prompt">In [4]:</div>'
            '<div class="zeroclipboard-container"><span class="notice" hidden>Copied!</span>'
            '</div><div class="clipboard-copy-txt" id="cell-4">x = 1</div>'
            '<div class="highlight-ipynb hl-python"><pre>x = 1</pre></div>')
    out = hooks.exclude_from_search(cell)
    assert out.count("data-search-exclude") == 3
    assert '<div class="highlight-ipynb hl-python">' in out  # the code stays searchable


def test_check_site_options_are_described():
    check_site = importlib.import_module("check_site")
    options = [a for a in check_site.parser()._actions if a.option_strings != ["-h", "--help"]]
    assert {o.dest for o in options} == {"site", "shots", "browser"}
    assert all(o.help and len(o.help) > 20 for o in options)
