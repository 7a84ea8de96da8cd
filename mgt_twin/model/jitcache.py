"""numba's on-disk cache keyed to the array layout and the kernel's sources.

numba treats IntEnum members (``layout.P.FX_UA`` ...) as compile-time constants, and its
cache checks only the modification stamp of the file that *defines* a function.  A changed
``layout.py`` (a column appended) or a changed callee in ``components/`` would therefore
leave ``kernel.py``'s cached machine code in place, indexing the arrays by the old layout --
silently wrong numbers.  :func:`install` puts a cache locator in front of numba's own for
the files of this package: the same cache places, but the source stamp also carries
:func:`layout_key`, a SHA-256 over the members of every layout enum and the text of every
module the kernel compiles from.  Any change there is a cache miss and a recompile.
"""
from __future__ import annotations

import hashlib
from functools import lru_cache
from pathlib import Path

from numba.core import caching

_PKG = Path(__file__).resolve().parents[1]
_KERNEL_DIRS = ("thermo", "components", "control", "model")


@lru_cache(maxsize=4)
def layout_key(root: Path | None = None) -> str:
    """Hash of the layout enums (names and values) and of the kernel's source files
    (those under ``root``, default this package)."""
    root = _PKG if root is None else Path(root)
    from . import layout
    h = hashlib.sha256()
    for enum in (layout.X, layout.P, layout.U, layout.Y, layout.S, layout.TSEL):
        h.update(repr([(m.name, int(m)) for m in enum]).encode())
    h.update(repr((layout.MAX_CELLS, layout.HEAT_SITES, layout.HEAT_FIELDS)).encode())
    for d in _KERNEL_DIRS:
        for f in sorted((root / d).glob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def _ours(py_file: str) -> bool:
    try:
        Path(py_file).resolve().relative_to(_PKG)
        return True
    except ValueError:
        return False


class _KeyedMixin:
    @classmethod
    def from_function(cls, py_func, py_file):
        if not _ours(py_file):
            return None
        return super().from_function(py_func, py_file)

    def get_source_stamp(self):
        return (super().get_source_stamp(), layout_key())


class _KeyedUserProvided(_KeyedMixin, caching.UserProvidedCacheLocator):
    pass


class _KeyedInTree(_KeyedMixin, caching.InTreeCacheLocator):
    pass


class _KeyedUserWide(_KeyedMixin, caching.UserWideCacheLocator):
    pass


def install() -> None:
    """Register the keyed locators (idempotent); call before the kernel's ``@njit(cache=True)``."""
    classes = caching.CacheImpl._locator_classes
    for cls in (_KeyedUserWide, _KeyedInTree, _KeyedUserProvided):     # end order: provided, in-tree, user-wide
        if cls not in classes:
            classes.insert(0, cls)


install()
