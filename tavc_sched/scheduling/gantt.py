"""Gantt charts of evaluated schedules, with the allocation slices of paper Fig. 1.

Two views: machine-oriented (one row per machine, bars labelled with jobs) and
job-oriented (one row per job, bars labelled with machines, as in the paper's Fig. 1).
Every instant where the allocation changes is drawn as a dashed vertical line, and each
slice is labelled ``A1, A2, ...``; :meth:`Evaluation.allocation_table` lists them.

An *allocation* is what every machine is doing at an instant: the job it processes, or
nothing (``∅``). It changes only when a job starts or completes, and while it holds
every running job progresses at the rate its processing time under that allocation
gives (the rate reading, ``docs/scheduling.md``). The caption under the chart says so
and lists the slices, ``A1 [0, 1): m1 a, m2 ∅``, so that the figure explains itself.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from tavc_sched._plot import pyplot

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from tavc_sched.scheduling.semantics import Evaluation

__all__ = ["plot_gantt", "slices_caption", "SLICES_EXPLAINED"]

#: What the labels ``A1, A2, ...`` of a Gantt chart are (its caption's first sentence, and
#: ``tavc gantt --help``'s).
SLICES_EXPLAINED = ("A1, A2, ...: the allocation slices, the intervals between dashed lines "
                    "over which the allocation (the job each machine processes, ∅ = idle) "
                    "stays the same; processing times, and so each job's rate of progress, "
                    "depend on the allocation.")

#: The caption lists the slices' allocations up to this many slices (more would not fit).
CAPTION_SLICES = 8


def slices_caption(evaluation: Evaluation, *, width: int = 130) -> str:
    """The caption of a Gantt chart: what ``A1, A2, ...`` are and, for up to
    :data:`CAPTION_SLICES` slices, each one's interval and allocation.

    Parameters
    ----------
    evaluation
        The result of :func:`~tavc_sched.scheduling.semantics.evaluate`.
    width
        Characters per line of the caption.

    Returns
    -------
    str
        Lines joined by newlines.

    Examples
    --------
    >>> from types import SimpleNamespace as NS
    >>> from tavc_sched.scheduling.schedule import Schedule
    >>> from tavc_sched.scheduling.semantics import evaluate
    >>> prob = NS(name="two", m=2, n=2, machines=[NS(name="M1"), NS(name="M2")],
    ...           jobs=[NS(name="a", weight=1.0), NS(name="b", weight=1.0)],
    ...           time=lambda i, j, A: 1.0 + i)
    >>> print(slices_caption(evaluate(prob, Schedule([[0], [1]])), width=300))
    A1, A2, ...: the allocation slices, the intervals between dashed lines over which the allocation (the job each machine processes, ∅ = idle) stays the same; processing times, and so each job's rate of progress, depend on the allocation.
    A1 [0, 1): M1 a, M2 b;  A2 [1, 2): M1 ∅, M2 b
    """
    import textwrap

    problem = evaluation.problem
    lines = textwrap.wrap(SLICES_EXPLAINED, width)
    slices = list(evaluation.slices)
    if slices and len(slices) <= CAPTION_SLICES:
        def name(entry: int | None) -> str:
            # semantics.IDLE, spelled out: semantics imports this module for its figures.
            return "∅" if entry is None else problem.jobs[entry].name

        items = [f"A{k + 1} [{sl.t0:.4g}, {sl.t1:.4g}): "
                 + ", ".join(f"{mach.name} {name(entry)}"
                             for mach, entry in zip(problem.machines, sl.allocation, strict=True))
                 for k, sl in enumerate(slices)]
        lines += textwrap.wrap(";  ".join(items), width)
    elif slices:
        lines.append(f"{len(slices)} slices: Evaluation.allocation_table() (tavc solve, "
                     "tavc evaluate) lists them.")
    return "\n".join(lines)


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
        Draw allocation changes as dashed lines, label the slices ``A1, A2, ...`` and,
        on a figure made here, explain them in a caption (:func:`slices_caption`); on
        a given ``ax`` the x label says what they are.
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
    caption = slices_caption(evaluation) if slices and ax is None else ""
    caption_in = 0.13 * (caption.count("\n") + 1) + 0.08 if caption else 0.0
    if ax is None:
        rows = problem.m if view == "machine" else problem.n
        fig, ax = pyplot().subplots(figsize=(8, 1.2 + 0.45 * max(rows, 1) + caption_in))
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
    ax.set_xlabel("time" if caption or not slices else
                  "time (A1, A2, ...: allocation slices, intervals of constant allocation)")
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
    if caption:
        height = fig.get_figheight()
        fig.text(0.01, 0.05 / height, caption, ha="left", va="bottom", fontsize=7,
                 color="dimgrey")
        fig.tight_layout(rect=(0, caption_in / height, 1, 1))
    else:
        fig.tight_layout()
    return fig
