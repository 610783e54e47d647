"""Measure how much Boltzmann softmax (tau = 0.005) explores at several reward scales.

Runs ``models/scenarios/heterogeneous.toml`` (3 fast + 3 slow robots) for each
``reward_scale`` and prints the mean and median non-greedy probability of the final
Q-table rows (states 0 and 1), and the share of stable-period traversals on the
high-value circuit by fast and by slow robots. Results are quoted in docs/learning.md.

Run: ``.venv/bin/python benchmarks/softmax_exploration.py [--trials 10]``  (~70 s;
``--smoke``: one trial per row, the same lines: does it still run?)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from tavc_sched.simulation.backends.queueing.engine import run_seeds
from tavc_sched.simulation.learners import softmax_probabilities
from tavc_sched.simulation.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--smoke", action="store_true", help="one trial per row (--trials 1)")
    args = ap.parse_args()
    if args.smoke:
        args.trials = 1
    base = load_scenario(ROOT / "models/scenarios/heterogeneous.toml")
    print("reward_scale  mean P(non-greedy)  median  fast on high  slow on high")
    for scale in (1e-3, 3e-4, 1e-4, 3e-5, 1e-5):
        sc = base.with_overrides({"learner.reward_scale": scale})
        explore, fast, slow = [], [], []
        for log in run_seeds(sc, range(args.trials)):
            q = log.q_snapshots[log.q_snapshots.time_s == log.q_snapshots.time_s.max()]
            for _, qq in q.groupby("robot"):
                table = qq.pivot(index="state", columns="action", values="q")
                for s in (0, 1):
                    explore.append(1.0 - softmax_probabilities(table.loc[s].values, sc.learner.tau).max())
            group = log.robots.set_index("robot").group
            tr = log.traversals[log.traversals.end_s > sc.convergence_hours * 3600]
            g = tr.robot.map(group)
            fast.append(float((tr[g == "fast"].circuit == 0).mean()))
            slow.append(float((tr[g == "slow"].circuit == 0).mean()))
        print(f"{scale:12g}  {np.mean(explore):18.3f}  {np.median(explore):6.3f}  "
              f"{np.mean(fast):12.3f}  {np.mean(slow):12.3f}")


if __name__ == "__main__":
    main()
