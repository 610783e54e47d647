"""Table 2, Figs. 6 and 7: filling a vacancy after a high-circuit breakdown."""

from __future__ import annotations

from paper_checks import paper_data as P
from paper_checks._experiments import experiment, experiment_claims, table_check
from paper_checks._framework import CheckResult, Context, timed

NAME = "table2"
TITLE = "Table 2 / Figs. 6-7: filling a vacancy (high-circuit breakdown), vs random and hand-coded"


@timed
def run(ctx: Context) -> CheckResult:
    """3:2 after the breakdown; performance above random and above the hand-coded group."""
    result = table_check(
        ctx, name=NAME, title=TITLE, experiment_name="vacancy", source="Table 2",
        paper=P.TABLE2, rows=(("vacancy", "tavc"), ("vacancy-random", "random")),
        captions={"state_time": "Fig. 6: state-time distributions after a high-circuit breakdown",
                  "performance": "Fig. 7: performance of TAVC, random and hand-coded control"},
    )
    hand = experiment(ctx, "hand-coded")
    result.claims += experiment_claims("Fig. 7 (hand-coded)", hand,
                                       skip=_shared_claims(hand, experiment(ctx, "vacancy")))
    return result


def _shared_claims(hand, vacancy) -> set[str]:
    """Claims of the hand-coded experiment that the vacancy experiment makes on the same runs.

    Both use ``vacancy-random`` as their random control (so "random matches the binomial
    baseline" is the same measurement) and both contain the breakdown runs, so only the
    claims about the hand-coded run itself are specific to it.
    """
    shared_runs = set(hand.logs) & set(vacancy.logs)
    skip = {f"breakdown removed a robot in every trial of {run}" for run in shared_runs}
    if hand.spec.control == vacancy.spec.control:
        skip.add("random matches the binomial baseline")
    return skip & set(vacancy.checks["claim"])


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
