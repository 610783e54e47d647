"""Eqs. 12 and 13 (random baselines) and Eq. 9's identity, measured in simulation."""

from __future__ import annotations

import pandas as pd

from paper_checks import paper_data as P
from paper_checks._experiments import experiment, quick_note
from paper_checks._framework import CheckResult, Claim, Context, timed, verdict
from tavc_sched.simulation.analysis.metrics import total_variation

NAME = "baselines"
TITLE = "Eqs. 12-13: random allocation is binomial; Eq. 9 measured"


def _baseline_claim(source: str, result, printed: dict, checked_in: str) -> tuple[Claim, pd.DataFrame]:
    """The random run beside the experiment's own baseline (Eq. 12 or 13) and the printed T.

    The pass/fail criterion on this distance is the experiment's claim "random matches the
    binomial baseline", reported by ``checked_in``; here the distance is information only,
    so a failure is counted once.
    """
    expected = result.baseline.set_index("state")["binomial_pct"]
    ours = result.run_table(result.spec.control).set_index("state")["mean"]
    paper_t = dict(zip(printed["states"], printed["T"], strict=True))
    frame = pd.DataFrame({"state": list(expected.index), "eq_pct": expected.to_numpy(),
                          "paper_T": [paper_t[s] for s in expected.index],
                          "ours_random_mean": [float(ours.get(s, 0.0)) for s in expected.index]})
    tv = total_variation(dict(zip(frame.state, frame.eq_pct, strict=True)),
                         dict(zip(frame.state, frame.ours_random_mean, strict=True)))
    claim = Claim(source, "random allocation follows the binomial shares", "closely aligned",
                  f"TV = {tv:.1f} points",
                  f"reported; the criterion is checked in {checked_in} "
                  "('random matches the binomial baseline')", "info", must_hold=False)
    return claim, frame


@timed
def run(ctx: Context) -> CheckResult:
    """Random runs against Eq. 12 (six robots) and Eq. 13 (3 + 3); Eq. 9's ratio."""
    base = experiment(ctx, "base")
    het = experiment(ctx, "heterogeneous")
    c12, t12 = _baseline_claim("Eq. 12", base, P.TABLE1, "table1")
    c13, t13 = _baseline_claim("Eq. 13", het, P.TABLE4, "table4")
    worst = max((t12.eq_pct - t12.paper_T).abs().max(), (t13.eq_pct - t13.paper_T).abs().max())
    # Printed to one decimal, so anything under 0.1 agrees to the printed precision;
    # Table 4 truncates 1.5625 to 1.5 where Table 1 rounds it to 1.6.
    printed = Claim("Eq. 12/13", "the printed T columns equal the equations (as percentages)",
                    "T columns", f"max |T - 100 x Eq| = {worst:.4f} points",
                    "< 0.1 (the printed precision)", verdict(worst < 0.1))
    eq9 = base.eq9[base.eq9["run"] == "base"]
    ratio = float(eq9["ratio"].mean())
    c9 = Claim("Eq. 9", "throughput = sum of average rewards (in aggregate)", "identity",
               f"sum of average rewards / throughput = {ratio:.3f} (mean over circuits and trials)",
               "reported; > 1 by Jensen's inequality when times vary", "info", must_hold=False)
    return CheckResult(NAME, TITLE, [c12, c13, printed, c9],
                       tables={"eq12": t12, "eq13": t13, "eq9": eq9}, notes=quick_note(ctx))


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
