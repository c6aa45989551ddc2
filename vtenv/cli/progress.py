"""The progress bar of ``vtenv simulate`` (tqdm, as ``vtenv sweep`` and SB3's training use)."""

from __future__ import annotations

import shutil
import sys

#: One line: label, 30 characters of bar, percentage, simulated and wall time with the estimate.
BAR_FORMAT = (
    "{desc} [{bar:30}] {percentage:5.1f}% ({n:.1f} of {total:g} s simulated, {elapsed}, "
    "~{remaining} left)"
)


class ProgressBar:
    """A tqdm bar for ``Simulation.run(progress=...)`` on a terminal.

    Drawn on ``stream`` (stderr) only when it is a terminal and ``enabled``, and only once the
    run has taken ``delay`` s of wall time (short runs stay silent); redrawn at most 10 times a
    second. :meth:`close` ends the line. Called as ``bar(done, total)`` in simulated seconds.
    """

    def __init__(self, label: str, stream=None, enabled: bool = True, delay: float = 1.0):
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = enabled and bool(isatty and isatty())
        self.label = label
        self.delay = delay
        self._bar = None

    def __call__(self, done: float, total: float) -> None:
        if not self.enabled or total <= 0:
            return
        if self._bar is None:
            from tqdm import tqdm

            # the terminal's size, 80 x 24 where it reports none (tqdm would draw nothing)
            self._bar = tqdm(
                ncols=shutil.get_terminal_size().columns,
                nrows=shutil.get_terminal_size().lines,
                total=total,
                desc=self.label,
                file=self.stream,
                delay=self.delay,
                mininterval=0.1,
                ascii=".#",
                bar_format=BAR_FORMAT,
            )
        self._bar.update(min(max(done, 0.0), total) - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
