"""Where numba keeps the compiled kernel, and the one-line notice before a cold compile.

numba's own cache (``cache=True``) is keyed by the file of each compiled function only:
a change in a file it *calls* -- the array layout (``model/layout.py``: IntEnum columns
compiled in as constants), a component, the thermo -- is not seen, and the old machine
code would run on the new layout.  So the cache directory itself is keyed here: a hash
of every source file the compiled kernel is made of (:data:`COMPILED_FILES`), of numba's
and Python's versions and of the machine.  A changed layout gets a new, empty directory
and compiles afresh; it can never load a stale kernel.  Files the kernel does not compile
(the config loader, the scenario reader, the ``Plant`` wrapper) are not in the key, so
editing them costs no compile; ``test/test_jitcache.py`` checks from the source that every
module a compiled function reaches is listed.

Inside that directory the files are laid out by package-relative path
(:class:`TreeCacheLocator`), not by numba's default of a hash of the source file's absolute
path: two clones, worktrees or installs of the same sources share one compiled kernel, so
a second checkout of a commit compiles nothing.  Each function's entry still carries the
hash of its own file's text (numba's "source stamp"), and numba keys every entry by the
CPU it was compiled for.

:func:`configure` runs on ``import mgt_twin`` (it only sets ``NUMBA_CACHE_DIR``; numba is
not imported, so ``mgt-twin --help`` stays fast).  :func:`notice_if_cold` prints, on
stderr and once per process, ``mgt_twin: compiling the plant kernel (first start only,
about N s)`` when the kernel's cache index is missing, before the compile starts; N is
the duration of the last cold compile of that entry point measured on this machine (the
first ever uses ``FIRST_COMPILE_GUESS_S``).
"""
from __future__ import annotations

import hashlib
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

_PKG = Path(__file__).resolve().parents[1]   # the mgt_twin package
# Every file the compiled kernel is made of: the modules that define ``@core_jit`` functions
# and the modules whose names those functions use (layout enums, status codes, row views),
# relative to the package.  test_jitcache derives the same set from the source and fails
# when this list misses one.
COMPILED_FILES = (
    "thermo/jit.py", "thermo/nasa7.py", "thermo/isentropic.py", "thermo/tables.py",
    "components/combustor.py", "components/compressor.py", "components/map_lookup.py",
    "components/map_status.py", "components/pipe.py", "components/recuperator.py", "components/shaft.py",
    "components/turbine.py",
    "control/fuel.py", "control/irb.py",
    "model/kernel.py", "model/channels.py", "model/layout.py", "model/rows.py", "model/steady.py",
    "model/jitcache.py",
    "units.py",
)
ENV_BASE = "MGT_TWIN_CACHE_DIR"          # base directory (default: $XDG_CACHE_HOME/mgt_twin)
FIRST_COMPILE_GUESS_S = 200              # s, shown before the very first compile (measured: 60-300 s on 2 cores;
                                         # the batch kernel with its recuperator lanes 190-220 s)
_STATE = {"dir": None, "announced": False, "t0": None, "entry": None, "checked": set()}


def source_key() -> str:
    """Hash of the compiled core's sources and of the toolchain (16 hex digits)."""
    h = hashlib.sha256()
    for rel in COMPILED_FILES:
        h.update(rel.encode())
        h.update((_PKG / rel).read_bytes())
    try:
        from importlib.metadata import version
        nb = version("numba")
    except Exception:  # noqa: BLE001 - not installed as a distribution: the key still changes with the sources
        nb = "?"
    h.update(f"{nb}|{sys.version}|{platform.machine()}".encode())
    return h.hexdigest()[:16]


_NUMBA_LOCATORS = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator", "IPythonCacheLocator",
                   "ZipCacheLocator")


def _file_digest(path: str) -> str:
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


class TreeCacheLocator:
    """numba cache locator for the package's own compiled functions, keyed by content.

    numba's locators (``numba.core.caching``) name a function's cache folder after a hash of
    its source file's absolute path, so a clone in another folder misses a cache that holds
    exactly its code.  This one puts the entries of ``mgt_twin/<pkg>/<file>.py`` in
    ``<keyed dir>/<pkg>/``: the keyed directory of :func:`configure` already stands for the
    whole compiled kernel's text, numba's version and the machine.  Functions outside the
    package return ``None``, so numba's own locators serve them as usual.  The interface
    is numba's ``_CacheLocator`` (``from_function``, ``ensure_cache_path``,
    ``get_cache_path``, ``get_source_stamp``, ``get_disambiguator``), selected through
    ``NUMBA_CACHE_LOCATOR_CLASSES``.
    """

    def __init__(self, py_func, py_file: str, rel: Path) -> None:
        self._py_file = py_file
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = str(configure() / rel.parent)

    @classmethod
    def from_function(cls, py_func, py_file: str):
        try:
            rel = Path(py_file).resolve().relative_to(_PKG)
        except (ValueError, OSError):
            return None
        self = cls(py_func, py_file, rel)
        try:
            self.ensure_cache_path()
        except OSError:
            return None
        return self

    def ensure_cache_path(self) -> None:
        os.makedirs(self._cache_path, exist_ok=True)
        tempfile.TemporaryFile(dir=self._cache_path).close()

    def get_cache_path(self) -> str:
        return self._cache_path

    def get_source_stamp(self) -> str:
        """The file's text, hashed: a stamp that a fresh clone (new mtimes) shares."""
        return _file_digest(self._py_file)

    def get_disambiguator(self) -> str:
        return str(self._lineno)


def _locator_setting(existing: str) -> str:
    """``NUMBA_CACHE_LOCATOR_CLASSES`` with this module's locator first, then the user's
    setting or numba's default list."""
    ours = f"{__name__}.TreeCacheLocator"
    rest = [c.strip() for c in existing.split(",") if c.strip() and c.strip() != ours] or list(_NUMBA_LOCATORS)
    return ",".join([ours, *rest])


def _writable(d: Path) -> bool:
    """Whether files can be made in ``d`` (created if missing).  The probe file has a name of
    its own in every call: with one shared name, processes starting together (the nodes of
    ``mgt-twin launch``) removed each other's probe, and the loser, finding its unlink
    failed, took the cold fallback cache in the temp directory and compiled the kernel
    for minutes (two benchmark processes started at once show it)."""
    try:
        d.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=d, prefix=".probe-"):
            pass
        return True
    except OSError:
        return False


def configure() -> Path:
    """Point numba's cache at the keyed directory (idempotent); returns it."""
    if _STATE["dir"] is not None:
        return _STATE["dir"]
    base = os.environ.get(ENV_BASE)
    if base:
        base_p = Path(base)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
        base_p = Path(xdg) / "mgt_twin"
    if not _writable(base_p):
        base_p = Path(tempfile.gettempdir()) / f"mgt_twin-{os.getuid() if hasattr(os, 'getuid') else 0}"
    d = base_p / f"numba-{source_key()}"
    os.environ["NUMBA_CACHE_DIR"] = str(d)
    locators = _locator_setting(os.environ.get("NUMBA_CACHE_LOCATOR_CLASSES", ""))
    os.environ["NUMBA_CACHE_LOCATOR_CLASSES"] = locators
    if "numba" in sys.modules:                     # numba imported first: tell its config too
        sys.modules["numba"].config.CACHE_DIR = str(d)
        sys.modules["numba"].config.CACHE_LOCATOR_CLASSES = locators
    _STATE["dir"] = d
    return d


def _compile_record(base: Path, entry: str) -> Path:
    """Where the last cold compile of ``entry`` is timed: one file per entry point, since
    each compiles a different set of functions: one shared record would announce a cold
    compile of the steady solver or the batch kernel (about 200 s each on 2 cores) as
    "about 10 s" after a short, partly cached compile of another entry."""
    return base / f"last_compile_{entry}_s"


def _last_compile_s(base: Path, entry: str) -> float | None:
    try:
        return float(_compile_record(base, entry).read_text())
    except (OSError, ValueError):
        return None


def is_cold(entry: str) -> bool:
    """True if the compiled entry point ``entry`` (e.g. ``kernel.run``) has no cache
    index yet, so that its first call will compile."""
    return not any(configure().rglob(f"{entry}-*.nbi"))


def notice_if_cold(entry: str) -> None:
    """Before the first call of ``entry`` in this process: print the one-line compile
    notice on stderr if its cache is cold (at most once per process)."""
    if entry in _STATE["checked"]:
        return
    _STATE["checked"].add(entry)
    if _STATE["announced"] or not is_cold(entry):
        return
    _STATE["announced"] = True
    _STATE["entry"] = entry
    n = _last_compile_s(configure().parent, entry)
    n = FIRST_COMPILE_GUESS_S if n is None else n
    print(f"mgt_twin: compiling the plant kernel (first start only, about {n:.0f} s)", file=sys.stderr, flush=True)
    _STATE["t0"] = time.perf_counter()


def compiled() -> None:
    """Record how long the cold compile took (for the next notice's N)."""
    if _STATE["t0"] is None:
        return
    dt = time.perf_counter() - _STATE["t0"]
    _STATE["t0"] = None
    try:
        _compile_record(configure().parent, _STATE["entry"]).write_text(f"{dt:.1f}\n")
    except OSError:
        pass
