"""Pictures of an environment's state (``render_mode="rgb_array"``).

The queueing backend has no geometry to speak of, so its picture is a circuit diagram:
one lane per circuit (its name and value), each robot a dot in the lane of the circuit
it is working on (hollow before its first decision), the state h:l in the title. The
spatial backend draws its arena with :func:`~tavc_sched.simulation.backends.spatial.render.draw_world`
from a one-frame recording of the robots' poses.

Figures are drawn on matplotlib's Agg canvas directly (no pyplot state, no window).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["rgb_array"]


def _canvas(env: Any, size: tuple[float, float]) -> tuple[Figure, Any]:
    fig = env._figure
    if fig is None or tuple(fig.get_size_inches()) != size:
        fig = Figure(figsize=size, dpi=80)
        FigureCanvasAgg(fig)
        fig.add_subplot(1, 1, 1)
        env._figure = fig
    ax = fig.axes[0]
    ax.clear()
    return fig, ax


def _pixels(fig: Figure) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].copy()


def _queueing(env: Any) -> np.ndarray:
    drv = env.driver
    k = env.n_circuits
    fig, ax = _canvas(env, (6.0, 1.2 + 0.8 * k))
    colours = [f"C{i % 10}" for i in range(k)]
    for c in range(k):
        ax.axhspan(c - 0.4, c + 0.4, color=colours[c], alpha=0.12)
        ax.text(-0.2, c, f"{env.circuit_names[c]}\nw = {drv.core.values[c]:g}",
                ha="right", va="center", fontsize=8)
    lanes: dict[int, list[tuple[int, bool]]] = {c: [] for c in range(k)}
    for r, alive in enumerate(drv.core.alive):
        if alive:
            t = env._target[r]
            lanes[t if t >= 0 else drv.stepper.last_circuit(r)].append((r, t >= 0))
    for c, robots in lanes.items():
        for j, (r, working) in enumerate(robots):
            ax.plot(0.5 + j, c, "o", ms=12, color=colours[c],
                    mfc=colours[c] if working else "white", mec="black")
            ax.text(0.5 + j, c - 0.33, str(r), ha="center", va="top", fontsize=7)
    n = max([len(v) for v in lanes.values()] + [1])
    ax.set_xlim(-1.5, n + 0.5)
    ax.set_ylim(-0.6, k - 0.4)
    ax.set_axis_off()
    ax.set_title(f"t = {drv.now:.0f} s   state {env.state_label()}", fontsize=9)
    return _pixels(fig)


def _spatial(env: Any) -> np.ndarray:
    from tavc_sched.simulation.backends.spatial import kernel as K
    from tavc_sched.simulation.backends.spatial.render import Recording, draw_world

    st = env.driver.stepper
    n = len(env.driver.core.name)
    cur = st.istate[:n, K.I_CIRCUIT].copy()
    cur[cur < 0] = st.istate[:n, K.I_LAST][cur < 0]
    rec = Recording(st.world, st.params.radius, st.params.reach, np.array([env.driver.now]),
                    st.pose[None, :n].copy(), (st.istate[:n, K.I_ACTIVE] == 1)[None],
                    cur[None], tuple(env.circuit_names))
    w = st.world
    scale = 8.0 / max(w.width, w.height)
    fig, ax = _canvas(env, (max(4.0, w.width * scale + 1.0), max(3.0, w.height * scale + 0.6)))
    draw_world(ax, rec, 0)
    ax.set_title(f"t = {env.driver.now:.0f} s   state {env.state_label()}")
    return _pixels(fig)


def rgb_array(env: Any) -> np.ndarray:
    """The picture of ``env``'s state, ``(height, width, 3)`` ``uint8``.

    Examples
    --------
    >>> from tavc_sched.envs import aec_env
    >>> from tavc_sched.model import model_path
    >>> from tavc_sched.simulation.scenario import load_scenario
    >>> env = aec_env(load_scenario(model_path("scenarios/base.toml")), hours=0.05,
    ...               render_mode="rgb_array")
    >>> env.reset(seed=0)
    >>> img = env.render(); img.dtype, img.shape[2]
    (dtype('uint8'), 3)
    """
    return _spatial(env) if env.backend == "spatial" else _queueing(env)
