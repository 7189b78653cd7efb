"""One input's admission: the stamp rule, freshness and counters; the checks the inputs share.

No clock of its own: every call takes times in seconds (see the supervisor's "Clocks"). The stamp
rule, the same for every input (:meth:`InputStream.admit`; ``stamp_skew``, ``stamp_jump_samples``):
a stamp more than ``stamp_skew`` ahead of ``clock`` is rejected (``future_stamp``); a stamp newer
than the last accepted one of that input is admitted; one at most ``stamp_skew`` older (duplicate,
out of order) is ignored and counted (``stale_stamp``); an older one starts or extends a run of
consecutive samples with increasing stamps whose offsets ``clock − stamp`` agree within
``stamp_skew``: the ``stamp_jump_samples``-th is accepted as a backward jump of the sensor's clock
(outcome ``clock_jump``, counted, ``last_clock_jump`` says how far), or the first at once when
``clock`` went back with the stamps (the node's own clock stepped back, a simulator restarted).
A ping (either source) about to be admitted is also refused when it is more than ``max_fix_age``
older than the newest AHRS stamp (``stale_fix``): one admission path for every stamp rule.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "ACCEPTED",
    "InputOutcome",
    "InputStream",
    "covariance_problem",
    "finite_vector",
    "last_refusal",
    "receipt_clock",
]


@dataclass(frozen=True)
class InputOutcome:
    """What happened to one input sample: ``accepted``, or why not (``reason`` is a short key)."""

    accepted: bool
    reason: str = ""
    detail: str = ""


#: The outcome of an accepted sample.
ACCEPTED = InputOutcome(True)


@dataclass
class InputStream:
    """Book-keeping of one input: the stamp rule, freshness, counters.

    :meth:`admit` applies the stamp rule of every input (module docstring); the caller then
    validates the content and calls :meth:`accept` or :meth:`reject`.
    """

    name: str
    timeout: float
    skew: float = math.inf
    """``stamp_skew`` [s]."""
    jump_samples: int = 1
    """``stamp_jump_samples``."""
    max_age: float = math.inf
    """``max_fix_age`` [s] against the newest AHRS stamp (the ping stream; unbounded for the others)."""
    last_stamp: float | None = None
    last_received: float | None = None
    last_clock: float | None = None
    """Receipt time of the last accepted sample on the stamps' clock [s]."""
    accepted: int = 0
    rejected: Counter[str] = field(default_factory=Counter)
    ignored_stamps: int = 0
    clock_jumps: int = 0
    last_jump: str = ""
    last_outcome: InputOutcome | None = None
    _run: list[tuple[float, float]] = field(default_factory=list)
    """(stamp, receipt time) of the consecutive samples since a possible backward jump."""
    _admitted: tuple[float, float, str] | None = None
    """The admitted sample's stamp and receipt time, and the jump it completes (or "")."""

    def admit(self, stamp: Any, clock: Any, newest: float | None = None) -> InputOutcome | None:
        """None if the sample stamped ``stamp``, received at ``clock`` (the stamps' clock), may be used.

        Else the refusal: ``bad_stamp``, ``future_stamp`` or ``stale_fix`` (more than ``max_age``
        older than ``newest``, the newest AHRS stamp; counted as rejected), ``stale_stamp``
        (duplicate, out of order, or part of a possible backward jump: counted as ignored).
        """
        self._admitted = None
        try:
            s, c = float(stamp), float(clock)
        except (TypeError, ValueError):
            return self.reject("bad_stamp", "stamp is not a number")
        if not math.isfinite(s):
            return self.reject("bad_stamp", f"stamp {s} is not finite")
        if not math.isfinite(c):
            return self.reject("bad_stamp", f"receipt time {c} is not finite")
        if s - c > self.skew:
            ahead = f"stamp {s:.6f} is {s - c:.6g} s ahead of its receipt time {c:.6f}"
            return self.reject("future_stamp", f"{ahead} (stamp_skew {self.skew:g} s)")
        last, last_clock = self.last_stamp, self.last_clock
        if last is None or last_clock is None or s > last:
            self._run.clear()
            return self._admit(s, c, "", newest)
        if last - s <= self.skew:
            what = "duplicate" if s == last else "out-of-order"
            return self._ignore(f"{what} stamp {s:.6f} ≤ last {last:.6f}")
        offset, last_offset = c - s, last_clock - last
        where = f"(stamp {s:.6f} after {last:.6f})"
        if c < last_clock - self.skew and abs(offset - last_offset) <= self.skew:
            jump = f"{self.name} clock jumped back {last_clock - c:.3f} s with the receipt clock {where}"
            return self._admit(s, c, jump, newest)
        run = self._run
        if run and not (s > run[-1][0] and abs(offset - (run[0][1] - run[0][0])) <= self.skew):
            run.clear()
        run.append((s, c))
        back = run[0][1] - run[0][0] - last_offset
        jump = f"{self.name} clock jumped back {back:.3f} s against the receipt clock {where}"
        if len(run) < self.jump_samples:
            return self._ignore(f"{jump}? {len(run)} of {self.jump_samples} consistent samples")
        return self._admit(s, c, f"{jump}: resumed after {len(run)} consistent samples", newest)

    def _admit(self, s: float, c: float, jump: str, newest: float | None) -> InputOutcome | None:
        """Admit the sample (stamp ``s``, receipt ``c``, the jump it ends) unless it is a stale fix."""
        if newest is not None and newest - s > self.max_age:
            return self.reject(
                "stale_fix",
                f"stamp {s:.3f} s is {newest - s:.3f} s older than the newest AHRS sample, more than "
                f"max_fix_age {self.max_age:g} s",
            )
        self._admitted = (s, c, jump)
        return None

    def _ignore(self, detail: str) -> InputOutcome:
        self.ignored_stamps += 1
        self.last_outcome = InputOutcome(False, "stale_stamp", detail)
        return self.last_outcome

    def reject(self, reason: str, detail: str) -> InputOutcome:
        """Count the sample as rejected for ``reason``; the outcome."""
        self._admitted = None
        out = InputOutcome(False, reason, detail)
        self.rejected[reason] += 1
        self.last_outcome = out
        return out

    def accept(self, stamp: float, received: float) -> InputOutcome:
        """Accept the admitted sample; the outcome is ``clock_jump`` (accepted) when it ends a jump."""
        s, c, jump = self._admitted if self._admitted is not None else (float(stamp), float(received), "")
        self._admitted = None
        self.last_stamp, self.last_clock = s, c
        self.last_received = float(received)
        self.accepted += 1
        out = ACCEPTED
        if jump:
            self._run.clear()
            self.clock_jumps += 1
            self.last_jump = jump
            out = InputOutcome(True, "clock_jump", jump)
        self.last_outcome = out
        return out

    def age(self, now: float) -> float:
        """Seconds since the last accepted sample (inf if none)."""
        return math.inf if self.last_received is None else now - self.last_received

    def fresh(self, now: float) -> bool:
        """The last accepted sample is at most ``timeout`` old (and not from after a clock jump back)."""
        return -self.skew <= self.age(now) <= self.timeout

    def values(self, now: float) -> dict[str, str]:
        """The input's counters and age for ``/diagnostics`` (strings, as ``diagnostic_msgs/KeyValue``)."""
        out = {
            "accepted": str(self.accepted),
            "rejected": str(sum(self.rejected.values())),
            "ignored_stamps": str(self.ignored_stamps),
            "clock_jumps": str(self.clock_jumps),
            "age_s": "never" if self.last_received is None else f"{self.age(now):.3f}",
            "timeout_s": f"{self.timeout:g}",
        }
        if self.last_jump:
            out["last_clock_jump"] = self.last_jump
        out.update({f"rejected_{k}": str(v) for k, v in sorted(self.rejected.items())})
        return out

    def reset(self) -> None:
        """Forget the last sample (stamps, receipt, outcome); the counters stay."""
        self.last_stamp = None
        self.last_received = None
        self.last_clock = None
        self.last_outcome = None
        self._run.clear()
        self._admitted = None


def receipt_clock(stamp: Any, received: float | None, clock: float | None) -> Any:
    """The receipt time on the stamps' clock: ``clock``, else ``received``, else the stamp itself."""
    return clock if clock is not None else received if received is not None else stamp


def last_refusal(s: InputStream) -> str:
    """``"; last sample rejected (<reason>): <detail>"`` when the stream's last sample was refused."""
    last = s.last_outcome
    return "" if last is None or last.accepted else f"; last sample rejected ({last.reason}): {last.detail}"


def finite_vector(x: Any, n: int) -> np.ndarray | None:
    """``x`` as a finite float vector of length n, else None."""
    try:
        a = np.asarray(x, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        return None
    if a.shape != (n,) or not np.isfinite(a).all():
        return None
    return a


def covariance_problem(cov: Any) -> str | None:
    """None if the DVL covariance (3×3 or 9) allows the sample, else why not."""
    if cov is None:
        return None
    try:
        c = np.asarray(cov, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        return "covariance is not numeric"
    if c.shape != (9,):
        return f"covariance must be 3×3 (9 values), got {c.size} values"
    if np.any(np.isnan(c)):
        return "covariance holds NaN"
    if c[0] < 0.0:
        return f"covariance[0] = {c[0]:g} < 0 marks the sample invalid (REP-145)"
    return None
