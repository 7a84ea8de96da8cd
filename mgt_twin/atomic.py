"""Outputs: a file or folder appears complete or not at all, whatever kind of path it is.

Every command that writes (JSON, CSV, YAML, PNG, report folders, bags) goes through these
helpers, so an error or a kill half-way never leaves a partly written output, an existing
output is replaced only when the caller says so, and a path that is not a plain file
(a device, a pipe, a link) is written the way a shell's ``>`` would write it rather than
replaced by a file.

- :func:`atomic_file` -- yields a name to write; the output appears on success only;
- :func:`write_text` -- :func:`atomic_file` for a string;
- :func:`atomic_dir` -- the same for a folder (a report, a bag);
- :func:`make_dirs` -- ``mkdir -p`` of an output folder, with the same one-line errors;
- :func:`check_writable` -- called *before* the work, so a long run does not end in
  "cannot write" (a replay, a diagnosis);
- :func:`output_kind` -- what a path names, for writers whose content depends on it.

What a file output path names decides how it is written:

- ``-``: standard output.  The content is spooled to a temporary file in the system's
  temporary folder and copied to stdout on success, so stdout too gets all of it or none.
  Only for the outputs where that makes sense (JSON, CSV, YAML; :func:`check_writable`'s
  ``stdout``), never for a folder.
- ``/dev/stdout``, ``/dev/stderr``, ``/dev/fd/N``, ``/proc/self/fd/N``: one of this
  process's open descriptors, written through that descriptor (as ``-`` for stdout).
  Re-opening the name would truncate a redirected file and write at offset 0, over what
  the descriptor itself writes.
- a regular file or a new name: a temporary file beside it (``.NAME.<random>.tmp``),
  ``fsync``-ed, renamed onto it, then the folder ``fsync``-ed, so not even a power cut
  leaves a half-written or empty file.  A replaced file keeps its permission bits; a new
  one gets what a plain ``open`` gives.  Missing parent folders are created.
- a symbolic link: followed to its final target, which is replaced as above (the
  temporary file beside the *target*, so the rename stays inside one file system); the
  link stays a link.  A dangling link has its target created, as the shell's ``>`` and
  ``open`` do, provided the target's folder exists (else refused: a link pointing into a
  folder that is not there is more likely stale than meant).  A link loop is refused.
- a character device, FIFO or socket (``/dev/null``, a named pipe, a listening Unix
  stream socket): written directly -- opened for writing, never renamed onto, never
  unlinked.  Opening a FIFO waits for its reader, as the shell does.  A socket is
  written from the spooled content on success.  A block device is refused.
- a folder (for a file output) is refused.

A folder output (:func:`atomic_dir`) follows a link to a folder the same way (the link
stays) and refuses ``-``, a device, FIFO, socket or file.

Any ``OSError`` of the output -- no space (ENOSPC, EDQUOT, EFBIG), a read-only file system
(EROFS), no permission (EACCES, EPERM), a folder that cannot hold the temporary name
(``/proc``: ENOENT), a folder where a file belongs (EISDIR), a dead reader (EPIPE), ... --
becomes :class:`~mgt_twin.errors.OutputError`: one line naming the path and the errno's
meaning (``os.strerror``), exit code 2, with the temporary file removed and the original
output untouched.  When the folder cannot hold the temporary file but the target itself
is writable (a file the user may write in a folder they may not), the write is refused
rather than done in place: in place it would not be atomic, and a failure would leave the
file half-written.  Write to ``-`` and redirect, if that is what is wanted.
"""
from __future__ import annotations

import contextlib
import errno
import os
import re
import shutil
import socket
import stat
import sys
import tempfile
from pathlib import Path
from typing import Iterator, NamedTuple

from .errors import OutputError

STDOUT = "-"

# errnos that are about the storage whatever file they name (a write() has no file name)
_STORAGE = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EIO}
# ... and those of a pipe or socket whose reader went away
_STREAM = {errno.EPIPE, errno.ECONNRESET, errno.ECONNREFUSED, errno.ENXIO}
_FD_NAME = re.compile(r"/proc/(?:self|thread-self|(\d+)(?:/task/\d+)?)/fd/(\d+)")


class Target(NamedTuple):
    """What an output path names.

    ``kind``: ``stdio`` (fd 1 or 2), ``fd`` (another descriptor of this process),
    ``stream`` (character device or FIFO), ``socket``, ``file`` (an existing regular
    file), ``new`` (nothing there yet) or ``dir`` (an existing folder, for folder outputs).
    ``path``: where the data go (a link's final target; the given name for streams).
    """

    kind: str
    path: Path
    given: str
    link: bool = False
    fd: int | None = None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def is_stdout(path) -> bool:
    """True for ``-`` (standard output)."""
    return path is not None and str(path) == STDOUT


# ----------------------------------------------------------------------------- errors
def _where(t: Target | str) -> str:
    if isinstance(t, str):
        return "standard output" if t == STDOUT else t
    if t.kind == "stdio":
        return "standard output" if t.fd == 1 else "standard error"
    return t.given + (f" (a link to {t.path})" if t.link else "")


def _fail(exc: OSError, t: Target | str, option: str | None, note: str = "") -> OutputError:
    """One line: ``[OPTION: ]cannot write PATH: <strerror> (ENAME)[; note]``."""
    no = exc.errno or errno.EIO
    msg = f"cannot write {_where(t)}: {os.strerror(no)} ({errno.errorcode.get(no, no)})"
    if note:
        msg += f"; {note}"
    return OutputError(f"{option}: {msg}" if option else msg)


def _refuse(option: str | None, given: str, expected: str) -> OutputError:
    return OutputError(option or given, "path", expected, given)


def _under(name, roots) -> bool:
    name = os.path.abspath(os.fsdecode(name))
    for r in roots:
        r = os.path.abspath(os.fspath(r))
        if name == r or name.startswith(r.rstrip("/") + "/"):
            return True
    return False


def _ours(exc: OSError, roots, stream: bool = False) -> bool:
    """Whether an ``OSError`` raised while writing is the output's (and not, say, an input's)."""
    if exc.errno in _STORAGE or (stream and exc.errno in _STREAM):
        return True
    return any(f is not None and _under(f, roots) for f in (exc.filename, exc.filename2))


# ----------------------------------------------------------------------------- what a path names
def _own_fd(given: str) -> int | None:
    """The descriptor number when ``given`` names one of this process's open descriptors
    (``/dev/stdout``, ``/dev/fd/3``, ``/proc/self/fd/1``, through any chain of links)."""
    p = os.path.abspath(given)
    for _ in range(40):
        head, tail = os.path.split(p)
        p = os.path.join(os.path.realpath(head), tail)
        m = _FD_NAME.fullmatch(p)
        if m:
            return int(m.group(2)) if m.group(1) is None or int(m.group(1)) == os.getpid() else None
        try:
            p = os.path.join(os.path.dirname(p), os.readlink(p))
        except OSError:
            return None
    return None


def output_kind(path) -> str:
    """What ``path`` names as an output: ``stdout``, ``fd``, ``stream``, ``socket``,
    ``link`` (a symbolic link, followed), ``file``, ``new`` or ``dir`` (never raises)."""
    if is_stdout(path):
        return "stdout"
    try:
        t = _target(path, None, "any")
    except OutputError:
        return "new"
    if t.kind == "stdio":
        return "stdout" if t.fd == 1 else "fd"
    return "link" if t.link else t.kind


def _target(path, option: str | None, kind: str = "file") -> Target:
    """Classify an output path (``kind``: ``file``, ``dir`` or ``any``); refuse the ones that
    cannot take that kind of output, with one line."""
    given = os.fspath(path)
    fd = 1 if given == STDOUT else _own_fd(given)
    if fd is not None:
        if kind == "dir":
            return _dir_refused(option, given, "standard output" if fd == 1 else f"descriptor {fd} of this process")
        return Target("stdio" if fd in (1, 2) else "fd", Path(given), given, False, fd)
    p = Path(given)
    try:
        st = os.lstat(p)
    except (FileNotFoundError, NotADirectoryError):
        return Target("new", p, given)
    except OSError as exc:
        raise _fail(exc, given, option) from None
    link = stat.S_ISLNK(st.st_mode)
    final = p
    if link:
        try:
            st = os.stat(p)
        except FileNotFoundError:
            final = Path(os.path.realpath(p))
            if not final.parent.is_dir():
                raise _refuse(option, given, f"a link to a file in an existing folder (it points to {final}, "
                                             f"and {final.parent} does not exist)") from None
            return Target("new", final, given, True)
        except OSError as exc:          # ELOOP, ENOTDIR, EACCES in the chain
            raise _fail(exc, given, option) from None
        final = Path(os.path.realpath(p))
    m = st.st_mode
    if stat.S_ISDIR(m):
        if kind == "file":
            raise _refuse(option, given, "a file name (it is an existing folder)")
        return Target("dir", final, given, link)
    if stat.S_ISREG(m):
        if kind == "dir":
            raise _refuse(option, given, "a folder name (it is an existing file)")
        return Target("file", final, given, link)
    what = ("a character device" if stat.S_ISCHR(m) else "a FIFO" if stat.S_ISFIFO(m)
            else "a socket" if stat.S_ISSOCK(m) else "a block device" if stat.S_ISBLK(m) else "a special file")
    if kind == "dir":
        return _dir_refused(option, given, what)
    if stat.S_ISCHR(m) or stat.S_ISFIFO(m):
        return Target("stream", p, given, link)
    if stat.S_ISSOCK(m):
        return Target("socket", p, given, link)
    raise _refuse(option, given, f"a file, character device, FIFO or socket (it is {what})")


def _dir_refused(option, given, what):
    raise _refuse(option, given, f"a folder name (it is {what}, which cannot hold a folder)")


# ----------------------------------------------------------------------------- the pre-flight check
def _note(folder: Path, what: str, t: Target) -> str:
    note = f"{folder} cannot hold the temporary {what} that makes the write atomic"
    if t.kind == "file" and os.access(t.path, os.W_OK):
        note += " (the file is not rewritten in place: give '-' and redirect to write it so)"
    return note


def _probe(folder: Path, option: str | None, t: Target, kind: str) -> None:
    """Create and remove a temporary entry in ``folder``: the write's rename needs one."""
    given = t.given
    try:
        if kind == "dir":
            os.rmdir(tempfile.mkdtemp(dir=folder, prefix=f".{Path(given).name}.", suffix=".tmp"))
        else:
            fd, name = tempfile.mkstemp(dir=folder, prefix=f".{Path(given).name}.", suffix=".tmp")
            os.close(fd)
            os.unlink(name)
    except OSError as exc:
        raise _fail(exc, t, option, _note(folder, "folder" if kind == "dir" else "file", t)) from None


def check_writable(path: str | Path, option: str, *, kind: str = "file", overwrite: bool = True,
                   suffix: str | None = None, stdout: bool = True) -> Path:
    """Check, before the work, that ``path`` can take the output; returns ``path`` as given.

    ``kind`` is ``file`` or ``dir``.  Accepted for a file: ``-`` (with ``stdout``; never
    for a folder), a descriptor of this process, a character device or FIFO or socket
    this process may write, a regular file, a new name, and a link to any of these.  For a
    regular file or a new name the folder that will hold the temporary file (the link
    target's, for a link; the nearest existing one, for a new name) is probed by creating
    and removing one there, so a read-only file system, a folder without permission or
    one like ``/proc`` is refused now, not at the end of a long run.  With ``overwrite``
    False an existing non-empty folder (or an existing file) is refused.  ``suffix``
    (e.g. ``.csv``) is required of a file name (of the given name or a link's target; not
    of ``-`` or a device).  Raises :class:`~mgt_twin.errors.OutputError` naming the option.
    """
    given = os.fspath(path)
    if given == STDOUT and kind == "file" and not stdout:
        raise _refuse(option, given, "a file name ('-', standard output, is not accepted for this output)")
    t = _target(given, option, kind)
    if t.kind in ("stdio", "fd"):
        return Path(given)
    if t.kind in ("stream", "socket"):
        if not os.access(given, os.W_OK):
            raise _fail(OSError(errno.EACCES, os.strerror(errno.EACCES)), t, option)
        return Path(given)
    if suffix is not None and Path(given).suffix.lower() != suffix and t.path.suffix.lower() != suffix:
        raise _refuse(option, given, f"a {suffix} file name")
    p = t.path
    if t.kind in ("file", "dir") and not overwrite and (t.kind == "file" or any(p.iterdir())):
        raise _refuse(option, given, "a new or empty folder (give --force to replace it)")
    parent = p.parent if str(p.parent) else Path(".")
    while not os.path.lexists(parent):
        if parent.parent == parent:
            break
        parent = parent.parent
    if not parent.is_dir():
        raise _refuse(option, given, "a path below a folder (a parent is a file)")
    _probe(parent, option, t, kind)
    return Path(given)


# ----------------------------------------------------------------------------- writing
def _fsync(name, *, folder: bool = False) -> None:
    """``fsync`` a file or folder by name; a file system that cannot sync a folder (EINVAL)
    is not an error."""
    fd = os.open(name, os.O_RDONLY | (os.O_DIRECTORY if folder else 0))
    try:
        os.fsync(fd)
    except OSError as exc:
        if not (folder and exc.errno in (errno.EINVAL, errno.ENOTSUP, errno.EBADF)):
            raise
    finally:
        os.close(fd)


def _mkdirs(folder: Path, t: Target | str, option: str | None) -> None:
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _fail(exc, t, option, f"cannot create the folder {folder}") from None


def _copy_out(src: str, t: Target) -> None:
    """Send the spooled content ``src`` to a descriptor or socket."""
    with open(src, "rb") as fh:
        if t.kind == "stdio":
            out = sys.stdout if t.fd == 1 else sys.stderr
            out.flush()
            buf = getattr(out, "buffer", None)
            if buf is not None:
                shutil.copyfileobj(fh, buf)
                buf.flush()
            else:
                out.write(fh.read().decode())
                out.flush()
        elif t.kind == "fd":
            while chunk := fh.read(1 << 16):
                view = memoryview(chunk)
                while view:
                    view = view[os.write(t.fd, view):]
        else:
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
                s.connect(os.fspath(t.given))
                while chunk := fh.read(1 << 16):
                    s.sendall(chunk)


@contextlib.contextmanager
def atomic_file(path: str | Path, *, option: str | None = None) -> Iterator[Path]:
    """Yield a name to write the output to; the output at ``path`` appears on success only.

    For a regular file, a new name or a link to either, the name is a temporary file
    beside the (final) target, renamed onto it on success; for a character device or
    FIFO it is ``path`` itself; for ``-``, a descriptor or a socket it is a spool file
    whose content is sent there on success (module docstring).  On an exception the
    temporary file is removed and ``path`` is untouched; an ``OSError`` of the output
    becomes a one-line :class:`~mgt_twin.errors.OutputError` (``option`` names it).
    """
    t = _target(path, option, "file")
    if t.kind == "stream":
        try:
            yield t.path
        except OSError as exc:
            if _ours(exc, [t.path, os.path.realpath(t.path)], stream=True):
                raise _fail(exc, t, option) from None
            raise
        return
    if t.kind in ("stdio", "fd", "socket"):
        try:
            fd, spool = tempfile.mkstemp(prefix="mgt_twin_out_", suffix=".tmp")
        except OSError as exc:
            raise _fail(exc, t, option, f"no spool file in {tempfile.gettempdir()}") from None
        os.close(fd)
        try:
            yield Path(spool)
            _copy_out(spool, t)
        except BrokenPipeError:
            if t.kind == "stdio":
                raise                   # stdout piped into head & co.: the command line ends quietly
            raise _fail(OSError(errno.EPIPE, ""), t, option) from None
        except OSError as exc:
            if _ours(exc, [spool, t.path], stream=True):
                raise _fail(exc, t, option) from None
            raise
        finally:
            with contextlib.suppress(OSError):
                os.unlink(spool)
        return
    final = t.path
    folder = final.parent if str(final.parent) else Path(".")
    if t.kind == "new" and not t.link:
        _mkdirs(folder, t, option)
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{final.name}.", suffix=".tmp")
    except OSError as exc:
        raise _fail(exc, t, option, _note(folder, "file", t)) from None
    roots = [final, tmp]
    try:
        try:
            bits = stat.S_IMODE(os.stat(final).st_mode) if t.kind == "file" else 0o666 & ~_umask()
            os.fchmod(fd, bits)
        finally:
            os.close(fd)
        yield Path(tmp)
        _fsync(tmp)
        os.replace(tmp, final)
        tmp = None
        _fsync(folder, folder=True)
    except OSError as exc:
        if _ours(exc, roots):
            raise _fail(exc, t, option) from None
        raise
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)


def write_text(path: str | Path, text: str, *, option: str | None = None) -> Path:
    """Write ``text`` to ``path`` through :func:`atomic_file` (``-``: stdout); returns ``path``."""
    with atomic_file(path, option=option) as tmp:
        tmp.write_text(text)
    return Path(path)


def make_dirs(path: str | Path, option: str | None = None) -> Path:
    """``mkdir -p`` of an output folder (a link to a folder is followed); ``-``, a device,
    FIFO, socket or file is refused, and an ``OSError`` becomes one line."""
    t = _target(path, option, "dir")
    if t.kind == "new":
        _mkdirs(t.path, t, option)
    return Path(path)


def _fsync_tree(root: Path) -> None:
    for d, _dirs, files in os.walk(root):
        for f in files:
            if os.path.isfile(os.path.join(d, f)) and not os.path.islink(os.path.join(d, f)):
                _fsync(os.path.join(d, f))
        _fsync(d, folder=True)


@contextlib.contextmanager
def atomic_dir(path: str | Path, *, overwrite: bool = False, create: bool = True,
               option: str | None = None) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``; on success it takes ``path``'s place.

    An existing ``path`` is replaced only with ``overwrite`` (else
    :class:`~mgt_twin.errors.OutputError`, checked before the work and again at the swap);
    the old folder is removed only after the new one is in place, and put back if the
    new one cannot be.  A link to a folder is followed (the temporary folder beside its
    target, the link kept); ``-``, a device, FIFO, socket or file is refused.  The files
    and folders are ``fsync``-ed before the swap.  With ``create`` False the yielded path
    does not exist yet (for writers that create their folder, like rosbags' ``Writer``).
    An ``OSError`` of the output becomes one line, with nothing left behind.
    """
    t = _target(path, option, "dir")
    final = t.path
    if t.kind == "dir" and not overwrite:
        raise OutputError(option or t.given, "(output)",
                          "a path that does not exist yet (give --force to replace it)", t.given)
    parent = final.parent if str(final.parent) else Path(".")
    if not t.link:
        _mkdirs(parent, t, option)
    try:
        work = Path(tempfile.mkdtemp(dir=parent, prefix=f".{final.name}.", suffix=".tmp"))
    except OSError as exc:
        raise _fail(exc, t, option, _note(parent, "folder", t)) from None
    tmp = work / final.name
    try:
        if create:
            tmp.mkdir()
        yield tmp
        os.chmod(tmp, 0o777 & ~_umask())
        _fsync_tree(tmp)
        old = None
        if os.path.lexists(final):
            if not overwrite:
                raise OutputError(option or t.given, "(output)", "a path that does not exist yet", t.given)
            if not final.is_dir() or final.is_symlink():
                raise _refuse(option, t.given, "a folder name (it is an existing file)")
            old = work / (final.name + ".old")
            os.replace(final, old)
        try:
            os.replace(tmp, final)
        except OSError:
            if old is not None:
                os.replace(old, final)
            raise
        _fsync(parent, folder=True)
    except OSError as exc:
        if _ours(exc, [final, work]):
            raise _fail(exc, t, option) from None
        raise
    finally:
        shutil.rmtree(work, ignore_errors=True)
