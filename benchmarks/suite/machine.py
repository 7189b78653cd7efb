"""What the figures were measured on: CPU, cores, memory, load, OS and library versions."""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

__all__ = ["describe_machine"]


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _mem_total_gib() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return int(line.split()[1]) / 1024.0**2
    except (OSError, ValueError, IndexError):
        pass
    return None


def _git(root: Path, *args: str) -> subprocess.CompletedProcess[str] | None:
    try:
        return subprocess.run(
            ["git", "-C", str(root), *args], capture_output=True, text=True, timeout=5, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None


def _git_commit(root: Path) -> str:
    """The short commit of ``root``, marked when tracked files differ from it (what was measured)."""
    out = _git(root, "rev-parse", "--short", "HEAD")
    if out is None:
        return "unknown"
    if out.returncode != 0:
        return "none (no commit yet)"
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    dirty = status is not None and bool(status.stdout.strip())
    return out.stdout.strip() + (" with uncommitted changes" if dirty else "")


def describe_machine(root: Path) -> dict[str, Any]:
    """The machine and software the figures were measured on, as JSON values.

    CPU model, logical cores (and those this process may use), memory [GiB], 1/5/15-min load
    average, OS, Python, numpy/scipy/numba/dask versions, numba's thread count, git commit of ``root``.
    """
    import numba
    import numpy
    import scipy

    try:
        import dask

        dask_version = str(getattr(dask, "__version__", "unknown"))
    except ImportError:
        dask_version = "not installed"
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count() or 1
    try:
        load = list(os.getloadavg())
    except OSError:
        load = []
    return {
        "cpu_model": _cpu_model(),
        "logical_cores": os.cpu_count(),
        "usable_cores": usable,
        "memory_gib": _mem_total_gib(),
        "load_average_1_5_15": load,
        "os": platform.platform(),
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "numba_threads": int(numba.get_num_threads()),
        "dask": dask_version,
        "git_commit": _git_commit(root),
    }
