"""Where numba keeps the compiled kernel, and the one-line notice before a cold compile.

numba's own cache (``cache=True``) is keyed by the file of each compiled function only:
a change in a file it *calls* -- the array layout (``model/layout.py``: IntEnum columns
compiled in as constants), a component, the thermo -- is not seen, and the old machine
code would run on the new layout.  So the cache directory itself is keyed here: a hash
of every source file of the compiled core (``thermo``, ``components``, ``control``,
``model``), of numba's and Python's versions and of the machine.  A changed layout gets
a new, empty directory and compiles afresh; it can never load a stale kernel.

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
_CORE_DIRS = ("thermo", "components", "control", "model")
ENV_BASE = "MGT_TWIN_CACHE_DIR"          # base directory (default: $XDG_CACHE_HOME/mgt_twin)
FIRST_COMPILE_GUESS_S = 200              # s, shown before the very first compile (measured: 60-300 s on 2 cores;
                                         # the batch kernel with its recuperator lanes 190-220 s)
_STATE = {"dir": None, "announced": False, "t0": None, "entry": None, "checked": set()}


def source_key() -> str:
    """Hash of the compiled core's sources and of the toolchain (16 hex digits)."""
    h = hashlib.sha256()
    for d in _CORE_DIRS:
        for f in sorted((_PKG / d).rglob("*.py")):
            h.update(str(f.relative_to(_PKG)).encode())
            h.update(f.read_bytes())
    try:
        from importlib.metadata import version
        nb = version("numba")
    except Exception:  # noqa: BLE001 - not installed as a distribution: the key still changes with the sources
        nb = "?"
    h.update(f"{nb}|{sys.version}|{platform.machine()}".encode())
    return h.hexdigest()[:16]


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
    if "numba" in sys.modules:                     # numba imported first: tell its config too
        sys.modules["numba"].config.CACHE_DIR = str(d)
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
