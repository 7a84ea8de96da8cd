"""The layout rule, checked on the source: folders are layers, and the core knows no ROS.

* The physics core (``thermo``, ``components``, ``control``, ``effects``, ``model``,
  ``studies``) never imports ``mgt_twin.ros``, ``mgt_twin.cli`` or rclpy (nor any ROS
  message package), not even lazily inside a function.
* There is no import cycle between the package's subpackages, nor between any two of its
  modules (an import under ``if TYPE_CHECKING:`` is for annotations and never runs).
* The package root holds at most five modules; everything else sits in a layer folder.

The imports are read with :mod:`ast` (static: a lazy import inside a function counts),
so the rule cannot be dodged by importing late.  Each check is also run on a synthetic
module, to show that it fails on a violation.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "mgt_twin"
CORE = ("thermo", "components", "control", "effects", "model", "studies")
ROS_ROOTS = {"rclpy", "rosidl_runtime_py", "rcl_interfaces", "builtin_interfaces", "std_msgs", "sensor_msgs",
             "diagnostic_msgs", "rosgraph_msgs", "ament_index_python", "launch", "launch_ros"}
MAX_ROOT_MODULES = 5


def module_name(path: Path, root: Path = PKG) -> str:
    rel = path.relative_to(root.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _typing_only(tree: ast.AST) -> set[int]:
    """ids of the nodes under ``if TYPE_CHECKING:`` (imports for annotations: never run)."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and (getattr(node.test, "id", None) == "TYPE_CHECKING"
                                         or getattr(node.test, "attr", None) == "TYPE_CHECKING"):
            out.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    return out


def imports_of(source: str, module: str, is_package: bool) -> set[str]:
    """Absolute names of every module ``source`` imports (relative imports resolved; an
    import under ``if TYPE_CHECKING:`` is for annotations only and never runs, so it is
    not one)."""
    tree = ast.parse(source)
    pkg = module if is_package else module.rpartition(".")[0]
    out = set()
    skip = _typing_only(tree)
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out.add(target)
            # "from pkg import submodule" imports the submodule too
            out.update(f"{target}.{a.name}" for a in node.names)
    return out


def package_imports(root: Path = PKG) -> dict[str, set[str]]:
    return {module_name(p, root): imports_of(p.read_text(), module_name(p, root), p.name == "__init__.py")
            for p in sorted(root.rglob("*.py"))}


def core_violations(graph: dict[str, set[str]], pkg: str = "mgt_twin") -> list[str]:
    bad = []
    for mod, deps in graph.items():
        parts = mod.split(".")
        if len(parts) < 2 or parts[1] not in CORE:
            continue
        for d in deps:
            top = d.split(".")[0]
            if d.startswith(f"{pkg}.ros") or d.startswith(f"{pkg}.cli") or top in ROS_ROOTS:
                bad.append(f"{mod} imports {d}")
    return sorted(bad)


def layer_graph(graph: dict[str, set[str]], pkg: str = "mgt_twin") -> dict[str, set[str]]:
    """Subpackage -> subpackages it imports (root modules count as their own layer)."""
    names = set(graph)

    def layer(m: str) -> str | None:
        parts = m.split(".")
        if parts[0] != pkg or len(parts) < 2:
            return None
        return parts[1]

    out: dict[str, set[str]] = {}
    for mod, deps in graph.items():
        a = layer(mod)
        if a is None:
            continue
        for d in deps:
            while d and d not in names:        # "mgt_twin.model.config.load_config" -> the module
                d = d.rpartition(".")[0]
            b = layer(d) if d else None
            if b is not None and b != a:
                out.setdefault(a, set()).add(b)
    return out


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(edges.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                c = visit(m)
                if c:
                    return c
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(edges):
        if n not in state:
            c = visit(n)
            if c:
                return c
    return None


def test_core_imports_no_ros_no_cli():
    assert core_violations(package_imports()) == []


def test_core_rule_fails_on_a_violation(tmp_path):
    """A synthetic core module importing rclpy (lazily, inside a function) is caught."""
    pkg = tmp_path / "mgt_twin"
    (pkg / "model").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "model" / "__init__.py").write_text("")
    (pkg / "model" / "bad.py").write_text("def f():\n    import rclpy\n    from ..ros import launcher\n")
    (pkg / "model" / "good.py").write_text("from ..io import config\n")
    bad = core_violations(package_imports(pkg))
    assert bad == ["mgt_twin.model.bad imports mgt_twin.ros", "mgt_twin.model.bad imports mgt_twin.ros.launcher",
                   "mgt_twin.model.bad imports rclpy"]


def test_no_import_cycle_between_subpackages():
    edges = layer_graph(package_imports())
    assert find_cycle(edges) is None, f"import cycle between subpackages: {' -> '.join(find_cycle(edges))}"
    # the layering the README describes: the core sits below io/validation/diagnosis, which sit below ros/cli
    for low in CORE:
        assert not edges.get(low, set()) & {"validation", "diagnosis", "ros", "cli"}, (low, edges.get(low))
    assert "cli" not in edges.get("ros", set())


def test_cycle_check_fails_on_a_cycle(tmp_path):
    pkg = tmp_path / "mgt_twin"
    for sub in ("validation", "diagnosis"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "validation" / "a.py").write_text("def f():\n    from ..diagnosis import b\n")
    (pkg / "diagnosis" / "b.py").write_text("from ..validation import a\n")
    assert find_cycle(layer_graph(package_imports(pkg))) in (["diagnosis", "validation", "diagnosis"],
                                                               ["validation", "diagnosis", "validation"])


def module_graph(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (a package counts as its ``__init__``)."""
    mods = set(graph)
    return {m: {d for d in deps if d in mods and d != m} for m, deps in graph.items()}


def test_no_import_cycle_between_modules():
    """Not even two modules of one subpackage import each other, lazily or not: a cycle
    is an order dependence at import time and two ideas that belong in one place (or a
    third module both can import)."""
    cycle = find_cycle(module_graph(package_imports()))
    assert cycle is None, f"import cycle between modules: {' -> '.join(cycle)}"


def test_module_cycle_check_fails_on_a_lazy_cycle_and_passes_typing_only_imports(tmp_path):
    pkg = tmp_path / "mgt_twin"
    (pkg / "diagnosis").mkdir(parents=True)
    for f in ("__init__.py", "diagnosis/__init__.py"):
        (pkg / f).write_text("")
    (pkg / "diagnosis" / "a.py").write_text("def f():\n    from .b import g\n")
    (pkg / "diagnosis" / "b.py").write_text("from .a import f\n")
    (pkg / "diagnosis" / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                                            "    from .d import D\n")
    (pkg / "diagnosis" / "d.py").write_text("from .c import x\n")
    cycle = find_cycle(module_graph(package_imports(pkg)))
    assert cycle is not None and set(cycle) == {"mgt_twin.diagnosis.a", "mgt_twin.diagnosis.b"}, cycle
    (pkg / "diagnosis" / "a.py").write_text("def f():\n    pass\n")
    assert find_cycle(module_graph(package_imports(pkg))) is None


def test_package_root_holds_few_modules():
    root = sorted(p.name for p in PKG.glob("*.py"))
    assert len(root) <= MAX_ROOT_MODULES, root
    folders = sorted(p.name for p in PKG.iterdir() if p.is_dir() and (p / "__init__.py").is_file())
    assert set(CORE) | {"io", "validation", "diagnosis", "ros", "cli"} <= set(folders), folders


@pytest.mark.parametrize("name", ["ZERO_CELSIUS_K", "RPM_TO_RAD_S"])
def test_unit_constants_defined_once(name):
    """273.15 and the rpm factor live in mgt_twin/units.py only."""
    literal = {"ZERO_CELSIUS_K": "273.15", "RPM_TO_RAD_S": "2.0 * math.pi / 60.0"}[name]
    hits = [str(p.relative_to(PKG)) for p in PKG.rglob("*.py")
            if p.name != "units.py" and literal in p.read_text()]
    assert hits == [], f"{literal} outside mgt_twin/units.py: {hits}"


def bare_njit_uses(root: Path = PKG) -> list[str]:
    """Core functions compiled with numba's own decorator instead of ``thermo.jit.core_jit``
    (which fixes cache=True and error_model="numpy": no exception may leave the ensemble's
    prange)."""
    out = []
    for d in CORE:
        for f in sorted((root / d).rglob("*.py")):
            if f.name == "jit.py":
                continue
            for node in ast.walk(ast.parse(f.read_text())):
                names = []
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    for dec in node.decorator_list:
                        target = dec.func if isinstance(dec, ast.Call) else dec
                        names.append(target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", ""))
                if isinstance(node, ast.ImportFrom) and node.module == "numba":
                    names += [a.name for a in node.names]
                if {"njit", "jit"} & set(names):
                    out.append(f"{f.relative_to(root)}:{node.lineno}")
    return out


def test_core_compiles_only_through_core_jit():
    assert bare_njit_uses() == []


def test_core_jit_rule_fails_on_a_violation(tmp_path):
    (tmp_path / "model").mkdir()
    (tmp_path / "model" / "x.py").write_text("from numba import njit\n\n@njit(cache=True)\ndef f(a):\n    return a\n")
    assert len(bare_njit_uses(tmp_path)) == 2


def test_diagnosis_has_one_public_diagnose():
    """One public way to diagnose: ``mgt_twin.diagnosis.diagnose``; no other module of the
    package defines a function of a bag whose name starts with ``diagnose``, and the CLI, the
    demo and the benchmarks call that one."""
    import ast

    import mgt_twin.diagnosis as d
    from mgt_twin.diagnosis.pipeline import diagnose
    assert "diagnose" in d.__all__ and d.diagnose is diagnose
    pkg = PKG
    defined = [f"{p.relative_to(pkg)}:{n.name}" for p in pkg.rglob("*.py")
               for n in ast.parse(p.read_text()).body
               if isinstance(n, ast.FunctionDef) and n.name.startswith("diagnose")
               and not n.name.endswith("_seconds")]         # bench's diagnose_seconds times the one diagnose
    assert defined == ["diagnosis/pipeline.py:diagnose"], defined
    for user in ("cli/diagnose.py", "cli/demo.py", "diagnosis/benchmark.py", "diagnosis/independent_truth.py"):
        text = (pkg / user).read_text()
        assert "import diagnose\n" in text and "diagnose(" in text, user
