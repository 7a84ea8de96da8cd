"""``mgt-twin bench --against REV``: the kernel's per-step cost against another commit, in one run.

A speed change of a few percent is invisible between two benchmark runs on a shared
machine (the same tree can measure 1509-1849 x real time within one day).  What can
be trusted is a ratio of the two trees measured *alternately*, in the same minutes, under
the same load.  This module exports ``REV`` with ``git archive`` into a temporary folder,
then times the ``hot_start`` scenario (one engine, plant + controllers + thermocouple, no
ROS: :func:`mgt_twin.studies.benchmark.bench`, present in both trees) in a fresh
interpreter per tree and round -- this tree, then ``REV``, ``rounds`` times -- and reports
the medians and their ratio.  With ``--against-ensemble`` each interpreter then runs the
256-engine ensemble once as well (``ensemble_ratio``).

The effect channels' cost goal reads this figure: with every effect channel neutral, the
step of the commit that added the channels may cost at most 20 % more than its parent's.

Each interpreter compiles the tree's kernel on its first use (numba's cache is keyed to the
tree's sources, :mod:`mgt_twin.model.jitcache`), outside the timed runs.
"""
from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

from ..errors import UserError
from ..paths import PACKAGE_DIR

ROUNDS = 3
# Times hot_start in the tree on sys.path: the same public objects exist in every tree with
# mgt_twin/studies/benchmark.py.  The fastest of the repeats, not their median: on a shared machine the
# other load only ever adds time, so the minimum is the estimate of the step's own cost.
_SNIPPET = """
import json, sys, time
from mgt_twin.model.config import load_config
from mgt_twin.model.plant import Plant
from mgt_twin.model.scenario import build_inputs, initialise, load_scenario
cfg = load_config()
sc = load_scenario("hot_start")
u = build_inputs(sc, cfg)
pl = Plant(cfg, n=1)
initialise(pl, sc, u[0])
x0 = pl.x.copy()
best = float("inf")
for i in range(int(sys.argv[1]) + 1):          # the first run loads or compiles the kernel
    pl.x[:] = x0
    t = time.perf_counter()
    pl.simulate(u)
    if i:
        best = min(best, time.perf_counter() - t)
res = {"wall_seconds_min": best, "steps": (len(u) - 1) * int(round(1.0 / cfg["sensors.sample_rate_hz"]
       / cfg["simulation.dt_s"]))}
n = int(sys.argv[2])
if n:                                           # the ensemble: one timed run (the kernel is loaded)
    many = Plant(cfg, n=n)
    many.x[:] = x0
    t = time.perf_counter()
    many.simulate(u)
    res["ensemble_sim_seconds_per_second"] = sc.duration_s * n / (time.perf_counter() - t)
print(json.dumps(res))
"""


def _git(repo: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, check=False)


def export_revision(rev: str, dest: Path) -> str:
    """Unpack the tree of ``rev`` (of the checkout this package runs from) into ``dest``;
    the full commit id."""
    repo = PACKAGE_DIR.parent
    if shutil.which("git") is None or _git(repo, "rev-parse", "--git-dir").returncode != 0:
        raise UserError("--against", "REV", "a run from a git checkout of mgt_twin (the package here is not in one)",
                        str(repo))
    full = _git(repo, "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}")
    if full.returncode != 0:
        raise UserError("--against", "REV", "a commit of this checkout", rev)
    sha = full.stdout.decode().strip()
    arch = _git(repo, "archive", "--format=tar", sha)
    if arch.returncode != 0:
        raise UserError("--against", "REV", "a commit git can archive", rev)
    tar_path = dest.with_suffix(".tar")
    tar_path.write_bytes(arch.stdout)
    with tarfile.open(tar_path) as tf:
        tf.extractall(dest, filter="data")
    tar_path.unlink()
    if not (dest / "mgt_twin" / "studies" / "benchmark.py").is_file():
        raise UserError("--against", "REV", "a commit with mgt_twin/studies/benchmark.py (the package's layers)", rev)
    return sha


def _time_tree(root: Path | None, repeats: int, ensemble_n: int = 0) -> tuple[float, float | None]:
    """Fastest wall seconds per 10 ms kernel step of ``hot_start`` in a fresh interpreter, and
    with ``ensemble_n`` the engine-seconds per second of that many engines (one run; else
    None); ``root`` None: this package."""
    env = dict(os.environ)
    if root is not None:
        env["PYTHONPATH"] = str(root)
    cwd = str(root) if root is not None else None
    proc = subprocess.run([sys.executable, "-c", _SNIPPET, str(repeats), str(ensemble_n)], capture_output=True, text=True,
                          env=env, cwd=cwd, check=False)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["failed"])[-1]
        raise UserError("--against", "REV", "a tree whose benchmark runs", last)
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    return r["wall_seconds_min"] / r["steps"], r.get("ensemble_sim_seconds_per_second")


def against(rev: str, repeats: int = 5, rounds: int = ROUNDS, base: str | None = None, log=None,
            ensemble_n: int = 0) -> dict:
    """Per-step cost of this tree (or of commit ``base``) and of ``rev``, measured
    alternately; JSON-ready dict.

    With ``ensemble_n`` each interpreter also runs that many engines once, and the dict gets
    their engine-seconds per second in each tree (``ensemble_sim_seconds_per_second_rounds``,
    ``..._against_rounds``) and the median of the paired ratios (``ensemble_ratio``, > 1 is
    faster).  Why: two separate bench runs of the ensemble figure differ by +-20 % on a
    shared 2-core machine.  Alternated rounds still scatter: the same kernel against itself
    gave 1.155 over 5 rounds (docs/benchmarks.md, "How far a ratio can be trusted"), so read
    a ratio against that, or take more rounds.
    """
    log = log if log is not None else (lambda s: print(s, file=sys.stderr, flush=True))
    with tempfile.TemporaryDirectory(prefix="mgt_twin_rev_") as tmp:
        tree = Path(tmp) / "tree"
        sha = export_revision(rev, tree)
        mine = None
        if base is not None:
            mine = Path(tmp) / "base"
            base = export_revision(base, mine)
        here, there = [], []
        for i in range(rounds):
            log(f"bench --against {sha[:10]}: round {i + 1} of {rounds} (a first run compiles a tree's kernel)")
            here.append(_time_tree(mine, repeats, ensemble_n))
            there.append(_time_tree(tree, repeats, ensemble_n))
    step_h, step_t = [a for a, _ in here], [a for a, _ in there]
    h, t = statistics.median(step_h), statistics.median(step_t)
    ratio = statistics.median(a / b for a, b in zip(step_h, step_t))     # paired by round: load drifts
    out = {"against_rev": sha, "base_rev": base or "this tree",
           "kernel_step_us": round(1e6 * h, 3), "kernel_step_us_against": round(1e6 * t, 3),
           "step_cost_ratio": round(ratio, 4), "against_rounds": rounds,
           "kernel_step_us_rounds": [round(1e6 * x, 3) for x in step_h],
           "kernel_step_us_against_rounds": [round(1e6 * x, 3) for x in step_t]}
    if ensemble_n:
        ens_h, ens_t = [b for _, b in here], [b for _, b in there]
        out.update({"ensemble_n_against": ensemble_n,
                    "ensemble_sim_seconds_per_second_rounds": [round(x, 1) for x in ens_h],
                    "ensemble_sim_seconds_per_second_against_rounds": [round(x, 1) for x in ens_t],
                    "ensemble_ratio": round(statistics.median(a / b for a, b in zip(ens_h, ens_t)), 4)})
    return out
