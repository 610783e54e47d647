"""What every paper check returns, and how a check is run, stored and resumed.

A check module defines ``NAME``, ``TITLE`` and ``run(ctx: Context) -> CheckResult``.
Each claim of the paper becomes a :class:`Claim`: the paper's figure, ours, the criterion
and the verdict. ``must_hold`` claims decide ``tavc reproduce``'s exit status; errata and
informational rows do not.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from paper_checks._figures import Figures
from tavc_sched._io import writing
from tavc_sched.simulation.backends import BACKENDS

#: Verdicts. ``pass``/``fail`` for claims, ``erratum`` for a confirmed error of the paper,
#: ``info`` for a figure reported without a criterion, ``error`` for a check that crashed.
VERDICTS = ("pass", "fail", "erratum", "info", "error")


@dataclass
class Claim:
    """One claim of the paper, checked.

    Examples
    --------
    >>> c = Claim("Table 5", "unique pure equilibrium", paper="[k2, k2]", ours="[k2, k2]",
    ...           criterion="equal", verdict="pass")
    >>> c.failed
    False
    """

    source: str
    statement: str
    paper: str
    ours: str
    criterion: str
    verdict: str
    must_hold: bool = True

    def __post_init__(self) -> None:
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS}, got {self.verdict!r}")

    @property
    def failed(self) -> bool:
        """Whether this is a claim that should hold and does not."""
        return self.must_hold and self.verdict == "fail"


def verdict(ok: bool) -> str:
    """``"pass"`` or ``"fail"``."""
    return "pass" if ok else "fail"


@dataclass
class CheckResult:
    """The outcome of one check: claims, tidy tables, figures (PNG paths) and notes."""

    name: str
    title: str
    claims: list[Claim]
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    figures: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    runtime_s: float = 0.0
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def failed(self) -> list[Claim]:
        return [c for c in self.claims if c.failed]

    def save(self, directory: Path) -> None:
        """Write the result (JSON + one CSV per table) atomically into ``directory``."""
        with writing(directory):
            self._save(directory)

    def _save(self, directory: Path) -> None:
        directory.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{self.name}-", dir=directory.parent))
        for key, frame in self.tables.items():
            frame.to_csv(tmp / f"{key}.csv", index=False)
        meta = {
            "name": self.name,
            "title": self.title,
            "claims": [asdict(c) for c in self.claims],
            # In the order the check made them: the report lists them so, stored or not.
            "tables": list(self.tables),
            "figures": self.figures,
            "notes": self.notes,
            "runtime_s": self.runtime_s,
            "settings": self.settings,
        }
        (tmp / "result.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")
        if directory.exists():
            old = directory.with_name(directory.name + ".old")
            os.replace(directory, old)
            os.replace(tmp, directory)
            _rmtree(old)
        else:
            os.replace(tmp, directory)

    @classmethod
    def load(cls, directory: Path) -> CheckResult:
        meta = json.loads((directory / "result.json").read_text(encoding="utf-8"))
        tables = {key: pd.read_csv(directory / f"{key}.csv") for key in meta["tables"]}
        return cls(
            name=meta["name"],
            title=meta["title"],
            claims=[Claim(**c) for c in meta["claims"]],
            tables=tables,
            figures=meta["figures"],
            notes=meta["notes"],
            runtime_s=meta["runtime_s"],
            settings=meta["settings"],
        )


def _rmtree(path: Path) -> None:
    import shutil

    shutil.rmtree(path, ignore_errors=True)


@dataclass
class Context:
    """What a check may use: where to write, how thorough to be, and shared experiments."""

    out: Path
    quick: bool = False
    backend: str = "queueing"
    jobs: int | None = None
    seed: int = 20040501
    run_seed: int | None = None
    quiet: bool = False
    _cache: dict[str, Any] = field(default_factory=dict)

    @property
    def figures_dir(self) -> Path:
        path = self.out / "figures"
        path.mkdir(parents=True, exist_ok=True)
        return path

    def figure_path(self, name: str) -> Path:
        return self.figures_dir / f"{name}.png"

    @property
    def figures(self) -> Figures:
        """Where this run's figures are drawn: here, unless the runner of the checks
        (``report.run_checks``) has handed them to its pool."""
        return self.shared("figures", lambda: Figures(None))

    def save_figure(self, fig: Any, name: str, *, dpi: int = 100) -> str:
        """Save ``fig`` as figure ``name`` (closing it); its path relative to the report."""
        path = self.figures.save(fig, self.figure_path(name), dpi=dpi)
        return str(path.relative_to(self.out))

    def shared(self, key: str, make: Callable[[], Any]) -> Any:
        """Compute once per reproduce run (for example the base experiment's trials)."""
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def settings(self) -> dict[str, Any]:
        return {"quick": self.quick, "backend": self.backend, "seed": self.seed,
                "run_seed": self.run_seed, "models": models_fingerprint()}


@functools.cache
def models_fingerprint() -> str:
    """A short hash of every shipped model file and the toolkit's version.

    Stored results and trials are reused only while it is unchanged, so editing a model
    file (or upgrading) makes ``tavc reproduce`` run the affected checks again.
    """
    import hashlib

    import tavc_sched
    from tavc_sched.model import model_path

    root = model_path("paper/table5.toml").parent.parent
    digest = hashlib.sha256(tavc_sched.__version__.encode())
    for path in sorted(root.rglob("*.toml")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def timed(run: Callable[..., CheckResult]) -> Callable[..., CheckResult]:
    """Decorator: fill in ``runtime_s`` and ``settings`` of a check's result.

    Keyword arguments after the context are passed through to the check.
    """

    def wrapper(ctx: Context, **kwargs: Any) -> CheckResult:
        start = time.perf_counter()
        result = run(ctx, **kwargs)
        result.runtime_s = time.perf_counter() - start
        result.settings = ctx.settings()
        return result

    wrapper.__name__ = run.__name__
    wrapper.__doc__ = run.__doc__
    return wrapper


def claims_frame(claims: list[Claim]) -> pd.DataFrame:
    """Claims as a tidy table (source, statement, paper, ours, criterion, verdict)."""
    return pd.DataFrame([asdict(c) for c in claims])


def main_for(module_name: str, argv: list[str] | None = None) -> int:
    """Run one check module alone: ``python -m paper_checks.check_x [--quick] [--out DIR]``."""
    import importlib

    module = importlib.import_module(module_name)
    parser = argparse.ArgumentParser(prog=f"python -m {module_name}", description=module.TITLE)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--backend", default="queueing", choices=list(BACKENDS))
    parser.add_argument("--out", default=f"paper-check-{module.NAME}")
    parser.add_argument("--jobs", type=int, default=None)
    args = parser.parse_args(argv)
    ctx = Context(out=Path(args.out), quick=args.quick, backend=args.backend, jobs=args.jobs)
    result = module.run(ctx)
    print(f"{result.title} ({result.runtime_s:.1f} s)")
    print(claims_frame(result.claims)[["source", "paper", "ours", "verdict"]].to_string(index=False))
    for note in result.notes:
        print(f"note: {note}")
    return 1 if result.failed else 0
