"""numba's compile cache: keyed by the core's sources, and a notice before a cold compile."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_key_changes_with_any_core_source(tmp_path, monkeypatch):
    """A changed layout (or any compiled core file) must get a new cache directory."""
    import shutil

    from mgt_twin.model import jitcache
    for d in ("thermo", "components", "control", "model"):
        shutil.copytree(ROOT / "mgt_twin" / d, tmp_path / d, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(jitcache, "_PKG", tmp_path)
    k0 = jitcache.source_key()
    assert jitcache.source_key() == k0
    layout = tmp_path / "model" / "layout.py"
    layout.write_text(layout.read_text().replace("MAX_CELLS = 24", "MAX_CELLS = 25"))
    assert jitcache.source_key() != k0


def test_cold_cache_prints_one_notice_then_silence(tmp_path):
    """A cold cache: one line on stderr before the compile; warm: nothing."""
    env = dict(os.environ, MGT_TWIN_CACHE_DIR=str(tmp_path), PYTHONPATH=str(ROOT))
    code = ("from mgt_twin.model.steady import steady_state; steady_state()")
    cold = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
    assert cold.returncode == 0, cold.stderr
    lines = [ln for ln in cold.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("mgt_twin: compiling the plant kernel (first start only, about ")
    assert float((tmp_path / "last_compile_steady.newton_s").read_text()) > 0.0
    warm = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
    assert warm.returncode == 0 and warm.stderr.strip() == "", warm.stderr


def test_processes_starting_together_all_take_the_keyed_cache(tmp_path):
    """Processes that import mgt_twin at the same moment (the nodes of ``mgt-twin launch``)
    must all take the keyed cache under the base directory.  With one shared probe file
    name they would remove each other's probe, and a loser would take the cold fallback
    cache in the temp directory and compile for minutes.  Checked with threads probing
    in a tight loop, the way the race ran, and with processes started together."""
    import threading

    from mgt_twin.model import jitcache
    d = tmp_path / "probe_race"
    results: list[bool] = []

    def probe():
        results.extend(jitcache._writable(d) for _ in range(300))

    threads = [threading.Thread(target=probe) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 2400 and all(results), f"{results.count(False)} of {len(results)} probes failed"
    assert not any(d.iterdir()), list(d.iterdir())        # no probe left behind

    env = dict(os.environ, MGT_TWIN_CACHE_DIR=str(tmp_path / "base"), PYTHONPATH=str(ROOT))
    code = "import mgt_twin; from mgt_twin.model import jitcache; print(jitcache.configure())"
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)
             for _ in range(8)]
    try:
        dirs = {p.communicate(timeout=120)[0].strip() for p in procs}
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    assert len(dirs) == 1 and Path(dirs.pop()).parent == tmp_path / "base"
