"""mgt_twin -- a ROS 2 digital twin of the MITIS MICRO-10 recuperated micro gas turbine.

The physics core (thermo, components, plant, control, sensors, effects) is plain
Python/numpy/numba and imports nothing from ROS; ``mgt_twin.nodes`` holds the thin rclpy
adapters around the same objects.
"""
from pathlib import Path

__version__ = "0.1.0"

PACKAGE_DIR = Path(__file__).resolve().parent


def share_dir() -> Path:
    """Directory holding ``config/`` and ``msg_defs/`` (source tree or installed share)."""
    src = PACKAGE_DIR.parent
    if (src / "config" / "micro10.yaml").is_file():
        return src
    try:  # installed with colcon / pip data_files
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory("mgt_twin"))
    except Exception:  # noqa: BLE001 - fall back to the sys.prefix share layout
        import sys
        return Path(sys.prefix) / "share" / "mgt_twin"


def default_config() -> Path:
    """The shipped engine configuration ``config/micro10.yaml``."""
    return share_dir() / "config" / "micro10.yaml"
