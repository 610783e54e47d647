"""``tavc simulate`` and ``tavc experiment``: run scenarios and the paper's experiments.

``tavc simulate FILE`` runs trials of a scenario file and prints the state-time
distribution over its stable period, the modal state, the performance and the number of
traversals; ``tavc experiment NAME`` runs one of the paper's experiments with its
controls and statistics (``tavc experiment list`` names them). ``--json`` prints one JSON
object whose keys ``state_time_distribution``, ``modal_state``, ``performance`` and
``traversals`` are public interface (see ``docs/experiments.md``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from tavc_sched.cli import _args
from tavc_sched.simulation.batch._interrupt import interruptible, kept_message


def _kept(args: argparse.Namespace) -> str:
    return kept_message(args.out)


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=list(_args.BACKEND_NAMES), default="queueing",
                   help="simulation backend (default: queueing)")
    p.add_argument("--trials", type=_args.positive_int, help="number of trials")
    p.add_argument("--hours", type=_args.positive_float, help="length of each trial in hours")
    p.add_argument("--jobs", type=_args.jobs, help=_args.JOBS_HELP)
    p.add_argument("--out", type=_args.out_dir(),
                   help="directory for resumable trial logs and results (rerun to resume); "
                        "without it nothing is stored, and Ctrl-C (exit 130) keeps nothing")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


#: ``tavc_sched.simulation.experiments.running.PARAMETER_SETS``, spelled out so that building the
#: parser does not import the simulator (tests/test_cli_startup.py checks they agree).
PARAMETER_SETS = ("paper", "paper-horizon", "working")


def register(subparsers: Any) -> None:
    """Add ``simulate`` and ``experiment`` to the ``tavc`` command line."""
    p = subparsers.add_parser(
        "simulate", help="simulate trials of a scenario file",
        description="Run trials of a scenario and report its state-time distribution "
                    "(stable period), modal state, performance and traversals.")
    p.add_argument("file", type=Path, help="scenario TOML file")
    _common(p)
    p.add_argument("--seed", type=_args.seed,
                   help="root seed, a non-negative integer (default: the scenario's seed)")
    p.set_defaults(func=_simulate, trials=None)

    e = subparsers.add_parser(
        "experiment", help="run one of the paper's experiments",
        description="Run one of the paper's experiments with its controls and statistics; "
                    "NAME 'list' lists them.")
    e.add_argument("name", help="experiment name, an experiment file (models/experiments/"
                                "*.toml is the format), or 'list'")
    _common(e)
    e.add_argument("--parameters", choices=PARAMETER_SETS, default="paper",
                   help="the learners' parameters: the paper's as printed (default), "
                        "paper-horizon (the paper's, trained longer: models/parameters/"
                        "paper-horizon.toml) or the "
                        "working set chosen by the vacancy-chain sweep (docs/learning.md)")
    e.add_argument("--seed", type=_args.seed,
                   help="a fresh seed set, a non-negative integer: every run's root seed becomes "
                        "[SEED, its scenario's seed] (default: the scenarios' own seeds)")
    e.add_argument("--curve", action="store_true",
                   help="a learning curve: the experiment at several training horizons "
                        "(--horizons), learning against frozen twins and random with 90 %% "
                        "bands, and the horizon from which each claim holds; with --out, "
                        "writes DIR/NAME/curve/ (CSV, JSON, PNG)")
    e.add_argument("--horizons", type=_args.positive_float, nargs="+", metavar="H",
                   help="training horizons of --curve or --replicate in hours (--curve's "
                        "default 10 20 30 50 100)")
    e.add_argument("--replicate", type=_args.positive_int, metavar="K",
                   help="the replication probability: run the experiment on K independent "
                        "seed sets (--seed S gives the sets S, S+1, ..., default 1000000 on) at "
                        "--hours H or at each of --horizons, and report per claim the fraction "
                        "of sets on which it holds with its 90 %% Clopper-Pearson interval; "
                        "with --out, resumable and written to DIR/NAME/replication/")
    e.add_argument("--scheduler", metavar="ADDRESS",
                   help="with --replicate: address of a running Dask scheduler, e.g. "
                        "tcp://host:8786, whose workers run the trials (default: local "
                        "processes, --jobs)")
    e.add_argument("--figure", type=_args.out_file(_args.IMAGE_EXTENSIONS), metavar="FILE",
                   help="with --replicate: write the replication probability against the "
                        "training horizon to FILE (png, pdf, svg ...)")
    e.set_defaults(func=_experiment)


def _progress(args: argparse.Namespace) -> bool:
    return not args.quiet


@interruptible(_kept)
def _simulate(args: argparse.Namespace) -> int:
    from tavc_sched.simulation.batch.runner import run_trials
    from tavc_sched.simulation.experiments.running import run_summary, stable_window
    from tavc_sched.simulation.scenario import load_scenario

    scenario = load_scenario(args.file)  # names a missing file, a directory, bad bytes
    trials = 1 if args.trials is None else args.trials
    warned = _warn_too_short("simulate", [scenario], args.hours)
    logs = run_trials(scenario, trials=trials, seed=args.seed, backend=args.backend,
                      hours=args.hours, jobs=args.jobs, out=args.out,
                      progress=_progress(args))
    window = stable_window(scenario, args.hours)
    _warn_no_traversals("simulate", {scenario.name: logs}, args.hours or scenario.hours,
                        warned=warned)
    summary = run_summary(logs, window)
    summary = {"scenario": scenario.name, "backend": args.backend, **summary}
    if args.json:
        print(_args.dumps(summary, indent=1))
        return 0
    print(f"{scenario.name}: {_args.plural(trials, 'trial')}, {args.backend} backend, "
          f"stable period {window[0]:g}-{window[1]:g} h")
    print(_state_table(summary["state_time_distribution"]))
    print(_footer(summary))
    return 0


def shortest_traversal(scenario: Any) -> tuple[float, float, float] | None:
    """A lower bound on the time of one traversal: ``(seconds, metres, metres per second)``.

    Every traversal covers at least one source-to-sink leg of its circuit, and no robot is
    faster than the fastest of the scenario's (those present at the start and those its
    events add), so no traversal completes sooner than the shortest leg at that speed.
    ``None`` for a scenario without circuits or robots.

    Examples
    --------
    >>> from tavc_sched.model import model_path
    >>> from tavc_sched.simulation.scenario import load_scenario
    >>> s, d, v = shortest_traversal(load_scenario(model_path("scenarios/base.toml")))
    >>> round(d, 2), v, round(s, 1)
    (4.53, 0.25, 18.1)
    """
    import math

    speeds = [r.speed for r in scenario.robots]
    speeds += [e.speed for e in scenario.events if getattr(e, "speed", None)]
    if not speeds or not scenario.circuits:
        return None
    metres = min(math.dist(c.source, c.sink) for c in scenario.circuits)
    speed = max(speeds)
    return metres / speed, metres, speed


def _scenarios(spec: Any) -> list[Any]:
    """The scenarios of an experiment's own runs (their twins run the same files)."""
    from tavc_sched.simulation.scenario import load_scenario

    return [load_scenario(spec.scenario_path(run)) for run in spec.own_runs]


def _warn_too_short(command: str, scenarios: list[Any], hours: float | None) -> bool:
    """Warn on stderr when ``hours`` is shorter than one traversal of a scenario (and
    say whether it did).

    Not refused: the run is well defined (its table is the starting state and its
    performance 0), a short run is a smoke test, and the queueing backend's random leg
    times do not bound a traversal from below as geometry does.
    """
    for scenario in scenarios:
        hours_here = scenario.hours if hours is None else hours
        bound = shortest_traversal(scenario)
        if bound is None or hours_here * 3600.0 >= bound[0]:
            continue
        seconds, metres, speed = bound
        print(f"tavc {command}: warning: a trial of {hours_here:g} h is shorter than one "
              f"traversal of {scenario.name} at the robots' speed ({metres:.3g} m from "
              f"source to sink at {speed:g} m/s: {seconds:.3g} s = {seconds / 3600:.3g} h): "
              "few or no traversals can complete, so the state table shows the starting "
              "state and the performance is 0; give a longer --hours", file=sys.stderr)
        return True
    return False


def _warn_no_traversals(command: str, logs: dict[str, list[Any]], hours: float | None,
                        *, warned: bool = False) -> None:
    """Warn on stderr when trials completed no traversal at all (unless ``warned``
    before the run, by :func:`_warn_too_short`)."""
    empty = {run: (sum(1 for log in run_logs if len(log.traversals) == 0), len(run_logs))
             for run, run_logs in logs.items()}
    empty = {run: counts for run, counts in empty.items() if counts[0]}
    if warned or not empty:
        return
    each = "" if hours is None else f" ({hours:g} h each)"
    print(f"tavc {command}: warning: trials{each} that completed no traversal: "
          + "; ".join(f"{run} {n} of {total}" for run, (n, total) in empty.items())
          + ": no robot delivered or learned in them, so their figures say nothing; give "
          "a longer --hours", file=sys.stderr)


def _state_table(dist: dict[str, dict[str, float | None]], **columns: dict[str, Any]) -> str:
    import pandas as pd

    frame = pd.DataFrame(
        {"mean %": {s: v["mean"] for s, v in dist.items()},
         "sd %": {s: v["sd"] for s, v in dist.items()}})
    for name, values in columns.items():
        frame[name] = pd.Series(values)
    frame.index.name = "state"
    return frame.to_string(float_format=lambda x: f"{x:.1f}", na_rep="-")


def _footer(summary: dict[str, Any]) -> str:
    perf = summary["performance"]
    sd = "-" if perf["sd"] is None else f"{perf['sd']:.0f}"
    return (f"modal state: {summary['modal_state']}\n"
            f"performance: {perf['mean']:.0f} +- {sd} value-weighted deliveries per hour\n"
            f"traversals per trial: {summary['traversals']:.0f}")


@interruptible(_kept)
def _experiment(args: argparse.Namespace) -> int:
    from tavc_sched.simulation.experiments.running import EXPERIMENTS, run_experiment
    from tavc_sched.simulation.experiments.spec import experiment_spec

    if args.name == "list":
        import pandas as pd

        rows = [{"name": e.name, "trials": e.trials, "paper": e.paper, "title": e.title}
                for e in EXPERIMENTS.values()]
        if args.json:
            print(_args.dumps(rows, indent=1))
        else:
            print(pd.DataFrame(rows).to_string(index=False))
        return 0
    from tavc_sched._errors import ModelError

    if args.replicate is not None:
        return _replicate(args)
    for flag in ("scheduler", "figure"):
        if getattr(args, flag) is not None:
            raise ModelError(f"--{flag} goes with --replicate", key=f"--{flag}")
    if args.curve:
        return _curve(args)
    if args.horizons:
        raise ModelError("--horizons goes with --curve or --replicate", key="--horizons")
    spec = experiment_spec(args.name)  # a name or a file: errors name the file and key
    warned = args.hours is not None and _warn_too_short("experiment", _scenarios(spec),
                                                        args.hours)
    result = run_experiment(spec, backend=args.backend, trials=args.trials,
                            hours=args.hours, jobs=args.jobs, out=args.out,
                            progress=_progress(args), parameters=args.parameters,
                            seed=args.seed)
    _warn_no_traversals("experiment", result.logs, args.hours, warned=warned)
    if args.out is not None:
        result.save(Path(args.out) / spec.name)
    else:
        print("tavc experiment: results not stored: add --out DIR to keep them and to resume",
              file=sys.stderr)
    data = result.to_json()
    if args.json:
        print(_args.dumps(data, indent=1))
        return 0
    print(_experiment_text(result, data, args.backend))
    if args.out is not None:
        print(f"\ntables and figures in {Path(args.out) / spec.name}", file=sys.stderr)
    return 0


#: The width ``tavc experiment`` keeps its text within (a terminal's).
WIDTH = 100


def _wrapped(text: str, indent: str = "", first: str | None = None) -> str:
    """``text`` wrapped at :data:`WIDTH`, continuation lines indented by ``indent``."""
    import textwrap

    return textwrap.fill(text, WIDTH, initial_indent=indent if first is None else first,
                         subsequent_indent=indent, break_on_hyphens=False)


def _head(spec: Any, *, trials: int, backend: str, runtime_s: float) -> str:
    """The first line of an experiment's text: its title, the paper's table or figure
    when the file names one (no empty parentheses otherwise), trials, backend, time."""
    from tavc_sched._text import titled

    return (f"{titled(spec.title, spec.paper)}; {_args.plural(trials, 'trial')} per run, "
            f"{backend} backend, {runtime_s:.1f} s")


def _experiment_text(result: Any, data: dict[str, Any], backend: str) -> str:
    """An experiment's result for people, within :data:`WIDTH` columns: the state table,
    the learning effect, then one block per claim (its state, verdict, expectation and
    observation)."""
    spec = result.spec
    head = _head(spec, trials=data["trials"], backend=backend, runtime_s=data["runtime_s"])
    control = data["runs"][spec.control]["state_time_distribution"]
    lines = [_wrapped(head), "", _wrapped(
        f"state-time distribution of {spec.main} (stable period {data['window_hours'][0]:g}-"
        f"{data['window_hours'][1]:g} h), random control {spec.control} and binomial "
        "baseline:"),
        _state_table(data["state_time_distribution"],
                     **{"random %": {s: v["mean"] for s, v in control.items()},
                        "random sd": {s: v["sd"] for s, v in control.items()},
                        "binomial %": data["baseline"]}),
        _footer(data)]
    effects = data.get("learning_effect", {})
    if effects:
        from tavc_sched.simulation.analysis.stats import p_text

        test = next(iter(effects.values()))["test"]
        lines += ["", _wrapped(f"learning effect ({spec.main} against its frozen twin, same "
                               f"seeds, α = 0; {test}):")]
        lines += [_wrapped(
            f"{what}: learning {e['learning_mean']:.2f}, frozen {e['frozen_mean']:.2f}, "
            f"difference {e['difference']:.2f}, {p_text(e['p'])}, {e['n_positive']} of "
            f"{e['n_nonzero']} differing pairs higher"
            + ("" if e["significant"] else " -- not significant at 90 %"), "    ", "  ")
            for what, e in effects.items()]
    checks = result.checks
    held = int(checks["holds"].sum()) if len(checks) else 0
    lines += ["", f"claims ({held} of {len(checks)} {'holds' if held == 1 else 'hold'}):"]
    for row in checks.itertuples(index=False):
        state = getattr(row, "state", None)
        about = "" if state is None or state != state else f" [state {state}]"
        lines += [_wrapped(f"{'yes' if row.holds else 'NO '}  {row.claim}{about}", "       ",
                           "  "),
                  _wrapped(f"expected: {row.expected}", "                 ", "       "),
                  _wrapped(f"observed: {row.observed}", "                 ", "       ")]
    return "\n".join(lines)


def _curve(args: argparse.Namespace) -> int:
    """``tavc experiment NAME --curve``: the learning curve, printed and (with --out) written."""
    from tavc_sched._errors import ModelError
    from tavc_sched.simulation.experiments.curves import learning_curve
    from tavc_sched.simulation.experiments.spec import experiment_spec

    spec = experiment_spec(args.name)
    if args.hours is not None:
        raise ModelError("--curve runs several horizons: give them with --horizons, not --hours",
                         key="--hours")
    if args.horizons:
        _warn_too_short("experiment", _scenarios(spec), min(args.horizons))
    curve = learning_curve(
        spec, horizons=args.horizons, parameters=args.parameters, seed=args.seed,
        trials=args.trials, backend=args.backend, jobs=args.jobs,
        out=None if args.out is None else Path(args.out) / "curve-runs" / spec.name,
        progress=_progress(args))
    if args.out is not None:
        written = curve.save(Path(args.out) / spec.name / "curve")
        print(f"tavc experiment: curve tables and figure in {written[0].parent}", file=sys.stderr)
    else:
        print("tavc experiment: curve not stored: add --out DIR to write its CSV, JSON and "
              "figure and to resume", file=sys.stderr)
    if args.json:
        print(_args.dumps(curve.to_json(), indent=1))
        return 0
    print(_curve_text(curve))
    return 0


def _curve_text(curve: Any) -> str:
    """The curve for people: one row per horizon, then each claim's onset."""
    import pandas as pd

    pts = curve.points
    rows = []
    for h in curve.horizons:
        at = pts[pts["horizon_h"] == h]
        share = at[at["quantity"] == "predicted_share"].set_index("role")["mean"]
        perf = at[at["quantity"] == "performance"].set_index("role")["mean"]
        eff = curve.effects[curve.effects["horizon_h"] == h].set_index("quantity")["p"]
        modal = curve.modal[curve.modal["horizon_h"] == h] if len(curve.modal) else None
        rows.append({
            "H (h)": f"{h:g}",
            f"{curve.predicted} learning %": share.get("tavc"),
            "frozen %": share.get("frozen"),
            "random %": share.get("random"),
            "runner-up %": share.get("runner-up"),
            "modal p": None if modal is None or modal.empty else modal["p"].iloc[0],
            "effect p": eff.get("predicted_share"),
            "perf learning": perf.get("tavc"),
            "perf frozen": perf.get("frozen"),
        })
    table = pd.DataFrame(rows).to_string(index=False, na_rep="-", float_format=lambda v: (
        f"{v:.3g}" if abs(v) < 1 else f"{v:.1f}" if abs(v) < 1000 else f"{v:,.0f}"))
    onset = curve.onset.copy()
    onset["onset"] = onset["onset_h"].map(lambda v: "-" if pd.isna(v) else f"{v:g} h")
    lines = [f"learning curve of {curve.experiment} ({curve.parameters} parameters; p one-sided: "
             f"modal = {curve.predicted} above its runner-up, effect = learning above frozen, "
             "both paired)", table, "", "onset (the claim holds at this horizon and every longer one):",
             onset[["claim", "onset"]].to_string(index=False)]
    return "\n".join(lines)


def _replicate(args: argparse.Namespace) -> int:
    """``tavc experiment NAME --replicate K``: each claim's replication probability."""
    from tavc_sched._errors import ModelError
    from tavc_sched.simulation.experiments.replication import REPLICATION_ROOT, replicate
    from tavc_sched.simulation.experiments.spec import experiment_spec

    if args.curve:
        raise ModelError("--replicate runs its own horizons: give them with --horizons, "
                         "without --curve", key="--curve")
    if args.hours is not None and args.horizons:
        raise ModelError("--replicate takes --hours H or --horizons H ..., not both",
                         key="--hours")
    spec = experiment_spec(args.name)
    horizons = args.horizons or (None if args.hours is None else [args.hours])
    if horizons:
        _warn_too_short("experiment", _scenarios(spec), min(horizons))
    root = REPLICATION_ROOT if args.seed is None else args.seed
    result = replicate(
        spec, seed_sets=args.replicate, horizons=horizons, trials=args.trials,
        parameters=args.parameters, backend=args.backend, jobs=args.jobs,
        scheduler=args.scheduler, root=root,
        out=None if args.out is None else Path(args.out) / "replication-runs" / spec.name,
        progress=_progress(args))
    if args.out is not None:
        written = result.save(Path(args.out) / spec.name / "replication")
        print(f"tavc experiment: replication tables and figure in {written[0].parent}",
              file=sys.stderr)
    else:
        print("tavc experiment: replication not stored: add --out DIR to keep its trials "
              "and tables and to resume", file=sys.stderr)
    if args.figure is not None:
        from tavc_sched._io import save_figure
        from tavc_sched._plot import pyplot

        fig = result.figure()
        save_figure(fig, args.figure, dpi=110, bbox_inches="tight")
        pyplot().close(fig)
    if args.json:
        print(_args.dumps(result.to_json(), indent=1))
        return 0
    print(_replication_text(result))
    return 0


def _replication_text(result: Any) -> str:
    """The replication probability for people, within 100 columns."""
    counts = sorted(set(result.trials.values()))
    trials = ", ".join(str(n) for n in counts) + (" trial" if counts == [1] else " trials")
    lines = [f"replication of {', '.join(result.experiments)} on "
             f"{_args.plural(result.k, 'seed set')} "
             f"({trials} each, {result.parameters} parameters, {result.backend} "
             "backend)",
             f"probability: the fraction of seed sets on which the claim holds; "
             f"{result.level:.0%} {result.ci_method}",
             "",
             f"{'claim':<60} {'H (h)':>6} {'held':>7} {'prob.':>6}  interval"]
    several = len(result.experiments) > 1
    for row in result.summary.itertuples(index=False):
        claim = f"{row.experiment}: {row.claim}" if several else str(row.claim)
        if len(claim) > 60:
            claim = claim[:57] + "..."
        lines.append(f"{claim:<60} {row.horizon_h:>6g} {f'{row.held}/{row.k}':>7} "
                     f"{row.probability:>6.2f}  [{row.ci_low:.2f}, {row.ci_high:.2f}]")
    return "\n".join(lines)
