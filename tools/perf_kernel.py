"""Where the ensemble kernel spends its time: ``perf`` samples of ``kernel.run`` on its own
machine code, as the benchmark runs it (the release build, from the warm cache).

    .venv/bin/python tools/perf_kernel.py [--engines 64] [--threads 1] [--annotate step_lanes]

Prints the share of all samples per compiled function (the ``prange`` body holds
everything inlined into the block loop: controllers' callers, ``step_front``, ``step_back``;
``step_lanes`` is the recuperator's vector code) and per library outside (libm's ``log``,
``pow``; the kernel's page clearing for the output array).  ``--annotate NAME`` adds the
hottest instruction windows of that function (``objdump``: no source lines in a release
build).

Why this way (docs/benchmarks.md, "Where the kernel spends its time"): numba's JIT code has no symbols for
``perf``.  The kernel's object code is the one numba loads from its cache; it is kept here
as it is loaded, and every sample is mapped onto its symbol table by the address of
``run``.  A build with ``NUMBA_DEBUGINFO=1`` gives source lines, but it is another
program: in it numba's ``int()``, ``min()`` and ``max()`` stayed calls (3.7 % of the
samples), which the release build inlines.

Needs ``perf`` (Debian's linux-perf; ``cpu-clock`` sampling, no hardware counters) and
binutils' ``nm`` and ``objdump``.
"""
from __future__ import annotations

import argparse
import bisect
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time


def _keep_object_code() -> None:
    """Keep each library's object code as numba loads it (numba hands it on and drops it).

    A private hook of numba's (``CPUCodeLibrary._set_compiled_object``, checked on numba 0.68.1): a tool
    for developers, not part of the twin; if a numba release renames it, this fails at once."""
    import numba.core.codegen as cg
    orig = cg.CPUCodeLibrary._set_compiled_object

    def keep(self, value):
        self.kept_object_code = value
        return orig(self, value)

    cg.CPUCodeLibrary._set_compiled_object = keep


def short_name(sym: str) -> str:
    """``_ZN8mgt_twin5model6kernel12control_tickB...`` -> ``mgt_twin.model.kernel.control_tick``."""
    if sym.startswith("__gufunc__"):
        return "gufunc wrapper of kernel.run's prange"
    if "parfor_gufunc" in sym:
        return "prange body of kernel.run (block loop, step_front, step_back inlined)"
    m = re.match(r"(?:cfunc\.)?_ZN(.*)", sym)
    if not m:
        return sym
    s, parts = m.group(1), []
    while s and s[0].isdigit():
        n = re.match(r"\d+", s).group(0)
        parts.append(s[len(n):len(n) + int(n)])
        s = s[len(n) + int(n):]
    name = ".".join(parts)
    return ("cpython wrapper of " if sym.startswith("_ZN7cpython") else "") + name if parts else sym


def _symbols(obj: str) -> list[tuple[int, int, str]]:
    out = subprocess.run(["nm", "-S", "--defined-only", obj], capture_output=True, text=True, check=True).stdout
    syms = []
    for line in out.splitlines():
        f = line.split()
        if len(f) == 4 and f[2] in "TtWw":
            syms.append((int(f[0], 16), int(f[1], 16), f[3]))
    return sorted(syms)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--engines", type=int, default=64)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--scenario", default="hot_start")
    ap.add_argument("--runs", type=int, default=2, help="simulate() calls sampled")
    ap.add_argument("--top", type=int, default=10)
    ap.add_argument("--annotate", default="", help="substring of a function name: its hottest instructions")
    a = ap.parse_args(argv)
    for tool in ("perf", "nm", "objdump"):
        if shutil.which(tool) is None:
            print(f"perf_kernel: '{tool}' not found on PATH (expected: linux-perf and binutils)", file=sys.stderr)
            return 2
    os.environ["NUMBA_NUM_THREADS"] = str(a.threads)
    _keep_object_code()
    from mgt_twin.model import kernel
    from mgt_twin.model.config import load_config
    from mgt_twin.model.plant import Plant
    from mgt_twin.model.scenario import build_inputs, initialise, load_scenario

    cfg = load_config()
    sc = load_scenario(a.scenario)
    u = build_inputs(sc, cfg)
    one = Plant(cfg, n=1)
    initialise(one, sc, u[0])
    pl = Plant(cfg, n=a.engines)
    pl.x[:] = one.x
    x0 = pl.x.copy()
    pl.simulate(u[:3])                                    # load (or compile) the kernel
    cres = next(iter(kernel.run.overloads.values()))
    lib = cres.library
    code = getattr(lib, "kept_object_code", None)
    if code is None:
        code = lib._get_compiled_object()                 # compiled in this process
    with tempfile.TemporaryDirectory(prefix="perf_kernel-") as tmp:
        obj = os.path.join(tmp, "run.o")
        with open(obj, "wb") as f:
            f.write(code)
        syms = _symbols(obj)
        entry = cres.fndesc.llvm_func_name
        off = next(o for o, _, s in syms if s == entry)
        base = lib.get_pointer_to_function(entry) - off
        data = os.path.join(tmp, "perf.data")
        rec = subprocess.Popen(["perf", "record", "-q", "-F", "2000", "-e", "cpu-clock", "-o", data, "-p",
                                str(os.getpid())], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(1.0)
        t = time.perf_counter()
        for _ in range(a.runs):
            pl.x[:] = x0
            pl.simulate(u)
        wall = time.perf_counter() - t
        rec.send_signal(2)
        rec.wait()
        lines = subprocess.run(["perf", "script", "-i", data, "-F", "ip,sym,dso"], capture_output=True,
                               text=True).stdout.splitlines()
        starts = [s[0] for s in syms]
        per, outside, offs = collections.Counter(), collections.Counter(), collections.defaultdict(list)
        for line in lines:
            f = line.split()
            if not f:
                continue
            o = int(f[0], 16) - base
            i = bisect.bisect_right(starts, o) - 1
            if i >= 0 and o < syms[i][0] + syms[i][1]:
                per[syms[i][2]] += 1
                offs[syms[i][2]].append(o)
            else:
                outside[" ".join(f[1:])[:70]] += 1
        tot = max(len(lines), 1)
        rate = sc.duration_s * a.engines * a.runs / wall
        print(f"{len(lines)} samples, {a.engines} engines on {a.threads} thread(s), {rate:.0f} engine-s/s while "
              f"sampled, load {os.getloadavg()[0]:.2f}")
        print("in the kernel's object code:")
        for s, c in per.most_common(a.top):
            print(f"  {100 * c / tot:5.1f} %  {short_name(s)}")
        print("outside it:")
        for s, c in outside.most_common(a.top):
            print(f"  {100 * c / tot:5.1f} %  {s}")
        if a.annotate:
            hits = [s for s in per if a.annotate in s]
            if not hits:
                print(f"perf_kernel: no sampled function matches '{a.annotate}'", file=sys.stderr)
                return 2
            _annotate(obj, hits[0], offs[hits[0]], tot)
    return 0


def _annotate(obj: str, sym: str, offs: list[int], tot: int, window: int = 64, n: int = 8) -> None:
    """The ``n`` hottest ``window``-byte stretches of ``sym``, each instruction with the samples
    that landed on it (a sample lands on the instruction after the one that stalled)."""
    cnt = collections.Counter(offs)
    dis = subprocess.run(["objdump", "-d", "--no-show-raw-insn", "-j", ".ltext", obj], capture_output=True,
                         text=True).stdout.splitlines()
    rows = []
    for line in dis:
        m = re.match(r"\s*([0-9a-f]+):\s+(.*)", line)
        if m:
            rows.append((int(m.group(1), 16), m.group(2).strip()))
    blocks = collections.Counter()
    for o, c in cnt.items():
        blocks[o // window] += c
    print(f"hottest stretches of {short_name(sym)}:")
    for b, c in blocks.most_common(n):
        print(f"-- {b * window:#x}: {100 * c / tot:.1f} % of all samples")
        for o, text in rows:
            if b * window <= o < (b + 1) * window:
                print(f"  {cnt.get(o, 0):5d}  {o:#7x}  {text[:80]}")


if __name__ == "__main__":
    sys.exit(main())
