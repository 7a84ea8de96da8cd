"""Checkpoints of long runs: the finished units of work, stored atomically as they finish.

A long batch job (``bench-diagnosis``: tens to hundreds of cases, each a truth run, a
calibration and a diagnosis) killed half-way -- SIGKILL, out of memory, a reboot -- must
not lose its finished work.  Each unit's result goes into a JSON checkpoint the moment it
is done, through :func:`mgt_twin.atomic.write_text` (a temporary file, fsync, rename), so
the file on disk is always a complete earlier state, never a torn one.  ``--resume``
reloads it and computes only what is missing.  Every case is a pure function of its spec
(its own seeds), so the resumed result equals an uninterrupted run's, timings aside.

A stored result is reused only when it is the result the run would compute:

* the checkpoint's ``key`` -- the command, the options that define the result, a hash of
  the engine config's values and the package version -- equals the run's;
* each stored unit carries its spec (the case as drawn), which must equal the spec the run
  draws for that index.  The draw of case i does not depend on the number of cases, so a
  checkpoint of ``--cases 40`` also resumes ``--cases 80``.

Anything else is refused in one line naming the file and the field, exit code 2.  A
checkpoint that exists is never overwritten by a run without ``--resume``: it holds work
the user may want (the refusal says how to continue it or start afresh).  It is deleted
when the run completes.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..atomic import check_writable, make_dirs, write_text
from ..errors import UserError

SCHEMA = "mgt_twin/checkpoint/1"


def cache_base() -> Path:
    """The user's cache folder for mgt_twin: the one the kernel cache lives in
    (:func:`mgt_twin.model.jitcache.configure`: ``$MGT_TWIN_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/mgt_twin``, a temporary folder where that cannot be written)."""
    from ..model import jitcache
    return jitcache.configure().parent


def config_hash(cfg) -> str:
    """Hash of an engine config's values (16 hex digits): what the results depend on."""
    text = json.dumps(dict(cfg.values), sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def plain(obj):
    """``obj`` as JSON gives it back (tuples as lists): how a stored spec compares."""
    return json.loads(json.dumps(obj))


def default_path(command: str, key: dict) -> Path:
    """Where a command's checkpoint lives unless ``--checkpoint`` says: the cache folder,
    one file per key, so two different runs never share one."""
    digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:16]
    return cache_base() / "checkpoints" / f"{command}-{digest}.json"


class Checkpoint:
    """The finished units of one run, keyed by index; see the module docstring.

    ``resume`` False and a checkpoint at ``path``: refused (``UserError``).  ``resume`` True
    and none there: the run starts afresh (``resumed`` is 0).
    """

    def __init__(self, path: str | Path, key: dict, *, resume: bool, option: str = "--checkpoint"):
        self.path, self.key, self.option = Path(path), plain(key), option
        self.units: dict[str, dict] = {}
        # before any work: a folder that cannot take the file is one line now, not a
        # traceback after the first finished case
        make_dirs(self.path.parent, option)
        check_writable(self.path, option, stdout=False)
        if self.path.exists() or self.path.is_symlink():
            if not resume:
                n = len(self._read().get("units", {}))
                raise UserError(str(self.path), "checkpoint",
                                "no checkpoint of an earlier run: --resume to continue it, or delete the file to "
                                "start afresh", f"{n} finished cases")
            self.units = self._load()
        self.resumed = len(self.units)

    def _read(self) -> dict:
        try:
            data = json.loads(self.path.read_text())
        except (OSError, UnicodeDecodeError, ValueError) as e:
            raise UserError(str(self.path), "checkpoint", "a JSON checkpoint written by mgt-twin",
                            f"{type(e).__name__}: {e}") from None
        if not isinstance(data, dict):
            raise UserError(str(self.path), "checkpoint", "a JSON object", type(data).__name__)
        return data

    def _load(self) -> dict[str, dict]:
        data = self._read()
        if data.get("schema") != SCHEMA:
            raise UserError(str(self.path), "schema", SCHEMA, data.get("schema"))
        key = data.get("key")
        if not isinstance(key, dict):
            raise UserError(str(self.path), "key", "a JSON object", type(key).__name__)
        for k in sorted(set(key) | set(self.key)):
            if key.get(k) != self.key.get(k):
                raise UserError(str(self.path), f"key.{k}", f"{self.key.get(k)!r} (this run's; the checkpoint is of "
                                                            "another run)", key.get(k))
        units = data.get("units")
        if not isinstance(units, dict) or not all(isinstance(u, dict) and {"spec", "result"} <= set(u)
                                                  for u in units.values()):
            raise UserError(str(self.path), "units", "an object of {spec, result} per finished case",
                            type(units).__name__)
        return units

    def get(self, index: int, spec):
        """The stored result of unit ``index``, or None; a stored spec other than ``spec`` is
        refused (the checkpoint is not of this draw)."""
        u = self.units.get(str(index))
        if u is None:
            return None
        if u["spec"] != plain(spec):
            raise UserError(str(self.path), f"units.{index}.spec", f"{plain(spec)!r} (this run's draw)", u["spec"])
        return u["result"]

    def put(self, index: int, spec, result) -> None:
        """Store unit ``index`` and write the checkpoint (atomically)."""
        self.units[str(index)] = {"spec": plain(spec), "result": plain(result)}
        write_text(self.path, json.dumps({"schema": SCHEMA, "key": self.key, "units": self.units}),
                   option=self.option)

    def finish(self) -> str | None:
        """The run is complete: the checkpoint goes.  Returns why it could not (None: gone)."""
        try:
            self.path.unlink()
        except FileNotFoundError:
            pass
        except OSError as exc:
            return f"{self.path}: the finished run's checkpoint could not be removed ({exc.strerror}); delete it"
        return None
