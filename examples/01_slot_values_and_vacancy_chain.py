# %% [markdown]
# # Slot values and a vacancy chain
#
# The TAVC model (paper §4.2) values the n-th robot on task class k by its *slot value*
# `s[k, n] = w_k (c[k, n] - c[k, n-1])`, where `c[k, n]` is the completion frequency of
# class k with n robots on it. Here `c` comes from the mean value analysis of the paper's
# two circuits (`models/scenarios/paper_base.toml`): FCFS contention at the targets makes
# every extra robot on a circuit worth less than the one before.

# %%
import numpy as np

from tavc_sched.games import predict_vacancy, slot_report, slot_values
from tavc_sched.model import model_path
from tavc_sched.simulation.scenario import load_scenario
from tavc_sched.simulation.theory.queueing_model import completion_frequencies

scenario = load_scenario(model_path("scenarios/paper_base.toml"))
w = [c.value for c in scenario.circuits]  # 2200 (high), 2000 (low)
c = completion_frequencies(scenario, 6)  # deliveries per hour, c[:, 0] = 0
print("c[k, n] per hour:\n", np.round(c, 1))
print("slot values s[k, n]:\n", np.round(slot_values(c, w), 0))

# %% [markdown]
# Every extra robot on a circuit is worth less than the one before: the slot values fall.

# %%
import matplotlib.pyplot as plt

s = slot_values(c, w)
fig, ax = plt.subplots(figsize=(5, 3))
for k, name in enumerate(("high", "low")):
    ax.plot(range(1, s.shape[1]), s[k, 1:], marker="o", label=f"{name} circuit")
ax.set_xlabel("n-th robot on the circuit")
ax.set_ylabel("slot value s[k, n]")
ax.legend()

# %% [markdown]
# ## The slot-optimal allocation and the learners' equilibrium
#
# The slot model fills the most valuable slots first. Learners rewarded `w / t` earn the
# *average* `w_k c[k, n] / n`, so they settle where no robot gains by moving: a Nash
# equilibrium of the average-reward game. The two need not agree; here they do.

# %%
report = slot_report(c, w, 6)
print("slot-optimal (high:low):", report.optimum.counts, "throughput", round(report.optimum.throughput))
print("equilibria:", [e.counts for e in report.equilibria], "price of anarchy", report.price_of_anarchy)

# %% [markdown]
# ## A breakdown: vacancy or not?
#
# Remove a robot from the high-value circuit: its freed slot is worth more than the
# least valuable occupied slot, so a robot from the low circuit should move up -- a
# vacancy chain of length one. Remove a robot from the low circuit instead: nothing moves.

# %%
for name, k in (("high", 0), ("low", 1)):
    p = predict_vacancy(c, w, (3, 3), k)
    print(f"remove a {name}-circuit robot: vacancy={p.vacancy}, optimum {p.optimal}, moves {p.optimal_moves}")
