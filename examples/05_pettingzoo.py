# %% [markdown]
# # The vacancy-chain task as a PettingZoo environment
#
# `tavc_sched.envs` (the `rl` extra: `pip install ".[rl]"`) offers the paper's problem to
# any multi-agent learning library: each robot is an agent that chooses a circuit when it
# finishes a traversal, and is paid `w / t` for the traversal just completed (Eq. 8). The
# trial is the toolkit's own, so TAVC driving every agent through the environment is
# exactly the trial `simulate` runs.
#
# Here independent tabular Q-learners, written below in a few lines and knowing nothing
# of the toolkit, learn from the environment loop. They are set against TAVC (the
# toolkit's Q-learner), its frozen twin (learning rate 0) and random allocation, on the
# base scenario and on the vacancy scenario (each base trial's end state, then a robot on
# the high-value circuit breaks down), paired by seed.

# %%
try:
    from tavc_sched.envs import aec_env, policies

    HAVE_RL = True
except ImportError as exc:  # the rl extra is not installed
    HAVE_RL = False
    print(f"This example needs PettingZoo and Gymnasium; it shows nothing more without them.\n{exc}")

# %% [markdown]
# The environment: six agents, actions the two circuits, observations the circuit of the
# last traversal (2: none yet). `agent_iter` walks the decisions in simulated time.

# %%
from tavc_sched.model import model_path
from tavc_sched.simulation.scenario import load_scenario

base = load_scenario(model_path("scenarios/base.toml"))
vacancy = load_scenario(model_path("scenarios/vacancy.toml"))
if HAVE_RL:
    env = aec_env(base, hours=0.1, render_mode="ansi")
    env.reset(seed=1)
    print(env.possible_agents, env.action_space("robot_0"), env.observation_space("robot_0"))
    for _ in range(8):
        env.step(env.action_space(env.agent_selection).sample())
    print(env.render())

# %% [markdown]
# Independent Q-learners: one table per agent, ε-greedy, the one-step Q-learning update
# applied when the agent is next asked to decide (its reward has arrived by then). The
# same α, γ and ε as the scenario's TAVC learner, so what differs is who wrote them.

# %%
import numpy as np


class IndependentQ:
    """Tabular Q-learning per agent, from the AEC loop's (observation, reward) pairs."""

    def __init__(self, n_states, n_actions, *, alpha=0.1, gamma=0.95, epsilon=0.1, seed=0):
        self.shape, self.alpha, self.gamma, self.epsilon = (n_states, n_actions), alpha, gamma, epsilon
        self.rng = np.random.default_rng(seed)
        self.q, self.last = {}, {}

    def act(self, agent, obs, reward):
        q = self.q.setdefault(agent, self.rng.uniform(-0.1, 0.1, self.shape))
        if agent in self.last:  # learn from the traversal that just ended
            s, a = self.last[agent]
            q[s, a] += self.alpha * (reward + self.gamma * q[obs].max() - q[s, a])
        if self.rng.random() < self.epsilon:
            a = int(self.rng.integers(self.shape[1]))
        else:
            a = int(q[obs].argmax())
        self.last[agent] = (obs, a)
        return a


def run_iql(scenario, learners, seed, start=None):
    """One episode with the example's learners; the trial log."""
    env = aec_env(scenario, start=start)
    env.reset(seed=seed)
    learners.last.clear()  # a continued episode: positions are new, tables are kept
    for agent in env.agent_iter():
        obs, reward, terminated, truncated, _ = env.last()
        env.step(None if terminated or truncated else learners.act(agent, int(obs), reward))
    return env.trial_log()


def run_toolkit(scenario, policy, seed, start=None):
    """One episode with the toolkit's policy (TAVC, frozen twin, random)."""
    env = aec_env(scenario, start=start, learner=policies.learner_for(scenario, policy))
    return policies.play(env, policies.ToolkitPolicy(env), seed=seed)


# %% [markdown]
# Each policy runs the base trial (the scenario's 10 h) and then continues into the
# vacancy trial from its own end state, eight seed pairs each. Seconds per 10 h trial:
# a few hundredths.

# %%
import time

import pandas as pd

from tavc_sched.simulation.analysis.metrics import performance, state_time_distribution

SEEDS = range(1, 9)
PREDICTED = {"base": "3:3", "vacancy": "3:2"}  # models/experiments/*.toml
POLICIES = ("IQL (this example)", "TAVC", "Frozen (α = 0)", "Random")
rows = []
if HAVE_RL:
    t0 = time.perf_counter()
    spec = base.learner
    for seed in SEEDS:
        iql = IndependentQ(len(base.circuits) + 1, len(base.circuits), alpha=spec.alpha,
                           gamma=spec.gamma, epsilon=spec.epsilon, seed=seed)
        for name in POLICIES:
            logs = {}
            if name.startswith("IQL"):
                logs["base"] = run_iql(base, iql, seed)
                logs["vacancy"] = run_iql(vacancy, iql, 1000 + seed, logs["base"].end_state)
            else:
                kind = {"TAVC": "tavc", "Random": "random"}.get(name, "frozen")
                logs["base"] = run_toolkit(base, kind, seed)
                logs["vacancy"] = run_toolkit(vacancy, kind, 1000 + seed, logs["base"].end_state)
            for what, log in logs.items():
                sc = base if what == "base" else vacancy
                dist = state_time_distribution([log], start_h=sc.convergence_hours)
                share = dist.set_index("state")["share_pct"].get(PREDICTED[what], 0.0)
                perf = performance([log], start_h=sc.convergence_hours)["value_per_hour"][0]
                rows.append({"scenario": what, "policy": name, "seed": seed,
                             "predicted_pct": share, "value_per_hour": perf})
    print(f"{len(rows)} trials in {time.perf_counter() - t0:.1f} s")
results = pd.DataFrame(rows)
if HAVE_RL:
    print(results.groupby(["scenario", "policy"], sort=False)[
        ["predicted_pct", "value_per_hour"]].mean().round(1))

# %% [markdown]
# Paired by seed: each policy against TAVC on the same seeds (mean difference and how
# many of the eight seeds it is ahead).

# %%
if HAVE_RL:
    wide = results.pivot_table(index=["scenario", "seed"], columns="policy",
                               values=["predicted_pct", "value_per_hour"])
    for what in ("base", "vacancy"):
        for name in POLICIES:
            if name == "TAVC":
                continue
            d = wide.loc[what]
            dp = d["predicted_pct"][name] - d["predicted_pct"]["TAVC"]
            dv = d["value_per_hour"][name] - d["value_per_hour"]["TAVC"]
            print(f"{what:8s} {name:19s} - TAVC: predicted state {dp.mean():+6.1f} points "
                  f"(ahead on {(dp > 0).sum()}/{len(dp)}), performance {dv.mean():+7.1f} "
                  f"per hour (ahead on {(dv > 0).sum()}/{len(dv)})")

# %% [markdown]
# The figure: per scenario, the predicted state's share of the stable period and the
# performance, a dot per seed, lines joining a seed's runs.

# %%
import matplotlib.pyplot as plt

fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
for col, what in enumerate(("base", "vacancy")):
    for row, (metric, label) in enumerate((("predicted_pct", "% of time in the predicted state"),
                                           ("value_per_hour", "performance (value per hour)"))):
        ax = axes[row, col]
        if not HAVE_RL:
            ax.text(0.5, 0.5, "needs the rl extra", ha="center", transform=ax.transAxes)
            continue
        d = results[results["scenario"] == what].pivot(index="seed", columns="policy",
                                                        values=metric)[list(POLICIES)]
        x = np.arange(len(POLICIES))
        ax.plot(x, d.to_numpy().T, color="grey", lw=0.5, alpha=0.6)
        ax.bar(x, d.mean(), color=["C3", "C0", "C1", "C7"], alpha=0.5)
        ax.plot(np.tile(x, (len(d), 1)).T, d.to_numpy().T, "o", color="black", ms=3)
        ax.set_xticks(x, POLICIES, rotation=15)
        ax.set_ylabel(label)
        if row == 0:
            ax.set_title(f"{what} (predicted {PREDICTED[what]})")
fig.tight_layout()
plt.show()
