"""``tavc reproduce``: run every paper check and write ``DIR/report.md`` with the data behind it.

The checks, their store and the report writer live in ``paper_checks.report`` (the
application); this module only parses arguments, calls it and prints the tally. The
toolkit does not know this command: ``paper_checks`` adds it to ``tavc`` through the
``tavc_sched.commands`` entry point (``pyproject.toml``), as any package can add one
(:data:`tavc_sched.cli.PLUGIN_GROUP`). Importing this module stays cheap (``tavc
--help`` reads :data:`HELP`): the checks are imported when the command runs.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tavc_sched.cli import _args
from tavc_sched.simulation.batch._interrupt import interruptible

#: The report's names of the checks (``--only`` takes these); kept here so that the parser
#: does not import the checks.
CHECK_NAMES = ("theorem1", "calibration", "table1", "table2", "table3", "table4", "learning",
               "replication", "baselines", "predictions", "tables5_6", "slots", "backends",
               "errata")

#: Seed of the deterministic checks when --seed is not given.
DEFAULT_SEED = 20040501

#: The command's line in ``tavc --help``.
HELP = "run every paper check and write a report"


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``reproduce`` to the ``tavc`` command line."""
    p = sub.add_parser(
        "reproduce", help=HELP,
        description="Run every check of the paper's tables and claims, each beside the paper's "
                    "figure, and write DIR/report.md with its tables and figures. Finished "
                    "checks and trials are stored, so a rerun resumes. Exit status 0 when the "
                    "report is complete, whatever the verdicts (1 with --strict if a required "
                    "claim failed; 3 if a check crashed).")
    p.add_argument("--backend", choices=list(_args.BACKEND_NAMES), default="queueing",
                   help="simulation backend of the experiments (default: queueing)")
    p.add_argument("--quick", action="store_true",
                   help="fewer and shorter trials (the verdicts have less power)")
    p.add_argument("--out", type=_args.out_dir(), default=None,
                   help="output directory (default: reproduce-out, or reproduce-quick with --quick)")
    p.add_argument("--jobs", type=_args.jobs, default=None, help=_args.JOBS_HELP)
    p.add_argument("--only", nargs="+", metavar="CHECK", choices=CHECK_NAMES,
                   help=f"run only these checks: {', '.join(CHECK_NAMES)} (by default all "
                        "but backends, which runs the spatial backend: it runs with --backend "
                        "spatial or when named here)")
    p.add_argument("--seed", type=_args.seed, default=None,
                   help="a fresh seed set, a non-negative integer (default: the scenarios' own "
                        "seeds; see tavc experiment --seed)")
    p.add_argument("--fresh", action="store_true",
                   help="ignore stored results and run everything again (also replaces a "
                        "directory written with another configuration)")
    p.add_argument("--strict", action="store_true",
                   help="exit 1 if a claim the paper makes (a required claim) fails")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr, no claim table")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object on stdout instead of the claim table and tally: "
                        "the tally, each check's verdict counts and runtime, the report's path "
                        "(keys in docs/experiments.md)")
    p.set_defaults(func=_reproduce)


def _out(args: argparse.Namespace) -> Path:
    return Path(args.out or ("reproduce-quick" if args.quick else "reproduce-out"))


@interruptible(lambda args: f"finished checks and trials are kept in {_out(args)}, run the same "
                            "command again to resume")
def _reproduce(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    from paper_checks._framework import Context
    from paper_checks.report import claims_text, reproduce, tally

    out = _out(args)
    ctx = Context(out=out, quick=args.quick, backend=args.backend, jobs=args.jobs,
                  seed=DEFAULT_SEED if args.seed is None else args.seed, run_seed=args.seed,
                  quiet=args.quiet)
    log = (lambda s: None) if args.quiet else None
    results, report, total = reproduce(ctx, only=args.only, fresh=args.fresh, log=log)
    counts = tally(results)
    if args.json:
        print(_args.dumps(summary_json(results, counts, report, total)))
    else:
        if not args.quiet:
            import shutil

            print(claims_text(results, width=min(100, shutil.get_terminal_size().columns)))
            print()
        print(f"{_args.plural(sum(counts.values()), 'claim')}: "
              + ", ".join(f"{n} {k}" for k, n in counts.items()))
        print(f"report: {report} ({total:.0f} s)")
    if counts["error"]:
        print("tavc reproduce: a check crashed (verdict 'error'; its traceback is in the report); "
              "please report it", file=sys.stderr)
        return 3
    return 1 if args.strict and counts["fail"] else 0


def summary_json(results: Sequence[Any], counts: dict[str, int], report: Path,
                 total_s: float) -> dict[str, Any]:
    """What ``tavc reproduce --json`` prints: the tally and one record per check.

    Keys: ``claims`` (how many), ``tally`` (verdict -> count, as the text's last lines),
    ``checks`` (per check in report order: ``name``, ``title``, ``verdicts`` with the same
    keys as ``tally``, ``runtime_s``), ``report`` (the path of ``report.md``) and
    ``runtime_s`` (the whole run, seconds).

    Examples
    --------
    >>> from paper_checks._framework import CheckResult, Claim
    >>> r = CheckResult("x", "X", [Claim("s", "a", "-", "-", "-", "pass")], runtime_s=1.5)
    >>> out = summary_json([r], {"pass": 1, "fail": 0}, Path("out/report.md"), 2.0)
    >>> out["checks"][0]["verdicts"]["pass"], out["report"], out["claims"]
    (1, 'out/report.md', 1)
    """
    from paper_checks.report import tally

    return {
        "claims": sum(counts.values()),
        "tally": dict(counts),
        "checks": [{"name": r.name, "title": r.title, "verdicts": tally([r]),
                    "runtime_s": r.runtime_s} for r in results],
        "report": str(report),
        "runtime_s": total_s,
    }
