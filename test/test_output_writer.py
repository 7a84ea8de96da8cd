"""The output writer (:mod:`mgt_twin.atomic`) on every kind of path, and on every errno.

Each case either writes correctly -- a new or existing file replaced whole, a link's
target replaced with the link kept, a character device or FIFO or socket written without
being replaced, ``-`` and ``/dev/stdout`` on stdout -- or ends in one line (exit code 2)
naming the path and the errno's meaning, with no ``.*.tmp`` left near the target and the
original content intact.

The file-system errors are real where this machine allows: a 64 KiB tmpfs for ENOSPC, a
tmpfs remounted read-only for EROFS (both need ``mount``, i.e. root), a 0o500 folder
written by a non-root subprocess (``setpriv``) for EACCES, ``/proc`` for ENOENT on the
temporary name, ``/dev/full`` for ENOSPC on a device.  Where the machine refuses (no
root, no ``mount``, no ``setpriv``), the same case runs with the errno raised by a
monkeypatched call and says so in a warning; EPERM, EDQUOT and EFBIG are always raised
that way (no file system at hand produces them on demand).
"""
from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import socket
import stat
import subprocess
import sys
import tempfile
import threading
import warnings
from pathlib import Path

import pytest
from conftest import ROOT, assert_one_line, run_cli
from test_bad_inputs import _one_line_error
from test_cli import _assert_one_line_error

from mgt_twin import atomic
from mgt_twin.atomic import atomic_dir, atomic_file, check_writable, make_dirs, write_text
from mgt_twin.errors import OutputError

ROOTED = os.geteuid() == 0
BAG = "bags/hot_start_clean"


# ----------------------------------------------------------------------------- helpers
def _temporaries(*folders) -> list[str]:
    """Leftover temporary entries (``.NAME.<random>.tmp``) in ``folders``."""
    return [str(p) for d in folders if Path(d).is_dir() for p in Path(d).glob(".*.tmp")]


def _one_line(exc: OutputError, *words: str) -> str:
    """An OutputError is one line, exit code 2, naming what it should."""
    assert exc.exit_code == 2
    return assert_one_line(exc, *words)


def _refused(fn, *words: str) -> str:
    with pytest.raises(OutputError) as info:
        fn()
    return _one_line(info.value, *words)


def _is_chr(p) -> bool:
    return stat.S_ISCHR(os.lstat(p).st_mode)


@pytest.fixture
def spool(tmp_path, monkeypatch):
    """A private system temporary folder: the spool files of stdout/socket outputs are
    seen there (and must be gone afterwards)."""
    d = tmp_path / "spool"
    d.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    return d


@contextlib.contextmanager
def _tmpfs(path: Path, size: str = "64k"):
    """A small tmpfs mounted at ``path`` (None when mounting is refused)."""
    path.mkdir()
    if not (ROOTED and shutil.which("mount")):
        yield None
        return
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size},mode=755", "tmpfs", str(path)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        yield None
        return
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], capture_output=True)


def _fallback(what: str) -> None:
    warnings.warn(f"{what}: the file system refused the real setup; the errno was raised by a monkeypatch",
                  stacklevel=2)


def _raise_on_write_text(monkeypatch, no: int) -> None:
    """Path.write_text writes part of the text, then fails with ``no`` (as a full disk does)."""
    real = Path.write_text

    def fail(self, text, *a, **k):
        real(self, text[: len(text) // 2], *a, **k)
        raise OSError(no, os.strerror(no))
    monkeypatch.setattr(Path, "write_text", fail)


# ----------------------------------------------------------------------------- plain files
def test_new_file_with_missing_folders(tmp_path):
    out = tmp_path / "a" / "b" / "new.json"
    assert write_text(out, '{"x": 1}') == out
    assert out.read_text() == '{"x": 1}'
    mask = os.umask(0)
    os.umask(mask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~mask
    assert not _temporaries(out.parent)


def test_existing_file_replaced_whole_keeping_its_mode(tmp_path):
    out = tmp_path / "r.json"
    out.write_text("old content, longer than the new")
    os.chmod(out, 0o640)
    ino = out.stat().st_ino
    write_text(out, "new")
    assert out.read_text() == "new"
    assert stat.S_IMODE(out.stat().st_mode) == 0o640
    assert out.stat().st_ino != ino                       # a new file renamed onto it, not rewritten
    assert not _temporaries(tmp_path)


def test_fsync_of_the_file_and_of_its_folder(tmp_path, monkeypatch):
    synced = []
    real = atomic._fsync
    monkeypatch.setattr(atomic, "_fsync", lambda name, folder=False: (synced.append((str(name), folder)),
                                                                      real(name, folder=folder)))
    write_text(tmp_path / "x.json", "{}")
    assert synced[0][0].endswith(".tmp") and not synced[0][1]          # the data, before the rename
    assert synced[1] == (str(tmp_path), True)                          # the rename, after it


def test_error_in_the_body_leaves_the_original(tmp_path):
    out = tmp_path / "r.json"
    out.write_text("original")
    with pytest.raises(RuntimeError), atomic_file(out) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed half-way")
    assert out.read_text() == "original" and not _temporaries(tmp_path)


def test_folder_as_file_output_is_refused(tmp_path):
    (tmp_path / "dir").mkdir()
    _refused(lambda: write_text(tmp_path / "dir", "x", option="--out"), "--out", "existing folder")
    _refused(lambda: check_writable(tmp_path / "dir", "--out"), "--out", "existing folder")
    assert not _temporaries(tmp_path)


# ----------------------------------------------------------------------------- links
def test_symlink_target_replaced_and_link_kept(tmp_path):
    (tmp_path / "results").mkdir()
    target = tmp_path / "results" / "r.json"
    target.write_text("old")
    link = tmp_path / "latest.json"
    link.symlink_to("results/r.json")
    chain = tmp_path / "current.json"                     # a link to the link
    chain.symlink_to("latest.json")
    assert check_writable(link, "--out") == link
    write_text(link, "new")
    assert stat.S_ISLNK(os.lstat(link).st_mode) and os.readlink(link) == "results/r.json"
    assert target.read_text() == "new"
    write_text(chain, "newer")
    assert os.readlink(chain) == "latest.json" and os.readlink(link) == "results/r.json"
    assert target.read_text() == "newer"
    assert not _temporaries(tmp_path, tmp_path / "results")


def test_dangling_symlink_creates_its_target(tmp_path):
    (tmp_path / "results").mkdir()
    link = tmp_path / "latest.json"
    link.symlink_to("results/new.json")
    check_writable(link, "--out")
    write_text(link, "created")
    assert os.readlink(link) == "results/new.json" and (tmp_path / "results" / "new.json").read_text() == "created"


def test_dangling_symlink_into_a_missing_folder_is_refused(tmp_path):
    link = tmp_path / "stale.json"
    link.symlink_to("gone/r.json")
    for fn in (lambda: write_text(link, "x", option="--out"), lambda: check_writable(link, "--out")):
        _refused(fn, "--out", "stale.json", "does not exist")
    assert os.readlink(link) == "gone/r.json" and not (tmp_path / "gone").exists()


def test_symlink_loop_is_refused(tmp_path):
    loop = tmp_path / "loop.json"
    loop.symlink_to("loop.json")
    _refused(lambda: write_text(loop, "x", option="--out"), "--out", os.strerror(errno.ELOOP), "ELOOP")
    assert os.readlink(loop) == "loop.json"


# ----------------------------------------------------------------------------- devices, FIFOs, sockets
def test_dev_null_stays_a_character_device(tmp_path):
    before = os.lstat("/dev/null")
    assert _is_chr("/dev/null")
    assert check_writable("/dev/null", "--out", suffix=".csv") == Path("/dev/null")   # no suffix asked of a device
    with atomic_file("/dev/null") as name:
        assert name == Path("/dev/null")                 # written directly, no temporary
        name.write_text("x" * 1000)
    write_text("/dev/null", "{}")
    link = tmp_path / "sink.json"
    link.symlink_to("/dev/null")
    write_text(link, "{}")
    after = os.lstat("/dev/null")
    assert _is_chr("/dev/null") and after.st_rdev == before.st_rdev and after.st_ino == before.st_ino
    assert os.readlink(link) == "/dev/null"
    assert not _temporaries("/dev", tmp_path)


def test_dev_full_is_enospc_in_one_line():
    _refused(lambda: write_text("/dev/full", "x" * 100_000, option="--out"), "--out", "/dev/full",
             os.strerror(errno.ENOSPC), "ENOSPC")
    assert _is_chr("/dev/full") and not _temporaries("/dev")


def test_fifo_reader_receives_the_bytes(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    done = threading.Event()
    threading.Thread(target=lambda: (check_writable(fifo, "--out"), done.set()), daemon=True).start()
    assert done.wait(10), "check_writable opened the FIFO (it would wait for a reader)"
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()), daemon=True)
    reader.start()
    text = json.dumps({"k": list(range(20_000))})         # more than a pipe buffer
    write_text(fifo, text)
    reader.join(10)
    assert got == [text.encode()]
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and not _temporaries(tmp_path)


def test_socket_receives_the_bytes(spool):
    d = Path(tempfile.mkdtemp(dir="/tmp", prefix="mgt_sock_"))     # AF_UNIX paths are short
    try:
        path = d / "s"
        srv = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        srv.bind(str(path))
        srv.listen(1)
        got = []

        def serve():
            conn, _ = srv.accept()
            with conn:
                data = b""
                while chunk := conn.recv(65536):
                    data += chunk
                got.append(data)
        t = threading.Thread(target=serve, daemon=True)
        t.start()
        check_writable(path, "--out")
        write_text(path, '{"over": "a socket"}')
        t.join(10)
        srv.close()
        assert got == [b'{"over": "a socket"}']
        assert stat.S_ISSOCK(os.lstat(path).st_mode)
        assert not list(spool.iterdir()) and not _temporaries(d)
    finally:
        shutil.rmtree(d)


def test_socket_without_listener_is_one_line(spool):
    d = Path(tempfile.mkdtemp(dir="/tmp", prefix="mgt_sock_"))
    try:
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        s.bind(str(d / "s"))
        s.close()                                        # the name stays, nobody listens
        _refused(lambda: write_text(d / "s", "x", option="--out"), "--out", os.strerror(errno.ECONNREFUSED))
        assert not list(spool.iterdir())
    finally:
        shutil.rmtree(d)


# ----------------------------------------------------------------------------- stdout and descriptors
def test_dash_is_stdout(capsys, spool):
    assert check_writable("-", "--out", suffix=".yaml") == Path("-")
    print("before")
    write_text("-", '{"a": 1}\n')
    write_text("/dev/stdout", '{"b": 2}\n')                # this process's fd 1, not a re-open of it
    assert capsys.readouterr().out == 'before\n{"a": 1}\n{"b": 2}\n'
    assert not list(spool.iterdir())


def test_dash_error_in_the_body_writes_nothing(capsys, spool):
    with pytest.raises(RuntimeError), atomic_file("-") as name:
        name.write_text("half a document")
        raise RuntimeError("failed")
    assert capsys.readouterr().out == "" and not list(spool.iterdir())


def test_own_descriptor(spool):
    r, w = os.pipe()
    try:
        os.write(w, b"first ")
        write_text(f"/dev/fd/{w}", "second")
        os.close(w)
        w = None
        with os.fdopen(r) as fh:
            r = None
            assert fh.read() == "first second"
    finally:
        for fd in (r, w):
            if fd is not None:
                os.close(fd)


def test_dash_refused_where_it_makes_no_sense(tmp_path):
    _refused(lambda: check_writable("-", "--plot", suffix=".png", stdout=False), "--plot", "standard output")
    for fn in (lambda: check_writable("-", "--report", kind="dir"),
               lambda: make_dirs("-", "--report"),
               lambda: atomic_dir("-", overwrite=True).__enter__()):
        _refused(fn, "standard output", "cannot hold a folder")


# ----------------------------------------------------------------------------- check_writable
def test_check_writable_accepts_the_new_kinds(tmp_path):
    (tmp_path / "r.json").write_text("{}")
    (tmp_path / "link.json").symlink_to("r.json")
    os.mkfifo(tmp_path / "fifo")
    for p in ("-", "/dev/stdout", "/dev/null", tmp_path / "link.json", tmp_path / "fifo", tmp_path / "new.json",
              tmp_path / "sub" / "new.json"):
        assert check_writable(p, "--out") == Path(p)
    assert not _temporaries(tmp_path) and not (tmp_path / "sub").exists()


def test_check_writable_probes_the_temporary_folder():
    _refused(lambda: check_writable("/proc/x.json", "--out"), "--out", "/proc/x.json", os.strerror(errno.ENOENT),
             "ENOENT", "/proc cannot hold the temporary file")


# ----------------------------------------------------------------------------- errnos
def test_enoent_on_the_temporary_name_in_proc():
    _refused(lambda: write_text("/proc/x.json", "{}", option="--out"), "--out", "/proc/x.json",
             os.strerror(errno.ENOENT), "ENOENT")
    assert not os.path.lexists("/proc/x.json") and not _temporaries("/proc")


def test_enospc_on_a_small_file_system(tmp_path, monkeypatch):
    with _tmpfs(tmp_path / "small") as fs:
        d = fs or tmp_path / "small"
        (d / "r.json").write_text("original")
        if fs is None:
            _fallback("ENOSPC (tmpfs)")
            _raise_on_write_text(monkeypatch, errno.ENOSPC)
        big = "x" * 300_000                                    # more than the 64 KiB of the file system
        for name in ("r.json", "new.json"):
            _refused(lambda name=name: write_text(d / name, big, option="--out"), "--out", str(d / name),
                     os.strerror(errno.ENOSPC), "ENOSPC")
            assert sorted(os.listdir(d)) == ["r.json"] and (d / "r.json").read_text() == "original"
        monkeypatch.undo()
        if fs is None:
            monkeypatch.setattr(atomic, "_fsync_tree", _raiser(errno.ENOSPC))
        with pytest.raises(OutputError) as info, atomic_dir(d / "report", option="--report") as tmp:
            for i in range(10):
                (tmp / f"{i}.png").write_bytes(b"p" * 30_000)
        _one_line(info.value, "--report", str(d / "report"), os.strerror(errno.ENOSPC), "ENOSPC")
        assert sorted(os.listdir(d)) == ["r.json"]


def test_erofs_on_a_read_only_file_system(tmp_path, monkeypatch):
    with _tmpfs(tmp_path / "ro") as fs:
        d = fs or tmp_path / "ro"
        (d / "r.json").write_text("original")
        remounted = fs is not None and subprocess.run(["mount", "-o", "remount,ro", str(d)],
                                                      capture_output=True).returncode == 0
        if not remounted:
            _fallback("EROFS (tmpfs remounted read-only)")
            monkeypatch.setattr(tempfile, "mkstemp", _raiser(errno.EROFS))
            monkeypatch.setattr(tempfile, "mkdtemp", _raiser(errno.EROFS))
        for fn in (lambda: check_writable(d / "r.json", "--out"), lambda: write_text(d / "r.json", "new", option="--out"),
                   lambda: write_text(d / "new.json", "new", option="--out"),
                   lambda: check_writable(d / "rep", "--report", kind="dir"),
                   lambda: atomic_dir(d / "rep", option="--report").__enter__()):
            _refused(fn, os.strerror(errno.EROFS), "EROFS")
        assert os.listdir(d) == ["r.json"] and (d / "r.json").read_text() == "original"


def _raiser(no):
    def fail(*a, **k):
        raise OSError(no, os.strerror(no))
    return fail


EACCES_SCRIPT = """
import json, sys
from mgt_twin.atomic import check_writable, write_text
from mgt_twin.errors import OutputError
out = []
for fn in (lambda: check_writable(sys.argv[1], "--out"), lambda: write_text(sys.argv[1], "new", option="--out"),
           lambda: write_text(sys.argv[2], "new", option="--out")):
    try:
        fn()
        out.append(None)
    except OutputError as exc:
        out.append(str(exc))
print(json.dumps(out))
"""


NOBODY = 65534


def _unprivileged(*argv, cwd=ROOT) -> subprocess.CompletedProcess | None:
    """``argv`` run by a user that permission bits apply to: this one when it is not root,
    else uid/gid 65534 through ``setpriv``; None where neither is possible."""
    env = dict(os.environ)
    prefix: list[str] = []
    if ROOTED:
        if not shutil.which("setpriv"):
            return None
        prefix = ["setpriv", f"--reuid={NOBODY}", f"--regid={NOBODY}", "--clear-groups"]
        # the venv's .pth re-executes the interpreter under a path only root may traverse;
        # the guard it sets itself says that was done (the ROS libraries are not needed here)
        env.update(_ROS_WHEELS_BOOTSTRAP_COMPLETE="1", HOME="/tmp")
    return subprocess.run([*prefix, *argv], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


@pytest.fixture
def locked():
    """A folder with mode 0o500 owned by the unprivileged user (:func:`_unprivileged`),
    holding a file that user may write: the case where the target is writable but its
    folder cannot hold the temporary file."""
    base = Path(tempfile.mkdtemp(dir="/tmp", prefix="mgt_eacces_"))        # tmp_path is 0o700: not reachable
    os.chmod(base, 0o755)
    d = base / "locked"
    d.mkdir()
    (d / "r.json").write_text("original")
    os.chmod(d / "r.json", 0o666)
    if ROOTED:
        os.chown(d, NOBODY, NOBODY)
        os.chown(d / "r.json", NOBODY, NOBODY)
    os.chmod(d, 0o500)
    yield d
    os.chmod(d, 0o755)
    shutil.rmtree(base)


def test_eacces_folder_mode_0500(locked, monkeypatch):
    proc = _unprivileged(sys.executable, "-c", EACCES_SCRIPT, str(locked / "r.json"), str(locked / "new.json"))
    if proc is None or proc.returncode != 0:
        _fallback("EACCES (non-root subprocess)" + (f": {proc.stderr.strip()[-300:]}" if proc else ""))
        monkeypatch.setattr(tempfile, "mkstemp", _raiser(errno.EACCES))
        msgs = []
        for fn in (lambda: check_writable(locked / "r.json", "--out"),
                   lambda: write_text(locked / "r.json", "new", option="--out"),
                   lambda: write_text(locked / "new.json", "new", option="--out")):
            msgs.append(_refused(fn))
    else:
        msgs = json.loads(proc.stdout)
    for m in msgs:
        assert m and "\n" not in m and "--out" in m and os.strerror(errno.EACCES) in m and "EACCES" in m, m
    assert "give '-' and redirect" in msgs[1]                 # the file itself is writable: refused, and why
    assert os.listdir(locked) == ["r.json"] and (locked / "r.json").read_text() == "original"


@pytest.mark.parametrize("no", [errno.EPERM, errno.EDQUOT, errno.EFBIG, errno.EACCES])
def test_errno_of_the_temporary_file(no, tmp_path, monkeypatch):
    (tmp_path / "r.json").write_text("original")
    monkeypatch.setattr(tempfile, "mkstemp", _raiser(no))
    _refused(lambda: write_text(tmp_path / "r.json", "new", option="--out"), "--out", os.strerror(no),
             errno.errorcode[no])
    assert os.listdir(tmp_path) == ["r.json"] and (tmp_path / "r.json").read_text() == "original"


@pytest.mark.parametrize("no", [errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO])
def test_errno_while_writing(no, tmp_path, monkeypatch):
    (tmp_path / "r.json").write_text("original")
    _raise_on_write_text(monkeypatch, no)
    _refused(lambda: write_text(tmp_path / "r.json", "new content", option="--out"), os.strerror(no))
    _refused(lambda: write_text(tmp_path / "new.json", "new content"), str(tmp_path / "new.json"), os.strerror(no))
    monkeypatch.undo()
    assert os.listdir(tmp_path) == ["r.json"] and (tmp_path / "r.json").read_text() == "original"


def test_an_input_error_in_the_body_is_not_an_output_error(tmp_path):
    with pytest.raises(FileNotFoundError), atomic_file(tmp_path / "r.json") as name:
        name.write_text((tmp_path / "missing_input.yaml").read_text())
    assert not _temporaries(tmp_path)


# ----------------------------------------------------------------------------- folders
def test_folder_through_a_symlink(tmp_path):
    real = tmp_path / "reports" / "r1"
    real.mkdir(parents=True)
    (real / "old.md").write_text("old")
    link = tmp_path / "latest"
    link.symlink_to("reports/r1")
    check_writable(link, "--report", kind="dir")
    with atomic_dir(link, overwrite=True) as tmp:
        (tmp / "index.md").write_text("new")
    assert os.readlink(link) == "reports/r1" and sorted(os.listdir(real)) == ["index.md"]
    assert not _temporaries(tmp_path, tmp_path / "reports")
    dangling = tmp_path / "next"
    dangling.symlink_to("reports/r2")
    with atomic_dir(dangling) as tmp:
        (tmp / "index.md").write_text("r2")
    assert os.readlink(dangling) == "reports/r2" and (tmp_path / "reports" / "r2" / "index.md").read_text() == "r2"
    make_dirs(link)                                      # an existing folder through a link: nothing to do
    assert os.readlink(link) == "reports/r1"


def test_device_and_fifo_refused_as_folders(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    (tmp_path / "file").write_text("keep")
    for p, what in (("/dev/null", "character device"), (tmp_path / "fifo", "FIFO"), (tmp_path / "file", "existing file")):
        for fn in (lambda p=p: check_writable(p, "--report", kind="dir"), lambda p=p: make_dirs(p, "--report"),
                   lambda p=p: atomic_dir(p, overwrite=True, option="--report").__enter__()):
            _refused(fn, "--report", what)
    assert _is_chr("/dev/null") and stat.S_ISFIFO(os.lstat(tmp_path / "fifo").st_mode)
    assert (tmp_path / "file").read_text() == "keep" and not _temporaries(tmp_path, "/dev")


def test_folder_in_proc_is_one_line():
    for fn in (lambda: check_writable("/proc/rep", "--report", kind="dir"),
               lambda: atomic_dir("/proc/rep", option="--report").__enter__()):
        _refused(fn, "--report", "/proc", os.strerror(errno.ENOENT))


# ----------------------------------------------------------------------------- the command line
def test_cli_compare_out_dev_null():
    proc = run_cli("compare", BAG, "--out", "/dev/null", "--json")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "signals_within_uncertainty" in json.loads(proc.stdout)
    assert _is_chr("/dev/null") and not _temporaries("/dev")


def test_cli_compare_out_dash_is_one_document(capsys, monkeypatch, spool):
    from mgt_twin.cli.main import main
    monkeypatch.chdir(ROOT)
    assert main(["compare", BAG, "--out", "-"]) == 0
    doc = json.loads(capsys.readouterr().out)                     # exactly one JSON document
    assert {"signals", "overall"} <= set(doc)
    assert not list(spool.iterdir())


def test_cli_compare_out_through_a_link(tmp_path, capsys, monkeypatch):
    from mgt_twin.cli.main import main
    monkeypatch.chdir(ROOT)
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "r.json").write_text("old")
    (tmp_path / "latest.json").symlink_to("results/r.json")
    assert main(["compare", BAG, "--out", str(tmp_path / "latest.json")]) == 0
    capsys.readouterr()
    assert os.readlink(tmp_path / "latest.json") == "results/r.json"
    assert "signals" in json.loads((tmp_path / "results" / "r.json").read_text())
    assert not _temporaries(tmp_path, tmp_path / "results")


def test_cli_one_line_errors(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    _one_line_error(capsys, ["compare", BAG, "--out", "/proc/x.json"], ["--out", "/proc/x.json", "ENOENT"],
                    ["/proc/x.json"])
    _one_line_error(capsys, ["compare", BAG, "--out", "/dev/full"], ["--out", "/dev/full", "ENOSPC"])
    _one_line_error(capsys, ["compare", BAG, "--report", "/dev/null"], ["--report", "character device"])
    _one_line_error(capsys, ["diagnose", BAG, "--write-config", "-"], ["--write-config", "standard output"])
    _one_line_error(capsys, ["simulate", "--scenario", "hot_start", "--out", str(tmp_path / "a.csv"), "--plot", "-"],
                    ["--plot"], [tmp_path / "a.csv"])
    assert _is_chr("/dev/null") and _is_chr("/dev/full")


def test_cli_simulate_csv_on_stdout(capsys, spool):
    from mgt_twin.cli.main import main
    assert main(["simulate", "--scenario", "hot_start", "--out", "-"]) == 0
    cap = capsys.readouterr()
    lines = cap.out.splitlines()
    assert lines[0].startswith("time_s,") and len(lines) > 100         # clean CSV: the summary is on stderr
    assert json.loads(cap.err.strip().splitlines()[-1])["out"] == "-"


def test_cli_report_on_a_full_file_system(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    with _tmpfs(tmp_path / "small") as fs:
        if fs is None:
            _fallback("ENOSPC of compare --report (tmpfs)")
            monkeypatch.setattr(atomic, "_fsync_tree", _raiser(errno.ENOSPC))
        d = tmp_path / "small"
        (d / "keep.txt").write_text("user data")
        _one_line_error(capsys, ["compare", BAG, "--report", str(d / "rep")], ["--report", "ENOSPC"], [d / "rep"])
        assert os.listdir(d) == ["keep.txt"]


def test_cli_eacces_as_a_non_root_user(locked):
    """Refused by the pre-flight check, before the run (seconds, not the compare's time)."""
    proc = _unprivileged(sys.executable, "-m", "mgt_twin.cli.main", "compare", BAG, "--out", str(locked / "r.json"))
    if proc is None:
        pytest.fail("no unprivileged subprocess on this machine (root without setpriv)")
    _assert_one_line_error(proc, "--out", str(locked / "r.json"), "EACCES")
    assert (locked / "r.json").read_text() == "original" and os.listdir(locked) == ["r.json"]


def test_cli_calibrate_config_on_stdout(tmp_path, capsys, monkeypatch, spool):
    """``calibrate --out -``: the config is the one document on stdout (the summary on
    stderr), with absolute map paths, so it loads wherever it is redirected to."""
    import yaml

    from mgt_twin.cli.main import main
    from mgt_twin.model.config import load_config
    monkeypatch.chdir(ROOT)
    assert main(["calibrate", "bags/bench_hot_start", "--max-steps", "1", "--out", "-"]) == 0
    cap = capsys.readouterr()
    doc = yaml.safe_load(cap.out)
    assert Path(doc["compressor"]["map_file"]["value"]).is_absolute()
    assert '"config": "-"' in cap.err
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "cal.yaml").write_text(cap.out)
    load_config(tmp_path / "elsewhere" / "cal.yaml")
    assert not list(spool.iterdir())
