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
    assert (tmp_path / "last_compile_s").is_file()
    warm = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=900)
    assert warm.returncode == 0 and warm.stderr.strip() == "", warm.stderr
