"""A griffe extension for the site: the docstrings' reStructuredText bits as Markdown.

The docstrings are numpy-style and cross-reference with Sphinx roles
(``:func:`solve```, ``:class:`~.trial.core.TrialCore```), which Markdown would print
as they are. Each becomes an autorefs cross-reference, ``[`name`][full.path.name]``,
to the object's entry in the API reference; the text is the name a reader sees in
Sphinx (the last part of the target with ``~``, else the target without its leading
dots). The target is resolved as Sphinx does, from the docstring's object outwards:
its class, its module (the module's imports included), the packages above it, then a
full ``tavc_sched.`` path, then, for a target with a leading dot or one found nowhere
else, any object of the project whose path ends with it. A target outside the project
(``numpy.random.Generator``, ``os.replace``, ``int``) has no page of ours and no
inventory to link to (the build has no network for numpy's or scipy's
``objects.inv``): it stays inline code. A project target that resolves to nothing
still becomes a cross-reference, which autorefs cannot resolve: the strict build
fails on it, as on any broken link.

Two more conversions: a doctest (``>>>`` lines and their output) outside an
``Examples`` section (where the numpy parser already makes it code) becomes a fenced
``pycon`` block, not Markdown's nested quotes; a simple table (columns under runs of
``=``) becomes a Markdown table.
"""

from __future__ import annotations

import builtins
import importlib.util
import re
from collections.abc import Callable
from typing import Any

import griffe

#: ``:role:`target``` for the Python domain's roles (``title <target>`` allowed).
ROLE = re.compile(r":(?:py:)?(func|class|mod|meth|attr|data|exc|obj|const|term):`([^`]+)`")
#: What a resolver answers for a target outside the project: no link, inline code.
EXTERNAL = None


def split_target(written: str) -> tuple[str, str, bool]:
    """``(display, name, dotted)`` of a role's text: what the reader sees, the target
    without ``~`` and leading dots, and whether it had a leading dot.

    Examples
    --------
    >>> split_target("~.runner.run_trials")
    ('run_trials', 'runner.run_trials', True)
    >>> split_target("Scenario")
    ('Scenario', 'Scenario', False)
    >>> split_target("the runner <.runner.run_trials>")
    ('the runner', 'runner.run_trials', True)
    """
    written = written.strip()
    title = None
    explicit = re.fullmatch(r"(.+?)\s*<([^<>]+)>", written)
    if explicit:
        title, written = explicit.group(1), explicit.group(2).strip()
    short = written.startswith("~")
    name = written.lstrip("~")
    dotted = name.startswith(".")
    name = name.lstrip(".")
    display = title or (name.rsplit(".", 1)[-1] if short else name)
    return display, name, dotted


def references(text: str, resolve: Callable[[str, str, bool], str | None]) -> str:
    """``text`` with every role as a cross-reference (``[`x`][path]``), or as inline
    code where ``resolve(role, name, dotted)`` answers :data:`EXTERNAL` (``None``).

    Examples
    --------
    >>> paths = {"run_trials": "pkg.runner.run_trials", "Scenario": "pkg.Scenario"}
    >>> references("see :func:`~.runner.run_trials` and :class:`numpy.ndarray`",
    ...            lambda role, name, dotted: paths.get(name.rsplit(".", 1)[-1]))
    'see [`run_trials`][pkg.runner.run_trials] and `numpy.ndarray`'
    """

    def link(match: re.Match[str]) -> str:
        role = match.group(1)
        display, name, dotted = split_target(match.group(2))
        path = None if role == "term" else resolve(role, name, dotted)
        return f"`{display}`" if path is None else f"[`{display}`][{path}]"

    return ROLE.sub(link, text)


def plain(text: str) -> str:
    """``text`` with every role as inline code (no resolution: the old rendering).

    Examples
    --------
    >>> plain("see :func:`~.runner.run_trials` and :class:`Scenario`")
    'see `run_trials` and `Scenario`'
    >>> plain(":mod:`.spec` -- the format")
    '`spec` -- the format'
    """
    return simple_tables(references(text, lambda role, name, dotted: None))


#: A numpy section's underline (``-------``) below its title.
UNDERLINE = re.compile(r"^\s*-{3,}\s*$")
FENCE = re.compile(r"^\s*(```|~~~)")


def doctest_blocks(text: str) -> str:
    """Each doctest outside an ``Examples`` section (and outside a fence) as a fenced
    ``pycon`` block: its ``>>>``/``...`` lines and the output down to a blank line.

    Examples
    --------
    >>> doctest_blocks("Intro.\\n\\n>>> 1 + 1\\n2\\n\\nAfter.").split("\\n")
    ['Intro.', '', '```pycon', '>>> 1 + 1', '2', '```', '', 'After.']
    >>> section = "Examples\\n--------\\n>>> 1 + 1\\n2"
    >>> doctest_blocks(section) == section
    True
    """
    lines, out, i = text.split("\n"), [], 0
    section, fenced = None, False
    while i < len(lines):
        line = lines[i]
        if FENCE.match(line):
            fenced = not fenced
        elif (not fenced and line.strip() and i + 1 < len(lines)
              and UNDERLINE.match(lines[i + 1])):
            section = line.strip()
        if fenced or section == "Examples" or not line.lstrip().startswith(">>>"):
            out.append(line)
            i += 1
            continue
        indent = line[: len(line) - len(line.lstrip())]
        if out and out[-1].strip():
            out.append("")
        out.append(f"{indent}```pycon")
        while i < len(lines) and lines[i].strip():
            out.append(lines[i])
            i += 1
        out.append(f"{indent}```")
    return "\n".join(out)


#: A border line of a reStructuredText simple table: runs of ``=`` apart by spaces.
BORDER = re.compile(r"^( *)=+( +=+)+ *$")


def simple_tables(text: str) -> str:
    r"""Each simple table (border, header, border, rows, border) as a Markdown table.

    Examples
    --------
    >>> rst = "===  =====\nname what\n===  =====\na    one\nb    two\n===  =====\nafter"
    >>> print(simple_tables(rst))
    | name | what |
    |---|---|
    | a | one |
    | b | two |
    after
    """
    lines, out, i = text.split("\n"), [], 0
    while i < len(lines):
        ends = [j for j in range(i + 1, len(lines)) if BORDER.match(lines[j])][:2]
        if not BORDER.match(lines[i]) or len(ends) < 2 or ends[0] != i + 2:
            out.append(lines[i])
            i += 1
            continue
        starts = [m.start() for m in re.finditer(r"=+", lines[i])]
        bounds = list(zip(starts, [*starts[1:], None], strict=True))
        rows = [[line[a:b].strip().replace("|", "\\|") for a, b in bounds]
                for line in [lines[i + 1], *lines[ends[0] + 1:ends[1]]]]
        out.append("| " + " | ".join(rows[0]) + " |")
        out.append("|" + "---|" * len(bounds))
        out += ["| " + " | ".join(row) + " |" for row in rows[1:]]
        i = ends[1] + 1
    return "\n".join(out)


class _Outside(Exception):
    """A name that leads out of the project (an import of numpy, say)."""


class Resolver:
    """Role targets -> the full paths of the project's objects (one griffe package).

    ``exports`` maps a module's exported name to where it is defined
    (``api_plan.exported_names()``): a name a package serves lazily through its
    ``__getattr__`` is not in griffe's tree under the package.
    """

    def __init__(self, package: Any, exports: dict[str, str] | None = None) -> None:
        self.package = package
        self.top = package.name
        self.exports = exports or {}
        self._index: dict[str, list[Any]] | None = None

    def _follow(self, obj: Any) -> Any:
        """The object an alias (an import) stands for; :class:`_Outside` if elsewhere."""
        for _ in range(50):
            if not obj.is_alias:
                return obj
            if obj.target_path.split(".", 1)[0] != self.top:
                raise _Outside(obj.target_path)
            try:
                obj = obj.target
            except (griffe.AliasResolutionError, griffe.CyclicAliasError) as err:
                raise _Outside(obj.target_path) from err
        raise _Outside(obj.path)

    def at(self, path: str) -> Any | None:
        """The object at a full path (through imports and lazy exports), or ``None``."""
        head, _, rest = path.partition(".")
        if head != self.top:
            return None
        return self.package if not rest else self.member(self.package, rest)

    def member(self, scope: Any, name: str) -> Any | None:
        """``scope.name`` (dotted, through imports), or ``None``."""
        obj = scope
        for part in name.split("."):
            obj = self._follow(obj)
            path = f"{obj.path}.{part}"
            if part in obj.members:
                obj = obj.members[part]
            elif self.exports.get(path, path) != path:  # served by the module's __getattr__
                obj = self.at(self.exports[path])
                if obj is None:
                    return None
            else:
                return None
        return self._follow(obj)

    def named(self, name: str) -> list[Any]:
        """Every object of the package (not an import) called ``name``."""
        if self._index is None:
            self._index = {}
            stack = [self.package]
            while stack:
                obj = stack.pop()
                self._index.setdefault(obj.name, []).append(obj)
                stack += [m for m in obj.members.values() if not m.is_alias]
        return self._index.get(name, [])

    @staticmethod
    def scopes(obj: Any) -> list[Any]:
        """Where a bare name is looked up from ``obj``'s docstring, innermost first."""
        out = []
        while obj is not None:
            if obj.is_module or obj.is_class:
                out.append(obj)
            obj = obj.parent
        return out

    def find(self, obj: Any, name: str) -> Any | None:
        """The object target ``name`` (without ``~`` and dots) in ``obj``'s docstring
        stands for: see the module docstring for the order. ``None`` if none;
        :class:`_Outside` if it is another project's."""
        for scope in self.scopes(obj):
            found = self.member(scope, name)
            if found is not None:
                return found
        found = self.at(name)
        if found is not None:
            return found
        # Any object whose path ends with the target (``.runner.run_trials``), the
        # nearest to the docstring's object first, as Sphinx's "best match".
        head, _, rest = name.partition(".")
        matches = {}
        for candidate in self.named(head):
            try:
                found = self.member(candidate, rest) if rest else candidate
            except _Outside:
                continue
            if found is not None:
                matches[found.path] = found
        if not matches:
            return None
        here = obj.path.split(".")
        best = max(matches, key=lambda p: (_common(here, p.split(".")), -len(p), p))
        return matches[best]

    def resolve(self, obj: Any, name: str, dotted: bool = False) -> str | None:
        """The full path of target ``name`` in ``obj``'s docstring; ``None`` for one
        outside the project; for one found nowhere, ``name`` as the docstring's module
        would see it (a cross-reference that fails the build)."""
        try:
            found = self.find(obj, name)
        except _Outside:
            return EXTERNAL
        if found is not None:
            return found.path
        if _external(name):
            return EXTERNAL
        return f"{obj.path if obj.is_module else obj.module.path}.{name}"


def _common(a: list[str], b: list[str]) -> int:
    n = 0
    for x, y in zip(a, b, strict=False):
        if x != y:
            break
        n += 1
    return n


#: Abbreviations the docstrings use for other projects' modules.
ABBREVIATIONS = {"np", "pd", "plt", "nx", "sp"}


def _external(name: str) -> bool:
    """Whether ``name`` belongs to Python or another installed project (not ours)."""
    head = name.split(".", 1)[0]
    if head in ABBREVIATIONS or hasattr(builtins, head):
        return True
    if head == "tavc_sched":
        return False
    try:
        return importlib.util.find_spec(head) is not None
    except (ImportError, ValueError):
        return False


def documented(resolver: Resolver, modules: dict[str, list[str] | None]) -> set[str]:
    """The paths of the objects the API reference renders (each an autorefs target).

    ``modules`` maps each public module to its ``__all__`` (``None``: every public
    name). As mkdocstrings renders them: a module's ``__all__`` names whatever their
    docstrings; below them (and in a module without ``__all__``) the members that are
    not private (mkdocs.yml's ``filters``), not imports, and have a docstring (theirs
    or a member's).
    """
    out: set[str] = set()

    def add(obj: Any) -> None:
        stack = [obj]
        while stack:
            obj = stack.pop()
            out.add(obj.path)
            stack += _shown_members(obj)

    for module, names in modules.items():
        mod = resolver.at(module)
        if mod is None:
            continue
        out.add(mod.path)
        if names is None:
            for member in _shown_members(mod):
                add(member)
            continue
        for name in names:
            try:
                found = resolver.member(mod, name)
            except _Outside:
                continue
            if found is not None:
                add(found)
    return out


def _shown_members(obj: Any) -> list[Any]:
    return [m for name, m in obj.members.items()
            if not name.startswith("_") and not m.is_alias and not m.is_module
            and m.has_docstrings]


def reference(display: str, path: str | None, resolver: Resolver, shown: set[str] | None) -> str:
    """The Markdown for one role: a cross-reference to a rendered object (or to one
    found nowhere: a broken reference the build must fail on); for one of ours the
    reference does not render (no docstring, or private), one to the class holding it
    if that is rendered, else inline code, as for another project's object."""
    if path is None:
        return f"`{display}`"
    if shown is not None and path not in shown:
        obj = resolver.at(path)
        if obj is not None:
            holder = obj.parent
            while holder is not None and holder.is_class and holder.path not in shown:
                holder = holder.parent
            if holder is None or not holder.is_class:
                return f"`{display}`"
            path = holder.path
    return f"[`{display}`][{path}]"


def api_plan() -> tuple[dict[str, str], dict[str, list[str] | None]]:
    """The exported names and the public modules with their ``__all__`` (docs/api_plan.py)."""
    import sys
    from pathlib import Path

    here = str(Path(__file__).resolve().parent)
    if here not in sys.path:
        sys.path.insert(0, here)
    import api_plan as plan

    modules = {m: plan.api_members(m) for package in plan.PACKAGES
               for m in plan.public_modules(package)}
    return plan.exported_names(), modules


class SphinxRoles(griffe.Extension):
    """Rewrite each object's docstring once the tree is loaded."""

    def __init__(self) -> None:
        super().__init__()
        self._resolvers: dict[str, tuple[Resolver, set[str] | None]] = {}

    def resolver(self, obj: Any) -> tuple[Resolver, set[str] | None]:
        package = obj.package
        if package.path not in self._resolvers:
            if package.path == "tavc_sched":
                exports, modules = api_plan()
                resolver = Resolver(package, exports)
                self._resolvers[package.path] = resolver, documented(resolver, modules)
            else:
                self._resolvers[package.path] = Resolver(package), None
        return self._resolvers[package.path]

    def on_object(self, *, obj: Any, **kwargs: Any) -> None:
        if obj.docstring is None or obj.is_alias:
            return
        resolver, shown = self.resolver(obj)

        def link(match: re.Match[str]) -> str:
            role = match.group(1)
            display, name, dotted = split_target(match.group(2))
            path = None if role == "term" else resolver.resolve(obj, name, dotted)
            return reference(display, path, resolver, shown)

        text = ROLE.sub(link, obj.docstring.value)
        obj.docstring.value = simple_tables(doctest_blocks(text))
