"""``tavc equilibria``: the pure equilibria of a scenario's allocation game (paper §7.2).

Every allocation of the scenario's robots to its circuits (up to interchangeable robots)
is simulated with the robots held on their circuits; a robot's payoff is its mean
reward per traversal ``E[w/t]`` (what its Q-learner estimates). The command prints the
payoffs, the throughput optimum, the pure Nash equilibria with every unilateral move
tested, and the prices of anarchy and stability (``docs/equilibria.md``). ``--json``
prints one object whose keys ``optimum``, ``equilibria``, ``deviations``,
``price_of_anarchy`` and ``price_of_stability`` are public interface.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from tavc_sched.cli import _args
from tavc_sched.simulation.batch._interrupt import NOTHING_WRITTEN, interruptible

#: Trials per state and hours per trial when not given: the queueing kernel runs a 20-h
#: trial in a few ms; a spatial 10-h trial takes about 0.7 s, so its default is smaller.
DEFAULTS = {"queueing": (8, 20.0), "spatial": (2, 2.0)}


def register(subparsers: Any) -> None:
    """Add ``equilibria`` to the ``tavc`` command line."""
    p = subparsers.add_parser(
        "equilibria", help="pure equilibria, optimum and price of anarchy of a scenario",
        description="Simulate every allocation of a scenario's robots to its circuits with "
                    "the robots pinned, take each robot's mean reward per traversal E[w/t] "
                    "as its payoff, and report the throughput optimum, the pure Nash "
                    "equilibria (every unilateral move tested, with 90 %% intervals) and the "
                    "prices of anarchy and stability; with the queueing backend, also w/E[t] "
                    "by mean value analysis.")
    p.add_argument("file", type=Path, help="scenario TOML file")
    p.add_argument("--backend", choices=list(_args.BACKEND_NAMES), default="queueing",
                   help="simulation backend (default: queueing)")
    p.add_argument("--trials", type=_args.positive_int,
                   help="trials per allocation (default: 8 queueing, 2 spatial)")
    p.add_argument("--hours", type=_args.positive_float,
                   help="hours per trial (default: 20 queueing, 2 spatial)")
    p.add_argument("--warmup", type=_args.non_negative_float, metavar="HOURS",
                   help="hours discarded at the start of each trial (default: "
                        "min(0.25, hours / 4))")
    p.add_argument("--seed", type=_args.seed,
                   help="root seed, a non-negative integer (default: the scenario's seed)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


@interruptible(lambda args: NOTHING_WRITTEN)
def run(args: argparse.Namespace) -> int:
    """Entry point of ``tavc equilibria``."""
    from tavc_sched._errors import ModelError
    from tavc_sched.simulation.analysis.equilibria import scenario_equilibria
    from tavc_sched.simulation.scenario import load_scenario

    scenario = load_scenario(args.file)
    trials, hours = DEFAULTS[args.backend]
    trials = args.trials if args.trials is not None else trials
    hours = args.hours if args.hours is not None else hours
    if args.warmup is not None and args.warmup >= hours:
        raise ModelError(f"the warm-up ({args.warmup:g} h) must be shorter than a trial "
                         f"({hours:g} h)", key="--warmup")
    try:
        result = scenario_equilibria(scenario, backend=args.backend, trials=trials, hours=hours,
                                     warmup_hours=args.warmup, rng=args.seed)
    except ModelError as exc:
        if exc.file is None and exc.key in ("hours", "trials"):
            raise ModelError(exc.reason, file=str(args.file), key=f"--{exc.key}") from None
        raise
    if args.json:
        print(_args.dumps(result.to_dict(), indent=2))
    else:
        print(result.table())
    return 0
