"""Pictures of the spatial simulation, in the style of the paper's Fig. 3.

:func:`draw_world` draws the arena, the targets (with their reach discs), the circuits
as dashed arrows, the robots as Pioneer 2DX footprints (0.45 m x 0.38 m rectangles
with a heading tick; the physics uses the equal-area disc, drawn faintly) and their
recent trails. :func:`record` runs a trial and samples poses; :func:`render_png` and
:func:`render_gif` (matplotlib's ``PillowWriter``; needs pillow) write files.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.patches import Circle, FancyArrowPatch, Polygon

from tavc_sched._errors import SolverError
from tavc_sched._plot import pyplot
from tavc_sched._rng import RngLike
from tavc_sched.simulation.backends.spatial import kernel as K
from tavc_sched.simulation.backends.spatial.backend import SpatialTrial
from tavc_sched.simulation.backends.spatial.params import PIONEER_LENGTH, PIONEER_WIDTH
from tavc_sched.simulation.backends.spatial.world import World
from tavc_sched.simulation.scenario import Scenario

plt = pyplot()  # Agg unless a file or notebook backend is in use

__all__ = ["Recording", "record", "draw_world", "render_png", "render_gif"]

_COLOURS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


@dataclass(frozen=True)
class Recording:
    """Poses sampled from a trial: ``poses[f]`` ``(R, 3)``, ``active[f]``, ``circuit[f]``;
    ``reach`` the pick-up / delivery distance drawn around the targets."""

    world: World
    radius: float
    reach: float
    times: np.ndarray
    poses: np.ndarray
    active: np.ndarray
    circuit: np.ndarray
    names: tuple[str, ...]


def record(scenario: Scenario, *, seconds: float = 120.0, every: float = 0.5,
           rng: RngLike = None) -> Recording:
    """Run ``seconds`` of a trial and sample every robot's pose each ``every`` seconds.

    Examples
    --------
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [2, 6], "sink": [2, 2]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> rec = record(sc, seconds=5, every=1.0, rng=1)
    >>> rec.poses.shape
    (6, 2, 3)
    """
    seed = scenario.seed if rng is None else rng
    trial = SpatialTrial(scenario, seed, hours=seconds / 3600.0)
    stride = max(1, int(round(every / trial.dt)))
    n = trial.n_robots
    times, poses, active, circuit = [], [], [], []
    while True:
        times.append(trial.step * trial.dt)
        poses.append(trial.pose[:n].copy())
        active.append(trial.active[:n].copy())
        # The circuit a robot works on, else (deciding) the one it last visited.
        cur = trial.istate[:n, K.I_CIRCUIT].copy()
        cur[cur < 0] = trial.istate[:n, K.I_LAST][cur < 0]
        circuit.append(cur)
        if trial.step >= trial.horizon_step:
            break
        trial.run_until(trial.step + stride)
    return Recording(trial.world, trial.params.radius, trial.params.reach, np.array(times),
                     np.array(poses),
                     np.array(active), np.array(circuit), trial.names)


def _footprint(x: float, y: float, th: float) -> np.ndarray:
    hl, hw = PIONEER_LENGTH / 2, PIONEER_WIDTH / 2
    corners = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    c, s = math.cos(th), math.sin(th)
    return corners @ np.array([[c, s], [-s, c]]) + (x, y)


def draw_world(ax, rec: Recording, frame: int = -1, *, trail_seconds: float = 30.0) -> None:
    """Draw frame ``frame`` of a recording on ``ax`` (arena, targets, circuits, robots)."""
    w = rec.world
    ax.clear()
    for x1, y1, x2, y2 in w.walls:
        ax.plot([x1, x2], [y1, y2], color="black", lw=2.5, solid_capstyle="round")
    for k, name in enumerate(rec.names):
        col = _COLOURS[k % len(_COLOURS)]
        src, snk = w.targets[k]
        for (px, py), label, marker in ((src, "source", "^"), (snk, "sink", "s")):
            ax.add_patch(Circle((px, py), rec.reach, fill=False, ls=":", lw=0.8, color=col))
            ax.plot(px, py, marker=marker, ms=11, color=col, mec="black")
            ax.annotate(f"{label} {name}", (px, py), xytext=(0, 12),
                        textcoords="offset points", ha="center", fontsize=8)
        for a, b in ((snk, src), (src, snk)):
            ax.add_patch(FancyArrowPatch(tuple(a), tuple(b), arrowstyle="-|>",
                                         mutation_scale=14, ls="--", lw=1.2, color=col,
                                         connectionstyle="arc3,rad=0.25",
                                         shrinkA=14, shrinkB=14))
    f = frame % len(rec.times)
    t_now = rec.times[f]
    first = int(np.searchsorted(rec.times, t_now - trail_seconds))
    for i in range(rec.poses.shape[1]):
        if not rec.active[f, i]:
            continue
        k = int(rec.circuit[f, i])
        col = _COLOURS[k % len(_COLOURS)] if k >= 0 else "grey"
        seg = rec.poses[first: f + 1, i, :2]
        ax.plot(seg[:, 0], seg[:, 1], color=col, lw=0.8, alpha=0.5)
        x, y, th = rec.poses[f, i]
        ax.add_patch(Polygon(_footprint(x, y, th), closed=True, fc=col, ec="black",
                             lw=0.6, alpha=0.9))
        ax.add_patch(Circle((x, y), rec.radius, fill=False, lw=0.3, color="black",
                            alpha=0.4))
        ax.plot([x, x + 0.3 * math.cos(th)], [y, y + 0.3 * math.sin(th)], color="black",
                lw=1.0)
    ax.set_xlim(-0.3, w.width + 0.3)
    ax.set_ylim(-0.3, w.height + 0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(f"t = {t_now:.0f} s")


def _figure(world: World):
    scale = 8.0 / max(world.width, world.height)
    return plt.subplots(figsize=(max(4.0, world.width * scale + 1.0),
                                 max(3.0, world.height * scale + 0.6)))


def render_png(scenario: Scenario, out: str | Path, *, seconds: float = 120.0,
               rng: RngLike = None, dpi: int = 120) -> Path:
    """Run ``seconds`` and draw the last moment with 30 s trails to a PNG.

    Examples
    --------
    >>> import tempfile, os
    >>> sc = Scenario.from_mapping({
    ...     "circuits": [{"name": "a", "value": 1.0, "source": [2, 6], "sink": [2, 2]}],
    ...     "robots": {"count": 2, "speed": 0.25}})
    >>> p = render_png(sc, os.path.join(tempfile.mkdtemp(), "a.png"), seconds=5, rng=1)
    >>> p.stat().st_size > 1000
    True
    """
    rec = record(scenario, seconds=seconds, rng=rng)
    fig, ax = _figure(rec.world)
    draw_world(ax, rec, -1)
    ax.set_title(f"{scenario.name}: t = {rec.times[-1]:.0f} s, trails of the last 30 s")
    fig.tight_layout()
    from tavc_sched._io import save_figure

    out = save_figure(fig, out, dpi=dpi)
    plt.close(fig)
    return out


def render_gif(scenario: Scenario, out: str | Path, *, seconds: float = 60.0,
               rng: RngLike = None, fps: int = 10, speedup: float = 5.0,
               dpi: int = 80) -> Path:
    """Animate ``seconds`` of a trial to a GIF (``speedup`` x real time).

    Needs pillow (matplotlib's ``PillowWriter``); raises :class:`SolverError` if absent.
    """
    try:
        import PIL  # noqa: F401
        from matplotlib.animation import FuncAnimation, PillowWriter
    except ImportError as exc:  # pragma: no cover - pillow ships with matplotlib
        raise SolverError("GIF output needs pillow (pip install pillow)") from exc
    rec = record(scenario, seconds=seconds, every=speedup / fps, rng=rng)
    fig, ax = _figure(rec.world)
    anim = FuncAnimation(fig, lambda f: draw_world(ax, rec, f, trail_seconds=20.0),
                         frames=len(rec.times), interval=1000 / fps)
    from tavc_sched._io import write_with

    def write(tmp: Path) -> None:
        # Pillow takes the format from the file name, and the atomic writer's temporary
        # name ends in .tmp: draw into a .gif of a scratch folder, then copy it there.
        with tempfile.TemporaryDirectory() as scratch:
            gif = Path(scratch) / "animation.gif"
            anim.save(gif, writer=PillowWriter(fps=fps), dpi=dpi)
            shutil.copyfile(gif, tmp)

    out = write_with(out, write)
    plt.close(fig)
    return out
