"""Agent steps per second of the PettingZoo environment (issue 31), against the toolkit.

Measured in the same run, on one core, for one scenario (default ``base.toml``):

* the AEC environment with random actions (drawn up front, so the figure is the
  environment's), and PettingZoo's own ``performance_benchmark`` (``action_space.sample()``
  per step, 5 s of wall time);
* the toolkit's Python-decided trial, ``simulate(..., fast=False)``, with the random
  learner: the same work (a random decision in Python per traversal) without the env;
* the same trial both ways: the toolkit's Q-learner through the env
  (``policies.ToolkitPolicy``) and ``simulate(..., fast=False)`` -- identical trial logs
  (``tests/envs/test_envs_faithful.py``), so their time ratio is the env's overhead.

Goals (reported, not enforced): >= 50,000 agent steps/s, and the env's time under 2x the
core's Python-decided path.

Run: ``python benchmarks/bench_envs.py [--smoke] [--scenario base] [--hours 10] [--trials 3]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import statistics
import sys
import time

import numpy as np

try:
    from pettingzoo.test import performance_benchmark

    from tavc_sched.envs import aec_env, policies
except ImportError as exc:  # the rl extra is optional: say so and leave
    print(f"bench_envs: skipped, {exc}")
    sys.exit(0)

from tavc_sched.model import model_path
from tavc_sched.simulation.backends.queueing.engine import simulate
from tavc_sched.simulation.learners import LearnerSpec
from tavc_sched.simulation.scenario import load_scenario


def env_random(sc, seed: int, hours: float) -> tuple[float, int]:
    """Seconds and agent steps (decisions) of one episode with random actions."""
    env = aec_env(sc, hours=hours)
    actions = np.random.default_rng(seed).integers(len(sc.circuits), size=1 << 20).tolist()
    t0 = time.perf_counter()
    env.reset(seed=seed)
    steps = 0
    step = env.step
    while env.agents:
        agent = env.agent_selection
        if env.terminations[agent] or env.truncations[agent]:
            step(None)
            continue
        step(actions[steps])
        steps += 1
    return time.perf_counter() - t0, steps


def env_toolkit(sc, seed: int, hours: float) -> tuple[float, int]:
    """Seconds and decisions of the toolkit's own learner driving every agent."""
    env = aec_env(sc, hours=hours, learner="scenario")
    pol = policies.ToolkitPolicy(env)
    t0 = time.perf_counter()
    env.reset(seed=seed)
    steps = 0
    while env.agents:
        agent = env.agent_selection
        if env.terminations[agent] or env.truncations[agent]:
            env.step(None)
            continue
        env.step(pol(agent))
        steps += 1
    return time.perf_counter() - t0, steps


def core_python(sc, seed: int, hours: float, learner=None) -> tuple[float, int]:
    """Seconds and decisions of ``simulate(..., fast=False)``."""
    t0 = time.perf_counter()
    log = simulate(sc, seed, hours=hours, learner=learner, fast=False)
    # Every decision dispatches a traversal; each robot present at the end has one open.
    decisions = len(log.traversals) + int(log.robots["removed_s"].isna().sum())
    return time.perf_counter() - t0, decisions


def pz_benchmark(sc, hours: float) -> float:
    """``pettingzoo.test.performance_benchmark``'s turns per second (it prints them)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        performance_benchmark(aec_env(sc, hours=hours))
    found = re.search(r"([\d.e+]+) turns per second", out.getvalue())
    return float(found.group(1)) if found else float("nan")


def median_rate(fn, trials: int) -> tuple[float, float, int]:
    """Median seconds, steps per second (total) and steps per trial of ``fn(seed)``."""
    runs = [fn(seed) for seed in range(1, trials + 1)]
    secs = [s for s, _ in runs]
    steps = sum(n for _, n in runs)
    return statistics.median(secs), steps / sum(secs), steps // trials


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--smoke", action="store_true", help="tiny run (0.2 h, 1 trial)")
    ap.add_argument("--scenario", default="base", help="a models/scenarios/ name")
    ap.add_argument("--hours", type=float, default=None, help="episode length (default: 10)")
    ap.add_argument("--trials", type=int, default=None, help="trials per measure (default 3)")
    args = ap.parse_args()
    hours = args.hours if args.hours is not None else (0.2 if args.smoke else 10.0)
    trials = args.trials if args.trials is not None else (1 if args.smoke else 3)
    sc = load_scenario(model_path(f"scenarios/{args.scenario}.toml"))
    rnd = LearnerSpec(kind="random", reward_scale=sc.learner.reward_scale)
    t0 = time.perf_counter()
    simulate(sc, 0, hours=0.05, fast=False)  # load (or compile) the kernel first
    env_random(sc, 0, 0.05)
    print(f"bench_envs: {args.scenario}.toml, {trials} trial(s) of {hours:g} h per measure, "
          f"one core; kernel ready in {time.perf_counter() - t0:.2f} s")
    rows = {
        "AEC env, random actions": median_rate(lambda s: env_random(sc, s, hours), trials),
        "simulate(fast=False), random learner": median_rate(
            lambda s: core_python(sc, s, hours, rnd), trials),
        "AEC env, toolkit Q-learner": median_rate(lambda s: env_toolkit(sc, s, hours), trials),
        "simulate(fast=False), Q-learner": median_rate(lambda s: core_python(sc, s, hours),
                                                       trials),
    }
    for name, (sec, rate, per) in rows.items():
        print(f"{name:38s}: {rate:12,.0f} agent steps/s  ({sec:.3f} s/trial, {per} steps/trial)")
    pz = pz_benchmark(sc, hours)
    print(f"{'pettingzoo performance_benchmark':38s}: {pz:12,.0f} turns/s (action_space.sample "
          "per step, resets at each episode end)")
    env_rate = rows["AEC env, random actions"][1]
    ratio_rnd = rows["simulate(fast=False), random learner"][1] / env_rate
    ratio_q = rows["AEC env, toolkit Q-learner"][0] / rows["simulate(fast=False), Q-learner"][0]
    print(f"ratio env time / core's Python-decided path: random {ratio_rnd:.2f}x, same trial "
          f"(Q-learner) {ratio_q:.2f}x")
    print(f"goal >= 50,000 agent steps/s: {'met' if env_rate >= 50_000 else 'NOT met'} "
          f"({env_rate:,.0f})")
    print(f"goal overhead < 2x: {'met' if max(ratio_rnd, ratio_q) < 2 else 'NOT met'} "
          f"({max(ratio_rnd, ratio_q):.2f}x)")


if __name__ == "__main__":
    main()
