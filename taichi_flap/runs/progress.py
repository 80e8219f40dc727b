"""The one terminal progress line of a long run (an optimisation's iterations, a study's tasks), on
stderr, apart from the results on stdout: on a terminal the status line is rewritten in place,
otherwise a line is printed when the caller says it should be."""
from __future__ import annotations

import math
import sys


def duration(seconds) -> str:
    """A time left or taken, short: '-' (unknown), '42 s', '3.5 min'."""
    if seconds is None or not math.isfinite(seconds):
        return "-"
    return f"{seconds / 60:.1f} min" if seconds > 90 else f"{seconds:.0f} s"


class ProgressLine:
    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def status(self, line: str, print_it: bool = True):
        """The current status: rewritten in place on a terminal; elsewhere printed when `print_it`."""
        if self.tty:
            self.stream.write("\r\x1b[2K" + line)
        elif print_it:
            self.stream.write(line + "\n")
        self.stream.flush()

    def note(self, text: str):
        """A line that stays (above the status line on a terminal)."""
        self.stream.write(("\r\x1b[2K" if self.tty else "") + text + "\n")
        self.stream.flush()

    def close(self):
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()
