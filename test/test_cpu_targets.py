"""The kernel gives the same numbers, within the stated tolerance, whatever CPU it runs on.

numba compiles the kernel for the host CPU (its vector width, FMA, AVX-512), and the steady
solver's linear solve runs in whichever OpenBLAS kernel the library picks for the CPU.  A
result pinned to the last bit on one machine therefore cannot hold on another.  Here the
same steady point and scenario run twice on this machine: once as the host build, once in a
subprocess compiled for LLVM's generic target of the architecture (``NUMBA_CPU_NAME=generic``, no CPU
features) with OpenBLAS's most generic kernel (``OPENBLAS_CORETYPE=Prescott``), in a cache
directory of its own.  They must agree within the tolerance of ``conftest.REF_RTOL`` -- the
same one the recorded reference is held to, so a machine that differs from the recording
machine the way this build differs from the host passes that test too.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
from conftest import ROOT, assert_near_reference, baseline_cols

_RUN = r"""
import json, sys
import numpy as np
from numba.core.registry import cpu_target
from mgt_twin.model.config import load_config
from mgt_twin.model.simulate import run_scenario
from mgt_twin.model.steady import steady_state
cfg = load_config(sys.argv[2])
np.savez(sys.argv[1], steady=steady_state(cfg).y, hot_start=run_scenario("hot_start", cfg).y[0])
cg = cpu_target.target_context.codegen()
print(json.dumps({"cpu": cg._get_host_cpu_name(), "features": cg._get_host_cpu_features()}))
"""


def _generic_cache() -> str:
    """A cache of the generic build's own, kept between runs (numba keys its entries by CPU name
    too, but a directory of its own keeps the two builds' files apart)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "mgt_twin", "generic-target")


def test_generic_x86_64_build_agrees_with_the_host_build(tmp_path, cfg, nominal, hot_start):
    out = tmp_path / "generic.npz"
    env = dict(os.environ, NUMBA_CPU_NAME="generic", OPENBLAS_CORETYPE="Prescott", MGT_TWIN_CACHE_DIR=_generic_cache(),
               PYTHONPATH=str(ROOT))
    env.pop("NUMBA_CPU_FEATURES", None)
    proc = subprocess.run([sys.executable, "-c", _RUN, str(out), str(cfg.path)], env=env, capture_output=True,
                          text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-2000:]
    built = json.loads(proc.stdout.strip().splitlines()[-1])
    assert built["cpu"] == "generic" and built["features"] == "", built   # it really was the generic build
    from llvmlite import binding
    assert binding.get_host_cpu_name() != "generic"                        # and this process's is not
    gen = np.load(out)
    host_hot = baseline_cols(hot_start.y[0])
    scale = np.max(np.abs(host_hot), axis=0)
    assert_near_reference(baseline_cols(gen["hot_start"]), host_hot, scale, "hot_start, generic vs host")
    assert_near_reference(baseline_cols(gen["steady"]), baseline_cols(nominal.y), scale, "steady point, generic vs host")
