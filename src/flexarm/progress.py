"""Progress of long work on standard error: runs, their phases, sweeps and ``flexarm reproduce``.

On a terminal the line is drawn by tqdm (``[3/8] soft t = 4.2/10 s  42% |████      | [00:03<00:04]``); when
standard error is a file or a pipe (CI, logs) a plain line is printed only every ``log_every`` seconds of
wall time and at the end, so logs stay short.  ``delay`` shows nothing at all for work that ends sooner
(a phase that takes less than a second or two needs no progress).  Nothing is printed when ``enabled`` is
false.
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
    delay : float
        Show nothing until this much wall time has passed (s); work that ends sooner prints nothing, not even
        the final line.
    """

    def __init__(self, total: float, label: str = "", unit: str = "", stream=None, enabled: bool = True,
                 log_every: float = 5.0, delay: float = 0.0):
        self.total = float(total)
        self.label = label
        self.unit = unit
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.log_every = log_every
        self.delay = delay
        self.done = 0.0
        self.start = time.perf_counter()
        self._last = self.start + max(delay - log_every, 0.0)  # the first plain line: after max(delay, log_every)
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._note = ""
        self._bar = None
        self._shown = False
        self._origin = None  # (wall time, amount done) of the first report: the rate is measured from there
        if enabled and self._tty:
            self._bar = _tqdm_bar(self)

    def remaining(self) -> float | None:
        """Estimated wall time left (s), or None while there is no rate to go by.

        The rate is measured from the first report on, not from the start: what comes before the first
        report (a kernel's compilation, building the model) is no measure of how fast the work itself goes,
        so a first run that compiles for a minute does not promise an hour."""
        if self._origin is None or not 0 < self.done < self.total:
            return None
        since, done0 = time.perf_counter() - self._origin[0], self._origin[1]
        if self.done <= done0 or since <= 0:
            return None
        return since * (self.total - self.done) / (self.done - done0)

    def text(self) -> str:
        """The current progress line (without line ending)."""
        frac = self.done / self.total if self.total > 0 else 1.0
        elapsed = time.perf_counter() - self.start
        count = (f"{self.done:.0f}/{self.total:.0f}" if float(self.total).is_integer() and float(self.done).is_integer()
                 else f"{self.done:.3g}/{self.total:.3g}")
        tail = f" {self._note}" if self._note else ""
        eta = self.remaining()
        eta_text = f", ~{eta:.0f} s left" if eta is not None and elapsed > 1 else ""
        return f"{self.label} {count} {self.unit} {100 * frac:3.0f}% ({elapsed:.1f} s{eta_text}){tail}".strip()

    def update(self, done: float | None = None, advance: float = 0.0, note: str | None = None) -> None:
        """Set the amount done (or ``advance`` it) and redraw when due."""
        self.done = float(done) if done is not None else self.done + advance
        if self._origin is None:
            self._origin = (time.perf_counter(), self.done)
        if note is not None:
            self._note = note
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.n = min(self.done, self.total) if self.total > 0 else self.done
            if note is not None:
                self._bar.set_postfix_str(note, refresh=False)
            self._bar.refresh() if self._bar.n >= self.total else self._bar.update(0)
            return
        now = time.perf_counter()
        if now - self._last >= self.log_every:
            self.stream.write(self.text() + "\n")
            self.stream.flush()
            self._last = now
            self._shown = True

    def clear(self) -> None:
        """Remove the progress line from a terminal without a final line (e.g. before a one-line message)."""
        if self._bar is not None:
            self._bar.leave = False
            self._bar.close()
            self._bar = None

    def close(self, note: str | None = None) -> None:
        """Print the final line (unless the work ended within ``delay``)."""
        if note is not None:
            self._note = note
        if not self.enabled:
            return
        if self._bar is not None:
            self.update()
            if time.perf_counter() - self.start < self.delay:
                self._bar.leave = False
            self._bar.close()
            self._bar = None
            return
        if self._shown or time.perf_counter() - self.start >= self.delay:
            self.stream.write(self.text() + "\n")
            self.stream.flush()

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        if exc and exc[0] is not None:
            self.clear()  # an error or Ctrl-C: its one-line message follows, no final progress line
            return
        self.close()


def _tqdm_bar(progress: Progress):
    """A tqdm bar for ``progress`` on its terminal stream (tqdm draws, resizes and rate-limits the line); the
    time left is :meth:`Progress.remaining` (tqdm's own would count the time before the first report)."""
    from tqdm import tqdm

    class _Bar(tqdm):
        @property
        def format_dict(self):
            d = super().format_dict
            left = progress.remaining()
            d["left"] = "?" if left is None else self.format_interval(left)
            return d

    integral = float(progress.total).is_integer() and progress.unit in ("runs", "sections", "figures", "")
    counter = "{n:.0f}/{total:.0f}" if integral else "{n:.3g}/{total:.3g}"
    return _Bar(total=progress.total, desc=progress.label, unit=progress.unit, file=progress.stream,
                delay=progress.delay, mininterval=0.1, dynamic_ncols=True, leave=True,
                bar_format="{desc} " + counter + " {unit} {percentage:3.0f}% |{bar}| [{elapsed}<{left}]{postfix}")


class Phase:
    """A phase of unknown progress (a derivation, a compile): elapsed time against an estimate, drawn from
    a background thread while the work runs in this one.

    On a terminal a tqdm bar fills towards the estimate (never past 99 % before the end); elsewhere one line
    at the start (with the estimate) and one at the end (with the time taken).  Use as a context manager.
    """

    def __init__(self, what: str, estimate_s: float, stream=None, enabled: bool = True):
        self.what = what
        self.estimate = max(float(estimate_s), 1.0)
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self._stop = None
        self._thread = None
        self._bar = None

    def __enter__(self) -> "Phase":
        import threading

        self.start = time.perf_counter()
        if not self.enabled:
            return self
        tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.stream.write(f"flexarm: {self.what} (about {duration_text(self.estimate)})\n")
        self.stream.flush()
        if tty:
            from tqdm import tqdm

            self._bar = tqdm(total=self.estimate, desc="  elapsed", file=self.stream, leave=False,
                             bar_format="{desc} {elapsed} of ~" + duration_text(self.estimate) + " |{bar}|")
            self._stop = threading.Event()

            def tick():
                while not self._stop.wait(0.5):
                    self._bar.n = min(time.perf_counter() - self.start, 0.99 * self.estimate)
                    self._bar.refresh()

            self._thread = threading.Thread(target=tick, daemon=True)
            self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._bar.close()
        if self.enabled and exc[0] is None:
            self.stream.write(f"flexarm: done in {duration_text(time.perf_counter() - self.start)}\n")
            self.stream.flush()


def duration_text(seconds: float) -> str:
    """A duration as people read it: ``40 s``, ``12 min``, ``2.5 h``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.0f} min" if seconds < 5400 else f"{seconds / 3600:.1f} h"


#: Time of the SymPy derivation of the equations for n = 5 modes (s), as the CPU time of one fresh derivation
#: (the wall time of an idle machine; a busy one takes longer); each further mode about 1.45 times that.
#: Measured 2026-12-24 (load ~3 on 2 shared cores): n = 5 11.9 s CPU (25 s wall), n = 6 17.3 s CPU (37 s wall).
DERIVATION_N5_S = 12.0
#: Growth of the derivation time per further mode (n = 6 over n = 5, the measurement above).
DERIVATION_GROWTH = 1.45


#: The Jacobian module's derivation (the exact linearization, ``lin_n<N>.py``, which ``flexarm derive`` writes after
#: the equations) over the equations' own: ``flexarm derive --n 5`` on a fresh cache, 2026-12-24 (load ~5 on 2
#: shared cores): the equations written after 10.2 s, the Jacobians 23.6 s later (35.5 s wall, 18.8 s CPU in all).
JACOBIANS_OVER_EQUATIONS = 2.3


def derivation_estimate_s(n: int, jacobians: bool = False) -> float:
    """Rough wall time (s) of deriving the equations for ``n`` modes (for the message before it starts); with
    ``jacobians``, also their Jacobian module, as ``flexarm derive`` does (a run derives only the equations)."""
    equations = DERIVATION_N5_S * DERIVATION_GROWTH ** (n - 5)
    return equations * (1.0 + JACOBIANS_OVER_EQUATIONS) if jacobians else equations
