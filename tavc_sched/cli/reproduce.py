"""``tavc reproduce``: run every paper check, write ``DIR/report.md`` and the data behind it.

Each check's result is stored atomically under ``DIR/checks/<name>/`` with the settings
it ran with; a rerun with the same settings loads it instead of running it again, so an
interrupted reproduce resumes where it stopped (simulation trials resume trial by trial
through the runner's store under ``DIR/trials/``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
import traceback
from pathlib import Path
from typing import TYPE_CHECKING

from tavc_sched.cli import _args

if TYPE_CHECKING:
    import pandas as pd

#: Check modules in report order.
CHECKS = (
    "check_theorem1",
    "check_calibration",
    "check_table1",
    "check_table2",
    "check_table3",
    "check_table4",
    "check_learning",
    "check_baselines",
    "check_predictions",
    "check_tables5_6",
    "check_slots",
    "check_backends",
    "check_errata",
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reproduce", help="run every paper check and write a report")
    p.add_argument("--backend", choices=list(_args.BACKEND_NAMES), default="queueing")
    p.add_argument("--quick", action="store_true", help="fewer and shorter trials (about a minute)")
    p.add_argument("--out", default="reproduce-out", type=_args.out_dir(),
                   help="output directory (default: reproduce-out)")
    p.add_argument("--jobs", type=_args.jobs, default=None, help=_args.JOBS_HELP)
    p.add_argument("--only", nargs="+", metavar="CHECK", help="run only these checks")
    p.add_argument("--fresh", action="store_true", help="ignore stored results and run everything again")
    p.set_defaults(func=_reproduce)


def _modules(only: list[str] | None) -> list[str]:
    names = list(CHECKS)
    if only:
        unknown = [n for n in only if n not in names and f"check_{n}" not in names]
        if unknown:
            from tavc_sched._errors import TavcError

            raise TavcError(f"unknown check {unknown[0]!r}; known: {', '.join(names)}")
        names = [n for n in names if n in only or n.removeprefix("check_") in only]
    return names


def run_checks(ctx, names: list[str], *, fresh: bool = False, log=print) -> list:
    """Run (or load) the named checks and return their results."""
    from paper_checks._framework import CheckResult, Claim

    results = []
    for name in names:
        module = importlib.import_module(f"paper_checks.{name}")
        store = ctx.out / "checks" / module.NAME
        if not fresh and (store / "result.json").exists():
            stored = CheckResult.load(store)
            if stored.settings == ctx.settings():
                log(f"[{module.NAME}] stored result ({stored.runtime_s:.1f} s when run)")
                results.append(stored)
                continue
        log(f"[{module.NAME}] {module.TITLE} ...")
        start = time.perf_counter()
        try:
            result = module.run(ctx)
        except Exception as exc:  # a broken check is reported, not fatal for the others
            result = CheckResult(
                name=module.NAME,
                title=module.TITLE,
                claims=[Claim(module.TITLE, "the check runs", "-", f"error: {exc}", "no exception", "fail")],
                notes=[traceback.format_exc()],
                runtime_s=time.perf_counter() - start,
                settings=ctx.settings(),
            )
        else:
            result.save(store)
        log(f"[{module.NAME}] {len(result.claims)} claims, {len(result.failed)} failed, {result.runtime_s:.1f} s")
        results.append(result)
    return results


def summary_frame(results: list) -> pd.DataFrame:
    """One row per claim over all checks."""
    import pandas as pd

    rows = []
    for r in results:
        for c in r.claims:
            rows.append(
                {
                    "check": r.name,
                    "source": c.source,
                    "claim": c.statement,
                    "paper": c.paper,
                    "ours": c.ours,
                    "criterion": c.criterion,
                    "verdict": c.verdict + ("" if c.must_hold or c.verdict != "fail" else " (not required)"),
                }
            )
    return pd.DataFrame(rows)


def _md_table(frame: pd.DataFrame) -> str:
    cols = list(frame.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in frame.iterrows():
        cells = [str(v).replace("|", "\\|").replace("\n", " ") for v in row]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_report(ctx, results: list) -> Path:
    """Write ``report.md`` (summary, one section per check, figures) and the data CSVs."""
    import pandas as pd

    data_dir = ctx.out / "data"
    data_dir.mkdir(parents=True, exist_ok=True)
    parts = [
        "# tavc-sched: the paper's claims, reproduced",
        "",
        f"Backend: `{ctx.backend}`; {'quick run (fewer, shorter trials)' if ctx.quick else 'the paper trial counts and durations'}; seed {ctx.seed}.",
        "Verdicts: `pass`/`fail` for claims the paper makes, `erratum` for a confirmed error of the "
        "paper, `info` for a figure reported without a criterion.",
        "",
        "## Summary",
        "",
    ]
    summary = summary_frame(results)
    summary.to_csv(data_dir / "summary.csv", index=False)
    parts.append(_md_table(summary) if len(summary) else "(no claims)")
    for r in results:
        parts += ["", f"## {r.title}", "", f"Check `{r.name}`, {r.runtime_s:.1f} s.", ""]
        claims = pd.DataFrame(
            [{"claim": c.statement, "paper": c.paper, "ours": c.ours, "criterion": c.criterion, "verdict": c.verdict} for c in r.claims]
        )
        if len(claims):
            parts.append(_md_table(claims))
        for key, frame in r.tables.items():
            frame.to_csv(data_dir / f"{r.name}__{key}.csv", index=False)
            parts += ["", f"**{key}**", "", _md_table(frame.round(4) if hasattr(frame, "round") else frame)]
        for caption, path in r.figures.items():
            rel = Path(path)
            for base in (ctx.out.resolve(), Path.cwd() / ctx.out):
                try:
                    rel = Path(path).resolve().relative_to(base)
                    break
                except ValueError:
                    continue
            parts += ["", f"![{caption}]({rel.as_posix()})", "", f"*{caption}*"]
        for note in r.notes:
            parts += ["", "> " + note.replace("\n", "\n> ")]
    report = ctx.out / "report.md"
    tmp = report.with_suffix(".md.tmp")
    tmp.write_text("\n".join(parts) + "\n", encoding="utf-8")
    tmp.replace(report)
    return report


def _reproduce(args: argparse.Namespace) -> int:
    import matplotlib
    import pandas as pd

    matplotlib.use("Agg")
    from paper_checks._framework import Context

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(out=out, quick=args.quick, backend=args.backend, jobs=args.jobs)
    start = time.perf_counter()
    results = run_checks(ctx, _modules(args.only), fresh=args.fresh, log=lambda s: print(s, file=sys.stderr))
    report = write_report(ctx, results)
    summary = summary_frame(results)
    with pd.option_context("display.max_colwidth", 48, "display.width", 200):
        print(summary[["check", "source", "claim", "verdict"]].to_string(index=False))
    failed = [c for r in results for c in r.failed]
    print(f"\n{len(summary)} claims, {len(failed)} failed; report: {report} ({time.perf_counter() - start:.0f} s)")
    return 1 if failed else 0
