"""Atomic outputs: a file or folder appears complete or not at all.

Every command that writes (CSV, PNG, JSON, report folders, bags) goes through these
helpers, so an error or a kill half-way never leaves a partly written output, and an
existing output is replaced only when the caller says so.

- :func:`atomic_file` -- a temporary file beside the target, renamed onto it on success;
- :func:`atomic_dir` -- the same for a folder (a report, a bag);
- :func:`check_writable` -- called *before* the work, so a long run does not end in
  "cannot write" (a replay, a diagnosis).
"""
from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterator

from .errors import OutputError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_writable(path: str | Path, option: str, *, kind: str = "file", overwrite: bool = True,
                   suffix: str | None = None) -> Path:
    """Check that ``path`` can be created (its nearest existing parent is a writable folder).

    ``kind`` is ``file`` or ``dir``; with ``overwrite`` False an existing non-empty folder
    (or an existing file) is refused.  ``suffix`` (e.g. ``.csv``) is required of a file name.
    Raises :class:`~mgt_twin.errors.OutputError` naming the option; returns the path.
    """
    p = Path(path)
    if suffix is not None and p.suffix.lower() != suffix:
        raise OutputError(option, "path", f"a {suffix} file name", str(p))
    if p.exists():
        if kind == "file" and p.is_dir():
            raise OutputError(option, "path", "a file name (it is an existing folder)", str(p))
        if kind == "dir" and not p.is_dir():
            raise OutputError(option, "path", "a folder name (it is an existing file)", str(p))
        if not overwrite and (p.is_file() or any(p.iterdir())):
            raise OutputError(option, "path", "a new or empty folder (give --force to replace it)", str(p))
    parent = p.parent if str(p.parent) else Path(".")
    while not parent.exists():
        if parent.parent == parent:
            break
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(option, "path", "a path below a folder (a parent is a file)", str(p))
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(option, "path", f"a writable location ({parent} is not writable)", str(p))
    return p


@contextlib.contextmanager
def atomic_file(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is renamed onto ``path``.

    The file gets the permissions a plain ``open`` would give (``mkstemp``'s are
    owner-only).  On an exception the temporary file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())
    tmp = Path(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""
    with atomic_file(path) as tmp:
        tmp.write_text(text)
    return Path(path)


@contextlib.contextmanager
def atomic_dir(path: str | Path, *, overwrite: bool = False, create: bool = True) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``; on success it takes ``path``'s place.

    An existing ``path`` is replaced only with ``overwrite`` (else
    :class:`~mgt_twin.errors.OutputError`, checked before the work and again at the swap);
    the old folder is removed only after the new one is in place.  With ``create`` False
    the yielded path does not exist yet (for writers that create their folder, like
    rosbags' ``Writer``).
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise OutputError(str(path), "(output)", "a path that does not exist yet (give --force to replace it)",
                          str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
    tmp = work / path.name
    if create:
        tmp.mkdir()
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        if path.exists():
            if not overwrite:
                raise OutputError(str(path), "(output)", "a path that does not exist yet", str(path))
            old = work / (path.name + ".old")
            os.replace(path, old)
        os.replace(tmp, path)
    finally:
        shutil.rmtree(work, ignore_errors=True)
