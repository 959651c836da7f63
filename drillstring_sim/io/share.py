"""The installed files of the ROS package: ``share/drillstring_monitor/`` (file adapter).

Everything a rig needs without the source tree (parameter files, scenarios, maps, the Foxglove layout:
setup.py's ``data_files``) is installed under ``share/drillstring_monitor/``, where ``ros2 launch`` and
``ros2 pkg prefix`` look. ``share_file("config", "observer.yaml")`` finds one of them: through
``ament_index_python`` when the package is installed in a sourced workspace (``AMENT_PREFIX_PATH``), else
in the source tree this module was imported from, else under ``sys.prefix/share/`` (a plain
``pip install`` without ROS). ament_index_python comes with rclpy; without it the lookup skips the index.
"""

from __future__ import annotations

import sys
from pathlib import Path

from drillstring_sim.errors import ConfigError

PACKAGE = "drillstring_monitor"  # the ROS package (package.xml), which installs both Python packages
SOURCE_TREE = Path(__file__).resolve().parents[2]  # the checkout's root when run from it (or an editable install)


def ament_share() -> Path | None:
    """``share/drillstring_monitor/`` of the package in the ament index, or None (not installed, no index)."""
    try:
        from ament_index_python.packages import get_package_share_directory
    except ImportError:
        return None
    try:
        return Path(get_package_share_directory(PACKAGE))
    except (OSError, LookupError, ValueError):  # AMENT_PREFIX_PATH unset, package not in the index
        return None


def share_roots() -> list[Path]:
    """The places a file of ``share/drillstring_monitor/`` is looked for, in order."""
    ament = ament_share()
    return ([ament] if ament is not None else []) + [SOURCE_TREE, Path(sys.prefix) / "share" / PACKAGE]


def share_file(*parts: str) -> Path:
    """The installed (or source) file ``share/drillstring_monitor/<parts>``; a ConfigError naming where it looked."""
    roots = share_roots()
    for root in roots:
        path = root.joinpath(*parts)
        if path.exists():
            return path
    raise ConfigError(f"{'/'.join(parts)}: not found under {', '.join(map(str, roots))}")
