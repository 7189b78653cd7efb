"""Sub-commands of ``auv-homing``: one module per command, each with ``register(subparsers)``.

A module's ``register`` adds its parser and sets ``func`` (taking the parsed ``argparse.Namespace``
and returning the process exit code) with ``parser.set_defaults(func=...)``. What several commands
share (scenario arguments, summaries, the run's figures) is in :mod:`.common`.
"""

__all__ = ["COMMAND_MODULES", "SUBCOMMANDS"]

#: Modules under ``auv_homing_ros.commands`` that provide sub-commands, in ``--help`` order.
COMMAND_MODULES = (
    "simulate",
    "demo",
    "sil",
    "params",
    "log_info",
    "log_commands",
    "montecarlo",
    "tune",
)
#: The sub-commands each module registers: ``auv-homing CMD`` imports only CMD's module (``info``
#: then starts without numba, matplotlib or the ROS nodes).
SUBCOMMANDS = {
    "simulate": ("simulate",),
    "demo": ("demo",),
    "sil": ("sil",),
    "params": ("params",),
    "log_info": ("info", "recover"),
    "log_commands": ("replay", "rerun", "plot"),
    "montecarlo": ("montecarlo",),
    "tune": ("tune",),
}
