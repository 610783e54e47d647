# %% [markdown]
# # A prisoner's dilemma and a game without equilibrium (paper §7.2)
#
# Table 5 gives two robots' processing times for each allocation of two task classes.
# Read as costs, defecting from the optimum [k1, k1] to k2 shortens the defector's time,
# and both end at [k2, k2]: a prisoner's dilemma. Table 6 has no pure equilibrium at all.

# %%
from tavc_sched.games import (
    all_equilibria,
    classify,
    game_from_problem,
    pure_equilibria,
    sink_components,
    stationary_distribution,
)
from tavc_sched.model import load_problem, model_path
from tavc_sched.simulation.play import play

table5 = load_problem(model_path("paper/table5.toml"))
g5 = game_from_problem(table5, payoff="cost")
print("pure equilibria:", [g5.label(p) for p in pure_equilibria(g5)])
print("classification:", classify(g5))

# %% [markdown]
# The better-response graph: an arrow leaves a profile when one robot gains by moving.
# [k2, k2] is its only sink.

# %%
import matplotlib.pyplot as plt

from tavc_sched.games.response_graph import draw_response_graph

fig, ax = plt.subplots(figsize=(4, 3.5))
draw_response_graph(g5, "better", ax)

# %% [markdown]
# Perturbed best response (one robot revises at a time; it best-responds with
# probability 1 - ε and picks at random otherwise) spends most of its time in [k2, k2].

# %%
pi = stationary_distribution(g5, 0.1)
for profile, share in zip(g5.profiles(), pi.ravel(), strict=True):
    print(g5.label(profile), round(float(share), 3))

# %% [markdown]
# ## Table 6: learners never settle
#
# The better-response graph has no sink; its only sink component is a cycle through all
# four profiles, and the only equilibrium is mixed: (1/2, 1/2) for both robots.

# %%
table6 = load_problem(model_path("paper/table6.toml"))
g6 = game_from_problem(table6, payoff="cost")
print("pure equilibria:", pure_equilibria(g6))
print("sink components:", sink_components(g6))
print("mixed:", all_equilibria(g6))

# %% [markdown]
# ## Played by TAVC learners
#
# The same problems, played in continuous time by the paper's Q-learners (reward w/t):

# %%
for problem in (table5, table6):
    r = play(problem, completions=20000, rng=1)
    print(problem.name, r.shares.round(1).to_dict())
