"""Packaging checks: package.xml, setup.cfg, launch file, and a real colcon build.

The colcon test builds the package the way a ROS 2 workspace does (ament_python build type,
isolated install layout) into a temporary directory and looks the executables up the way
``ros2 run mgt_twin <exe>`` does (ament index -> <prefix>/lib/mgt_twin/<exe>).

colcon / setuptools notes (tested with colcon-core 0.21.3, colcon-ros 0.5.0,
colcon-python-setup-py 0.2.9 on Python 3.11):
* colcon-core itself requires ``setuptools<80``; requirements.txt pins ``setuptools>=64,<80``
  so pip never upgrades the venv past what colcon accepts.  setuptools 65.5 (the venv
  default of Python 3.11) and 79.x both build this package, with and without
  ``--symlink-install``; 84.x also built it here, but outside colcon-core's declared range.
* The build here is a plain (copying) install on purpose: it leaves nothing in the source
  tree, which other people are editing while the tests run.
* The isolated layout (colcon's default) puts the package at <install>/mgt_twin, so the
  AMENT_PREFIX_PATH entry that ``install/setup.bash`` exports is <install>/mgt_twin.
"""
from __future__ import annotations

import ast
import configparser
import os
import py_compile
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PKG = "mgt_twin"
NODE_EXECUTABLES = (
    "plant_node",
    "irb_speed_controller_node",
    "fuel_controller_node",
    "sensor_noise_node",
)
ALL_EXECUTABLES = NODE_EXECUTABLES + ("clock_node", "residual_monitor_node", "mgt-twin")
EXEC_DEPENDS = {
    "rclpy", "std_msgs", "sensor_msgs", "diagnostic_msgs", "rosgraph_msgs",
    "ament_index_python", "python3-numpy", "python3-scipy", "python3-yaml",
}
LAUNCH_FILE = REPO / "launch" / "mgt_twin.launch.py"
COLCON_TIMEOUT_S = 300


# --------------------------------------------------------------------------- package.xml
def test_package_xml_is_format3_ament_python():
    root = ET.parse(REPO / "package.xml").getroot()
    assert root.tag == "package"
    assert root.get("format") == "3"
    assert root.findtext("name") == PKG
    assert root.findtext("version") == "0.1.0"
    assert root.findtext("license") == "Apache-2.0"
    assert "MICRO-10" in root.findtext("description")
    maintainer = root.find("maintainer")
    assert maintainer is not None and maintainer.get("email") == "mgt-twin@example.invalid"
    assert maintainer.text.strip() == "mgt_twin developers"
    exec_depends = {e.text.strip() for e in root.findall("exec_depend")}
    assert EXEC_DEPENDS <= exec_depends, EXEC_DEPENDS - exec_depends
    assert "python3-pytest" in {e.text.strip() for e in root.findall("test_depend")}
    assert root.findtext("export/build_type") == "ament_python"


def test_ament_resource_marker_exists():
    assert (REPO / "resource" / PKG).is_file()


# --------------------------------------------------------------------------- setup.cfg
def test_setup_cfg_installs_scripts_to_lib_pkg():
    cfg = configparser.ConfigParser()
    assert cfg.read(REPO / "setup.cfg")
    assert cfg.get("develop", "script_dir") == f"$base/lib/{PKG}"
    assert cfg.get("install", "install_scripts") == f"$base/lib/{PKG}"


def test_every_python_dir_is_a_package():
    """setup.py uses find_packages(): a folder of modules without __init__.py is silently
    left out of every installed copy (colcon, pip), though it imports from the source tree."""
    missing = sorted(
        str(d.relative_to(REPO))
        for d in {p.parent for p in (REPO / PKG).rglob("*.py")}
        if "__pycache__" not in d.parts and not (d / "__init__.py").is_file())
    assert not missing, f"add an __init__.py to: {missing}"


# --------------------------------------------------------------------------- launch file
def test_launch_file_compiles(tmp_path):
    # cfile in tmp_path: do not write __pycache__ into the source tree.
    py_compile.compile(str(LAUNCH_FILE), cfile=str(tmp_path / "launch.pyc"), doraise=True)
    tree = ast.parse(LAUNCH_FILE.read_text())
    names = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in names
    strings = {n.value for n in ast.walk(tree)
               if isinstance(n, ast.Constant) and isinstance(n.value, str)}
    for needed in NODE_EXECUTABLES + (PKG, "params_file", "use_sim_time", "nodes.yaml"):
        assert needed in strings, needed


def _fake_launch_modules(share: Path) -> dict:
    """Recording stand-ins for ``launch``, ``launch_ros`` and ``ament_index_python``, which
    have no PyPI wheels here: each action keeps its arguments, and the two substitutions
    the launch file uses resolve like ``ros2 launch`` resolves them (``evaluate(args)``)."""
    import types

    class Rec:
        def __init__(self, *args, **kwargs):
            self.args, self.kwargs = args, kwargs

    class LaunchConfiguration(Rec):
        def evaluate(self, args):
            return args[self.args[0]]

    class PythonExpression(Rec):
        def evaluate(self, args):
            return str(eval("".join(p if isinstance(p, str) else p.evaluate(args) for p in self.args[0])))

    mods = {}
    for name, attrs in {
        "ament_index_python": {}, "ament_index_python.packages":
            {"get_package_share_directory": lambda pkg: str(share)},
        "launch": {"LaunchDescription": Rec}, "launch.actions": {"DeclareLaunchArgument": Rec},
        "launch.conditions": {"IfCondition": Rec},
        "launch.substitutions": {"LaunchConfiguration": LaunchConfiguration, "PythonExpression": PythonExpression},
        "launch_ros": {}, "launch_ros.actions": {"Node": Rec},
        "launch_ros.parameter_descriptions": {"ParameterValue": Rec},
    }.items():
        m = types.ModuleType(name)
        m.__dict__.update(attrs)
        mods[name] = m
    return mods


def test_launch_file_starts_the_nodes_by_their_parameter_sections(monkeypatch):
    """The launch file's node names are the parameter file's sections (a renamed node would
    silently ignore its parameters), its executables are console scripts, and
    ``clock_rate`` > 0 adds the clock node and sim time for the four, like
    ``mgt-twin launch --clock-rate``."""
    import importlib.util

    import yaml

    from mgt_twin.ros.launcher import NODE_NAMES, NODES
    for name, mod in _fake_launch_modules(REPO).items():
        monkeypatch.setitem(sys.modules, name, mod)
    spec = importlib.util.spec_from_file_location("mgt_twin_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    desc = module.generate_launch_description()
    actions = desc.args[0]
    declared = {a.args[0]: a.kwargs["default_value"] for a in actions if "default_value" in a.kwargs}
    assert {"params_file", "use_sim_time", "clock_rate"} <= set(declared)
    nodes = [a for a in actions if "executable" in a.kwargs]
    sections = set(yaml.safe_load((REPO / "config" / "nodes.yaml").read_text()))
    scripts = set(re.findall(r"'([\w-]+) = mgt_twin", (REPO / "setup.py").read_text()))
    assert {n.kwargs["name"] for n in nodes} == {NODE_NAMES[n] for n in NODES} | {"clock"}
    for n in nodes:
        assert f"/**/{n.kwargs['name']}" in sections, n.kwargs       # applies in any namespace
        assert n.kwargs["executable"] in scripts, n.kwargs
        assert n.kwargs["package"] == PKG
        assert n.kwargs["namespace"].evaluate({"namespace": "bench2"}) == "bench2", n.kwargs   # the launch argument
    assert declared["namespace"] == "mgt"

    def started(**over):
        args = {**declared, **over}
        out = {}
        for n in nodes:
            cond = n.kwargs.get("condition")
            if cond is not None and cond.args[0].evaluate(args) != "True":
                continue
            extra = n.kwargs["parameters"][1]
            out[n.kwargs["name"]] = {k: v.args[0].evaluate(args) for k, v in extra.items()}
        return out

    plain = started()
    assert set(plain) == {"plant", "irb", "fuel_controller", "sensors"}
    assert all(v["use_sim_time"] == "False" for v in plain.values()), plain
    assert all(v["use_sim_time"] == "True" for v in started(use_sim_time="true").values())
    clocked = started(clock_rate="10.0")
    assert clocked["clock"] == {"rate": "10.0"}
    assert all(clocked[n]["use_sim_time"] == "True" for n in plain), clocked


# --------------------------------------------------------------------------- colcon
def _run(cmd, env, timeout, cwd):
    proc = subprocess.run(cmd, env=env, cwd=cwd, timeout=timeout, text=True,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    assert proc.returncode == 0, f"{cmd} -> {proc.returncode}\n{proc.stdout[-6000:]}"
    return proc.stdout


def _source_modules(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*.py")
            if "__pycache__" not in p.parts}


@pytest.mark.slow
def test_colcon_build_and_ros2_run_lookup(tmp_path):
    build, install = tmp_path / "build", tmp_path / "install"
    env = dict(os.environ)
    env.update({
        "COLCON_HOME": str(tmp_path / "colcon_home"),  # ignore any user defaults.yaml
        "PYTHONDONTWRITEBYTECODE": "1",
        "PYTHONWARNINGS": "ignore",                    # setuptools deprecation chatter
    })
    _run([sys.executable, "-m", "colcon", "--log-base", str(tmp_path / "log"),
          "build", "--base-paths", str(REPO), "--packages-select", PKG,
          "--build-base", str(build), "--install-base", str(install),
          "--event-handlers", "console_direct-"],
         env=env, timeout=COLCON_TIMEOUT_S, cwd=tmp_path)

    prefix = install / PKG                       # isolated layout (colcon default)
    lib = prefix / "lib" / PKG
    for exe in ALL_EXECUTABLES:
        path = lib / exe
        assert path.is_file() and os.access(path, os.X_OK), f"missing executable {path}"
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / PKG).is_file()

    share = prefix / "share" / PKG
    assert (share / "package.xml").is_file()
    assert (share / "launch" / LAUNCH_FILE.name).is_file()
    for src in (REPO / "config").rglob("*"):     # config/ tree, sub-folders kept
        if src.is_file() and "__pycache__" not in src.parts:
            assert (share / src.relative_to(REPO)).is_file(), f"not installed: {src}"

    sites = [p.parent.parent for p in prefix.glob(f"lib*/python*/*-packages/{PKG}/__init__.py")]
    assert len(sites) == 1, f"{PKG} not installed once below {prefix}: {sites}"
    site = sites[0]
    missing = _source_modules(REPO / PKG) - _source_modules(site / PKG)
    assert not missing, f"modules not installed (missing __init__.py?): {sorted(missing)}"
    assert list((site / PKG / "thermo" / "data").glob("*.yaml")), "package_data missing"

    # `ros2 run mgt_twin plant_node`: ament index -> <prefix>/lib/mgt_twin/plant_node.
    lookup = (
        "import os, sys\n"
        "from ament_index_python.packages import get_package_prefix, "
        "get_package_share_directory\n"
        f"prefix = get_package_prefix({PKG!r})\n"
        f"exe = os.path.join(prefix, 'lib', {PKG!r}, 'plant_node')\n"
        "assert os.path.isfile(exe) and os.access(exe, os.X_OK), exe\n"
        f"share = get_package_share_directory({PKG!r})\n"
        "assert os.path.isfile(os.path.join(share, 'config', 'micro10.yaml')), share\n"
        "print(prefix)\n")
    lookup_env = dict(env, AMENT_PREFIX_PATH=str(prefix))
    out = _run([sys.executable, "-c", lookup], env=lookup_env, timeout=60, cwd=tmp_path)
    assert Path(out.strip().splitlines()[-1]).resolve() == prefix.resolve()

    # Same lookup after sourcing the workspace's generated setup script, as a user would.
    bash = shutil.which("bash")
    if bash:
        sourced_env = {k: v for k, v in env.items() if k != "AMENT_PREFIX_PATH"}
        script = f'. "{install}/local_setup.bash" && exec "{sys.executable}" -c "$LOOKUP"'
        out = _run([bash, "-c", script], env=dict(sourced_env, LOOKUP=lookup),
                   timeout=60, cwd=tmp_path)
        assert Path(out.strip().splitlines()[-1]).resolve() == prefix.resolve()
