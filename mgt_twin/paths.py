"""Where the package finds its data: ``config/``, ``msg_defs/`` and the shipped bags.

From the source tree they sit beside the package; installed with colcon or pip they are
in ``share/mgt_twin`` (found through the ament index, or under ``sys.prefix``).
"""
from __future__ import annotations

import sys
from pathlib import Path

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
        return Path(sys.prefix) / "share" / "mgt_twin"


def fastdds_profile() -> Path:
    """The Fast DDS participant profile of every process (``config/fastdds_localhost.xml``)."""
    return share_dir() / "config" / "fastdds_localhost.xml"


def default_config() -> Path:
    """The shipped engine configuration ``config/micro10.yaml``."""
    return share_dir() / "config" / "micro10.yaml"
