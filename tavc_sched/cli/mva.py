"""``tavc mva``: Mean Value Analysis of a network file or of a circuit scenario.

Which of the two a file is comes from :func:`tavc_sched.model.kinds.file_kind`, the rule
``tavc validate`` uses. Units: a scenario's times are in seconds, so its JSON gives
``c_per_h`` (completions per hour), ``t_s`` (traversal seconds) and, per station,
``throughput_per_s`` and ``response_time_s`` beside the older unit-less keys ``c``,
``t``, ``throughput`` and ``response_time``. A network file's numbers are in the file's
own time unit.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from tavc_sched._errors import ModelError, TooLargeError
from tavc_sched.cli import _args
from tavc_sched.simulation.batch._interrupt import NOTHING_WRITTEN, interruptible

#: ``--method`` choices (``tavc_sched.simulation.theory.mva.METHODS``, spelled out so that the
#: parser does not import pandas; tests/test_cli_startup.py checks they agree).
METHODS = ("auto", "exact", "load-dependent", "schweitzer")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``mva`` subcommand."""
    p = subparsers.add_parser(
        "mva", help="mean value analysis of a closed network or of a scenario's circuits",
        description="Solve a closed queueing network file (models/networks/*.toml) or, for "
                    "a scenario file with [[circuits]], each circuit with n = 1..N robots.")
    p.add_argument("file", type=Path, help="network or scenario TOML file")
    p.add_argument("--population", "-n", type=_args.non_negative_int, nargs="+", metavar="N",
                   help="customers per class (network; default network.population), or "
                        "the largest number of robots per circuit (scenario; default: "
                        "the scenario's robot count)")
    p.add_argument("--method", choices=METHODS, default="auto",
                   help="solution method (default: auto)")
    p.add_argument("--speed", type=_args.positive_float, default=None,
                   help="robot speed in m/s for a scenario whose robots differ in speed")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


#: Largest --population of a scenario's circuit sweep (one table row per n).
MAX_ROBOTS = 10_000


def _cli_words(text: str) -> str:
    """The library's advice in the command line's words (``method='schweitzer'`` is
    ``--method schweitzer`` here, and ``max_states`` has no flag).

    Examples
    --------
    >>> _cli_words("too many; use method='schweitzer' or raise max_states")
    'too many; use --method schweitzer'
    """
    return (text.replace("use method='schweitzer' or raise max_states", "use --method schweitzer")
            .replace("method='schweitzer'", "--method schweitzer"))


def _check_size(net: Any, pop: Any, method: str) -> None:
    """Refuse up front an exact recursion too long to finish: "auto" solves one class
    exactly at any size (multi-class "auto" switches to Schweitzer by itself, and "exact"
    refuses), so a single class of 10^9 customers would run for hours."""
    from tavc_sched.simulation.theory.mva import MAX_STATES, lattice_size

    counts = pop if isinstance(pop, list) else [pop]
    if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in counts):
        return  # mva() reports the malformed population
    if method == "auto" and net.n_classes == 1 and len(counts) == 1 and \
            lattice_size(counts) > MAX_STATES:
        raise TooLargeError(
            f"population {counts}: exact MVA would visit {lattice_size(counts):,} population "
            f"vectors (limit {MAX_STATES:,}, about a second); use --method schweitzer")


@interruptible(lambda args: NOTHING_WRITTEN)
def run(args: argparse.Namespace) -> int:
    """Entry point of ``tavc mva``."""
    from tavc_sched.model.kinds import kind_of_mapping, read_toml

    data = read_toml(args.file)
    kind = kind_of_mapping(data, file=str(args.file))
    if kind == "network":
        return _run_network(args, data)
    if kind == "scenario":
        return _run_scenario(args)
    raise ModelError(f"expected a network ([[stations]]) or scenario ([[circuits]]) file, "
                     f"got a {kind} file", file=str(args.file))


def _fmt(x: float) -> str:
    return f"{x:12.6g}"


def _table(res: Any) -> str:
    lines = [f"{'station':<14}{'class':<12}{'throughput':>12}{'response':>12}"
             f"{'queue':>12}{'utilisation':>12}"]
    xs = res.station_throughput()
    for i, st in enumerate(res.network.stations):
        for c, cls in enumerate(res.network.classes):
            lines.append(f"{st.name:<14}{cls:<12}{_fmt(xs[i, c])}"
                         f"{_fmt(res.response_time[i, c])}{_fmt(res.queue_length[i, c])}"
                         f"{_fmt(res.utilisation[i, c])}")
    return "\n".join(lines)


def _run_network(args: argparse.Namespace, data: dict[str, Any]) -> int:
    from tavc_sched.simulation.theory.mva import load_network, mva

    net = load_network(args.file)
    pop = args.population or data.get("network", {}).get("population")
    if pop is None:
        raise ModelError("no population: pass --population or set network.population",
                         file=str(args.file), key="network.population")
    from_file = not args.population
    # The population is the one input not checked when the file was read: say where it
    # came from (the file's network.population, or --population).
    where = {"file": str(args.file), "key": "network.population"} if from_file else {
        "key": "--population"}
    try:
        _check_size(net, pop, args.method)
    except TooLargeError as exc:
        raise TooLargeError(": ".join([*where.values(), _cli_words(str(exc))])) from None
    if from_file and (isinstance(pop, bool) or not isinstance(pop, int | list) or any(
            isinstance(n, bool) or not isinstance(n, int) for n in (pop if isinstance(pop, list) else [pop]))):
        raise ModelError(f"expected a whole number per class, got {pop!r}", file=str(args.file),
                         key="network.population")
    try:
        res = mva(net, pop, method=args.method)
    except ModelError as exc:
        if exc.file is not None or exc.key is not None:
            raise
        raise ModelError(exc.reason, **where) from None
    except TooLargeError as exc:
        raise TooLargeError(": ".join([*where.values(), _cli_words(str(exc))])) from None
    if args.json:
        out = res.to_dict()
        out["population"] = [int(n) for n in res.population]
        print(_args.dumps(out, indent=2))
        return 0
    print(f"{net.name or args.file.name}: population "
          f"{dict(zip(net.classes, res.population.tolist(), strict=True))}, "
          f"method {res.method}")
    for c, cls in enumerate(net.classes):
        print(f"  class {cls}: throughput {res.throughput[c]:.6g} /s, cycle time "
              f"{res.cycle_time[c]:.6g} s")
    print(_table(res))
    return 0


def _run_scenario(args: argparse.Namespace) -> int:
    from tavc_sched.simulation.scenario import load_scenario
    from tavc_sched.simulation.theory.queueing_model import as_layout, circuit_sweep

    scenario = load_scenario(args.file)
    lay = as_layout(scenario)
    if len(set(lay.speeds)) > 1 and args.speed is None:
        return _run_mixed(args, scenario, lay)
    if args.population and len(args.population) != 1:
        raise ModelError("a scenario takes one --population (robots per circuit)",
                         key="--population")
    max_n = args.population[0] if args.population else max(1, len(lay.speeds))
    if max_n < 1:
        raise ModelError("expected at least 1 robot per circuit", key="--population")
    if max_n > MAX_ROBOTS:
        raise TooLargeError(f"--population {max_n}: a circuit sweep prints one row per n; at "
                            f"most {MAX_ROBOTS:,} robots per circuit")
    if args.method not in ("auto", "exact"):
        raise ModelError("circuits are solved by exact MVA; use --method auto or exact",
                         key="--method")
    out: dict[str, Any] = {"scenario": getattr(scenario, "name", str(args.file)),
                           "circuits": {}}
    for k, circuit in enumerate(lay.circuits):
        sweep = circuit_sweep(lay, k, max_n, speed=args.speed)
        rows = []
        for n, res in enumerate(sweep, start=1):
            x = float(res.throughput[0])
            stations = {s: v[res.network.classes[0]] for s, v in res.to_dict()["stations"].items()}
            for v in stations.values():  # unit-named keys beside the older ones
                v["throughput_per_s"] = v["throughput"]
                v["response_time_s"] = v["response_time"]
            rows.append({"n": n, "c": 3600.0 * x, "c_per_h": 3600.0 * x, "t": n / x,
                         "t_s": n / x, "stations": stations})
        out["circuits"][circuit.name] = rows
        if not args.json:
            print(f"circuit {circuit.name} (value {circuit.value:g}):")
            print(f"  {'n':>3}{'c[k,n] /h':>12}{'t[k,n] s':>12}   per station "
                  "(queue length / utilisation)")
            for row in rows:
                per = "  ".join(f"{s} {v['queue_length']:.3g}/{v['utilisation']:.3g}"
                                for s, v in row["stations"].items())
                print(f"  {row['n']:>3}{row['c']:12.2f}{row['t']:12.2f}   {per}")
    if args.json:
        print(_args.dumps(out, indent=2))
    return 0


def _run_mixed(args: argparse.Namespace, scenario: Any, lay: Any) -> int:
    """Robots of several speeds: multi-class MVA for every mix, per circuit."""
    from tavc_sched.simulation.theory.queueing_model import mixed_traversal_table

    if args.population:
        raise ModelError("robots differ in speed: mixes come from the scenario's robots; "
                         "pass --speed V for a single-speed sweep with --population",
                         key="--population")
    table = mixed_traversal_table(lay)
    if args.json:
        print(_args.dumps({"scenario": getattr(scenario, "name", str(args.file)),
                           "mixes": table.to_dict(orient="records")}, indent=2))
        return 0
    print("robots of several speeds: multi-class MVA per circuit and mix "
          "(traversal_s = mean traversal of one robot of that speed)")
    print(table.to_string(index=False, float_format=lambda x: f"{x:.2f}"))
    return 0
