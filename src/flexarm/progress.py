"""A small progress display on standard error, for long runs, sweeps and ``flexarm reproduce``.

On a terminal it redraws one line (``[3/8] soft  t = 4.20 / 10 s  42%``); when standard error is a file
or a pipe (CI, logs) it prints a line only every ``log_every`` seconds of wall time and at the end, so logs
stay short.  Nothing is printed when ``enabled`` is false.
"""

from __future__ import annotations

import sys
import time


class Progress:
    """Progress of ``total`` units of work (runs, or seconds of simulated time).

    Parameters
    ----------
    total : float
        Amount of work at completion (e.g. the number of runs, or t_end in s).
    label : str
        Text shown before the counter.
    unit : str
        Unit of ``total`` shown after the counter (e.g. ``"runs"``, ``"s"``).
    stream : file-like, optional
        Where to write (default ``sys.stderr``).
    enabled : bool
        False silences the display.
    log_every : float
        Minimum wall time between lines when ``stream`` is not a terminal (s).
    """

    def __init__(self, total: float, label: str = "", unit: str = "", stream=None, enabled: bool = True,
                 log_every: float = 5.0):
        self.total = float(total)
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.log_every = log_every
        self.done = 0.0
        self.start = time.perf_counter()
        self._last = -float("inf")
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._note = ""

    def text(self) -> str:
        """The current progress line (without line ending)."""
        frac = self.done / self.total if self.total > 0 else 1.0
        elapsed = time.perf_counter() - self.start
        eta = elapsed * (1 - frac) / frac if 0 < frac < 1 else 0.0
        count = (f"{self.done:.0f}/{self.total:.0f}" if float(self.total).is_integer() and float(self.done).is_integer()
                 else f"{self.done:.3g}/{self.total:.3g}")
        tail = f" {self._note}" if self._note else ""
        eta_text = f", ~{eta:.0f} s left" if 0 < frac < 1 and elapsed > 1 else ""
        return f"{self.label} {count} {self.unit} {100 * frac:3.0f}% ({elapsed:.1f} s{eta_text}){tail}".strip()

    def update(self, done: float | None = None, advance: float = 0.0, note: str | None = None) -> None:
        """Set the amount done (or ``advance`` it) and redraw when due."""
        self.done = float(done) if done is not None else self.done + advance
        if note is not None:
            self._note = note
        if not self.enabled:
            return
        now = time.perf_counter()
        if self._tty:
            if now - self._last >= 0.1:
                self.stream.write("\r\033[K" + self.text())
                self.stream.flush()
                self._last = now
        elif now - self._last >= self.log_every:
            self.stream.write(self.text() + "\n")
            self.stream.flush()
            self._last = now

    def close(self, note: str | None = None) -> None:
        """Print the final line."""
        if note is not None:
            self._note = note
        if self.enabled:
            self.stream.write(("\r\033[K" if self._tty else "") + self.text() + "\n")
            self.stream.flush()

    def clear(self) -> None:
        """Remove the progress line from a terminal without a final line (e.g. before a one-line message)."""
        if self.enabled and self._tty:
            self.stream.write("\r\033[K")
            self.stream.flush()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
