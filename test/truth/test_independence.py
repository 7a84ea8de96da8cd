"""mgt_truth shares no model code with mgt_twin: every module of the package is parsed with
``ast`` and may import from mgt_twin only the topic contract, the bag writer, the config
loader (for write_bag) and the error classes."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PKG = ROOT / "mgt_truth"
ALLOWED = {"mgt_twin.model.contract", "mgt_twin.io.bag", "mgt_twin.model.config", "mgt_twin.errors"}


def twin_imports(source: str, filename: str = "<src>") -> list[tuple[int, str]]:
    """(line, module) of every import of an mgt_twin module in ``source`` that is not allowed.

    ``import mgt_twin.x.y`` and ``from mgt_twin.x import y`` name the module directly; ``from
    mgt_twin.x import y`` may also import a submodule y, so ``mgt_twin.x.y`` is accepted when
    it is allowed; ``import mgt_twin`` / ``from mgt_twin import errors`` likewise.  A string
    handed to ``importlib.import_module`` / ``__import__`` is checked too.
    """
    bad = []
    tree = ast.parse(source, filename)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if (a.name == "mgt_twin" or a.name.startswith("mgt_twin.")) and a.name not in ALLOWED:
                    bad.append((node.lineno, a.name))
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if node.level == 0 and (mod == "mgt_twin" or mod.startswith("mgt_twin.")):
                if mod in ALLOWED:
                    continue
                for a in node.names:
                    full = f"{mod}.{a.name}"
                    if full not in ALLOWED:
                        bad.append((node.lineno, full))
            elif node.level > 1:           # a relative import climbing out of mgt_truth
                bad.append((node.lineno, "." * node.level + mod))
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            fn = node.func
            name = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", "")
            arg = node.args[0].value
            if name in ("import_module", "__import__") and isinstance(arg, str) and arg.startswith("mgt_twin") \
                    and arg not in ALLOWED:
                bad.append((node.lineno, arg))
    return bad


def modules():
    return sorted(p for p in PKG.rglob("*.py") if "__pycache__" not in p.parts)


def test_package_has_modules():
    names = {p.name for p in modules()}
    assert {"__init__.py", "model.py", "thermo.py", "maps.py"} <= names


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_twin_model_imports(path):
    bad = twin_imports(path.read_text(), str(path))
    assert not bad, f"{path.relative_to(ROOT)} imports twin code: " + ", ".join(f"line {ln}: {m}" for ln, m in bad)


@pytest.mark.parametrize("src", [
    "import mgt_twin.model.kernel",
    "from mgt_twin.thermo import nasa7",
    "from mgt_twin.model import steady",
    "from mgt_twin import components",
    "import mgt_twin",
    "import importlib\nimportlib.import_module('mgt_twin.effects.base')",
    "from ..mgt_twin import x",
])
def test_checker_catches_a_violation(src):
    assert twin_imports(src)


@pytest.mark.parametrize("src", [
    "from mgt_twin.model.contract import load_contract",
    "from mgt_twin.io.bag import write_bag",
    "import mgt_twin.errors",
    "from mgt_twin import errors",
    "from mgt_twin.model import config",
    "from .model import TruthModel",
])
def test_checker_accepts_the_allowed(src):
    assert not twin_imports(src)
