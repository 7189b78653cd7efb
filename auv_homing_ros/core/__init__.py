"""The paper's algebra, the vehicle model and the simulation: numpy, scipy and numba only (no rclpy).

Importing this package points numba's on-disk cache at a folder named after a hash of every source
file of ``core/``. Numba keys a cached function on its own file only, so an edit of a callee in
another file would otherwise leave a stale compiled caller in use; with the hash, any edit of the
core starts a fresh cache. The folder is ``$XDG_CACHE_HOME/auv_homing_ros/numba/<hash>`` (default
``~/.cache``), or ``$AUV_HOMING_NUMBA_CACHE``/``<hash>`` when that variable is set.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path


def _numba_cache_dir() -> Path:
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    root = os.environ.get("AUV_HOMING_NUMBA_CACHE")
    if root is None:
        cache_home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
        root = str(cache_home / "auv_homing_ros" / "numba")
    return Path(root) / digest.hexdigest()[:16]


def _configure_numba_cache() -> None:
    import numba

    numba.config.CACHE_DIR = str(_numba_cache_dir())  # type: ignore[attr-defined]


_configure_numba_cache()
