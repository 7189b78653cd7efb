"""Where the package's data files (``config/``) are: installed share folder or the source tree."""

from __future__ import annotations

import sys
from functools import cache
from pathlib import Path

PACKAGE = "auv_homing_ros"


@cache
def share_dir() -> Path:
    """The package's share folder.

    Order: the source tree this module was imported from (an editable install or a checkout), then
    the ament index (a colcon install; needs ``AMENT_PREFIX_PATH``), then ``<prefix>/share`` of the
    running Python (a plain ``pip install``).
    """
    source = Path(__file__).resolve().parents[2]
    if (source / "package.xml").is_file() and (source / "config").is_dir():
        return source
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            return Path(get_package_share_directory(PACKAGE))
        except (PackageNotFoundError, KeyError, ValueError):
            pass
    except ImportError:
        pass
    return Path(sys.prefix) / "share" / PACKAGE


def config_dir() -> Path:
    """``config/``: node parameter files, vehicles/, arrays/, scenarios/."""
    return share_dir() / "config"
