"""``tavc nash``, ``tavc response-graph``, ``tavc slots``, ``tavc design-rewards``.

Each command reads a problem model file, builds the game its interaction function
defines (one player per machine, one strategy per task class) and reports on it. The
game libraries are imported when a command runs, not when the parser is built.
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator
from typing import Any

from tavc_sched._errors import ModelError
from tavc_sched.cli import _args


def _load(path: str):
    from tavc_sched.model import load_problem

    return load_problem(path)


@contextlib.contextmanager
def _about(path: str) -> Iterator[None]:
    """Name the file in a ModelError raised while analysing its problem (for example
    ``slots`` on a problem that is not count-based)."""
    try:
        yield
    except ModelError as exc:
        if exc.file is not None or (exc.key or "").startswith("--"):
            raise
        raise ModelError(exc.reason, file=str(path), key=exc.key) from None


def register(subparsers) -> None:
    """Add the games subcommands to the ``tavc`` parser."""
    p = subparsers.add_parser(
        "nash", help="equilibria, cycles, potential and welfare of a problem's game",
        description="Build the normal-form game of a problem file (players = machines, "
                    "strategies = task classes) and report its pure and mixed equilibria, "
                    "social optimum, prices of anarchy and stability, response cycles, "
                    "potential and classification.")
    p.add_argument("file", help="problem model file (TOML)")
    p.add_argument("--payoff", choices=("reward", "cost"), default="reward",
                   help="reward rate w/g (maximise, default) or processing time g (minimise)")
    p.add_argument("--epsilon", type=_args.non_negative_float, default=0.0,
                   help="also report epsilon-equilibria: a finite number >= 0 "
                        "(default 0: exact equilibria only)")
    p.add_argument("--idle", action="store_true", help="offer idling as a strategy (reward payoffs only)")
    p.add_argument("--gambit", action="store_true", help="mixed equilibria of >2-player games via pygambit")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_nash)

    p = subparsers.add_parser(
        "response-graph", help="draw the better- or best-response graph",
        description="Draw the response graph of a problem's game: one node per profile, an "
                    "arrow for each improving move of one player; pure equilibria in green, "
                    "closed cycles in red.")
    p.add_argument("file", help="problem model file (TOML)")
    p.add_argument("--out", required=True, metavar="IMAGE",
                   type=_args.out_file(_args.IMAGE_EXTENSIONS),
                   help="image file to write (.png, .pdf, .svg, ...: any format matplotlib writes)")
    p.add_argument("--kind", choices=("better", "best"), default="better",
                   help="better-response (any improvement, default) or best-response arrows")
    p.add_argument("--payoff", choices=("reward", "cost"), default="reward",
                   help="reward rate w/g (maximise, default) or processing time g (minimise)")
    p.set_defaults(func=_cmd_response_graph)

    p = subparsers.add_parser(
        "slots", help="slot values, slot-optimal and equilibrium allocations, vacancies",
        description="Slot values s[k, n] of a count-based problem (paper section 3), the "
                    "slot-optimal allocation, the equilibria under average rewards and, with "
                    "--remove, the vacancy a removed robot leaves.")
    p.add_argument("file", help="count-based problem file (c[k, n] or times per count)")
    p.add_argument("--robots", type=_args.positive_int, required=True,
                   help="number of robots N: at most the file's number of machines (its "
                        "times or frequencies cover n = 1..machines)")
    p.add_argument("--remove", metavar="CLASS", help="remove one robot of this class from the optimum")
    p.add_argument("--idle", action="store_true", help="robots may idle (leave negative slots empty)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_slots)

    p = subparsers.add_parser(
        "design-rewards", help="class values that make a target allocation an equilibrium",
        description="Find class values w (rewards) under which a target allocation is a "
                    "pure equilibrium: the largest-margin values, the cheapest values and the "
                    "range of each value ratio.")
    p.add_argument("file", help="problem model file (TOML)")
    p.add_argument("--target", required=True,
                   help='counts per class like "3:3" (machines in file order) or class names per machine "k1,k1,k2"')
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_design)


# ----------------------------------------------------------------------------- helpers
def parse_allocation(problem, text: str, *, idle: bool = False) -> tuple[int, ...]:
    """A profile from ``"3:3"`` (counts per class, machines filled in order) or ``"k1,k2,..."``.

    Examples
    --------
    >>> from tavc_sched.model import load_problem, model_path
    >>> p = load_problem(model_path("paper/table5.toml"))
    >>> parse_allocation(p, "1:1"), parse_allocation(p, "k2,k1")
    ((0, 1), (1, 0))
    """
    names = [c.name for c in problem.classes] + (["idle"] if idle else [])
    text = text.strip()
    if ":" in text and "," not in text:
        try:
            counts = [int(x) for x in text.split(":")]
        except ValueError:
            raise ModelError(f"expected counts like 3:3, got {text!r}", key="--target") from None
        if len(counts) != problem.K or sum(counts) != problem.m or min(counts) < 0:
            raise ModelError(
                f"expected {problem.K} non-negative counts summing to "
                f"{_args.plural(problem.m, 'machine')}, got {text!r}",
                key="--target",
            )
        return tuple(k for k, n in enumerate(counts) for _ in range(n))
    parts = [x.strip() for x in text.split(",")]
    if len(parts) != problem.m:
        raise ModelError(f"expected one class name per machine ({problem.m}), got {len(parts)}", key="--target")
    out = []
    for x in parts:
        if x not in names:
            raise ModelError(f"unknown class {x!r}; known: {', '.join(names)}", key="--target")
        out.append(names.index(x))
    return tuple(out)


# ----------------------------------------------------------------------------- commands
def _cmd_nash(args: argparse.Namespace) -> int:
    from tavc_sched.games import analysis
    from tavc_sched.games.from_problem import game_from_problem

    if args.idle and args.payoff == "cost":
        raise ModelError("idling has no processing time to minimise: use --idle with "
                         "--payoff reward", key="--idle")
    problem = _load(args.file)
    with _about(args.file):
        game = game_from_problem(problem, args.payoff, idle=args.idle or None)
        report = analysis.analyse(game, epsilon=args.epsilon, use_gambit=args.gambit,
                                  name=problem.name)
    if args.json:
        print(_args.dumps(report, indent=2))
    else:
        print(analysis.format_report(report))
    return 0


def _cmd_response_graph(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tavc_sched.games.from_problem import game_from_problem
    from tavc_sched.games.response_graph import draw_response_graph

    problem = _load(args.file)
    with _about(args.file):
        game = game_from_problem(problem, args.payoff)
    fig, ax = plt.subplots(figsize=(7, 6))
    draw_response_graph(game, args.kind, ax)
    ax.set_title(f"{problem.name}: {args.kind}-response graph ({args.payoff})\n"
                 "green: pure equilibria, red: closed cycles")
    from tavc_sched._io import save_figure

    save_figure(fig, args.out, dpi=120, bbox_inches="tight")
    plt.close(fig)
    print(f"wrote {args.out}")
    return 0


def _state(counts) -> str:
    return ":".join(map(str, counts))


def _cmd_slots(args: argparse.Namespace) -> int:
    from tavc_sched.games.from_problem import frequencies_of
    from tavc_sched.games.slots import slot_report
    from tavc_sched.games.vacancy import predict_vacancy

    problem = _load(args.file)
    with _about(args.file):
        c = frequencies_of(problem)
    w = problem.values
    limit = c.shape[1] - 1
    if args.robots > limit:
        # The limit is the file's: a count-based table gives times for n = 1..m robots on a
        # class, m = the number of [[machines]]; slot values beyond m are not defined.
        raise ModelError(
            f"--robots {args.robots} is more than the file defines: its times cover n = 1.."
            f"{_args.plural(limit, 'robot')} per class (one entry per [[machines]] entry, "
            f"{_args.plural(problem.m, 'machine')}); expected 1..{limit}",
            file=str(args.file), key="machines")
    c = c[:, : args.robots + 1]
    names = [k.name for k in problem.classes]
    with _about(args.file):
        rep = slot_report(c, w, args.robots, allow_idle=args.idle)
    out: dict[str, Any] = {
        "problem": problem.name,
        "robots": args.robots,
        "classes": names,
        "values": w.tolist(),
        # n = 0..N (c[k, 0] = 0), kept for scripts that index c[k][n] ...
        "completion_frequencies": c.tolist(),
        # ... and n = 1..N, the same columns as slot_values.
        "n": list(range(1, args.robots + 1)),
        "frequencies": c[:, 1:].tolist(),
        **rep.to_dict(names),
    }
    if args.remove is not None:
        try:
            k = problem.index("class", args.remove)
        except ModelError as exc:
            raise ModelError(exc.reason, key="--remove") from None
        if rep.optimum.counts[k] == 0:
            occupied = [n for n, x in zip(names, rep.optimum.counts, strict=True) if x]
            raise ModelError(
                f"the slot-optimal allocation {_state(rep.optimum.counts)} has no robot on "
                f"{args.remove} to remove; expected one of: {', '.join(occupied)}",
                key="--remove")
        v = predict_vacancy(c, w, rep.optimum.counts, k)
        out["removal"] = {
            "class": args.remove,
            "before": _state(v.before),
            "after": _state(v.after),
            "freed_slot_value": v.freed_slot_value,
            "least_occupied_slot_value": v.least_occupied_slot_value,
            "least_occupied_class": None if v.least_occupied_class is None else names[v.least_occupied_class],
            "vacancy": v.vacancy,
            "optimal": _state(v.optimal),
            "optimal_moves": [f"{names[a]} -> {names[b]}" for a, b in v.optimal_moves],
            "equilibrium": _state(v.equilibrium),
            "equilibrium_moves": [f"{names[a]} -> {names[b]}" for a, b in v.equilibrium_moves],
            "throughput_after": v.throughput_after,
            "throughput_optimal": v.throughput_optimal,
            "throughput_equilibrium": v.throughput_equilibrium,
        }
    if args.json:
        print(_args.dumps(out, indent=2))
        return 0
    h = _args.human
    print(f"{problem.name}: {_args.plural(args.robots, 'robot')}, classes {', '.join(names)} (values {h(w)})")
    print("slot values s[k, n] (n = 1..N):")
    for k, nm in enumerate(names):
        print(f"  {nm:>10}: " + " ".join(f"{x:9.3f}" for x in rep.slot_values[k, 1:]))
    print(f"slot values decrease: {rep.decreasing} (method: {rep.optimum.method})")
    print(f"slot-optimal allocation {out['slot_optimal']['state']}  T = {h(rep.optimum.throughput)}")
    eqs = ", ".join(f"{e['state']} (T = {h(e['throughput'])})" for e in out["equilibria_average_reward"])
    print(f"equilibria under average rewards: {eqs or 'none'}")
    print(f"price of anarchy {h(out['price_of_anarchy'])}, price of stability "
          f"{h(out['price_of_stability'])}")
    if "removal" in out:
        r = out["removal"]
        print(f"remove one robot from {r['class']}: {r['before']} -> {r['after']}; freed slot "
              f"{h(r['freed_slot_value'])} vs least occupied {h(r['least_occupied_slot_value'])}: "
              f"{'VACANCY' if r['vacancy'] else 'no vacancy'}")
        print(f"  optimum {r['optimal']} via {', '.join(r['optimal_moves']) or 'no moves'}; "
              f"learners' equilibrium {r['equilibrium']} via "
              f"{', '.join(r['equilibrium_moves']) or 'no moves'}")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    import numpy as np

    from tavc_sched.games.from_problem import game_from_problem
    from tavc_sched.games.rewards import design_rewards, ratio_range

    problem = _load(args.file)
    target = parse_allocation(problem, args.target, idle=problem.allow_idle)
    K = problem.K
    with _about(args.file):
        rate = game_from_problem(problem, "reward", values=np.ones(K))
        best = design_rewards(rate, target, "margin")
        cheap = design_rewards(rate, target, "cheapest")
    names = [c.name for c in problem.classes]
    out: dict[str, Any] = {
        "problem": problem.name,
        "target": rate.label(target),
        "current_values": problem.values.tolist(),
        "current_values_make_equilibrium": _is_eq(game_from_problem(problem, "reward"), target),
        "largest_margin": {
            "values": None if best.values is None else dict(zip(names, best.values.tolist(), strict=True)),
            "margin": best.margin, "strict_equilibrium_possible": best.strict, "feasible": best.feasible,
            "note": "sum of values normalised to 1; margin = smallest reward gain of staying",
        },
        "cheapest": {
            "values": None if cheap.values is None else dict(zip(names, cheap.values.tolist(), strict=True)),
            "feasible": cheap.feasible,
            "note": "smallest total value with every robot gaining at least 1 reward unit by staying",
        },
        "ratio_ranges": {},
    }
    for b in range(1, K):
        rr = ratio_range(rate, target, 0, b)
        out["ratio_ranges"][f"{names[0]}/{names[b]}"] = None if rr is None else list(rr)
    if args.json:
        print(_args.dumps(out, indent=2))
        return 0
    h = _args.human
    print(f"{problem.name}: target {', '.join(out['target'])}")
    print(f"current values {h(out['current_values'])} make it an equilibrium: "
          f"{out['current_values_make_equilibrium']}")
    lm = out["largest_margin"]
    print(f"largest margin (sum w = 1): w = {h(lm['values'])}, margin {h(lm['margin'])}, "
          f"strict equilibrium possible: {lm['strict_equilibrium_possible']}")
    print(f"cheapest (every gain >= 1): w = {h(out['cheapest']['values'])}")
    for k, v in out["ratio_ranges"].items():
        print(f"{k} must lie in {h(v)}" if v else f"no ratio {k} works")
    return 0


def _is_eq(game: Any, target: tuple[int, ...]) -> bool:
    return bool(float(game.regret(game.pure_to_mixed(target)).max()) <= game.tolerance)
