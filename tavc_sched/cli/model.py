"""``tavc validate``: read a toolkit file and report what it describes, or what is wrong;
``tavc convert``: write a problem file as the project's TOML model.

The file's kind (problem, scenario, network or sweep) is told by its top-level tables,
by the one rule in :func:`tavc_sched.model.kinds.file_kind`.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from tavc_sched.cli._args import dumps, out_file, plural

#: The line of ``tavc --help`` for ``convert`` (cli._COMMANDS holds the same).
CONVERT_HELP = "write a problem file (TOML or UPMSP-TWCT .xlsx) as the project's TOML model"


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``validate`` to the ``tavc`` command line."""
    p = sub.add_parser(
        "validate", help="check a problem, scenario, network or sweep file (TOML)",
        description="Read a problem model, scenario, queueing network or sweep file, check "
                    "every key, and say what it describes. The kind of file is told by its "
                    "tables: [sweep] sweep, [[stations]] network, [[circuits]]/extends "
                    "scenario, [[machines]] problem. An invalid file exits with status 2.")
    p.add_argument("file", help="TOML file (problem, scenario, network or sweep)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (on an invalid file: valid false, error, key)")
    p.set_defaults(func=_validate)
    c = sub.add_parser(
        "convert", help=CONVERT_HELP,
        description="Read a problem file -- the project's TOML model, or an instance workbook "
                    "of the public UPMSP-TWCT benchmark (.xlsx: sheets 'Weights' and "
                    "'Processing times'; needs pip install \"tavc-sched[benchmarks]\") -- and "
                    "write it as the project's TOML model (to --out, else to standard output).")
    c.add_argument("file", help="problem file (TOML or .xlsx)")
    c.add_argument("--out", metavar="FILE", type=out_file((".toml",)),
                   help="where to write the TOML model (default: standard output)")
    c.set_defaults(func=_convert)


def _problem_summary(path: str) -> dict[str, Any]:
    from tavc_sched.model import load_problem
    from tavc_sched.model.kinds import problem_uses

    problem = load_problem(path)
    holds, uses = problem_uses(problem)
    return {
        "name": problem.name,
        "machines": [m.name for m in problem.machines],
        "classes": {c.name: c.value for c in problem.classes},
        "jobs": [j.name for j in problem.jobs],
        "interaction": problem.interaction.kind,
        "interaction_dependent": not problem.is_classical,
        "spatially_classifiable": problem.is_sc,
        "allow_idle": problem.allow_idle,
        "description": problem.description,
        "holds": holds,
        "commands": uses,
        "_text": f"{plural(problem.m, 'machine')}, {plural(problem.K, 'class')}, {plural(problem.n, 'job')}, "
                 f"interaction {problem.interaction.kind!r}\n  {holds}",
    }


def _scenario_summary(path: str) -> dict[str, Any]:
    from tavc_sched.simulation.scenario import load_scenario

    sc = load_scenario(path)
    return {"name": sc.name, "circuits": list(sc.circuit_names), "robots": len(sc.robots),
            "description": sc.description,
            "_text": f"{plural(len(sc.circuit_names), 'circuit')}, {plural(len(sc.robots), 'robot')}"}


def _network_summary(path: str) -> dict[str, Any]:
    from tavc_sched.simulation.theory.mva import load_network

    net = load_network(path)
    return {"name": net.name, "stations": [st.name for st in net.stations],
            "classes": list(net.classes),
            "_text": f"{plural(len(net.stations), 'station')}, {plural(len(net.classes), 'class')}"}


#: ``tavc validate`` says, before it starts, how big a sweep of at least this many points
#: is: it builds and checks every point's scenario (about 0.6 ms a point), so 100,000
#: points take a minute and a gigabyte.
LARGE_SWEEP_POINTS = 1000


def _sweep_summary(path: str) -> dict[str, Any]:
    from tavc_sched.sweeps.spec import estimate_size, load_sweep

    size = estimate_size(path)  # from the axes alone: no point is built yet
    if size.points >= LARGE_SWEEP_POINTS:
        print(f"tavc validate: {path}: {size.text()}; building and checking every point's "
              "scenario ...", file=sys.stderr, flush=True)
    spec = load_sweep(path)
    size = type(size)(points=len(spec.points), trials=spec.trials, runs=size.runs)
    return {"name": spec.name, "points": len(spec.points), "trials": spec.trials,
            "runs_per_trial": size.runs, "total_trials": size.total,
            "description": spec.description, "_text": size.text()}


def _parameters_summary(path: str) -> dict[str, Any]:
    from tavc_sched.simulation.experiments.running import load_parameter_set

    sets = load_parameter_set(path)
    text = "; ".join(f"[{rule}] " + (", ".join(f"{k} = {v}" for k, v in table.items()) or "none")
                     for rule, table in sets.items())
    return {"overrides": sets, "_text": f"parameter set: {text}"}


def _experiment_summary(path: str) -> dict[str, Any]:
    from tavc_sched.simulation.experiments.spec import load_experiment

    spec = load_experiment(path)
    return {"name": spec.name, "runs": list(spec.runs), "main": spec.main,
            "control": spec.control, "trials": spec.trials, "predicted": spec.predicted,
            "claims": [c.kind for c in spec.claims],
            "_text": f"experiment {spec.name!r}: {plural(len(spec.own_runs), 'run')} (and "
                     f"{plural(len(spec.runs) - len(spec.own_runs), 'frozen twin')}), "
                     f"{plural(spec.trials, 'trial')}, {plural(len(spec.claims), 'claim')}"}


_SUMMARY = {"problem": _problem_summary, "scenario": _scenario_summary,
            "network": _network_summary, "sweep": _sweep_summary,
            "parameters": _parameters_summary, "experiment": _experiment_summary}


def _validate(args: argparse.Namespace) -> int:
    from tavc_sched._errors import ModelError
    from tavc_sched.model.kinds import file_kind

    try:
        kind = file_kind(args.file)
        summary = _SUMMARY[kind](args.file)
    except ModelError as exc:
        if not args.json:
            raise  # main() prints the one-line error and exits 2
        print(dumps({"file": args.file, "valid": False, "error": exc.reason,
                          "key": exc.key, "error_file": exc.file or args.file,
                          "message": str(exc)}))
        print(f"tavc validate: error: {exc}", file=sys.stderr)
        return 2
    text = summary.pop("_text")
    if args.json:
        print(dumps({"file": args.file, "valid": True, "kind": kind, **summary}))
        return 0
    print(f"{args.file}: valid {kind}")
    print(f"  {text}")
    if summary.get("description"):
        print(f"  {summary['description']}")
    return 0


def _convert(args: argparse.Namespace) -> int:
    from tavc_sched.model import load_problem
    from tavc_sched.model.io import dump_problem

    problem = load_problem(args.file)
    text = dump_problem(problem, args.out)
    if args.out is None:
        print(text, end="")
    else:
        print(f"{args.file}: {plural(problem.m, 'machine')}, {plural(problem.n, 'job')} -> {args.out}")
    return 0
