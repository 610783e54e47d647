"""Atomic file output: the one way the toolkit writes a file a user asked for.

Every writer goes through a temporary file in the target's own folder, flushed and
fsynced, then :func:`os.replace` d onto the target. A reader (or a crash, or Ctrl-C)
therefore sees either the old file or the whole new one, never a half-written file; and
because the rename replaces the directory entry, writing to ``out.png`` when ``out.png``
is a symbolic link replaces the link, never the file it points to.

This module imports nothing heavy (it is used while ``tavc`` commands start).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import tempfile
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

__all__ = [
    "OutputError",
    "writing",
    "atomic_path",
    "atomic_open",
    "write_text",
    "write_bytes",
    "write_json",
    "save_figure",
    "write_with",
    "same_file",
]


#: The errors of a write that failed for the file system's reasons, not the toolkit's:
#: a file too large, a full disk or quota, a read-only or unwritable folder, an I/O error.
WRITE_ERRNOS = frozenset({errno.EFBIG, errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES,
                          errno.EPERM, errno.EIO})


class OutputError(OSError):
    """A file could not be written: ``filename`` names it, ``strerror`` says why.

    The command line reports it in one line with exit 2 (a user's disk, not a bug);
    what was written before stays, so a rerun resumes.
    """


def _errno_of(exc: OSError) -> int | None:
    # pyarrow's errors carry the errno in their text only ("... [errno 27] File too large").
    if exc.errno is not None:
        return exc.errno
    found = re.search(r"\[errno (\d+)\]", str(exc), flags=re.IGNORECASE)
    return int(found.group(1)) if found else None


@contextlib.contextmanager
def writing(path: str | os.PathLike[str]) -> Iterator[None]:
    """Turn a failed write in the block into an :class:`OutputError` naming ``path``.

    A write that fails inside a library (``write()`` on a full disk, pyarrow, matplotlib)
    raises an ``OSError`` without a file name; this names the file the user asked for.

    Examples
    --------
    >>> try:
    ...     with writing("out/report.md"):
    ...         raise OSError(errno.ENOSPC, "No space left on device")
    ... except OutputError as e:
    ...     print(e.filename, "--", e.strerror)
    out/report.md -- No space left on device
    """
    try:
        yield
    except OutputError:
        raise
    except OSError as exc:
        code = _errno_of(exc)
        if code not in WRITE_ERRNOS:
            raise
        raise OutputError(code, os.strerror(code), os.fspath(path)) from exc


def _fsync_dir(directory: Path) -> None:
    # The rename is durable only once the directory entry is on disk (POSIX); some
    # file systems refuse to open a directory, which costs durability, not correctness.
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _mode_for(target: Path) -> int:
    try:
        return target.stat().st_mode & 0o7777
    except OSError:
        return 0o666 & ~_umask()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, suffix: str | None = None,
                durable: bool = True) -> Iterator[Path]:
    """A temporary path beside ``path``; on success it is fsynced and renamed onto ``path``.

    For writers that want a file name rather than a handle (matplotlib, pyarrow,
    pandas). On an exception (Ctrl-C included) the temporary file is removed and
    ``path`` is untouched. ``suffix`` defaults to ``path``'s own, so writers that infer a
    format from the extension still do. ``durable=False`` skips the fsyncs: the rename is
    still atomic for every reader and for a crash of this process, only a power cut may
    lose the new file (for an index that is rewritten after every trial and rebuilt
    from the trials themselves).

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> with atomic_path(d / "a.txt") as tmp:
    ...     _ = tmp.write_text("hello")
    >>> (d / "a.txt").read_text(), sorted(p.name for p in d.iterdir())
    ('hello', ['a.txt'])
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    with writing(target):
        tmp = _temporary(target, directory, suffix, durable)
    try:
        with writing(target):
            yield tmp
            if durable:
                with open(tmp, "rb+") as fh:
                    os.fsync(fh.fileno())
                # mkstemp makes the file private (0600); give it the mode a plain open()
                # would (the old file's, or 0666 less the umask).
                os.chmod(tmp, _mode_for(target))
            os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    if durable:
        _fsync_dir(directory)


def _temporary(target: Path, directory: Path, suffix: str | None, durable: bool) -> Path:
    """The temporary file :func:`atomic_path` writes before its rename."""
    if durable:
        fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=(
            target.suffix if suffix is None else suffix) + ".tmp", dir=directory)
        os.close(fd)
        return Path(name)
    # An index rewritten after every trial: one temporary name per process and thread is
    # enough (no other writer shares it) and costs no mkstemp.
    return directory / (f".{target.name}.{os.getpid()}.{threading.get_ident()}"
                        f"{target.suffix if suffix is None else suffix}.tmp")


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w",
                encoding: str | None = "utf-8", *, durable: bool = True) -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path`` for writing; it replaces ``path`` on success.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> with atomic_open(d / "b.txt") as fh:
    ...     _ = fh.write("x")
    >>> (d / "b.txt").read_text()
    'x'
    """
    if "b" in mode:
        encoding = None
    with atomic_path(path, durable=durable) as tmp, open(tmp, mode, encoding=encoding) as fh:
        yield fh
        fh.flush()


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns ``path``.

    Examples
    --------
    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "c.toml"
    >>> write_text(p, "a = 1\\n").read_text()
    'a = 1\\n'
    """
    with atomic_open(path, "w") as fh:
        fh.write(text)
    return Path(path)


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    with atomic_open(path, "wb") as fh:
        fh.write(data)
    return Path(path)


def write_json(path: str | os.PathLike[str], data: Any, *, durable: bool = True,
               **kwargs: Any) -> Path:
    """Write ``data`` as JSON (``json.dump`` options in ``kwargs``) atomically.

    Examples
    --------
    >>> import tempfile
    >>> p = Path(tempfile.mkdtemp()) / "d.json"
    >>> json.loads(write_json(p, {"a": 1}, indent=1).read_text())
    {'a': 1}
    """
    with atomic_open(path, "w", durable=durable) as fh:
        json.dump(data, fh, **kwargs)
    return Path(path)


def save_figure(fig: Any, path: str | os.PathLike[str], **kwargs: Any) -> Path:
    """``fig.savefig`` to ``path`` atomically, the format taken from ``path``'s extension."""
    target = Path(path)
    kwargs.setdefault("format", target.suffix.lstrip(".").lower() or None)
    with atomic_path(target) as tmp:
        fig.savefig(tmp, **kwargs)
    return target


def write_with(path: str | os.PathLike[str], writer: Callable[[Path], Any]) -> Path:
    """Call ``writer(tmp)`` on a temporary path and move it onto ``path`` atomically."""
    with atomic_path(path) as tmp:
        writer(tmp)
    return Path(path)


def same_file(a: str | os.PathLike[str], b: str | os.PathLike[str]) -> bool:
    """Whether ``a`` and ``b`` are the same file, through symbolic links and ``..``.

    Two paths that do not both exist are compared by their resolved names, so a
    dangling link to an input is caught too.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "i.toml").write_text("x")
    >>> (d / "l.png").symlink_to(d / "i.toml")
    >>> same_file(d / "l.png", d / "sub" / ".." / "i.toml"), same_file(d / "l.png", d / "o")
    (True, False)
    """
    try:
        if os.path.exists(a) and os.path.exists(b):
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.realpath(a) == os.path.realpath(b)
