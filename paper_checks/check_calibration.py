"""§5.3: the scenario's traversal times and the reward constraints Eqs. 10 and 11."""

from __future__ import annotations

import numpy as np
import pandas as pd

from paper_checks import paper_data as P
from paper_checks._framework import CheckResult, Claim, Context, timed, verdict
from tavc_sched.model import model_path
from tavc_sched.simulation.scenario import load_scenario
from tavc_sched.simulation.theory.queueing_model import (
    check_eq10_eq11,
    completion_frequencies,
    traversal_times,
)

NAME = "calibration"
TITLE = "Calibration: ~3000 traversals in 10 h and Eqs. 10-11 (MVA of the paper scenario)"


def _fit_claim(record: dict) -> Claim:
    """How well the shipped queueing model fits the spatial measurement it came from."""
    worst = max((abs(v) for k, v in record.items() if k.startswith("rel_error_")), default=None)
    if worst is None:
        return Claim("§5.3", "the queueing model is fitted to the spatial simulation", "-",
                     "no spatial fit recorded in the scenario", "reported", "info",
                     must_hold=False)
    return Claim("§5.3", "the queueing model is fitted to the spatial simulation's c[k, n]",
                 "-", f"rms relative error {record['rms_relative_error']:.3f}, worst "
                 f"{worst:.3f} (n = 1..6, both circuits)", "reported, no criterion", "info",
                 must_hold=False)


@timed
def run(ctx: Context) -> CheckResult:
    """MVA of ``models/scenarios/paper_base.toml``: t[k, n], traversals, Eqs. 10 and 11."""
    scenario = load_scenario(model_path("scenarios/paper_base.toml"))
    n_max = len(scenario.robots)
    c = completion_frequencies(scenario, n_max)  # per hour, c[:, 0] = 0
    t = traversal_times(scenario, n_max)  # seconds, t[:, 0] = nan
    n = np.arange(1, n_max + 1)
    values = [circ.value for circ in scenario.circuits]
    eq = check_eq10_eq11(t, values)
    per_trial = float(scenario.hours * (c[0, 3] + c[1, 3]))
    table = pd.DataFrame(
        {
            "n": n,
            **{f"t_{circ.name}_s": t[k, 1:] for k, circ in enumerate(scenario.circuits)},
            **{f"c_{circ.name}_per_h": c[k, 1:] for k, circ in enumerate(scenario.circuits)},
        }
    )
    ratio = float(np.min(eq["t4_over_t3"]))
    claims = [
        Claim(
            "§6.1",
            "six robots make about 3000 traversals in a 10-h trial",
            f"{P.TRAVERSALS_PER_TRIAL}",
            f"{per_trial:.0f} (MVA, 3:3)",
            "calibration target (the spatial dwell is tuned to t3 = 72 s), so not a test",
            "info",
            must_hold=False,
        ),
        Claim(
            "Eq. 10",
            "the 4th robot on a circuit earns less than the 3rd on the other",
            "holds for w = 2200 / 2000",
            f"t4/t3 = {ratio:.3f} (needs > {max(values) / min(values):.2f}); margin {eq['eq10_margin']:.3f}",
            "min r[y,3] / max r[x,4] > 1",
            verdict(eq["eq10"]),
        ),
        Claim(
            "Eq. 11",
            "the 3rd robot on the high circuit earns more than the 3rd on the low one",
            "holds for w = 2200 / 2000",
            f"margin {eq['eq11_margin']:.3f}",
            "r[high,3] / r[low,3] > 1",
            verdict(eq["eq11"]),
        ),
        _fit_claim(dict(scenario.queueing_params.calibration)),
    ]
    notes = [f"Scenario provenance: {scenario.queueing_params.provenance}"]
    return CheckResult(NAME, TITLE, claims, tables={"traversal_times": table}, notes=notes)


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
