"""Cross-validation of the two backends on the base experiment (six robots, TAVC).

The queueing backend abstracts the robots into FCFS targets and travel legs; the spatial
backend lets interference emerge from bodies and behaviours. Both run the same learners
on the same scenario (``models/scenarios/base.toml``); this check puts their state-time
distributions side by side, and asks the game/slot model what the spatial robots'
measured ``c[k, n]`` predicts.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from paper_checks._experiments import experiment, trials_dir
from paper_checks._framework import CheckResult, Claim, Context, timed, verdict
from paper_checks.check_predictions import pbr_distribution
from tavc_sched.games import slot_report
from tavc_sched.model import model_path
from tavc_sched.simulation.analysis.metrics import (
    measured_completion_frequencies,
    modal_state,
    total_variation,
)
from tavc_sched.simulation.scenario import load_scenario

NAME = "backends"
TITLE = "Cross-validation: queueing and spatial backends on the base experiment"

#: The other backend's base run, when reproduce runs on one backend: (trials, hours).
OTHER_RUN = {True: (2, 2.0), False: (6, 10.0)}


def _base(ctx: Context, backend: str):
    if backend == ctx.backend:
        return experiment(ctx, "base")
    from tavc_sched.simulation.experiments.running import run_experiment

    trials, hours = OTHER_RUN[ctx.quick]
    out = trials_dir(ctx, backend, cross=True)
    return ctx.shared(f"cross:{backend}", lambda: run_experiment(
        "base", backend=backend, trials=trials, hours=hours, jobs=ctx.jobs, out=out,
        progress=not ctx.quiet))


def _dist(result) -> dict[str, float]:
    table = result.run_table("base")
    return dict(zip(table["state"], table["mean"], strict=True))


@timed
def run(ctx: Context) -> CheckResult:
    """State-time distributions of both backends, their distance and modal states."""
    results = {b: _base(ctx, b) for b in ("queueing", "spatial")}
    dists = {b: _dist(r) for b, r in results.items()}
    states = sorted(set(dists["queueing"]) | set(dists["spatial"]), key=lambda s: -int(s.split(":")[0]))
    table = pd.DataFrame({"state": states,
                          **{f"{b}_mean_pct": [dists[b].get(s, 0.0) for s in states] for b in dists}})
    modal = {b: modal_state(r.run_table("base")) for b, r in results.items()}
    tv = total_variation(dists["queueing"], dists["spatial"])
    n_trials = {b: int(r.run_table("base")["n_trials"].max()) for b, r in results.items()}
    claims = [
        Claim("backends", "the two backends agree on the base experiment's modal state", "3:3 (paper)",
              f"queueing {modal['queueing']}, spatial {modal['spatial']}", "equal modal states",
              verdict(modal["queueing"] == modal["spatial"])),
        Claim("backends", "distance between the two backends' state-time distributions", "-",
              f"TV = {tv:.1f} points (trials: {n_trials})", "reported, no criterion", "info", must_hold=False),
    ]
    spatial = results["spatial"]
    a, b = spatial.windows["base"]
    c = measured_completion_frequencies(spatial.logs["base"], start_h=a, end_h=b, max_robots=6)
    w = [circ.value for circ in load_scenario(model_path("scenarios/base.toml")).circuits]
    if np.all(np.isfinite(c[:, 1:])) and np.all(c[:, 1:] > 0):
        report = slot_report(c, w, 6)
        eq = ", ".join(":".join(map(str, e.counts)) for e in report.equilibria)
        pbr = pbr_distribution(c, w, 6)
        claims.append(Claim("Part 3", "prediction from the spatial robots' measured c[k, n]", "3:3",
                            f"slot optimum {':'.join(map(str, report.optimum.counts))}, equilibria {eq}; "
                            f"perturbed best response modal {max(pbr, key=pbr.get)}, TV to the spatial "
                            f"distribution {total_variation(pbr, dists['spatial']):.1f} points",
                            "reported", "info", must_hold=False))
    else:
        claims.append(Claim("Part 3", "prediction from the spatial robots' measured c[k, n]", "3:3",
                            "c[k, n] not measured for every n in these runs", "reported", "info", must_hold=False))
    notes = [f"Backend of this reproduce: {ctx.backend}; the other backend ran "
             f"{OTHER_RUN[ctx.quick][0]} trials of {OTHER_RUN[ctx.quick][1]:g} h."]
    return CheckResult(NAME, TITLE, claims, tables={"state_time_by_backend": table}, notes=notes)


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
