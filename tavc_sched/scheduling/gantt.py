"""Gantt charts of evaluated schedules, with the allocation slices of paper Fig. 1.

Two views: machine-oriented (one row per machine, bars labelled with jobs) and
job-oriented (one row per job, bars labelled with machines, as in the paper's Fig. 1).
Every instant where the allocation changes is drawn as a dashed vertical line, and each
slice is labelled ``A1, A2, ...``; :meth:`Evaluation.allocation_table` lists them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from tavc_sched._plot import pyplot

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from tavc_sched.scheduling.semantics import Evaluation

__all__ = ["plot_gantt"]


def plot_gantt(
    evaluation: Evaluation,
    *,
    view: str = "machine",
    ax: Axes | None = None,
    slices: bool = True,
    title: str | None = None,
) -> Figure:
    """Draw a Gantt chart of an evaluated schedule.

    Parameters
    ----------
    evaluation
        The result of :func:`~tavc_sched.scheduling.semantics.evaluate`.
    view
        ``"machine"`` (rows are machines) or ``"job"`` (rows are jobs, paper Fig. 1).
    ax
        Axes to draw on; a new figure is made when omitted.
    slices
        Draw allocation changes as dashed lines and label the slices ``A1, A2, ...``.
    title
        Figure title; defaults to the problem name and ``Σ w C``.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> from tavc_sched.scheduling.schedule import Schedule
    >>> from tavc_sched.scheduling.semantics import evaluate
    >>> prob = NS(name="two", m=2, n=2, machines=[NS(name="M1"), NS(name="M2")],
    ...           jobs=[NS(name="a", weight=1.0), NS(name="b", weight=1.0)],
    ...           time=lambda i, j, A: 1.0 + i)
    >>> fig = plot_gantt(evaluate(prob, Schedule([[0], [1]])), view="job")
    >>> [t.get_text() for t in fig.axes[0].get_yticklabels()]
    ['a', 'b']
    """
    if view not in ("machine", "job"):
        raise ValueError(f"view must be 'machine' or 'job', got {view!r}")
    problem = evaluation.problem
    if ax is None:
        rows = problem.m if view == "machine" else problem.n
        fig, ax = pyplot().subplots(figsize=(8, 1.2 + 0.45 * max(rows, 1)))
    else:
        fig = ax.figure
    colours = pyplot().get_cmap("tab20")
    if view == "machine":
        labels = [mach.name for mach in problem.machines]
    else:
        labels = [job.name for job in problem.jobs]
    for i, job in enumerate(problem.jobs):
        j = int(evaluation.machine[i])
        s, c = float(evaluation.start[i]), float(evaluation.completion[i])
        row = j if view == "machine" else i
        text = job.name if view == "machine" else problem.machines[j].name
        ax.barh(row, c - s, left=s, height=0.6, color=colours(i % 20), edgecolor="black")
        ax.text((s + c) / 2, row, text, ha="center", va="center", fontsize=8)
    ax.set_yticks(range(len(labels)), labels)
    ax.invert_yaxis()
    ax.set_xlabel("time")
    ax.set_xlim(0, max(evaluation.makespan, 1e-9) * 1.02)
    if slices:
        for k, sl in enumerate(evaluation.slices):
            if k:
                ax.axvline(sl.t0, linestyle="--", color="grey", linewidth=0.8)
            ax.text(
                (sl.t0 + sl.t1) / 2,
                -0.65,
                f"A{k + 1}",
                ha="center",
                va="bottom",
                fontsize=7,
                color="grey",
            )
    ax.set_ylim(len(labels) - 0.5, -0.9)
    ax.set_title(
        title or f"{getattr(problem, 'name', '')}  Σ w C = {evaluation.objective:g}".strip()
    )
    fig.tight_layout()
    return fig
