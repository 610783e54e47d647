"""The pages of the documentation site that are generated when it is built.

Run by mkdocs-gen-files (``mkdocs.yml``); nothing it writes is committed, so no page can
go stale:

* ``api/``: the API reference, one page per public module of ``tavc_sched.model``,
  ``scheduling``, ``games``, ``simulation`` and ``sweeps``, its members those of the
  module's ``__all__`` (mkdocstrings renders them from the docstrings);
* ``cli.md``: every ``tavc`` command's ``--help``, from the argparse parser itself;
* ``examples/*.py``: the four jupytext examples, executed by mkdocs-jupyter;
* ``reproducing.md``: the tally and the per-table verdicts of a ``tavc reproduce``
  report (``$TAVC_DOCS_REPORT``, else ``reproduce-out/``, else a ``--quick`` run made
  now into ``.docs-cache/``);
* ``img/gen/``: the landing page's figures of Table 5's response graph and a Gantt chart;
* ``SUMMARY.md``: the navigation.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import mkdocs_gen_files

sys.path.insert(0, str(Path(__file__).resolve().parent))
from api_plan import PACKAGES, api_members, lazy_members, public_modules, target  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
#: The guides, in reading order: (title, file in docs/).
GUIDES = (
    ("Concepts", "concepts.md"),
    ("Model files", "model-format.md"),
    ("Scenario files", "scenario-format.md"),
    ("Scheduling", "scheduling.md"),
    ("Games and slot values", "games.md"),
    ("Equilibria of a scenario", "equilibria.md"),
    ("Mean value analysis", "mva.md"),
    ("Learners", "learning.md"),
    ("The paper's experiments", "experiments.md"),
    ("The spatial backend", "spatial.md"),
    ("Parameter sweeps", "sweeps.md"),
    ("Learning environments (PettingZoo)", "envs.md"),
    ("Architecture", "architecture.md"),
)
#: Help text is wrapped at this width whatever the terminal (a stable page).
HELP_COLUMNS = "88"


def api_page(module_name: str) -> str:
    """The module's docstring, then its ``__all__`` members (all public ones if none).

    A top-level package's lazily exported names are listed as links to the modules that
    define them. A subpackage whose names are lazy aliases of one of its modules (kept
    for the module paths from before the split) shows its docstring only: that module's
    page documents the names.
    """
    members = api_members(module_name)
    lazy = lazy_members(module_name)
    lines = [f"# `{module_name}`", "", f"::: {module_name}", "    options:",
             "      show_root_heading: false"]
    if members is not None:
        lines.append("      members: " + (json.dumps(members) if not lazy else "false"))
    lines.append("")
    if lazy and module_name.count(".") == 1:
        lines += ["## Names", "", "Importable from here; each is documented where it is "
                  "defined.", ""]
        lines += [f"- [`{n}`][{target(module_name, n)}]" for n in members]
    return "\n".join(lines) + "\n"


def write_api() -> list[tuple[str, str]]:
    nav = []
    for package in PACKAGES:
        for name in public_modules(package):
            path = "api/" + name.removeprefix("tavc_sched.").replace(".", "/") + ".md"
            if name == f"tavc_sched.{package}":
                path = f"api/{package}/index.md"
            with mkdocs_gen_files.open(path, "w") as fh:
                fh.write(api_page(name))
            nav.append((name, path))
    return nav


def write_cli() -> None:
    os.environ["COLUMNS"] = HELP_COLUMNS
    from tavc_sched.cli import build_parser

    parser = build_parser()
    sub = parser._subparsers._group_actions[0]  # argparse keeps its subparsers here
    out = ["# Command-line reference", "",
           "Every `tavc` command with its options, generated from the command line's own "
           "parser when this site was built.", "", "```text", parser.format_help().rstrip(),
           "```", ""]
    for name, command in sub.choices.items():
        out += [f"## `tavc {name}`", "", "```text", command.format_help().rstrip(), "```", ""]
    with mkdocs_gen_files.open("cli.md", "w") as fh:
        fh.write("\n".join(out))


def write_examples() -> list[tuple[str, str]]:
    nav = []
    for path in sorted((ROOT / "examples").glob("*.py")):
        with mkdocs_gen_files.open(f"examples/{path.name}", "w") as fh:
            fh.write(path.read_text(encoding="utf-8"))
        title = path.stem.split("_", 1)[1].replace("_", " ").capitalize()
        nav.append((title, f"examples/{path.name}"))
    return nav


def report_dir() -> Path:
    """The report the reproduce page shows (see the module docstring)."""
    given = os.environ.get("TAVC_DOCS_REPORT")
    if given:
        path = Path(given)
        if not (path / "report.md").is_file():
            raise SystemExit(f"TAVC_DOCS_REPORT={given}: no report.md there")
        return path
    default = ROOT / "reproduce-out"
    if (default / "report.md").is_file():
        return default
    cache = ROOT / ".docs-cache" / "reproduce-quick"
    subprocess.run([sys.executable, "-m", "tavc_sched.cli", "reproduce", "--quick", "--quiet",
                    "--out", str(cache)], check=True, cwd=ROOT)
    return cache


def write_reproducing() -> None:
    from paper_checks._framework import CheckResult

    where = report_dir()
    text = (where / "report.md").read_text(encoding="utf-8")
    head, _, rest = text.partition("## What the algorithm reproduces, table by table")
    tables, _, _ = rest.partition("\n## ")
    head_lines = head.splitlines()[2:]  # below the report's own title
    rows = ["| check | claims | pass | fail | fail (not required) | erratum | info | error |",
            "|---|---|---|---|---|---|---|---|"]
    for store in sorted((where / "checks").iterdir()):
        if not (store / "result.json").is_file():
            continue
        r = CheckResult.load(store)
        count = {v: 0 for v in ("pass", "fail", "optional", "erratum", "info", "error")}
        for c in r.claims:
            count["optional" if c.verdict == "fail" and not c.must_hold else c.verdict] += 1
        rows.append(f"| {r.name} | {len(r.claims)} | " + " | ".join(str(n) for n in count.values())
                    + " |")
    page = ["# Reproducing the paper", "",
            "`tavc reproduce` runs every check of `paper_checks/` and writes a report; this "
            "page is generated from such a report when the site is built "
            f"(here: `{where.relative_to(ROOT) if where.is_relative_to(ROOT) else where}`). "
            "Run it yourself with `tavc reproduce --out reproduce-out` (about a minute; "
            "`--quick` in about 20 s).", "",
            "## The run", "", *head_lines, "",
            "## Per check", "", *rows, "",
            "## What the algorithm reproduces, table by table", "", tables.strip(), ""]
    with mkdocs_gen_files.open("reproducing.md", "w") as fh:
        fh.write("\n".join(page))


def write_figures() -> None:
    """The landing page's figures of the scheduling and games parts, drawn now."""
    from tavc_sched._plot import pyplot
    from tavc_sched.games import game_from_problem
    from tavc_sched.games.response_graph import draw_response_graph
    from tavc_sched.model import load_problem, model_path
    from tavc_sched.scheduling.semantics import evaluate
    from tavc_sched.scheduling.solvers import solve

    plt = pyplot()
    problem = load_problem(model_path("teaching/idling.toml"))
    fig = evaluate(problem, solve(problem).schedule).figure(view="machine")
    with mkdocs_gen_files.open("img/gen/idling_gantt.png", "wb") as fh:
        fig.savefig(fh, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(4, 3.5))
    draw_response_graph(game_from_problem(load_problem(model_path("paper/table5.toml")),
                                          payoff="cost"), "better", ax)
    ax.set_title("Table 5: better responses")
    with mkdocs_gen_files.open("img/gen/table5_response.png", "wb") as fh:
        fig.savefig(fh, format="png", dpi=90, bbox_inches="tight")
    plt.close(fig)
    # The shipped sweep's heatmaps (recomputed with the sweep, so copied, not duplicated).
    heatmaps = ROOT / "models" / "sweeps" / "vacancy_chains_heatmaps.png"
    with mkdocs_gen_files.open("img/gen/vacancy_chains_heatmaps.png", "wb") as fh:
        fh.write(heatmaps.read_bytes())


def write_nav(api: list[tuple[str, str]], examples: list[tuple[str, str]]) -> None:
    lines = ["* [Home](index.md)", "* [Tutorial](tutorial.md)", "* Guides"]
    lines += [f"    * [{title}]({path})" for title, path in GUIDES]
    lines += ["* Examples"] + [f"    * [{title}]({path})" for title, path in examples]
    lines += ["* [Reproducing the paper](reproducing.md)", "* [Command line](cli.md)",
              "* API reference"]
    for package in PACKAGES:
        lines.append(f"    * [tavc_sched.{package}](api/{package}/index.md)")
        lines += [f"        * [{name.removeprefix(f'tavc_sched.{package}.')}]({path})"
                  for name, path in api if name != f"tavc_sched.{package}"
                  and name.startswith(f"tavc_sched.{package}.")]
    with mkdocs_gen_files.open("SUMMARY.md", "w") as fh:
        fh.write("\n".join(lines) + "\n")


def main() -> None:
    api = write_api()
    write_cli()
    examples = write_examples()
    write_reproducing()
    write_figures()
    write_nav(api, examples)


main()
