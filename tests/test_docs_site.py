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
