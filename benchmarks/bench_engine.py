"""Benchmark: the queueing engine against a fair SimPy model of the same network.

The same 10-h six-robot trials run several ways, interleaved batch by batch so that
they share the machine's load: the engine with the built-in learner decided in its
compiled kernel (``simulate``, the default); the same kernel loop with every decision
made by the learner object in Python (``simulate(..., fast=False)``: the path of every
plug-in learner); on the learning trial, a plug-in learner proper (WoLF-PHC, which the
kernel does not know); the pure-Python loop the kernel replaced (the oracle in
``tests/reference_engine.py``); and ``simpy_circuits.simpy_trial``
(processes, ``simpy.Resource`` servers, plain timeouts; see that module). For

* the bare simulation -- a fixed 3:3 allocation, no learner (``hand_coded.toml``;
  SimPy robots keep their circuit without calling a learner), exponential times and,
  second, lognormal times with leg congestion 0.2;
* the full learning trial -- ``base.toml``, TAVC Q-learning, ε-greedy 0.1;

each simulator runs a batch of trials as one timed block, several times, interleaved;
it prints the medians over these repeats of seconds per trial and of events per second
(an event is a leg completion or a service completion: 2 per target visit, counted the
same way for all three) and the ratio kernel / SimPy of the median events per second,
all measured in the same run. Then it
checks that SimPy and the engine agree: per-circuit mean traversal times and
traversals per trial with 95 % t intervals on the fixed allocation, and, with
deterministic times and distinct speeds on congested legs, the exact visit sequence.
The compile (or cache load) of the kernel is timed first and kept out of the trials.

Run: ``.venv/bin/python benchmarks/bench_engine.py [--trials N] [--repeats R] [--hours H]``
(``--smoke``: its smallest size, 2 trials of 0.2 h, one repeat, the same lines).
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from reference_engine import reference_simulate  # noqa: E402
from simpy_circuits import simpy_cycle_rate, simpy_trial  # noqa: E402

from tavc_sched.simulation.backends.queueing.engine import simulate  # noqa: E402
from tavc_sched.simulation.scenario import load_scenario  # noqa: E402
from tavc_sched.sweeps.summary import t_interval  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 0.05  # seconds per 10-h six-robot learning trial (issue 14)
TARGET_RATIO = 10.0  # kernel / SimPy events per second


def _timed(fn):
    gc.collect()  # every batch starts from a clean heap, whoever ran before
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _summary(events: int, durations: list[float], circuits: list[int], n_circ: int) -> dict:
    d, c = np.asarray(durations), np.asarray(circuits)
    return {"events": events, "trav": len(d), "dur": [d[c == k].mean() for k in range(n_circ)]}


def _engine(sc, seed, hours, fast):
    log = (reference_simulate(sc, seed, hours=hours) if fast is None
           else simulate(sc, seed, hours=hours, fast=fast))
    return _summary(2 * len(log.visits), log.traversals.duration_s.tolist(),
                    log.traversals.circuit.tolist(), len(sc.circuits))


def _simpy(sc, seed, hours, learner):
    out = simpy_trial(sc, 1000 + seed, hours, learner=learner)
    _, circuits, durations = zip(*out["traversals"], strict=True)
    return _summary(2 * len(out["visits"]), list(durations), list(circuits), len(sc.circuits))


def run_all(sc, trials: int, repeats: int, hours: float, *, learner: bool) -> dict[str, dict]:
    """Each simulator runs ``trials`` trials as one timed batch, ``repeats`` times,
    interleaved (kernel, Python decisions, reference, SimPy, kernel, ...). A batch, not a single trial,
    is timed so that a short kernel trial and a long SimPy trial see the same average
    share of a loaded machine. Returns per simulator the batch seconds per trial, the
    batch events per second and the per-trial summaries of the first batch."""
    seeds = range(trials)
    run = {
        "kernel": lambda: [_engine(sc, s, hours, True) for s in seeds],
        "python": lambda: [_engine(sc, s, hours, False) for s in seeds],
        "reference": lambda: [_engine(sc, s, hours, None) for s in seeds],
        "simpy": lambda: [_simpy(sc, s, hours, learner) for s in seeds],
    }
    if learner:
        plug_in = sc.with_overrides({"learner": {"kind": "wolf-phc", "epsilon": 0.1}})
        run["plug-in"] = lambda: [_engine(plug_in, s, hours, True) for s in seeds]
    res = {k: {"s": [], "rate": [], "trials": None} for k in run}
    for _ in range(repeats):
        for key, fn in run.items():
            out, dt = _timed(fn)
            res[key]["s"].append(dt / trials)
            res[key]["rate"].append(sum(o["events"] for o in out) / dt)
            res[key]["trials"] = res[key]["trials"] or out
    return res


def report(label: str, res: dict[str, dict]) -> tuple[float, float]:
    """Print one comparison; returns (kernel median s/trial, kernel/SimPy ratio)."""
    n, reps = len(res["kernel"]["trials"]), len(res["kernel"]["s"])
    print(f"\n== {label}: batches of {n} trials, {reps} repeats, interleaved; medians over repeats")
    names = {"kernel": "engine, kernel decides", "python": "engine, Python decides",
             "plug-in": "engine, plug-in (WoLF-PHC)",
             "reference": "pure-Python loop (oracle)", "simpy": "SimPy model"}
    for key, r in res.items():
        print(f"{names[key]:28s}: {np.median(r['s']):.4f} s/trial (min {min(r['s']):.4f}), "
              f"{np.median(r['rate']):>11,.0f} events/s, "
              f"{np.mean([t['trav'] for t in r['trials']]):.0f} traversals/trial")
    rate = {k: float(np.median(r["rate"])) for k, r in res.items()}
    ratio = rate["kernel"] / rate["simpy"]
    print(f"ratio of median events/s: kernel/SimPy {ratio:.1f}x, kernel/Python decisions "
          f"{rate['kernel'] / rate['python']:.1f}x, Python decisions/pure-Python loop "
          f"{rate['python'] / rate['reference']:.1f}x")
    return float(np.median(res["kernel"]["s"])), ratio


def agreement(label: str, res: dict[str, dict[str, list]]) -> bool:
    """Engine vs SimPy: mean traversal time per circuit and traversals per trial."""

    def ci(x):
        mean, _, hi, _ = t_interval(np.asarray(x, dtype=float), level=0.95)
        return mean, hi - mean

    ok = True
    eng, sim = res["kernel"]["trials"], res["simpy"]["trials"]
    rows = [(f"mean traversal s, circuit {k}", [t["dur"][k] for t in eng], [t["dur"][k] for t in sim])
            for k in range(len(eng[0]["dur"]))]
    rows.append(("traversals per trial", [t["trav"] for t in eng], [t["trav"] for t in sim]))
    print(f"-- {label}: engine vs SimPy (95 % t intervals over trials)")
    for name, a, b in rows:
        (ma, ha), (mb, hb) = ci(a), ci(b)
        same = abs(ma - mb) <= np.hypot(ha, hb)
        ok &= same
        print(f"   {name:30s}: engine {ma:8.2f} +- {ha:5.2f}, SimPy {mb:8.2f} +- {hb:5.2f}  "
              f"{'agree' if same else 'DIFFER'}")
    return ok


def exact_cross_check(sc, hours: float) -> bool:
    """With deterministic times and a fixed allocation both simulators are exact: the
    visit sequences must coincide (this checks the congested-leg rate semantics).
    Speeds are all different, so no two robots arrive anywhere at the same instant
    (simultaneous arrivals are ordered by each simulator's own tie rule)."""
    det = sc.with_overrides({
        "queueing.distribution": "deterministic", "queueing.congestion": 0.2,
        "learner": {"kind": "fixed", "counts": {"high": 4, "low": 2}},
        "robots": [{"name": f"r{i}", "speed": 0.2 + 0.0173 * i} for i in range(6)],
    })
    a = simulate(det, 0, hours=hours).visits
    ta = list(zip(a.time_s, a.robot, 2 * a.circuit + (a.target == "sink"), strict=True))
    tb = simpy_trial(det, 0, hours, learner=False)["visits"]
    same = len(ta) == len(tb) and all(x[1:] == y[1:] for x, y in zip(ta, tb, strict=True))
    gap = max((abs(x[0] - y[0]) for x, y in zip(ta, tb, strict=False)), default=0.0)
    same = same and gap < 1e-6
    print(f"\ndeterministic 4:2 allocation, distinct speeds, congestion 0.2, {hours:g} h: {len(ta)} engine "
          f"visits, {len(tb)} SimPy visits, same sequence: {same}, max time difference {gap:.1e} s")
    return same


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10, help="trials per timed batch")
    ap.add_argument("--repeats", type=int, default=5, help="timed batches per simulator")
    ap.add_argument("--hours", type=float, default=10.0)
    ap.add_argument("--smoke", action="store_true",
                    help="smallest size (2 trials of 0.2 h, 1 repeat): does it still run?")
    args = ap.parse_args()
    if args.smoke:
        args.trials, args.repeats, args.hours = 2, 1, 0.2
    bare = load_scenario(ROOT / "models/scenarios/hand_coded.toml")
    learning = load_scenario(ROOT / "models/scenarios/base.toml")
    _, warm = _timed(lambda: simulate(learning, 0, hours=0.1))
    print(f"kernel ready in {warm:.2f} s (numba cache load, or the compile on a cold cache); "
          f"plain SimPy closed cycle now: {simpy_cycle_rate():,.0f} events/s")
    congested = bare.with_overrides(
        {"queueing.congestion": 0.2, "queueing.distribution": "lognormal", "queueing.cv": 0.3})
    results = {}
    for label, sc, learner in (
        ("bare simulation: fixed 3:3 allocation, exponential, congestion 0", bare, False),
        ("bare simulation: fixed 3:3, lognormal cv 0.3, congestion 0.2", congested, False),
        ("full learning trial: base.toml, Q-learning, epsilon-greedy 0.1", learning, True),
    ):
        res = run_all(sc, args.trials, args.repeats, args.hours, learner=learner)
        results[label] = (res, *report(label, res))
        if not learner:
            agreement(label, res)
    exact = exact_cross_check(bare, args.hours)
    (_, _, bare_ratio), _, (learn_res, learn_s, learn_ratio) = results.values()
    print("\n== targets (all measured in this run)")
    print(f"learning trial <= {TARGET_S} s: {'met' if learn_s <= TARGET_S else 'NOT met'} (kernel median "
          f"{learn_s:.4f} s; Python decisions {np.median(learn_res['python']['s']):.4f} s, "
          f"plug-in {np.median(learn_res['plug-in']['s']):.4f} s, pure-Python loop "
          f"{np.median(learn_res['reference']['s']):.4f} s)")
    for what, ratio in (("bare simulation", bare_ratio), ("full learning trial", learn_ratio)):
        print(f"{what} kernel/SimPy events/s >= {TARGET_RATIO:g}x: "
              f"{'met' if ratio >= TARGET_RATIO else 'NOT met'} ({ratio:.1f}x)")
    print(f"deterministic cross-check: {'passed' if exact else 'FAILED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
