"""Table 4, Fig. 9: heterogeneous robots (3 fast, 3 slow) with softmax selection."""

from __future__ import annotations

from paper_checks import paper_data as P
from paper_checks._experiments import experiment, parameter_sets, table_check
from paper_checks._framework import CheckResult, Claim, Context, timed

NAME = "table4"
TITLE = "Table 4 / Fig. 9: heterogeneous robots with softmax (f:s states)"


#: A third seed set for Table 4 (besides the scenarios' own and the calibration seeds).
EXTRA_SEED = 1
#: The parameter sets Table 4 reports besides the paper's: the working set's softmax
#: scale. (paper-horizon gives softmax no horizon: no candidate passed its rule on
#: Table 4, so it would repeat the paper's runs.)
SETS = ("working",)


@timed
def run(ctx: Context) -> CheckResult:
    """3:0 above random and above its frozen twin; performance; Q-tables (§6.2); the largest
    relative increase (info), on the paper's parameters and the working set's softmax scale."""
    from tavc_sched.simulation.experiments.running import largest_relative_increase

    result = table_check(
        ctx, name=NAME, title=TITLE, experiment_name="heterogeneous", source="Table 4",
        paper=P.TABLE4, rows=(("heterogeneous", "tavc"), ("heterogeneous-random", "random")),
        captions={"state_time": "State-time distributions, heterogeneous robots",
                  "performance": "Performance, heterogeneous robots",
                  "difference": "Fig. 9: difference to random allocation (absolute and relative)"},
        extra_seeds=(EXTRA_SEED,), sets=SETS,
    )
    for label, parameters, seed in parameter_sets(ctx, extra_seeds=(EXTRA_SEED,), sets=SETS,
                                                  calibration=True, selection="softmax"):
        r = experiment(ctx, "heterogeneous", parameters, seed)
        state, value = largest_relative_increase(r.run_table("heterogeneous"),
                                                 r.run_table("heterogeneous-random"))
        tag = "" if parameters == "paper" else f" [{label}]"
        result.claims.append(Claim(
            "Fig. 9 b" + tag, "state with the largest relative increase over random",
            "0:3 in the text; 3:0 in Table 4 and the model", f"{state} ({value:+.2f})",
            "reported, no criterion", "info", must_hold=False))
    return result


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
