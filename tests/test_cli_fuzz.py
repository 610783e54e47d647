"""Fuzzing the command line with malformed files of every kind.

Hypothesis mutates a valid problem, scenario, network, sweep and schedule file (a key
deleted, a value replaced by one of the wrong type or range, an unknown key added, the
text truncated or spliced, a byte that is not UTF-8) and runs it through ``tavc
validate``, ``tavc simulate`` (tiny), ``tavc mva``, ``tavc solve`` and ``tavc evaluate``.
The only outcomes allowed: success (0), or exit 2 with a message naming the file. Exit 3
(an internal error), a traceback or any other status fails the test.

Deterministic (``derandomize=True``) and small (``max_examples``), so it runs in seconds.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import tempfile
import tomllib
from pathlib import Path
from typing import Any

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tavc_sched.cli import main
from tavc_sched.model import model_path


def _doc(rel: str) -> dict[str, Any]:
    return tomllib.loads(model_path(rel).read_text(encoding="utf-8"))


PAPER_BASE = str(model_path("scenarios/paper_base.toml"))
IDLING = str(model_path("teaching/idling.toml"))

BASES: dict[str, dict[str, Any]] = {
    "problem": _doc("teaching/idling.toml"),
    "game": _doc("paper/table5.toml"),
    "interaction": _doc("teaching/synergy.toml"),
    "parameters": _doc("parameters/working.toml"),
    "experiment-sweep": {"sweep": {"name": "fuzz-chains", "base": str(model_path(
        "scenarios/base.toml")), "experiment": "no-vacancy", "seed": 1, "trials": 2,
        "hours": 0.5, "convergence_hours": 0.1},
        "grid": {"learner.gamma": [0.0, 0.95], "hours": [0.5, 1.0]}},
    "scenario": _doc("scenarios/paper_base.toml"),
    "network": _doc("networks/two_class_batch.toml"),
    "sweep": {"sweep": {"name": "fuzz", "base": PAPER_BASE, "seed": 1, "trials": 2,
                        "hours": 0.5, "convergence_hours": 0.1},
              "grid": {"learner.epsilon": [0.05, 0.2], "robots.count": [2, 3]}},
    "schedule": {"schedule": {"m1": ["a"], "m2": [{"job": "b", "after": ["a"]}]}},
}

#: Commands each kind of file goes through ({} is the file).
COMMANDS: dict[str, list[list[str]]] = {
    "problem": [["validate", "{}"], ["solve", "{}", "--json"]],
    "game": [["validate", "{}"], ["nash", "{}"], ["nash", "{}", "--payoff", "cost"]],
    "interaction": [["validate", "{}"], ["nash", "{}"], ["solve", "{}", "--json"]],
    "parameters": [["validate", "{}"]],
    "experiment-sweep": [["validate", "{}"]],
    "scenario": [["validate", "{}"], ["mva", "{}"],
                 ["simulate", "{}", "--trials", "1", "--hours", "0.01", "--jobs", "1",
                  "--quiet"]],
    "network": [["validate", "{}"], ["mva", "{}"]],
    "sweep": [["validate", "{}"]],
    "schedule": [["evaluate", IDLING, "--schedule", "{}", "--json"]],
}

# Values of every TOML type, wrong ranges and non-finite numbers included; integers stay
# small so that a mutated count or population is malformed, not merely a long run.
VALUES = st.one_of(
    st.integers(-3, 12),
    st.sampled_from([10**9, 10**18, -(10**9)]),
    st.sampled_from([0.0, -1.0, 1e-9, 0.5, 1e300, math.nan, math.inf, -math.inf]),
    st.sampled_from([1e308, -1e308, 1e-308, 5e-324]),
    st.booleans(),
    st.sampled_from(["", "idle", "high", "low", "m1", "a", "nonsense", "../nowhere.toml",
                     "../../x", "/tmp", "."]),
    st.lists(st.integers(-2, 5), max_size=3),
    st.lists(st.sampled_from(["A", "B", "idle", "x"]), max_size=3),
    st.fixed_dictionaries({"name": st.sampled_from(["a", "m1", "zz"])}),
    st.builds(dict),
)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*prefix, i))
    return out


def _parent(doc: Any, path: tuple) -> tuple[Any, Any]:
    node = doc
    for part in path[:-1]:
        node = node[part]
    return node, path[-1]


@st.composite
def malformed(draw, kind: str) -> bytes:
    doc = copy.deepcopy(BASES[kind])
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(doc) if p]
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, last = _parent(doc, path)
        op = draw(st.sampled_from(["delete", "replace", "replace", "unknown"]))
        if op == "delete":
            del parent[last]
        elif op == "replace":
            parent[last] = copy.deepcopy(draw(VALUES))  # never share a drawn table
        else:
            target = parent[last] if isinstance(parent[last], dict) else (
                parent if isinstance(parent, dict) else doc)
            target[draw(st.sampled_from(["colour", "extra", "name2"]))] = copy.deepcopy(draw(VALUES))
    try:
        data = tomli_w.dumps(doc).encode()
    except (TypeError, ValueError):  # e.g. a mixed-type array TOML cannot write
        data = tomli_w.dumps(BASES[kind]).encode()
    text_ops = ["none", "none", "truncate", "splice", "latin1"]
    op = draw(st.sampled_from(text_ops))
    if op != "none" and data:
        at = draw(st.integers(0, len(data) - 1))
        if op == "truncate":
            data = data[:at]
        elif op == "splice":
            data = data[:at] + draw(st.sampled_from([b"=", b"[", b"]]", b'"', b"\n[x]\n", b"{"])) + data[at:]
        else:
            data = data[:at] + b"\xe9" + data[at:]
    return data


def _check(kind: str, data: bytes) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{kind}.toml"
        path.write_bytes(data)
        for template in COMMANDS[kind]:
            argv = [a.replace("{}", str(path)) for a in template]
            err, out = io.StringIO(), io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
                status = main(argv)
            message = err.getvalue()
            assert "Traceback" not in message, message
            assert status in (0, 2), f"{argv}: exit {status}\n{message}\nfile:\n{data!r}"
            if status == 2:
                last = message.strip().splitlines()[-1]
                assert str(path) in last, f"{argv}: the error does not name the file: {last}"


def test_the_unmutated_files_pass_every_command():
    # The fuzzer's starting points are valid, so an exit 2 below comes from a mutation.
    for kind, doc in BASES.items():
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"{kind}.toml"
            path.write_text(tomli_w.dumps(doc), encoding="utf-8")
            for template in COMMANDS[kind]:
                argv = [a.replace("{}", str(path)) for a in template]
                with contextlib.redirect_stdout(io.StringIO()), \
                        contextlib.redirect_stderr(io.StringIO()) as err:
                    assert main(argv) == 0, (argv, err.getvalue())


FUZZ = settings(max_examples=50, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])


@pytest.mark.parametrize("kind", list(BASES))
@FUZZ
@given(data=st.data())
def test_malformed_files(kind, data):
    _check(kind, data.draw(malformed(kind)))
