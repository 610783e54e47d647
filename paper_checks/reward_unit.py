"""How the learning curve shifts with the reward unit (``docs/learning.md``).

The paper does not fix the unit of its reward ``w / t``. For ε-greedy, choices compare
Q-values, so multiplying every reward and the initial Q-values by the same factor changes
nothing: the reward unit and the Q-init spread are **one** parameter, their ratio. With
the Q-tables initialised in ±0.1 (the paper's), reward scale 1e-3 (value per
millisecond, ours) makes a traversal's reward about 0.03, so the initial spread is about
three rewards; at 1e-1 it is 3 % of one. This script draws the vacancy experiment's
learning curve at several reward scales (everything else the paper's, the scenarios'
own seeds) and writes the figure shown in ``docs/learning.md``::

    .venv/bin/python -m paper_checks.reward_unit --out docs/img/reward_unit_curves.png
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import pandas as pd

#: Reward scales drawn (1e-3 is the paper's reading; see docs/learning.md).
SCALES = (1e-3, 1e-2, 1e-1)
HORIZONS = (10.0, 20.0, 30.0, 50.0, 100.0)


def curves(scales: Sequence[float] = SCALES, *, experiment: str = "vacancy",
           jobs: int | None = None, progress: bool = True) -> dict[float, object]:
    """The learning curve of ``experiment`` at every reward scale."""
    from tavc_sched.simulation.experiments.curves import learning_curve

    cache: dict = {}
    return {s: learning_curve(experiment, horizons=HORIZONS, jobs=jobs, progress=progress,
                              cache=cache,
                              parameters={"epsilon": {"learner.reward_scale": s}})
            for s in scales}


def table(by_scale: dict[float, object]) -> pd.DataFrame:
    """``reward_scale, horizon_h, learning, frozen, runner_up, modal_p`` for the figure.

    Examples
    --------
    >>> table({})
    Empty DataFrame
    Columns: [reward_scale, horizon_h, learning, frozen, runner_up, modal_p]
    Index: []
    """
    rows = []
    for scale, c in by_scale.items():
        pts = c.points[c.points["quantity"] == "predicted_share"]
        modal = c.modal.set_index("horizon_h")
        for h in c.horizons:
            at = pts[pts["horizon_h"] == h].set_index("role")["mean"]
            rows.append({"reward_scale": scale, "horizon_h": h, "learning": at.get("tavc"),
                         "frozen": at.get("frozen"), "runner_up": at.get("runner-up"),
                         "modal_p": modal["p"].get(h)})
    return pd.DataFrame(rows, columns=["reward_scale", "horizon_h", "learning", "frozen",
                                       "runner_up", "modal_p"])


def figure(frame: pd.DataFrame, predicted: str = "3:2"):
    """The predicted share over the horizon, one line per reward scale, frozen dashed."""
    from tavc_sched._plot import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    for scale, sub in frame.groupby("reward_scale"):
        line, = ax.plot(sub["horizon_h"], sub["learning"], "-o", ms=3,
                        label=f"learning, reward scale {scale:g}")
        ax.plot(sub["horizon_h"], sub["runner_up"], ":", color=line.get_color(), lw=1,
                label=f"  runner-up state, {scale:g}")
    frozen = frame.groupby("horizon_h")["frozen"].first()
    ax.plot(frozen.index, frozen.to_numpy(), "--", color="k", label="frozen twin (any scale)")
    ax.set_xscale("log")
    ax.set_xticks(list(HORIZONS), [f"{h:g}" for h in HORIZONS])
    ax.minorticks_off()
    ax.set_xlabel("training horizon H (h)")
    ax.set_ylabel(f"{predicted} share after the breakdown (%)")
    ax.set_title("Vacancy: the learning curve at three reward units\n"
                 "(Q-init ±0.1; paper's α, γ, ε; the scenarios' seeds)", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_checks.reward_unit",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", metavar="PNG", help="figure to write")
    parser.add_argument("--jobs", type=int, default=None)
    args = parser.parse_args(argv)
    frame = table(curves(jobs=args.jobs))
    print(frame.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if args.out:
        from tavc_sched._io import save_figure

        save_figure(figure(frame), args.out, dpi=110)
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
