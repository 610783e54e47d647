"""A write that fails (a file too large, a full disk, a read-only folder) is the user's
disk, not a bug: exit 2 naming the file, what was written is kept, a rerun resumes.

At b0062a6 ``(ulimit -f 30; tavc experiment base --out e1)`` exited 3 with "internal
error: OSError: [Errno 27] File too large ... this is a bug in tavc" and no file name,
and a quick reproduce under ``ulimit -f 200`` marked checks "error (a bug of ours)".
Here ``RLIMIT_FSIZE`` in the child stands for the full disk (Python ignores SIGXFSZ, so
``write`` fails with EFBIG as it would with ENOSPC).
"""

from __future__ import annotations

import errno
import resource
import subprocess
import sys

import pytest
from subprocesses import checkout_env, default_sigint

from tavc_sched._io import OutputError, write_text, writing
from tavc_sched._outlock import LOCK_NAME


def _limited(blocks: int):
    def limit() -> None:
        default_sigint()
        resource.setrlimit(resource.RLIMIT_FSIZE, (blocks * 512, blocks * 512))
    return limit


def _tavc(argv, cwd, blocks=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "tavc_sched.cli", *argv], cwd=cwd,
                          env=checkout_env(), capture_output=True, text=True, timeout=timeout,
                          preexec_fn=None if blocks is None else _limited(blocks))


def _one_clear_line(proc) -> str:
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr
    line = next(ln for ln in proc.stderr.splitlines() if "cannot write" in ln)
    assert "File too large" in line and "rerun" in line
    return line


def test_experiment_on_a_full_disk_exits_2_naming_the_file_and_resumes(tmp_path):
    proc = _tavc(["experiment", "base", "--out", "e1"], tmp_path, blocks=30)
    line = _one_clear_line(proc)
    assert "e1/runs/" in line
    again = _tavc(["experiment", "base", "--out", "e1"], tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    assert (tmp_path / "e1" / "base" / "result.json").is_file()
    # RLIMIT_FSIZE bounds each file, so no trial log fitted: a worker stopped while it
    # wrote may leave its temporary directory, which the rerun clears (no half-written
    # log is ever at a trial's own path); the lock file of the directory stays.
    left = [p for p in (tmp_path / "e1").rglob("*") if p.name.startswith(".")
            and p.name != LOCK_NAME]
    assert not left, left


@pytest.mark.slow
def test_reproduce_on_a_full_disk_exits_2_not_an_error_of_ours(tmp_path):
    proc = _tavc(["reproduce", "--quick", "--only", "table1", "--out", "q", "--quiet"],
                 tmp_path, blocks=200)
    _one_clear_line(proc)
    again = _tavc(["reproduce", "--quick", "--only", "table1", "--out", "q", "--quiet"],
                  tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    assert "0 error" in again.stdout + again.stderr


@pytest.mark.parametrize("code", [errno.EFBIG, errno.ENOSPC, errno.EDQUOT, errno.EROFS,
                                  errno.EACCES, errno.EIO])
def test_each_write_errno_names_the_file(code):
    with pytest.raises(OutputError) as caught, writing("out/x.csv"):
        raise OSError(code, "whatever the library said")
    assert caught.value.filename == "out/x.csv" and caught.value.errno == code


def test_a_library_error_with_the_errno_in_its_text_only():
    # pyarrow: "IOError: Error writing bytes to file. Detail: [errno 28] No space left".
    with pytest.raises(OutputError) as caught, writing("t.arrow"):
        raise OSError("Error writing bytes to file. Detail: [errno 28] No space left on device")
    assert caught.value.errno == errno.ENOSPC


def test_other_os_errors_pass_through(tmp_path):
    with pytest.raises(FileNotFoundError), writing(tmp_path / "x"):
        raise FileNotFoundError(errno.ENOENT, "No such file", "x")


def test_a_failed_atomic_write_keeps_the_old_file(tmp_path, monkeypatch):
    target = write_text(tmp_path / "a.txt", "old")

    def full(*_args, **_kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr("tavc_sched._io.os.replace", full)
    with pytest.raises(OutputError):
        write_text(target, "new")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]
