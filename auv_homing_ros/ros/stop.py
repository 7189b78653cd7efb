"""Stop requests of a node process: SIGINT and SIGTERM set a flag that the node's spin loop reads.

The handler raises nothing, so a signal never lands half-way through building an object, publishing
or writing a file; rclpy's own handlers (``SignalHandlerOptions.NO`` turns them off) shut the
context down from another thread instead, which made the final publish fail and raced the executor
(``benchmarks/bench_signals.py`` measures both). The node's loop spins with a timeout
(:data:`SPIN_PERIOD`), so it sees the flag within that time and leaves through its exit path.

A second signal while the node is stopping ends the process at once with that signal's default
action (a stuck exit can still be interrupted), except inside :func:`protected` (a file being
finished). No rclpy here: the console scripts (:mod:`.entry`) install the handlers before
importing anything heavy.
"""

from __future__ import annotations

import os
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = [
    "SPIN_PERIOD",
    "StopRequested",
    "event",
    "install",
    "protected",
    "received",
    "request",
    "requested",
]

#: Longest time [s] a node's loop waits in the executor before it looks at the stop flag again.
SPIN_PERIOD = 0.1

_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_stop = threading.Event()
_received: list[int] = []
_protected = threading.Event()


class StopRequested(Exception):  # noqa: N818 - a request, not an error
    """Raised by the package's spin helpers once a stop was requested (never by the handler)."""


def _on_signal(signum: int, frame: FrameType | None) -> None:
    if _stop.is_set() and not _protected.is_set():
        signal.signal(signum, signal.SIG_DFL)
        os.kill(os.getpid(), signum)
        return
    _received.append(signum)
    _stop.set()


def install() -> None:
    """Handle SIGINT and SIGTERM as stop requests (idempotent; main thread only).

    SIGINT is handled even when the process was started with it ignored (``&`` in a script), as
    rclpy's own handler does.
    """
    for sig in _SIGNALS:
        if signal.getsignal(sig) is not _on_signal:
            signal.signal(sig, _on_signal)


def request(signum: int | None = None) -> None:
    """Ask for the stop from inside the process, as a signal would.

    ``signum``: the signal that asked for it before :func:`install` (the console scripts note
    one); ``None`` for a request of the process itself (a lifecycle shutdown).
    """
    if signum is not None:
        _received.append(signum)
    _stop.set()


def event() -> threading.Event:
    """The stop flag itself, for a loop that waits on it (the player's playback)."""
    return _stop


def requested() -> bool:
    """Whether a stop was requested."""
    return _stop.is_set()


def received() -> str:
    """The name of the signal that requested the stop (empty if none)."""
    return signal.Signals(_received[0]).name if _received else ""


@contextmanager
def protected() -> Iterator[None]:
    """Within the block, further signals only request the stop (they never end the process)."""
    _protected.set()
    try:
        yield
    finally:
        _protected.clear()
