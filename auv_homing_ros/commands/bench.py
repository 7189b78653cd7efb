"""``auv-homing bench [--json] [--quick] [--out FILE]``: run the benchmark suite, write BENCHMARKS.md."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from auv_homing_ros.commands.simulate import json_safe

__all__ = ["find_root", "register"]


def find_root(start: Path) -> Path:
    """The repository root at or above ``start`` (``package.xml`` beside ``auv_homing_ros/``) or ``start``."""
    for folder in (start, *start.parents):
        if (folder / "package.xml").is_file() and (folder / "auv_homing_ros").is_dir():
            return folder
    return start


def run(args: argparse.Namespace) -> int:
    """Measure, write the Markdown file, print the targets table (or everything as JSON)."""
    from auv_homing_ros.bench.report import render_markdown
    from auv_homing_ros.bench.suite import run_suite

    root = find_root(Path.cwd())
    out = Path(args.out) if args.out else root / "BENCHMARKS.md"
    res = run_suite(root, quick=args.quick)
    out.write_text(render_markdown(res))
    if args.json:
        print(json.dumps(json_safe(res | {"written": str(out)})))
    else:
        for t in res["targets"]:
            print(f"{t['verdict']:>8}  {t['figure']}: {t['measured']} (target {t['target']})")
        print(f"wrote {out}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``bench`` sub-command."""
    p = sub.add_parser(
        "bench",
        help="run the benchmark suite and write BENCHMARKS.md (figures, baselines, targets met / not met)",
        description=__doc__,
    )
    p.add_argument("--json", action="store_true", help="print every measured figure as one JSON object")
    p.add_argument(
        "--quick",
        action="store_true",
        help="about a minute: fewer repeats, short horizons, a small campaign extrapolated, no ROS scripts",
    )
    p.add_argument(
        "--out", metavar="FILE", help="where to write (default: BENCHMARKS.md at the repo root or here)"
    )
    p.set_defaults(func=run)
