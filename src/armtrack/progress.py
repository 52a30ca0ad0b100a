"""The one progress printer of armtrack's commands: a stage, done / total and an ETA on
stderr, redrawn in place on a terminal, whole lines on a pipe or a file.

Lives at the base so that every layer's long work can report through it (the commands of
:mod:`armtrack.cli`, :mod:`armtrack.experiments.reproduce`); it imports nothing heavy.
"""

from __future__ import annotations

import bisect
import sys
import time
from dataclasses import dataclass, field
from typing import Callable

__all__ = ["Progress", "ProgressView", "clock"]


def clock(seconds: float) -> str:
    """``m:ss``, or ``h:mm:ss`` from an hour on."""
    s = int(round(seconds))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


@dataclass(frozen=True)
class ProgressView:
    """What a line says, handed to the line's ``text`` function.

    Attributes
    ----------
    fraction : float, 0…1
    done, total : int or None (None: the work reports a fraction only)
    stage : str or None, who reported (the stage this line is about)
    elapsed_s : float, since the bar was made [s]
    eta_s : float or None, the time left at the rate of the work done so far in this
        count [s]; None until that rate is known, and at the end
    tty : bool, the line is a frame redrawn on a terminal
    info : dict, what the caller added (``update(..., failed=3)``)
    """

    fraction: float
    done: int | None
    total: int | None
    stage: str | None
    elapsed_s: float
    eta_s: float | None
    tty: bool
    info: dict = field(default_factory=dict)


def percent_text(v: ProgressView) -> str:
    """The default line: ``40% friction step 256/639, ETA 1:52``."""
    pct = f"{100 * v.fraction:5.1f}%" if v.tty else f"{100 * v.fraction:.0f}%"
    where = f" {v.stage}" if v.stage else ""
    counts = f" {v.done}/{v.total}" if v.done is not None and v.total is not None else ""
    eta = f", ETA {clock(v.eta_s)}" if v.eta_s is not None else ""
    return f"{pct}{where}{counts}{eta}"


class Progress:
    """A progress line on ``stream`` (default stderr) for work counted as done / total.

    On a terminal one line is redrawn in place (``\\r``, at most every 0.1 s, at once when
    a stage first reports or the work ends) as ``label [#####.....] text``. On a pipe or a
    file whole lines ``label: text``, never a frame: one when the work starts, one when a
    stage first reports a change (stages that run side by side, as ``reproduce``'s
    studies, each start once; a stage that reports nothing new adds no line), one at every
    tenth of the work, one at the end.

    The ETA is the time left at the rate of the latter half of the work done so far in
    this count: from the report where half of it was done to now. Not since the bar was
    made (compiling kernels, starting a pool, runs stored by an earlier session are not
    work done at this rate), and not since the count's first report either: a slow start
    (``reproduce``'s IK grids, seconds each, before its studies' runs) weighs less as the
    work goes on. The work is the ``fraction`` reported, which a caller may weigh apart
    from the count shown (``reproduce`` weighs each run by its cost); :meth:`update`
    reports ``done / total``. A new count (another total, or ``done`` going back) starts
    again: its tenths, its rate, its end.

    Parameters
    ----------
    label : str, what runs (``reproduce``, ``sweep``, a controller's name)
    delay_s : float
        Show nothing until this long after the bar was made (a short run draws no bar).
    stream : text stream, default ``sys.stderr``
    text : callable ``(ProgressView) -> str``, optional
        The words of a line after the label; default ``40% stage 256/639, ETA 1:52``.
    """

    def __init__(self, label: str, *, delay_s: float = 1.0, stream=None,
                 text: Callable[[ProgressView], str] | None = None):
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.label, self.delay, self.text = label, delay_s, text or percent_text
        self.t0 = time.perf_counter()
        self.shown = False  # something was written
        self.open = False  # a terminal frame is drawn and its line not ended
        self.finished = False  # the current count reached its end
        self._total = None  # the current count's total
        self._done_at: list[float] = []  # the fraction done at each report of the count (none: no count yet)
        self._time_at: list[float] = []  # and the time of each
        self._last = None  # done of the last report
        self._printed = None  # done of the last line written (pipe)
        self._tenth = -1
        self._seen: set[str] = set()
        self._stage: str | None = None
        self._drawn_at = -1.0

    # ------------------------------------------------------------------ reports
    def __call__(self, fraction: float, *, stage: str | None = None, done: int | None = None,
                 total: int | None = None, **info) -> None:
        """Report a ``fraction`` of the work (with ``done`` / ``total`` shown if given)."""
        self._report(min(max(float(fraction), 0.0), 1.0), done, total, stage, info)

    def update(self, done: int, total: int, stage: str | None = None, **info) -> None:
        """Report ``done`` of ``total`` units (``info``: for the ``text`` function)."""
        self._report(min(done / total, 1.0) if total else 1.0, done, total, stage, info)

    def line(self, text: str) -> None:
        """Write a message on a line of its own (ending an open frame first)."""
        self.end()
        self.stream.write(text + "\n")
        self.stream.flush()

    def end(self) -> None:
        """End a frame a stopped run left open, so the next message gets its own line."""
        if self.open:
            self.stream.write("\n")
            self.stream.flush()
            self.open = False

    # ------------------------------------------------------------------ the one rule
    def _report(self, fraction: float, done, total, stage, info) -> None:
        now = time.perf_counter()
        size = total if total is not None else 1.0
        progress = done if done is not None else fraction
        if not self._done_at or size != self._total or progress < self._last:  # a new count
            self._total, self._tenth, self.finished = size, -1, False
            self._done_at, self._time_at = [], []
        self._last = progress
        if not self._done_at or fraction > self._done_at[-1]:
            self._done_at.append(fraction)
            self._time_at.append(now)
        # a stage is announced by the first line that shows it with something new
        new_stage = stage is not None and stage not in self._seen
        if stage is not None:
            self._stage = stage
        if self.finished or (not self.shown and now - self.t0 < self.delay):
            return
        end = fraction >= 1.0
        tenth = int(10 * fraction)
        if self.tty:
            if not end and not new_stage and now - self._drawn_at < 0.1:
                return
        elif not (end or tenth > self._tenth or (new_stage and progress != self._printed)):
            return
        # the rate of the fraction (the work, which the caller may weigh unlike the count)
        # since the last report at or before half of the count's work done so far
        f0 = self._done_at[0]
        i = max(bisect.bisect_right(self._done_at, f0 + (fraction - f0) / 2) - 1, 0)
        f_half, t_half = self._done_at[i], self._time_at[i]
        rate = (fraction - f_half) / (now - t_half) if fraction > f_half and now > t_half else 0.0
        eta = (1.0 - fraction) / rate if rate > 0 and not end else None
        view = ProgressView(fraction, done, total, self._stage, now - self.t0, eta, self.tty, info)
        words = self.text(view)
        if self.tty:
            width = 30
            k = int(round(width * fraction))
            self.stream.write(f"\r{self.label:<12} [{'#' * k}{'.' * (width - k)}] {words}\033[K")
            self._drawn_at, self.open = now, True
            if end:
                self.stream.write("\n")
                self.open = False
        else:
            self.stream.write(f"{self.label}: {words}\n")
            self._printed = progress
        if self._stage is not None:
            self._seen.add(self._stage)
        self._tenth = max(self._tenth, tenth)
        self.shown = True
        self.finished = end
        self.stream.flush()
