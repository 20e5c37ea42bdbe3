"""The progress line of a long render, on stderr.

On a terminal one line is rewritten in place (carriage return); into a file or
a pipe (CI logs) each frame gets a plain line, as a log should read.
"""
from __future__ import annotations

import sys
import time


def duration(seconds: float) -> str:
    seconds = max(0, round(seconds))
    hours, rest = divmod(seconds, 3600)
    return f"{hours}:{rest // 60:02d}:{rest % 60:02d}" if hours else f"{rest // 60}:{rest % 60:02d}"


class Progress:
    def __init__(self, total: int, first: int = 0, stream=None):
        self.stream = stream or sys.stderr
        self.tty = self.stream.isatty()
        self.total = total
        self.first = first
        self.start = time.perf_counter()
        self.steps = 0
        self.sim_seconds = 0.0
        self._width = 0

    def frame(self, index: int, steps: int, sim_seconds: float):
        """Frame `index` is written; it took `steps` steps in `sim_seconds` of simulation."""
        self.steps += steps
        self.sim_seconds += sim_seconds
        done = index + 1 - self.first
        elapsed = time.perf_counter() - self.start
        rate = f"{self.steps / self.sim_seconds:.1f} steps/s" if self.steps else "- steps/s"
        left = (self.total - index - 1) * elapsed / done
        line = f"frame {index + 1}/{self.total}  {rate}  {elapsed / done:.2f} s/frame  {duration(left)} left"
        if self.tty:
            self.stream.write("\r" + line.ljust(self._width))
            self._width = len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self):
        if self.tty and self._width:
            self.stream.write("\n")
            self.stream.flush()
