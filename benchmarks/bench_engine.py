"""Benchmark: the queueing engine against a SimPy implementation of the same network.

Prints, for the paper scenario (congestion 0) and a congested variant (beta = 0.2):
seconds per 10-h six-robot trial, events per second (an event is a leg completion or
a target service completion: 2 per target visit, the same count for both), the speed
ratio engine / SimPy measured in this run, and a cross-check of the two simulators'
mean traversal times and completions per hour (they must agree statistically).

Run: ``/work/venv/bin/python benchmarks/bench_engine.py [--trials N] [--hours H]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from simpy_circuits import simpy_trial  # noqa: E402

from tavc_sched.simulation.engine import simulate  # noqa: E402
from tavc_sched.simulation.scenario import load_scenario  # noqa: E402
from tavc_sched.sweeps.summary import t_interval  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def measure(label, sc, trials, hours):
    eng_t, sim_t, eng_ev, sim_ev = [], [], 0, 0
    eng_dur, sim_dur, eng_n, sim_n = [], [], [], []
    for seed in range(trials):
        t0 = time.perf_counter()
        log = simulate(sc, seed, hours=hours)
        eng_t.append(time.perf_counter() - t0)
        eng_ev += 2 * len(log.visits)
        eng_dur.append(log.traversals.duration_s.mean())
        eng_n.append(len(log.traversals))
        t0 = time.perf_counter()
        out = simpy_trial(sc, 1000 + seed, hours)
        sim_t.append(time.perf_counter() - t0)
        sim_ev += 2 * len(out["visits"])
        sim_dur.append(np.mean([t for _, _, t in out["traversals"]]))
        sim_n.append(len(out["traversals"]))
    e_rate, s_rate = eng_ev / sum(eng_t), sim_ev / sum(sim_t)
    print(f"\n== {label}: {trials} trials x {hours:g} h, {len(sc.robots)} robots")
    print(f"engine : {np.median(eng_t):.3f} s/trial (median; min {min(eng_t):.3f}), {e_rate:,.0f} events/s, "
          f"{np.mean(eng_n):.0f} traversals/trial")
    print(f"simpy  : {np.median(sim_t):.3f} s/trial (median; min {min(sim_t):.3f}), {s_rate:,.0f} events/s, "
          f"{np.mean(sim_n):.0f} traversals/trial")
    print(f"ratio engine/simpy events/s: {e_rate / s_rate:.1f}x")

    def ci(x):  # mean and half-width of the 95 % t interval over trials
        mean, _, hi, _ = t_interval(x, level=0.95)
        return mean, hi - mean

    (a, ha), (b, hb) = ci(eng_dur), ci(sim_dur)
    print(f"mean traversal s: engine {a:.2f} +- {ha:.2f}, simpy {b:.2f} +- {hb:.2f}")
    (a, ha), (b, hb) = ci(eng_n), ci(sim_n)
    print(f"traversals/trial: engine {a:.0f} +- {ha:.0f}, simpy {b:.0f} +- {hb:.0f}")
    return np.median(eng_t)


def exact_cross_check(sc, hours):
    """With deterministic times and a fixed allocation both simulators are exact: the
    visit sequences must coincide (this checks the congested-leg rate semantics).
    Speeds are all different, so no two robots arrive anywhere at the same instant
    (simultaneous arrivals are ordered arbitrarily, differently by the two)."""
    det = sc.with_overrides({
        "queueing.distribution": "deterministic", "queueing.congestion": 0.2,
        "learner": {"kind": "fixed", "counts": {"high": 4, "low": 2}},
        "robots": [{"name": f"r{i}", "speed": 0.2 + 0.0173 * i} for i in range(6)],
    })
    a = simulate(det, 0, hours=hours).visits
    ta = list(zip(a.time_s, a.robot, 2 * a.circuit + (a.target == "sink"), strict=True))
    tb = simpy_trial(det, 0, hours)["visits"]
    same = len(ta) == len(tb) and all(x[1:] == y[1:] for x, y in zip(ta, tb, strict=True))
    gap = max((abs(x[0] - y[0]) for x, y in zip(ta, tb, strict=False)), default=0.0)
    same = same and gap < 1e-6
    print(f"\ndeterministic 4:2 allocation, distinct speeds, congestion 0.2, {hours:g} h: {len(ta)} engine visits, "
          f"{len(tb)} SimPy visits, same sequence: {same}, max time difference {gap:.1e} s")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--hours", type=float, default=10.0)
    args = ap.parse_args()
    sc = load_scenario(ROOT / "models/scenarios/paper_base.toml")
    t = measure("paper_base (exponential, congestion 0)", sc, args.trials, args.hours)
    congested = sc.with_overrides(
        {"queueing.congestion": 0.2, "queueing.distribution": "lognormal", "queueing.cv": 0.3}
    )
    measure("paper_base, lognormal cv 0.3, congestion 0.2", congested, args.trials, args.hours)
    exact_cross_check(sc, args.hours)
    print(f"\ntarget <= 0.2 s per 10-h six-robot trial: {'met' if t <= 0.2 else 'NOT met'} "
          f"(paper_base median {t:.3f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
