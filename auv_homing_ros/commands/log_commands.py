"""``auv-homing replay | rerun | plot``: the MCAP log sub-commands that need ROS, the law or figures.

``info`` and ``recover`` are in :mod:`.log_info`, so that they start without them.

Errors the user caused (not MCAP, empty, truncated, unknown type, existing output) are raised as
:class:`~auv_homing_ros.errors.LogFileError`; the CLI prints them as one line and exits 2.
"""

from __future__ import annotations

import argparse
import json

from auv_homing_ros.commands.sil_files import parse_node_params
from auv_homing_ros.log.rerun import format_rerun, rerun
from auv_homing_ros.plots import plot_log, plot_rerun
from auv_homing_ros.ros.player import add_replay_arguments, replay


def cmd_replay(args: argparse.Namespace) -> int:
    """``auv-homing replay LOG.mcap ...``: republish the log on its topics (see ``player``)."""
    return replay(args)


def cmd_rerun(args: argparse.Namespace) -> int:
    """``auv-homing rerun LOG.mcap``: the controller's supervisor and law on the logged inputs."""
    result = rerun(
        args.log,
        scenario=args.scenario,
        overrides=args.set,
        convention=args.frame_convention,
        rel_tol=args.rel_tol,
        tdoa_from_arrivals=args.from_arrivals,
        params=parse_node_params(args.params, {"controller"}).get("controller", {}),
    )
    if args.plot:
        plot_rerun(result, args.plot)
    print(json.dumps(result.to_dict(), indent=2) if args.json else format_rerun(result))
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    """``auv-homing plot LOG.mcap --out DIR``: the run's figures from a log."""
    paths = plot_log(
        args.log, args.out, scenario=args.scenario, overrides=args.set, convention=args.frame_convention
    )
    for path in paths:
        print(path)
    return 0


def _add_controller_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario",
        default="paper_section6",
        help="scenario (name in config/scenarios or a YAML file) with the vehicle and gains (%(default)s)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override a scenario value, e.g. controller.k2=0.05 (repeatable)",
    )
    parser.add_argument(
        "--frame-convention",
        choices=["ned_frd", "enu_flu"],
        default=None,
        help="frames of the logged messages (default: inferred from the wrench's body frame id)",
    )


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``replay``, ``rerun`` and ``plot`` sub-commands to ``sub``."""
    rep = sub.add_parser(
        "replay",
        help="republish an MCAP log on its topics with the recorded timing",
        description="Republish a recorded MCAP log on its topics (the recorded bytes, with the recorded "
        "QoS and timing scaled by --rate), as the player node does; optionally publish /clock.",
    )
    add_replay_arguments(rep)
    rep.set_defaults(func=cmd_replay)

    rr = sub.add_parser(
        "rerun",
        help="re-run the controller (supervisor and law) on a log's inputs and compare with its wrench",
        description="Feed a log's inputs to the controller's supervisor and law (with the scenario's "
        "vehicle and gains, changed by --set), in the node's order and on its clock, and compare the "
        "wrench with the logged one, axis by axis.",
    )
    rr.add_argument("log", metavar="LOG.mcap")
    _add_controller_options(rr)
    rr.add_argument("--json", action="store_true", help="print the comparison as JSON")
    rr.add_argument(
        "--from-arrivals",
        action="store_true",
        help="rebuild the TDOAs from usbl/arrivals with the driver's ping check even when usbl/tdoa is "
        "logged (a log recorded with sil --record-arrivals has no usbl/tdoa: then always)",
    )
    rr.add_argument(
        "--param",
        dest="params",
        action="append",
        default=[],
        metavar="controller.NAME=VALUE",
        help="a node-only controller parameter the run had, as given to sil (YAML value), e.g. the "
        "sensors' mounting: --param controller.dvl_mount_rpy_deg=[0.0,0.0,90.0]",
    )
    rr.add_argument("--plot", metavar="DIR", help="also write rerun_wrench.png into DIR")
    rr.add_argument(
        "--rel-tol",
        type=float,
        default=1e-6,
        help="relative difference counted as divergence (default %(default)g)",
    )
    rr.set_defaults(func=cmd_rerun)

    pl = sub.add_parser(
        "plot",
        help="write the run's figures (trajectory, velocities, inputs, V3, bearing) from a log",
        description="Write the run's figures from an MCAP log into --out: trajectory, velocities, inputs, "
        "V3 and the measured bearing (paper Figs. 2-4 and V3, from the logged messages).",
    )
    pl.add_argument("log", metavar="LOG.mcap")
    pl.add_argument("--out", required=True, metavar="DIR", help="folder for the PNG files")
    _add_controller_options(pl)
    pl.set_defaults(func=cmd_plot)
