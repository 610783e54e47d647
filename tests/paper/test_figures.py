"""Figures drawn in a worker are the figures drawn here, and a check is stored only
once its figures are on disk (paper_checks/_figures.py)."""

from __future__ import annotations

from concurrent.futures import Future, ProcessPoolExecutor

import pytest

from paper_checks._figures import Figures
from tavc_sched._plot import pyplot


def _figure():
    fig, ax = pyplot().subplots(figsize=(3, 2))
    ax.plot([0, 1, 2], [2, 0, 1], label="a line")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))  # outside: bbox_inches matters
    ax.set_title("a title")
    return fig


@pytest.fixture(scope="module")
def pool():
    with ProcessPoolExecutor(1) as executor:
        yield executor


def test_a_figure_drawn_in_a_worker_is_the_same_png(tmp_path, pool):
    # Figures other tests left open in this process are not this test's to count.
    pyplot().close("all")
    here, there = tmp_path / "here.png", tmp_path / "there.png"
    Figures(None).save(_figure(), here)
    figures = Figures(pool)
    figures.save(_figure(), there)
    figures.settle()
    assert there.read_bytes() == here.read_bytes()
    assert not pyplot().get_fignums()  # both closed here


def test_callbacks_wait_for_the_figures_saved_before_them(tmp_path, pool):
    gate = {"open": False}
    figures = Figures(pool, ready=lambda: gate["open"])
    seen = []
    figures.save(_figure(), tmp_path / "a.png")
    figures.when_drawn(lambda: seen.append(("first", (tmp_path / "a.png").is_file())))
    figures.save(_figure(), tmp_path / "b.png")
    figures.when_drawn(lambda: seen.append(("second", (tmp_path / "b.png").is_file())))
    figures.settle(block=False)
    assert seen == []  # held: the pool is not ready, so nothing is drawn yet
    assert not (tmp_path / "a.png").exists()
    figures.settle()  # the end of a run: drawn whether or not the pool became ready
    assert seen == [("first", True), ("second", True)]


def test_without_a_pool_the_callback_runs_at_once(tmp_path):
    seen = []
    figures = Figures(None)
    figures.save(_figure(), tmp_path / "a.png")
    figures.when_drawn(lambda: seen.append((tmp_path / "a.png").is_file()))
    assert seen == [True]


class _Stopped:
    """A pool that has been shut down (a check stopped the shared pool)."""

    def submit(self, *args, **kwargs) -> Future:
        raise RuntimeError("cannot schedule new futures after shutdown")


def test_a_stopped_pool_leaves_the_figure_to_this_process(tmp_path):
    figures = Figures(_Stopped())
    figures.save(_figure(), tmp_path / "a.png")
    figures.settle()
    Figures(None).save(_figure(), tmp_path / "b.png")
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
