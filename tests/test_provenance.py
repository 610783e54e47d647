"""One definition of "uncommitted changes" (issue 29): the report and the trial manifests
agree. At b0062a6 the report read ``git status --porcelain`` (untracked files count), so
the README's own ``tavc gantt ... --out idling.png`` in the repository root made it say
"with uncommitted changes" while the manifests (``git describe --dirty``) did not."""

from __future__ import annotations

import shutil
import uuid
from pathlib import Path

import pytest

from tavc_sched import _provenance

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("git") is None or not (REPO / ".git").exists(),
                    reason="not a git checkout")
def test_an_untracked_file_does_not_make_the_code_dirty():
    _provenance.git_revision.cache_clear()
    before = _provenance.git_revision()
    stray = REPO / f"idling-{uuid.uuid4().hex}.png"
    stray.write_bytes(b"not code")
    try:
        _provenance.git_revision.cache_clear()
        assert _provenance.git_revision() == before
    finally:
        stray.unlink()
        _provenance.git_revision.cache_clear()


def test_the_report_header_and_the_manifests_share_the_definition(monkeypatch):
    from paper_checks._framework import Context
    from paper_checks.report import _header

    monkeypatch.setattr(_provenance, "git_revision", lambda: ("abc123def456", True))
    line = _header(Context(out=Path("D"), quick=True), [], 0.0)[0]
    assert "git commit abc123def456 (with uncommitted changes)" in line
    monkeypatch.setattr(_provenance, "git_revision", lambda: ("abc123def456", False))
    line = _header(Context(out=Path("D"), quick=True), [], 0.0)[0]
    assert "git commit abc123def456;" in line
