"""Where a check's figures are drawn: in this process, or in the run's pool beside it.

Building a figure is cheap; drawing it into a PNG is most of the cost (about 0.25 s per
figure of the report, 14 of them in ``--quick``). With a pool of two or more workers the
checks run here while a worker draws: the figure travels pickled (matplotlib's own
pickle support; a figure of ours, never user input) and the PNG is the same, byte for
byte, as one drawn here. A check's ``result.json``, which marks it finished for a
resumed run, is written only once all its figures are on disk.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import Any

#: How every figure of the report is written (``bbox_inches``: legends outside the axes).
SAVE_OPTIONS = {"bbox_inches": "tight"}


def draw(fig: Any, path: Path, dpi: int) -> Path:
    """Write ``fig`` to ``path`` as a PNG (atomically) and close it."""
    from tavc_sched._io import save_figure
    from tavc_sched._plot import pyplot

    try:
        return save_figure(fig, path, dpi=dpi, **SAVE_OPTIONS)
    finally:
        pyplot().close(fig)


def _draw_pickled(data: bytes, path: str, dpi: int) -> str:
    """:func:`draw` for a figure pickled by :meth:`Figures.save` (runs in a worker)."""
    from tavc_sched._plot import pyplot

    pyplot()  # the backend, before unpickling makes the figure's canvas
    return str(draw(pickle.loads(data), Path(path), dpi))  # noqa: S301 - our own figure


class Figures:
    """The figures of a run: drawn in ``pool`` when given, else at once, here.

    Examples
    --------
    >>> import tempfile
    >>> from tavc_sched._plot import pyplot
    >>> figures = Figures(None)
    >>> fig, ax = pyplot().subplots()
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = figures.save(fig, Path(d) / "f.png")
    ...     done = []
    ...     figures.when_drawn(lambda: done.append(path.is_file()))
    >>> done
    [True]
    """

    def __init__(self, pool: Executor | None, *,
                 ready: Callable[[], bool] = lambda: True) -> None:
        self.pool = pool
        self.ready = ready  # whether a worker of the pool is free for figures yet
        self._held: list[tuple[bytes, Path, int]] = []  # pickled, waiting for ``ready``
        self._drawing: list[tuple[Future, bytes, Path, int]] = []
        self._waiting: list[tuple[int, Callable[[], None]]] = []
        self._finished = 0  # how many of _drawing are known to be on disk

    def save(self, fig: Any, path: Path, *, dpi: int = 100) -> Path:
        """Draw ``fig`` into ``path`` (now, or in the pool) and close it here."""
        if self.pool is None:
            return draw(fig, path, dpi)
        from tavc_sched._plot import pyplot

        self._held.append((pickle.dumps(fig), path, dpi))
        pyplot().close(fig)
        self._submit(force=False)
        return path

    def _submit(self, *, force: bool) -> None:
        """Hand the held figures to the pool once it is ready (or at once, ``force``)."""
        if not self._held or not (force or self.ready()):
            return
        held, self._held = self._held, []
        for data, path, dpi in held:
            try:
                future = self.pool.submit(_draw_pickled, data, str(path), dpi)
            except RuntimeError:  # the pool was stopped (BrokenExecutor is a RuntimeError)
                future = Future()
                future.set_exception(RuntimeError("pool stopped"))
            self._drawing.append((future, data, path, dpi))

    def when_drawn(self, then: Callable[[], None]) -> None:
        """Call ``then`` once every figure saved so far is on disk (at once if it is)."""
        self._waiting.append((len(self._drawing) + len(self._held), then))
        self.settle(block=False)

    def settle(self, *, block: bool = True) -> None:
        """Run the callbacks whose figures are drawn; with ``block``, wait for all."""
        self._submit(force=block)
        while self._waiting:
            upto, then = self._waiting[0]
            if upto > len(self._drawing) or not block and not all(
                    f.done() for f, *_ in self._drawing[self._finished:upto]):
                return
            self._finish_upto(upto)
            self._waiting.pop(0)
            then()
        if block:
            self._finish_upto(len(self._drawing))

    def rescue(self) -> None:
        """After a Ctrl-C: draw here every figure the pool has not drawn, then run every
        waiting callback (which stores the checks that finished), so that no check
        reported finished is lost. A second Ctrl-C meanwhile is held back."""
        from tavc_sched.simulation.batch._interrupt import sigint_ignored

        with sigint_ignored():
            held, self._held = self._held, []
            for data, path, dpi in held:
                lost: Future = Future()
                lost.set_exception(RuntimeError("interrupted"))
                self._drawing.append((lost, data, path, dpi))
            for future, data, path, dpi in self._drawing[self._finished:]:
                drawn = future.done() and not future.cancelled() and future.exception() is None
                if not drawn and not path.is_file():
                    draw(pickle.loads(data), path, dpi)  # noqa: S301 - our own figure
            self._finished = len(self._drawing)
            waiting, self._waiting = self._waiting, []
            for _, then in waiting:
                then()

    def _finish_upto(self, upto: int) -> None:
        """Wait for the first ``upto`` figures; one the pool lost is drawn here."""
        for future, data, path, dpi in self._drawing[self._finished:upto]:
            try:
                future.result()
            except Exception:  # BrokenProcessPool (a check stopped the pool)
                if not path.is_file():
                    draw(pickle.loads(data), path, dpi)  # noqa: S301 - our own figure
        self._finished = max(self._finished, upto)
