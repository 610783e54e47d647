# %% [markdown]
# # Learning in the simulator and reading its figures
#
# Six robots on the paper's two circuits learn with TAVC (Q-learning, reward w/t,
# ε-greedy). The state h:l counts robots by the circuit of the last target each visited;
# the state-time distribution is the share of the stable period spent in each state.

# %%
from tavc_sched.model import model_path
from tavc_sched.simulation.analysis.metrics import (
    binomial_baseline,
    performance,
    state_time_distribution,
    summarize_state_time,
)
from tavc_sched.simulation.backends import get_backend
from tavc_sched.simulation.batch.runner import trial_seeds
from tavc_sched.simulation.scenario import load_scenario

scenario = load_scenario(model_path("scenarios/paper_base.toml"))
logs = get_backend("queueing").run_seeds(scenario, trial_seeds(1, 4), hours=5.0)
dist = state_time_distribution(logs, start_h=1.0)
print(summarize_state_time(dist).round(1))
print("random allocation (Eq. 12):", binomial_baseline(6).round(1).to_dict())

# %% [markdown]
# The same as the paper's Fig. 4: mean share of time per state over the trials (bars,
# with s.d.), and random allocation's binomial shares (markers).

# %%
from tavc_sched.simulation.experiments.running import state_time_figure

fig = state_time_figure({"TAVC, 4 trials of 5 h": summarize_state_time(dist)},
                        baseline=binomial_baseline(6), title="paper_base.toml")

# %% [markdown]
# Performance is the value-weighted delivery frequency (paper Figs. 5, 7, 8).

# %%
print(performance(logs, start_h=1.0))
