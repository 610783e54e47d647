"""Simulation backends behind one protocol: ``run_seeds(scenario, seeds, ...)``.

* ``"queueing"``: the discrete-event queueing simulator (:mod:`.engine`);
* ``"spatial"``: the 2-D robot simulator, :mod:`tavc_sched.simulation.backends.spatial.backend`,
  imported only when asked for.

Both return a list of :class:`~tavc_sched.simulation.trial.log.TrialLog`, so metrics and
experiments never depend on which backend ran.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

from tavc_sched._errors import ModelError, SolverError

if TYPE_CHECKING:  # the protocol's types only: the registry itself imports no simulator,
    # so the command line reads its names (cli._args.BACKEND_NAMES) for free.
    from tavc_sched._rng import RngLike
    from tavc_sched.simulation.scenario import LearnerSpec, Scenario
    from tavc_sched.simulation.trial.log import TrialLog

__all__ = ["Backend", "BACKENDS", "STEPPERS", "get_backend", "get_stepper", "renamed_run_seeds"]

#: Backend name -> module that defines ``run_seeds``.
BACKENDS = {
    "queueing": "tavc_sched.simulation.backends.queueing.engine",
    "spatial": "tavc_sched.simulation.backends.spatial.backend",
}

#: Backend name -> (module, class) of its :class:`~tavc_sched.simulation.trial.core.Stepper`
#: (the motion and service the shared trial core drives).
STEPPERS = {
    "queueing": ("tavc_sched.simulation.backends.queueing.kernel", "QueueingStepper"),
    "spatial": ("tavc_sched.simulation.backends.spatial.backend", "SpatialStepper"),
}


class Backend(Protocol):
    """What :func:`get_backend` returns (a module or any object with this function)."""

    def run_seeds(
        self,
        scenario: Scenario,
        seeds: Sequence[RngLike],
        *,
        hours: float | None = None,
        starts: Sequence[Mapping[str, Any] | None] | None = None,
        learner: LearnerSpec | None = None,
    ) -> list[TrialLog]: ...


def get_backend(name: str) -> Backend:
    """The backend called ``name`` (``"queueing"`` or ``"spatial"``).

    Examples
    --------
    >>> get_backend("queueing").run_seeds.__name__
    'run_seeds'
    >>> get_backend("warp")
    Traceback (most recent call last):
    ...
    tavc_sched._errors.ModelError: backend: unknown backend 'warp'; expected queueing or spatial
    """
    if name not in BACKENDS:
        raise ModelError(
            f"unknown backend {name!r}; expected {' or '.join(BACKENDS)}", key="backend"
        )
    module_name = BACKENDS[name]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name is not None and module_name.startswith(exc.name):
            raise SolverError(
                f"the {name} backend is not available ({module_name} is not installed)"
            ) from None
        raise
    if callable(getattr(module, "run_seeds", None)):
        return module
    legacy = getattr(module, "run_trials", None)
    if not callable(legacy):
        raise SolverError(f"the {name} backend ({module_name}) defines no run_seeds")
    # A backend written before the protocol's function was renamed (one run_trials in
    # the package: the runner's): still run, with a warning.
    import warnings
    from types import SimpleNamespace

    warnings.warn(f"the {name} backend ({module_name}) defines run_trials(scenario, seeds); "
                  "the backend protocol calls it run_seeds", DeprecationWarning, stacklevel=2)
    return SimpleNamespace(run_seeds=legacy, __name__=module_name)


def get_stepper(name: str) -> Any:
    """The :class:`~tavc_sched.simulation.trial.core.Stepper` class of backend ``name``.

    Examples
    --------
    >>> get_stepper("spatial").__name__
    'SpatialStepper'
    """
    get_backend(name)  # the same error for an unknown or missing backend
    module, cls = STEPPERS[name]
    return getattr(importlib.import_module(module), cls)


def renamed_run_seeds(run_seeds: Any) -> Any:
    """``run_seeds`` under the protocol's old name ``run_trials``, warning at each call.

    There is one ``run_trials`` in the package, the runner's ``run_trials(scenario,
    trials, *, seed=)``; a backend module keeps its old name for scripts written to it.

    Examples
    --------
    >>> import warnings
    >>> old = renamed_run_seeds(lambda scenario, seeds: list(seeds))
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     old(None, [1, 2]), caught[0].category.__name__
    ([1, 2], 'DeprecationWarning')
    """

    def run_trials(*args: Any, **kwargs: Any) -> Any:
        import warnings

        warnings.warn("the backend's run_trials(scenario, seeds) is now run_seeds; "
                      "tavc_sched.simulation.run_trials(scenario, trials, seed=) runs trials",
                      DeprecationWarning, stacklevel=2)
        return run_seeds(*args, **kwargs)

    run_trials.__doc__ = f"Deprecated name of ``run_seeds``.\n\n{run_seeds.__doc__ or ''}"
    return run_trials
