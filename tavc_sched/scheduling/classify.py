"""Graham et al. (1979) ``α|β|γ`` notation of a problem, and what is known of its complexity.

α is the machine environment: ``1``, ``P`` (identical), ``Q`` (uniform), ``R`` (unrelated),
with the subscript ``_ID`` when processing times depend on the allocation (paper §2.2).
The machine count is written for m = 2 (``P2``), the paper's case and the smallest with
NP-hard weighted problems; for other m the letter alone is printed and
:attr:`Classification.m` gives the count. β is ``sc`` for spatially classifiable jobs
(paper §4.3) and empty otherwise. γ is ``ΣwjCj``, or ``ΣCj`` when all weights are equal.
References are in ``docs/scheduling.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from tavc_sched.scheduling.solvers import choose_solver
from tavc_sched.scheduling.solvers._common import equal_weights

__all__ = ["Classification", "classify"]


@dataclass(frozen=True)
class Classification:
    """The ``α|β|γ`` class of a problem with its known complexity.

    Attributes
    ----------
    alpha, beta, gamma
        The three fields; ``notation`` joins them.
    m, n
        Machine and job counts of the instance.
    complexity
        A sentence: polynomial (with the algorithm) or NP-hard (with the reason).
    polynomial
        ``True`` / ``False`` when known, ``None`` when open or not established here.
    references
        Short citations backing ``complexity``.
    solver
        The solver ``solve(..., solver="auto")`` picks for this class.
    """

    alpha: str
    beta: str
    gamma: str
    m: int
    n: int
    complexity: str
    polynomial: bool | None
    references: tuple[str, ...]
    solver: str

    def __post_init__(self) -> None:
        if self.m < 1 or self.n < 0:
            raise ValueError("expected m >= 1 and n >= 0")

    @property
    def notation(self) -> str:
        """``α|β|γ`` (``||`` when β is empty)."""
        return f"{self.alpha}|{self.beta}|{self.gamma}"

    def __str__(self) -> str:
        """The class for people: notation and size, complexity, references, solver.

        ``repr`` keeps the dataclass's field listing; ``print`` shows this.

        Examples
        --------
        >>> c = Classification("R", "", "ΣwjCj", 3, 1, "NP-hard (R2||ΣwjCj is)", False,
        ...                    ("Lenstra et al. 1977",), "milp")
        >>> print(c)
        R||ΣwjCj  (m = 3 machines, n = 1 job)
        complexity: NP-hard (R2||ΣwjCj is)
        references: Lenstra et al. 1977
        exact solver ('auto' picks it): milp
        """
        from tavc_sched._text import plural

        return "\n".join([
            f"{self.notation}  (m = {plural(self.m, 'machine')}, n = {plural(self.n, 'job')})",
            f"complexity: {self.complexity}",
            f"references: {'; '.join(self.references) or 'none'}",
            f"exact solver ('auto' picks it): {self.solver}",
        ])


def _environment(problem: Any) -> str:
    kind = problem.interaction.kind
    if kind == "identical" or problem.is_homogeneous_sc:
        return "P"
    if kind == "uniform":
        return "Q"
    if kind == "function":
        # Theorem 1's reduction records which classical environment it came from.
        return getattr(problem.interaction.fn, "environment", "R")
    return "R"


def classify(problem: Any) -> Classification:
    """Classify a problem in ``α|β|γ`` notation and state the known complexity.

    Examples
    --------
    >>> from tavc_sched.scheduling.reductions import identical_problem, unrelated_problem
    >>> classify(identical_problem([3.0, 1.0], [1.0, 2.0], m=2)).notation
    'P2||ΣwjCj'
    >>> c = classify(unrelated_problem([[1.0, 2.0, 3.0]]))
    >>> c.notation, c.polynomial, c.solver
    ('R||ΣCj', True, 'assignment')
    >>> print(classify(identical_problem([3.0, 1.0], [1.0, 2.0], m=1)).complexity)
    polynomial: O(n log n) by Smith's rule (WSPT)

    ``problem`` may also be the path of a model file.
    """
    from tavc_sched.model.io import as_problem

    problem = as_problem(problem)
    m, n = problem.m, problem.n
    unit = equal_weights(problem.weights)
    gamma = "ΣCj" if unit else "ΣwjCj"
    letter = _environment(problem)
    if m == 1:
        # With one machine the only allocations are "job i" and "idle", so g_i is a
        # constant even for interaction-dependent kinds: the problem is 1||ΣwC.
        return Classification(
            "1",
            "",
            gamma,
            m,
            n,
            "polynomial: O(n log n) by Smith's rule (WSPT)",
            True,
            ("Smith 1956",),
            choose_solver(problem),
        )
    count = "2" if m == 2 else ""
    if problem.is_classical:
        alpha = f"{letter}{count}"
        if unit:
            return Classification(
                alpha,
                "",
                gamma,
                m,
                n,
                "polynomial: a linear assignment of jobs to (machine, position from the end) "
                "slots at cost k * p_ij",
                True,
                ("Horn 1973", "Bruno, Coffman, Sethi 1974"),
                choose_solver(problem),
            )
        if m == 2:
            text = (
                "NP-hard (already P2||ΣwjCj); pseudo-polynomial dynamic programming exists "
                "for fixed m"
            )
        else:
            text = (
                "NP-hard for fixed m >= 2, strongly NP-hard when m is part of the input (P||ΣwjCj)"
            )
        return Classification(
            alpha,
            "",
            gamma,
            m,
            n,
            text,
            False,
            ("Bruno, Coffman, Sethi 1974", "Lenstra, Rinnooy Kan, Brucker 1977"),
            choose_solver(problem),
        )
    alpha = f"{letter}_ID{count}"
    beta = "sc" if problem.is_sc else ""
    if n == 0:
        text = "no jobs (a game-only model): only the machine environment is classified"
        return Classification(alpha, beta, gamma, m, n, text, None, (), choose_solver(problem))
    if unit:
        text = (
            "not established here: Theorem 1 reduces the weighted R||ΣwjCj, while R||ΣCj "
            "is polynomial, so the reduction proves nothing for unit weights"
        )
        return Classification(
            alpha,
            beta,
            gamma,
            m,
            n,
            text,
            None,
            ("Dahl, Mataric, Sukhatme, Theorem 1",),
            choose_solver(problem),
        )
    source = "P2||ΣwjCj (paper §4.3)" if letter == "P" else "R||ΣwjCj (paper Theorem 1, §2.3)"
    if beta:
        source += "; spatially classifiable jobs keep it NP-hard (§4.3)"
    return Classification(
        alpha,
        beta,
        gamma,
        m,
        n,
        f"NP-hard: contains {source}",
        False,
        ("Dahl, Mataric, Sukhatme, Theorem 1", "Bruno, Coffman, Sethi 1974"),
        choose_solver(problem),
    )
