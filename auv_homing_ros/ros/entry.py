"""The console scripts of the nodes: stop requests are handled from the module's first statement on.

This module's first statements put a handler on SIGINT and SIGTERM that only notes the signal; each
entry point then installs :mod:`.stop`'s handlers (passing on a noted signal), imports its node
module (about 0.5 s of rclpy, numpy and numba) and runs the node's ``main()``. A signal during those
imports is a stop request like any other (exit 0), instead of a KeyboardInterrupt traceback. Only a
signal during the interpreter's own start-up, before this module runs, still meets Python's default
handler. ``python -m auv_homing_ros.ros.entry NODE [ARGS]`` does the same.
"""

from __future__ import annotations

# _signal is the built-in module behind signal, loaded by the interpreter before any script runs:
# importing it is a dictionary lookup, where importing signal.py searches sys.path (a stop signal
# landed there in bench_signals).
import _signal

_noted: list[int] = []


def _note(signum: int, frame: FrameType | None) -> None:
    _noted.append(signum)


for _sig in (_signal.SIGINT, _signal.SIGTERM):
    _signal.signal(_sig, _note)

# The handler above goes in before anything else of the package is imported: that is the point.
import importlib  # noqa: E402
import sys  # noqa: E402
from collections.abc import Callable, Sequence  # noqa: E402
from types import FrameType  # noqa: E402

from auv_homing_ros.ros import stop  # noqa: E402

__all__ = ["NODES", "controller", "main", "player", "recorder", "simulator", "usbl_driver"]

#: Console script → module of the node.
NODES = {
    "controller": "auv_homing_ros.ros.controller",
    "usbl_driver": "auv_homing_ros.ros.usbl_driver",
    "simulator": "auv_homing_ros.ros.simulator",
    "recorder": "auv_homing_ros.ros.recorder",
    "player": "auv_homing_ros.ros.player",
}


def _run(node: str) -> int:
    stop.install()
    for signum in _noted:
        stop.request(signum)
    # Imported here, after the handlers, on purpose: that is the point of this module.
    module = importlib.import_module(NODES[node])
    if stop.requested():
        return 0
    node_main: Callable[[], int] = module.main
    return node_main()


def controller() -> int:
    """``controller``."""
    return _run("controller")


def usbl_driver() -> int:
    """``usbl_driver``."""
    return _run("usbl_driver")


def simulator() -> int:
    """``simulator``."""
    return _run("simulator")


def recorder() -> int:
    """``recorder``."""
    return _run("recorder")


def player() -> int:
    """``player``."""
    return _run("player")


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m auv_homing_ros.ros.entry NODE [ARGS]``."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] not in NODES:
        print(f"usage: python -m auv_homing_ros.ros.entry {{{','.join(NODES)}}} [ARGS]", file=sys.stderr)
        return 2
    sys.argv = args  # the node reads its arguments from sys.argv, as its console script does
    return _run(args[0])


if __name__ == "__main__":
    sys.exit(main())
