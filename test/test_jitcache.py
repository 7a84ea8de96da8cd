"""numba's compile cache: keyed by the core's sources, and a notice before a cold compile."""
from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _copy_compiled(dst: Path) -> None:
    import shutil

    from mgt_twin.model import jitcache
    for rel in jitcache.COMPILED_FILES:
        (dst / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / "mgt_twin" / rel, dst / rel)


def test_key_changes_with_any_compiled_source(tmp_path, monkeypatch):
    """A changed layout (or any file of the compiled kernel) must get a new cache directory;
    a file the kernel does not compile (the config loader) leaves the key alone."""
    from mgt_twin.model import jitcache
    _copy_compiled(tmp_path)
    monkeypatch.setattr(jitcache, "_PKG", tmp_path)
    k0 = jitcache.source_key()
    assert jitcache.source_key() == k0
    (tmp_path / "model" / "config.py").write_text("# not compiled\n")
    assert jitcache.source_key() == k0
    layout = tmp_path / "model" / "layout.py"
    layout.write_text(layout.read_text().replace("MAX_CELLS = 24", "MAX_CELLS = 25"))
    assert jitcache.source_key() != k0


def _jitted_functions(tree: ast.Module):
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            for d in node.decorator_list:
                f = d.func if isinstance(d, ast.Call) else d
                if isinstance(f, ast.Name) and f.id == "core_jit":
                    yield node


def _imported_names(tree: ast.Module, module: str) -> dict[str, str]:
    """name -> the package module it stands for (``from .layout import P`` -> model.layout;
    ``from . import channels as fx`` -> model.channels), package modules only."""
    pkg = module.rpartition(".")[0]
    out = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level:
            base = pkg.split(".")[:len(pkg.split(".")) - (node.level - 1)]
            target = ".".join(base + ([node.module] if node.module else []))
            for a in node.names:
                sub = f"{target}.{a.name}"
                is_mod = (ROOT / (sub.replace(".", "/") + ".py")).exists()
                out[a.asname or a.name] = sub if is_mod else target
    return out


def test_compiled_files_list_every_module_the_kernel_compiles():
    """``jitcache.COMPILED_FILES`` holds every module that defines a ``@core_jit`` function
    and every package module whose names a compiled function uses (closed under the same
    rule for the modules it adds), so no change that reaches the machine code escapes the key."""
    from mgt_twin.model import jitcache
    pkg = ROOT / "mgt_twin"
    listed = {f"mgt_twin.{rel[:-3].replace('/', '.')}" for rel in jitcache.COMPILED_FILES}
    need, todo = set(), []
    for f in pkg.rglob("*.py"):
        tree = ast.parse(f.read_text())
        if any(True for _ in _jitted_functions(tree)):
            todo.append(f"mgt_twin.{f.relative_to(pkg).with_suffix('').as_posix().replace('/', '.')}")
    while todo:
        mod = todo.pop()
        if mod in need:
            continue
        need.add(mod)
        tree = ast.parse((ROOT / (mod.replace(".", "/") + ".py")).read_text())
        names = _imported_names(tree, mod)
        funcs = list(_jitted_functions(tree)) or [tree]    # a constant module: everything it imports
        used = {n.id for fn in funcs for n in ast.walk(fn) if isinstance(n, ast.Name)}
        todo.extend(m for n, m in names.items() if n in used and m.startswith("mgt_twin."))
    missing = sorted(need - listed)
    assert not missing, f"jitcache.COMPILED_FILES misses {missing}"
    for rel in jitcache.COMPILED_FILES:
        assert (pkg / rel).is_file(), rel


def _clone(dst: Path) -> Path:
    import shutil
    for d in ("mgt_twin", "config", "msg_defs"):
        shutil.copytree(ROOT / d, dst / d, ignore=shutil.ignore_patterns("__pycache__"))
    return dst


def test_cold_cache_notice_then_a_second_clone_compiles_nothing(tmp_path):
    """A cold cache: one line on stderr before the compile.  Then a second copy of the same
    sources in another folder (a second clone, with new file times) finds that compiled
    kernel and compiles nothing: no notice, and no new file in the cache."""
    cache = tmp_path / "cache"
    code = ("from mgt_twin.model.steady import steady_state; steady_state()")
    a, b = _clone(tmp_path / "clone_a"), _clone(tmp_path / "clone_b")
    cold = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, MGT_TWIN_CACHE_DIR=str(cache),
                          PYTHONPATH=str(a)), cwd=a, capture_output=True, text=True, timeout=1800)
    assert cold.returncode == 0, cold.stderr
    lines = [ln for ln in cold.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("mgt_twin: compiling the plant kernel (first start only, about ")
    assert float((cache / "last_compile_steady.newton_s").read_text()) > 0.0
    files = sorted(p.relative_to(cache) for p in cache.rglob("*.nb[ic]"))
    assert files
    for f in (b / "mgt_twin").rglob("*.py"):          # the clone's own file times
        os.utime(f, (1e9, 1e9))
    warm = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, MGT_TWIN_CACHE_DIR=str(cache),
                          PYTHONPATH=str(b)), cwd=b, capture_output=True, text=True, timeout=1800)
    assert warm.returncode == 0 and warm.stderr.strip() == "", warm.stderr
    assert sorted(p.relative_to(cache) for p in cache.rglob("*.nb[ic]")) == files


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
