"""Summaries of a sweep store: per-point tables with t-based confidence intervals, plots.

:func:`point_table` gives one row per sweep point: its parameters, the derived value
ratio ``w1/w2`` (first over second circuit), the number of trials, the modal state of
the mean state-time distribution, the predicted (slot-optimal and equilibrium) states,
and for every numeric outcome the mean, sample s.d. and a Student-t confidence interval
``mean +- t_{(1+level)/2, n-1} s / sqrt(n)`` (level 0.9 by default, the paper's).
:func:`state_table` gives the same per point and state. :func:`plot_heatmaps` draws the
modal state and the share of time in the predicted state over two parameters (by
default ``learner.epsilon`` x ``w1/w2``); :func:`write_summary` writes it all to a
directory (``tavc results``).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tavc_sched._errors import ModelError
from tavc_sched._io import save_figure, write_with
from tavc_sched._text import plural
from tavc_sched.simulation.analysis.stats import t_interval as stats_t_interval
from tavc_sched.sweeps.store import ResultStore, load_manifest

__all__ = ["random_share", "t_interval", "point_table", "state_table", "plot_heatmaps",
           "plot_scatter", "write_summary",
           "default_axes", "RATIO"]

#: Name of the derived column ``value of circuit 0 / value of circuit 1``.
RATIO = "w1/w2"
_NUMERIC = ("optimal_share_pct", "equilibrium_share_pct", "robots_first", "value_per_hour",
            "deliveries", "convergence_h")


def t_interval(values: Sequence[float], level: float = 0.9) -> tuple[float, float, float, int]:
    """Mean, lower and upper bound of the two-sided Student-t interval, and n
    (:func:`tavc_sched.simulation.analysis.stats.t_interval`, where it is defined).

    Examples
    --------
    >>> t_interval([1.0, 2.0, 3.0], level=0.9)[3]
    3
    """
    return stats_t_interval(values, level)


def random_share(states: str) -> float:
    """Percent of time robots choosing uniformly at random spend in ``states`` (Eq. 12).

    ``states`` is one ``h:l`` label or several joined by ``|``; the baseline is the
    multinomial of :func:`tavc_sched.simulation.analysis.metrics.binomial_baseline`. NaN for "".

    Examples
    --------
    >>> round(random_share("3:3"), 4), round(random_share("2:4|4:2"), 4)   # 20/64, 30/64
    (31.25, 46.875)
    """
    from tavc_sched.simulation.analysis.metrics import binomial_baseline

    labels = [s for s in states.split("|") if s]
    if not labels:
        return math.nan
    counts = [int(x) for x in labels[0].split(":")]
    table = binomial_baseline(sum(counts), len(counts))
    return float(sum(table[s] for s in labels))


def _with_ratio(df: pd.DataFrame, manifest: Mapping[str, Any]) -> pd.DataFrame:
    ratio = {}
    for pid, entry in manifest.get("points", {}).items():
        values = list(entry.get("values", {}).values())
        ratio[pid] = values[0] / values[1] if len(values) >= 2 and values[1] else math.nan
    out = df.copy()
    out[RATIO] = out["point"].map(ratio).astype(float)
    return out


def _state_key(state: str) -> tuple[int, tuple[int, ...]]:
    parts = [int(x) for x in state.split(":")]
    return (sum(parts), tuple(parts))


def _distributions(df: pd.DataFrame) -> pd.DataFrame:
    """Long form (point, trial, state, share_pct) of the ``state_time_json`` column."""
    rows = [
        (p, t, s, float(v))
        for p, t, text in zip(df["point"], df["trial"], df["state_time_json"], strict=True)
        for s, v in json.loads(text).items()
    ]
    long = pd.DataFrame(rows, columns=["point", "trial", "state", "share_pct"])
    # A point lists the same states in every trial (same robots); fill gaps with 0 anyway.
    full = long.pivot_table(index=["point", "trial"], columns="state", values="share_pct",
                            fill_value=0.0)
    return full.stack().rename("share_pct").reset_index()


def _mean_first(text: str) -> float:
    """Time-average number of robots on the first circuit, from a state-time JSON."""
    share = json.loads(text)
    total = sum(share.values())
    if not total:
        return math.nan
    return sum(v * int(s.split(":")[0]) for s, v in share.items()) / total


def state_table(results: pd.DataFrame, *, level: float = 0.9) -> pd.DataFrame:
    """Per point and state: mean share of time (percent), s.d., t interval, n.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"point": ["p", "p"], "trial": [0, 1], "state_time_json": [
    ...     '{"0:1": 20.0, "1:0": 80.0}', '{"0:1": 40.0, "1:0": 60.0}']})
    >>> state_table(df)[["state", "mean", "n"]].values.tolist()
    [['0:1', 30.0, 2], ['1:0', 70.0, 2]]
    """
    if "state_time_json" not in results.columns:
        raise ModelError("the store has no state-time distributions (outcome 'state_time')",
                         key="outcomes")
    long = _distributions(results)
    rows = []
    for (point, state), g in long.groupby(["point", "state"], sort=False):
        mean, lo, hi, n = t_interval(g["share_pct"], level)
        rows.append({"point": point, "state": state, "mean": mean,
                     "sd": float(g["share_pct"].std(ddof=1)) if n > 1 else math.nan,
                     "ci_low": lo, "ci_high": hi, "n": n})
    out = pd.DataFrame(rows)
    out["_k"] = out["state"].map(_state_key)
    return out.sort_values(["point", "_k"], kind="stable").drop(columns="_k").reset_index(drop=True)


def point_table(results: pd.DataFrame, manifest: Mapping[str, Any], *,
                level: float = 0.9, states: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per sweep point: parameters, predictions, outcome means with t intervals.

    Columns: the parameters, ``w1/w2``, ``n_trials``, ``modal_state`` (of the mean
    state-time distribution), ``optimal_state``, ``equilibrium_states``,
    ``modal_is_optimal_pct`` (percentage of trials whose own modal state is the
    slot-optimal one) and, for each numeric outcome ``x`` (and ``robots_first``, the
    time-average number of robots on the first circuit), ``x_mean``, ``x_sd``,
    ``x_ci_low``, ``x_ci_high``; ``converged_pct`` is the percentage of trials with a
    finite convergence time (``convergence_h_*`` are over those trials). ``states``:
    :func:`state_table` of ``results`` if the caller has it already.
    """
    if results.empty:
        raise ModelError("the store holds no finished trials", key="points")
    params = list(manifest.get("parameters", []))
    df = _with_ratio(results, manifest)
    modal_mean = {}
    if "state_time_json" in df.columns:
        st = states if states is not None else state_table(df, level=level)
        for point, g in st.groupby("point", sort=False):
            modal_mean[point] = str(g.loc[g["mean"].idxmax(), "state"])
    if "state_time_json" in df.columns:
        df = df.assign(robots_first=[_mean_first(t) for t in df["state_time_json"]])
    rows = []
    for point, g in df.groupby("point", sort=True):
        row: dict[str, Any] = {"point": point}
        for p in (*params, RATIO):
            if p in g.columns:
                row[p] = g[p].iloc[0]
        row["n_trials"] = len(g)
        if modal_mean:
            row["modal_state"] = modal_mean.get(point, "")
        for col in ("optimal_state", "equilibrium_states"):
            if col in g.columns:
                row[col] = g[col].iloc[0]
        if "modal_state" in g.columns and "optimal_state" in g.columns:
            row["modal_is_optimal_pct"] = 100.0 * float((g["modal_state"] == g["optimal_state"])
                                                        .mean())
        if "converged" in g.columns:
            row["converged_pct"] = 100.0 * float(g["converged"].astype(bool).mean())
        for col in _NUMERIC:
            if col not in g.columns:
                continue
            x = g[col].to_numpy(float)
            mean, lo, hi, n = t_interval(x, level)
            row[f"{col}_mean"] = mean
            row[f"{col}_sd"] = float(np.nanstd(x, ddof=1)) if n > 1 else math.nan
            row[f"{col}_ci_low"], row[f"{col}_ci_high"] = lo, hi
        for kind, states in (("optimal", row.get("optimal_state")),
                             ("equilibrium", row.get("equilibrium_states"))):
            if f"{kind}_share_pct_mean" not in row:
                continue
            base = random_share(str(states or ""))
            row[f"{kind}_random_pct"] = base
            # The t interval against the random baseline: +1 above, -1 below, 0 neither.
            lo, hi = row[f"{kind}_share_pct_ci_low"], row[f"{kind}_share_pct_ci_high"]
            row[f"{kind}_vs_random"] = (1 if lo > base else -1 if hi < base else 0
                                        ) if math.isfinite(base) and math.isfinite(lo) else 0
        rows.append(row)
    out = pd.DataFrame(rows)
    keys = [p for p in params if p in out.columns]
    return out.sort_values(keys, kind="stable").reset_index(drop=True) if keys else out


def default_axes(table: pd.DataFrame, parameters: Sequence[str]) -> tuple[str | None, str | None]:
    """The heatmap axes: ``learner.epsilon`` (else the first parameter) on x, ``w1/w2`` if
    a circuit value varies (else the next parameter) on y.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"learner.epsilon": [0.1, 0.2], "circuits.high.value": [1, 2],
    ...                   "w1/w2": [0.5, 1.0]})
    >>> default_axes(t, ["circuits.high.value", "learner.epsilon"])
    ('learner.epsilon', 'w1/w2')
    """
    params = [p for p in parameters if p in table.columns and table[p].nunique() > 1]
    x = "learner.epsilon" if "learner.epsilon" in params else (params[0] if params else None)
    value_keys = [p for p in params if p.startswith("circuits") and p.endswith(".value")]
    if value_keys and RATIO in table.columns and table[RATIO].nunique() > 1:
        y = RATIO
    else:
        y = next((p for p in params if p != x), None)
    return x, y


def _check_varies(table: pd.DataFrame, axis: str | None, flag: str,
                  parameters: Sequence[str]) -> None:
    """Refuse a heatmap axis asked for that has one value (the heatmap would be one line).

    Examples
    --------
    >>> t = pd.DataFrame({"a": [1, 1], "b": [1, 2]})
    >>> _check_varies(t, "a", "--x", ["a", "b"])
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: --x: 'a' has one value in this store (1); a heatmap axis must vary: expected one of b
    """
    if axis is None or table[axis].nunique(dropna=False) > 1:
        return
    varying = [p for p in parameters if p in table.columns and table[p].nunique() > 1]
    raise ModelError(f"{axis!r} has one value in this store ({table[axis].iloc[0]}); a heatmap "
                     f"axis must vary: expected one of {', '.join(varying) or '(none varies)'}",
                     key=flag)


def _grid(table: pd.DataFrame, x: str, y: str, value: str) -> pd.DataFrame:
    if not pd.api.types.is_numeric_dtype(table[value]):
        return table.pivot_table(index=y, columns=x, values=value,
                                 aggfunc=lambda s: s.mode().iloc[0])
    return table.pivot_table(index=y, columns=x, values=value, aggfunc="mean")


def _scattered(table: pd.DataFrame, x: str, y: str) -> bool:
    # A random sample has no grid: more than 12 distinct values on an axis, or many
    # empty cells, and a scatter plot shows it better than a sparse heatmap.
    nx, ny = table[x].nunique(), table[y].nunique()
    return nx > 12 or ny > 12 or nx * ny > 2 * len(table)


def plot_scatter(table: pd.DataFrame, x: str, y: str, *, title: str = "",
                 share: str = "optimal_share_pct"):  # -> matplotlib Figure
    """The panels of :func:`plot_heatmaps` as scatter plots, for randomly sampled points.

    Each point is labelled with its modal state (bold where it is the predicted state)
    and coloured by the mean share of time in the predicted state, and by that share
    minus the random-choice baseline.
    """
    from tavc_sched._plot import pyplot

    plt = pyplot()

    kind = "optimal" if share == "optimal_share_pct" else "equilibrium"
    pred_col = "optimal_state" if kind == "optimal" else "equilibrium_states"
    panels = [(f"{share}_mean", "magma", "% of stable time",
               f"share of time in the {'slot-optimal' if kind == 'optimal' else 'equilibrium'}"
               " state (mean)")]
    if f"{kind}_random_pct" in table.columns:
        table = table.assign(_lift=table[f"{share}_mean"] - table[f"{kind}_random_pct"])
        panels.append(("_lift", "PuOr_r", "percentage points", "minus random choice"))
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 4.8),
                             constrained_layout=True, squeeze=False)
    for ax, (col, cmap, label, head) in zip(axes[0], panels, strict=True):
        values = table[col].to_numpy(float)
        lim = float(np.nanmax(np.abs(values))) if col == "_lift" else None
        sc = ax.scatter(table[x], table[y], c=values, cmap=cmap, s=90, edgecolors="k",
                        vmin=-lim if lim else 0.0, vmax=lim)
        fig.colorbar(sc, ax=ax, label=label)
        for _, r in table.iterrows():
            state = str(r.get("modal_state", ""))
            hit = state in str(r.get(pred_col, "")).split("|")
            ax.annotate(state, (r[x], r[y]), textcoords="offset points", xytext=(0, 7),
                        ha="center", fontsize=7, fontweight="bold" if hit else "normal")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(head + "\n(labels: modal state; bold = the predicted state)")
    if title:
        fig.suptitle(title)
    return fig


def _fmt(v: Any) -> str:
    return f"{v:.3g}" if isinstance(v, float | np.floating) else str(v)


def plot_heatmaps(table: pd.DataFrame, x: str, y: str, *, title: str = "",
                  share: str = "optimal_share_pct"):  # -> matplotlib Figure
    """Heatmaps over ``x`` by ``y``: the modal state; the mean share of time in the
    predicted state (``share``: ``optimal_share_pct`` or ``equilibrium_share_pct``); and
    that share minus the random-choice baseline (:func:`random_share`).

    Modal-state cells are coloured by the robots on the first circuit and boxed where
    the modal state is the predicted one. In the last panel ``*`` marks points whose t
    interval excludes the baseline.
    """
    from tavc_sched._plot import pyplot

    plt = pyplot()

    kind = "optimal" if share == "optimal_share_pct" else "equilibrium"
    pred_col = "optimal_state" if kind == "optimal" else "equilibrium_states"
    has_base = f"{kind}_random_pct" in table.columns
    fig, axes = plt.subplots(1, 3 if has_base else 2, figsize=(16 if has_base else 11, 4.6),
                             constrained_layout=True)
    modal = _grid(table, x, y, "modal_state")
    pred = _grid(table, x, y, pred_col) if pred_col in table.columns else None
    first = modal.map(lambda s: float(str(s).split(":")[0]) if isinstance(s, str) and s
                      else np.nan)
    total = max((sum(int(v) for v in str(s).split(":")) for s in modal.to_numpy().ravel()
                 if isinstance(s, str) and s), default=1)
    ax = axes[0]
    im = ax.imshow(first.to_numpy(float), origin="lower", cmap="coolwarm", vmin=0, vmax=total,
                   aspect="auto")
    fig.colorbar(im, ax=ax, label="robots on the first circuit in the modal state")
    for i in range(modal.shape[0]):
        for j in range(modal.shape[1]):
            s = modal.iat[i, j]
            hit = pred is not None and isinstance(s, str) and s in str(pred.iat[i, j]).split("|")
            ax.text(j, i, str(s), ha="center", va="center", fontsize=9, color="black",
                    fontweight="bold" if hit else "normal")
            if hit:
                ax.add_patch(plt.Rectangle((j - 0.45, i - 0.45), 0.9, 0.9, fill=False,
                                           ec="black", lw=1.5))
    ax.set_title(f"modal state (boxed: = {'slot-optimal' if kind == 'optimal' else 'equilibrium'})")
    grids = [modal]
    mean = _grid(table, x, y, f"{share}_mean")
    panels = [(axes[1], mean, "magma", 0.0, None, "% of stable time",
               f"share of time in the {'slot-optimal' if kind == 'optimal' else 'equilibrium'}"
               " state (mean)", None)]
    if has_base:
        lift = _grid(table.assign(_lift=table[f"{share}_mean"] - table[f"{kind}_random_pct"]),
                     x, y, "_lift")
        sign = _grid(table, x, y, f"{kind}_vs_random")
        bound = float(np.nanmax(np.abs(lift.to_numpy(float)))) or 1.0
        panels.append((axes[2], lift, "PuOr_r", -bound, bound, "percentage points",
                       "minus random choice (*: t interval excludes it)", sign))
    for a, g, cmap, vmin, vmax, label, head, marks in panels:
        im2 = a.imshow(g.to_numpy(float), origin="lower", cmap=cmap, vmin=vmin, vmax=vmax,
                       aspect="auto")
        fig.colorbar(im2, ax=a, label=label)
        hi = np.nanmax(g.to_numpy(float)) if g.size else 0.0
        for i in range(g.shape[0]):
            for j in range(g.shape[1]):
                v = g.iat[i, j]
                mark = ""
                if marks is not None and not pd.isna(marks.iat[i, j]):
                    mark = "*" if int(round(marks.iat[i, j])) else ""
                dark = cmap == "magma" and (pd.isna(v) or v < 0.6 * hi)
                a.text(j, i, "" if pd.isna(v) else f"{0.0 if abs(v) < 0.5 else v:.0f}{mark}",
                       ha="center", va="center",
                       fontsize=9, color="white" if dark else "black")
        a.set_title(head)
        grids.append(g)
    for a, g in zip(axes, grids, strict=True):
        a.set_xticks(range(g.shape[1]), [_fmt(v) for v in g.columns])
        a.set_yticks(range(g.shape[0]), [_fmt(v) for v in g.index])
        a.set_xlabel(x)
        a.set_ylabel(y)
    if title:
        fig.suptitle(title)
    return fig


def write_summary(root: str | os.PathLike[str], out: str | os.PathLike[str] | None = None, *,
                  x: str | None = None, y: str | None = None, level: float = 0.9,
                  share: str = "optimal_share_pct", plots: bool = True) -> dict[str, Path]:
    """Write ``points.csv``, ``states.csv`` and ``heatmaps.png`` of the store at ``root``.

    ``out`` defaults to ``root/summary``. The heatmaps need two axes (given, or from
    :func:`default_axes`) and the ``modal_state`` and ``predicted_share`` outcomes; they
    are skipped otherwise, or with ``plots=False``. Returns the written paths by name.
    """
    manifest = load_manifest(root)
    results = ResultStore(root).read()  # the manifest is checked just above
    if manifest.get("fingerprint", {}).get("experiment"):
        return _write_chain_summary(manifest, results, root, out, x=x, y=y, plots=plots)
    states = state_table(results, level=level) if "state_time_json" in results.columns else None
    table = point_table(results, manifest, level=level, states=states)
    out_dir = Path(out) if out is not None else Path(root) / "summary"
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {"points": out_dir / "points.csv"}
    write_with(written["points"], lambda tmp: table.to_csv(tmp, index=False))
    if "state_time_json" in results.columns:
        written["states"] = out_dir / "states.csv"
        write_with(written["states"], lambda tmp: states.to_csv(tmp, index=False))
    dx, dy = default_axes(table, manifest.get("parameters", []))
    for axis, flag in ((x, "--x"), (y, "--y")):
        if axis is not None and axis not in table.columns:
            raise ModelError(f"no such parameter {axis!r}; expected one of "
                             f"{', '.join([*manifest.get('parameters', []), RATIO])}", key=flag)
        _check_varies(table, axis, flag, [*manifest.get("parameters", []), RATIO])
    x, y = x or dx, y or dy
    if plots and x and y and {"modal_state", f"{share}_mean"} <= set(table.columns):
        import matplotlib.pyplot as plt

        n = int(table["n_trials"].min())
        plot = plot_scatter if _scattered(table, x, y) else plot_heatmaps
        fig = plot(table, x, y, share=share,
                            title=f"{manifest.get('name', '')}: {plural(len(table), 'point')}, "
                                  f">= {plural(n, 'trial')} each")
        written["heatmaps"] = out_dir / "heatmaps.png"
        save_figure(fig, written["heatmaps"], dpi=110)
        plt.close(fig)
    return written


def _write_chain_summary(manifest: Mapping[str, Any], results: pd.DataFrame,
                         root: str | os.PathLike[str], out: str | os.PathLike[str] | None, *,
                         x: str | None, y: str | None, plots: bool) -> dict[str, Path]:
    """``points.csv`` and ``heatmaps.png`` of an experiment sweep (``sweeps.chains``)."""
    from tavc_sched.sweeps.chains import chain_heatmaps, chain_table

    parameters = list(manifest.get("parameters", []))
    table = chain_table(results, parameters)
    out_dir = Path(out) if out is not None else Path(root) / "summary"
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {"points": out_dir / "points.csv"}
    write_with(written["points"], lambda tmp: table.to_csv(tmp, index=False))
    for axis, flag in ((x, "--x"), (y, "--y")):
        if axis is not None and axis not in table.columns:
            raise ModelError(f"no such parameter {axis!r}; expected one of "
                             f"{', '.join(parameters)}", key=flag)
        _check_varies(table, axis, flag, parameters)
    x = x or ("learner.gamma" if "learner.gamma" in parameters else parameters[0])
    rest = [p for p in parameters if p != x]
    y = y or ("learner.epsilon" if "learner.epsilon" in rest else (rest[0] if rest else x))
    facets = [p for p in parameters if p not in (x, y)]
    if plots and len(parameters) >= 2:
        import matplotlib.pyplot as plt

        fig = chain_heatmaps(table, x, y, facets,
                             title=f"{manifest.get('name', '')}: {plural(len(table), 'point')}, "
                                   f">= {plural(int(table['n_trials'].min()), 'trial')} each "
                                   "\n(*: learning effect; boxed: the predicted state beats its runner-up; both paired, "
                                   "Benjamini-Hochberg over the points, 10 %)")
        written["heatmaps"] = out_dir / "heatmaps.png"
        save_figure(fig, written["heatmaps"], dpi=100)
        plt.close(fig)
    return written
