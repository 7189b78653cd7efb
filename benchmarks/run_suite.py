"""The benchmark suite: measure every figure and write ``BENCHMARKS.md`` (what ``make bench`` runs).

Usage: python benchmarks/run_suite.py [--quick] [--scripts NAME ...] [--carry-from FILE] [--json]
[--out FILE]

Beside the Markdown file it writes the results as JSON (``BENCHMARKS.json``), which a later run with
``--scripts`` can carry the other scripts' figures from.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from suite.external import select_scripts
from suite.report import render_markdown
from suite.suite import run_suite

from auv_homing_ros.commands.common import json_safe

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    """Measure, write the Markdown file, print the targets table (or everything as JSON)."""
    parser = argparse.ArgumentParser(prog="run_suite.py", description=__doc__)
    parser.add_argument("--json", action="store_true", help="print every measured figure as one JSON object")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="about a minute: fewer repeats, short horizons, a small campaign extrapolated, no ROS scripts",
    )
    parser.add_argument(
        "--scripts",
        nargs="+",
        metavar="NAME",
        help="run only these benchmarks/ scripts (e.g. bench_hostile); the others are reported as not "
        "selected. The suite's own figures are always measured",
    )
    parser.add_argument(
        "--carry-from",
        metavar="FILE",
        help="an earlier run's results (its BENCHMARKS.json): scripts not selected by --scripts take "
        "the figures that run measured, marked with its commit and date",
    )
    parser.add_argument(
        "--out",
        metavar="FILE",
        help="where to write (default: BENCHMARKS.md at the repo root; the JSON beside it, .json)",
    )
    args = parser.parse_args(argv)
    out = Path(args.out) if args.out else ROOT / "BENCHMARKS.md"
    try:
        scripts = select_scripts(args.scripts)
    except ValueError as exc:
        parser.error(str(exc))
    previous = None
    if args.carry_from:
        if scripts is None:
            parser.error("--carry-from needs --scripts: without it every script is measured")
        try:
            previous = json.loads(Path(args.carry_from).read_text())
        except (OSError, json.JSONDecodeError) as exc:
            parser.error(f"--carry-from {args.carry_from}: {exc}")
        if not isinstance(previous, dict) or not isinstance(previous.get("external"), dict):
            parser.error(f"--carry-from {args.carry_from}: not the results of run_suite.py (no 'external')")
    res = run_suite(ROOT, quick=args.quick, scripts=scripts, previous=previous)
    safe = json_safe(res | {"written": str(out)})
    out.write_text(render_markdown(res))
    out.with_suffix(".json").write_text(json.dumps(safe, indent=1) + "\n")
    if args.json:
        print(json.dumps(safe))
    else:
        for t in res["targets"]:
            print(f"{t['verdict']:>8}  {t['figure']}: {t['measured']} (target {t['target']})")
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
