"""``auv_homing_ros.core`` must never import rclpy (testable and benchmarkable without DDS)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

CORE = Path(__file__).resolve().parents[2] / "auv_homing_ros" / "core"


def test_no_rclpy_import_statement_under_core() -> None:
    offenders = []
    for path in sorted(CORE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [
                f"{path.name}: {n}" for n in names if n.split(".")[0] in {"rclpy", "rosidl_runtime_py"}
            ]
    assert len(list(CORE.rglob("*.py"))) >= 8
    assert offenders == []


def test_importing_every_core_module_loads_no_rclpy() -> None:
    modules = [f"auv_homing_ros.core.{p.stem}" for p in sorted(CORE.glob("*.py")) if p.stem != "__init__"]
    code = "import importlib, sys\n" + "".join(f"importlib.import_module({m!r})\n" for m in modules)
    code += "bad = [m for m in sys.modules if m.split('.')[0] in ('rclpy', 'rmw')]\n"
    code += "print(bad); sys.exit(1 if bad else 0)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
