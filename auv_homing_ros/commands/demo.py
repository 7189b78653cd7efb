"""``auv-homing demo [--out DIR]``: the main job of ``make demo``.

Runs the paper's Section VI scenario through software in the loop (simulator, usbl_driver and
controller as separate ROS 2 processes, recorded to MCAP) when the SIL runner is available, and in
any case through the core simulation; writes the figures and the JSON summaries into ``DIR``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from auv_homing_ros.commands.simulate import human_summary, plot_result
from auv_homing_ros.core.run import simulate
from auv_homing_ros.core.scenario import load_scenario

SCENARIO = "paper_section6"


def run(args: argparse.Namespace) -> int:
    """Simulate the paper scenario (core, then SIL when available) and write plots and summaries."""
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scn = load_scenario(SCENARIO)
    print(f"[demo] core simulation of {scn.source} ...", file=sys.stderr, flush=True)
    result = simulate(scn)
    summary = result.summary()
    (out / "simulate_summary.json").write_text(json.dumps(summary, indent=2))
    written = plot_result(result, str(out / "simulate"))
    print(human_summary(summary))
    print(f"[demo] figures: {', '.join(written)}", file=sys.stderr)
    try:
        from auv_homing_ros.commands import sil  # type: ignore[attr-defined]
    except ImportError:
        print("[demo] SIL runner not available in this build; core simulation only", file=sys.stderr)
        return 0
    return int(sil.demo(out) or 0)  # type: ignore[attr-defined]


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``demo`` sub-command."""
    p = sub.add_parser("demo", help="the paper scenario end to end, figures into --out", description=__doc__)
    p.add_argument("--out", default="out", help="output folder (default: out)")
    p.set_defaults(func=run)
