# %% [markdown]
# # Exact scheduling under interference: when idling pays
#
# For classical R||ΣwC an optimal schedule sequences every machine by Smith's rule, so
# it never pays to leave a machine idle while it has work. Under interaction it can:
# in `models/teaching/idling.toml` jobs a and b slow each other down tenfold while both
# run, so machine m2 should *wait* until a is done before it starts b (sum wC 3, not 20).

# %%
from tavc_sched.model import load_problem, model_path
from tavc_sched.scheduling import Schedule, evaluate, solve
from tavc_sched.scheduling.classify import classify

problem = load_problem(model_path("teaching/idling.toml"))
print(classify(problem))
best = solve(problem, solver="bnb")
print(f"{best.status}: sum wC = {best.objective:g}")
print(f"optimal over: {best.schedule_class}")

# %% [markdown]
# The rate reading: while allocation A holds a job progresses at rate 1/g(A). The
# evaluation lists the allocation slices (the paper's Fig. 1) and the completion times.

# %%
ev = evaluate(problem, best.schedule)
print(ev.completion_times)
print(ev.allocation_table())

# %% [markdown]
# Running both jobs from time 0 -- what a schedule without deliberate idling does -- costs
# 20: while both run each takes 10.

# %%
print(evaluate(problem, Schedule([[0], [1]])).objective)

# %%
fig = ev.figure(view="machine")
