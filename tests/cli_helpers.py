"""Running a ``tavc`` command in-process and reading its JSON, written once."""

from __future__ import annotations

import json
from typing import Any

from tavc_sched.cli import main


def strict_json(text: str) -> Any:
    """``json.loads`` that refuses NaN and Infinity: the toolkit's JSON is standard."""
    def refuse(name: str) -> Any:
        raise AssertionError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


def cli_json(capsys: Any, argv: list[str]) -> Any:
    """Run ``tavc argv`` (which asks for ``--json``), check it exits 0, return its JSON."""
    status = main(argv)
    out, err = capsys.readouterr()
    assert status == 0, err[-2000:] or out[-2000:]
    return strict_json(out)
