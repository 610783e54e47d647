"""Table 4, Fig. 9: heterogeneous robots (3 fast, 3 slow) with softmax selection."""

from __future__ import annotations

from paper_checks import paper_data as P
from paper_checks._experiments import table_check
from paper_checks._framework import CheckResult, Context, timed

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
    """The paper's own Table 4 claims (3:0 the largest relative increase over random, its
    share above random, performance above random, the fast robots' larger Q(high) -
    Q(low)), each with its learning effect, and the stricter ones, labelled; on the
    paper's parameters and the working set's softmax scale."""
    return table_check(
        ctx, name=NAME, title=TITLE, experiment_name="heterogeneous", source="Table 4",
        paper=P.TABLE4, rows=(("heterogeneous", "tavc"), ("heterogeneous-random", "random")),
        captions={"state_time": "State-time distributions, heterogeneous robots",
                  "performance": "Performance, heterogeneous robots",
                  "difference": "Fig. 9: difference to random allocation (absolute and relative)"},
        extra_seeds=(EXTRA_SEED,), sets=SETS,
    )


if __name__ == "__main__":
    import sys

    from paper_checks._framework import main_for

    sys.exit(main_for(__name__))
