"""``tavc classify | solve | gantt | evaluate``: Part 1 (scheduling) on the command line."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

from tavc_sched._errors import ModelError
from tavc_sched.cli import _args

__all__ = ["register", "load_schedule"]


def load_schedule(problem: Any, path: str | Path) -> Any:
    """Read a schedule file (``docs/scheduling.md``): a ``[schedule]`` table of machine lists.

    Examples
    --------
    >>> import tempfile, os
    >>> from tavc_sched.scheduling.reductions import unrelated_problem
    >>> prob = unrelated_problem([[1.0, 2.0], [2.0, 1.0]])
    >>> with tempfile.NamedTemporaryFile("w", suffix=".toml", delete=False) as fh:
    ...     _ = fh.write('[schedule]\\nM1 = ["J1"]\\nM2 = [{ job = "J2", after = ["J1"] }]\\n')
    >>> load_schedule(prob, fh.name).sequences[1][0].after
    (0,)
    >>> os.unlink(fh.name)
    """
    from tavc_sched.model.kinds import read_toml
    from tavc_sched.scheduling.schedule import Schedule

    path = Path(path)
    data = read_toml(path)  # one rule for a directory, non-UTF-8 bytes and bad TOML
    unknown = set(data) - {"schedule"}
    if "schedule" not in data:
        raise ModelError(
            "expected a [schedule] table (machine name = [job names])",
            file=str(path),
            key="schedule",
        )
    if unknown:
        raise ModelError(
            f"unknown top-level keys {sorted(unknown)}; expected only [schedule]", file=str(path)
        )
    return Schedule.from_mapping(problem, data["schedule"], file=str(path))


#: :data:`tavc_sched.scheduling.gantt.SLICES_EXPLAINED`, spelled out so that building the
#: parser does not import the scheduling package (pandas); tests/scheduling/test_cli.py
#: checks that they agree.
SLICES_EXPLAINED = ("A1, A2, ...: the allocation slices, the intervals between dashed lines "
                    "over which the allocation (the job each machine processes, ∅ = idle) "
                    "stays the same; processing times, and so each job's rate of progress, "
                    "depend on the allocation.")

#: Exit status of `tavc solve` / `tavc gantt` when Ctrl-C stopped the search (128 + SIGINT).
EXIT_INTERRUPTED = 130


def _fmt(x: float) -> str:
    """A number for people: at most 2 decimals, no trailing zeros (``--json`` keeps all).

    Examples
    --------
    >>> _fmt(94581.28080000004), _fmt(44.0), _fmt(float("inf")), _fmt(-0.001), _fmt(1e24)
    ('94581.28', '44', 'inf', '0', '1e+24')
    """
    if not math.isfinite(x):
        return str(x)
    if abs(x) >= 1e15:  # beyond float's 15-16 digits a fixed format prints noise digits
        return f"{x:.15g}"
    text = f"{x:.2f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def _gap(result: Any) -> str:
    return "inf" if not math.isfinite(result.gap) else f"{100 * result.gap:.2f} %"


def _print_progress(p: Any) -> None:
    """One stderr line per report: incumbent, bound, gap and nodes."""
    gap = "inf" if not math.isfinite(p.gap) else f"{100 * p.gap:.2f} %"
    print(
        f"[{p.solver} {p.elapsed:6.1f} s] incumbent {_fmt(p.incumbent)}  bound {_fmt(p.bound)}  "
        f"gap {gap}  nodes {p.nodes}",
        file=sys.stderr,
        flush=True,
    )


def _print_evaluation(evaluation: Any) -> None:
    # Rounded for reading; `--json` has the exact times.
    print(evaluation.gantt().round(2).to_string(index=False))
    print()
    print("allocation slices:")
    print(evaluation.allocation_table().round(2).to_string(index=False))


def _need_jobs(problem: Any, path: str, verb: str) -> None:
    """Refuse a problem without jobs, saying what the file is instead (a game model)."""
    if problem.n == 0:
        from tavc_sched.model.kinds import problem_uses

        _, uses = problem_uses(problem)
        raise ModelError(f"the problem has no jobs to {verb}; it is a game/interaction "
                         f"model: use {', '.join(uses)}", file=str(path), key="jobs")


def _solve(args: argparse.Namespace) -> tuple[Any, Any, Any]:
    from tavc_sched.model import load_problem
    from tavc_sched.scheduling.semantics import evaluate
    from tavc_sched.scheduling.solvers import solve

    problem = load_problem(args.file)
    _need_jobs(problem, args.file, "schedule")
    progress = None if getattr(args, "quiet", False) else _print_progress
    result = solve(
        problem,
        args.solver,
        time_limit=args.time_limit,
        node_limit=args.node_limit,
        progress=progress,
    )
    evaluation = evaluate(problem, result.schedule) if result.schedule is not None else None
    return problem, result, evaluation


def _cmd_classify(args: argparse.Namespace) -> int:
    from tavc_sched.model import load_problem
    from tavc_sched.scheduling.classify import classify
    from tavc_sched.scheduling.solvers import choose_solver

    problem = load_problem(args.file)
    c = classify(problem)
    if args.json:
        print(
            json.dumps(
                {
                    "problem": problem.name,
                    "notation": c.notation,
                    "alpha": c.alpha,
                    "beta": c.beta,
                    "gamma": c.gamma,
                    "m": c.m,
                    "n": c.n,
                    "complexity": c.complexity,
                    "polynomial": c.polynomial,
                    "references": list(c.references),
                    "solver": c.solver,
                },
                ensure_ascii=False,
            )
        )
        return 0
    print(f"{problem.name}: {c.notation}   (m = {_args.plural(c.m, 'machine')}, "
          f"n = {_args.plural(c.n, 'job')})")
    print(f"complexity: {c.complexity}")
    print(f"references: {'; '.join(c.references)}")
    limited = choose_solver(problem, limited=True)
    print(f"solver 'auto' uses: {c.solver}"
          + (f" ({limited} with a time or node limit)" if limited != c.solver else ""))
    return 0


def _write_certificate(args: argparse.Namespace, problem: Any, result: Any) -> None:
    """Write ``--certificate`` for a proven result; for any other, say why none is written.

    The result itself (incumbent, bound, gap) is printed either way: a time limit or a
    Ctrl-C must not lose it, nor may a certificate claim what the search did not prove.
    """
    if getattr(result, "certificate", None) is None:
        why = (f"the search ended {result.status} (no proof of optimality)"
               if result.solver == "branch_price" else
               f"solver {result.solver!r} gives none; --solver branch_price does, for "
               "integer times")
        print(f"tavc solve: no certificate written to {args.certificate}: {why}",
              file=sys.stderr)
        return
    from tavc_sched._io import write_text
    from tavc_sched.scheduling.certificate import certificate

    write_text(args.certificate, json.dumps(certificate(problem, result)))


def _cmd_solve(args: argparse.Namespace) -> int:
    problem, result, evaluation = _solve(args)
    if args.write_schedule and result.schedule is not None:
        import tomli_w

        from tavc_sched._io import write_text

        write_text(args.write_schedule,
                   tomli_w.dumps({"schedule": result.schedule.to_mapping(problem)}))
    if args.certificate:
        _write_certificate(args, problem, result)
    status = EXIT_INTERRUPTED if result.status == "interrupted" else 0
    if args.json:
        out: dict[str, Any] = {"problem": problem.name, **result.to_dict()}
        if evaluation is not None:
            out.update(evaluation.to_dict())
        else:
            out.update({"schedule": {}, "completion_times": {}})
        print(json.dumps(out, ensure_ascii=False))
        return status
    print(
        f"{problem.name}: Σ w C = {_fmt(result.objective)}  [{result.status}, solver "
        f"{result.solver}, bound {_fmt(result.best_bound)}, gap {_gap(result)}, "
        f"{_args.plural(result.nodes, 'node')}, {result.runtime:.3f} s]"
    )
    if result.status == "optimal":
        print(f"optimal over: {result.schedule_class}")
    else:
        # Stopped early: the schedule is the best found, not a proven optimum.
        print(f"not proven optimal; the bound holds over: {result.schedule_class}")
    if evaluation is not None:
        print()
        _print_evaluation(evaluation)
    return status


def _cmd_gantt(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt

    problem, result, evaluation = _solve(args)
    if evaluation is None:
        raise ModelError(f"no schedule to draw (status {result.status})", file=str(args.file))
    from tavc_sched._io import save_figure

    fig = evaluation.figure(view=args.view)
    save_figure(fig, args.out, dpi=120)
    plt.close(fig)
    print(f"{problem.name}: Σ w C = {_fmt(result.objective)} [{result.status}] -> {args.out}")
    return EXIT_INTERRUPTED if result.status == "interrupted" else 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from tavc_sched.model import load_problem
    from tavc_sched.scheduling.semantics import evaluate

    problem = load_problem(args.file)
    # Without jobs the tables would print as "Empty DataFrame".
    _need_jobs(problem, args.file, "evaluate a schedule on")
    schedule = load_schedule(problem, args.schedule)
    try:
        evaluation = evaluate(problem, schedule)
    except ModelError as exc:
        raise ModelError(exc.reason, file=str(args.schedule), key=exc.key) from None
    if args.json:
        out = {"problem": problem.name, "objective": evaluation.objective,
               **evaluation.to_dict()}
        print(json.dumps(out, ensure_ascii=False))
        return 0
    print(
        f"{problem.name}: Σ w C = {_fmt(evaluation.objective)}, "
        f"makespan {_fmt(evaluation.makespan)}"
    )
    print()
    _print_evaluation(evaluation)
    return 0


def _solver_options(p: argparse.ArgumentParser) -> None:
    from tavc_sched.scheduling.solvers import SOLVERS

    p.add_argument("--solver", choices=SOLVERS, default="auto", help="exact solver (default: auto)")
    # Checked here so that the error names the flag (--time-limit nan, --node-limit 0).
    p.add_argument(
        "--time-limit", type=_args.positive_float, default=None, metavar="S",
        help="wall-clock limit in seconds (a number > 0)"
    )
    p.add_argument("--node-limit", type=_args.positive_int, default=None, metavar="N",
                   help="search-node limit (an integer >= 1)")
    p.add_argument(
        "--quiet", action="store_true", help="no progress lines on stderr (default: after 2 s)"
    )


def register(subparsers: Any) -> None:
    """Add ``classify``, ``solve``, ``gantt`` and ``evaluate`` to the ``tavc`` parser."""
    p = subparsers.add_parser("classify", help="α|β|γ class and known complexity of a problem file")
    p.add_argument("file", help="problem model file (TOML)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_classify)

    p = subparsers.add_parser(
        "solve",
        help="solve a problem file exactly (minimise Σ w C)",
        description=(
            "Solve exactly (minimise Σ w C). After 2 s a progress line (incumbent, bound, "
            "gap, nodes) goes to stderr once a second. Ctrl-C or --time-limit stops the "
            "search with the best schedule found, its bound and gap; exit status 130 after "
            "Ctrl-C, 0 after a time or node limit."
        ),
    )
    p.add_argument("file", help="problem model file (TOML, or a UPMSP-TWCT .xlsx instance)")
    _solver_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument(
        "--write-schedule",
        metavar="TOML",
        default=None,
        type=_args.out_file(("toml",)),
        help="also write the schedule in the format `tavc evaluate` reads",
    )
    p.add_argument(
        "--certificate",
        metavar="JSON",
        default=None,
        type=_args.out_file(("json",)),
        help="also write a certificate of optimality (branch and price, integer times): the "
             "schedule, its exact evaluation and the duals that prove the bound; recheck it "
             "with python -m tavc_sched.scheduling.certificate FILE",
    )
    p.set_defaults(func=_cmd_solve)

    p = subparsers.add_parser(
        "gantt", help="solve and draw the optimal schedule with allocation slices",
        description="Solve exactly (as tavc solve) and draw the schedule as a Gantt chart: "
                    "one bar per job, rows machines (--view machine) or jobs (--view job, "
                    "the paper's Fig. 1). " + SLICES_EXPLAINED + " A caption under the "
                    "chart lists each slice's interval and allocation.",
    )
    p.add_argument("file", help="problem model file (TOML)")
    _solver_options(p)
    p.add_argument("--out", required=True, metavar="PNG", type=_args.out_file(_args.IMAGE_EXTENSIONS),
                   help="image file to write (an extension matplotlib writes: .png, .pdf, .svg, ...)")
    p.add_argument(
        "--view", choices=("machine", "job"), default="machine", help="rows are machines or jobs"
    )
    p.set_defaults(func=_cmd_gantt)

    p = subparsers.add_parser("evaluate", help="evaluate a given schedule exactly (rate semantics)")
    p.add_argument("file", help="problem model file (TOML)")
    p.add_argument(
        "--schedule", required=True, metavar="TOML", help="schedule file ([schedule] table)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_evaluate)
