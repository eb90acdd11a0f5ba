"""Live progress inside a run: after every evaluation, env steps (or updates) done, the rate, the
ETA and the last return. On an interactive terminal with one worker the line is redrawn in place;
otherwise (CI, log files, several workers writing to one terminal) it is one line per evaluation.
The sweep chooses through BENCH_PROGRESS (bar | lines | off), which its worker processes inherit."""
from __future__ import annotations

import os
import sys
import time


def format_duration(seconds: float) -> str:
    seconds = int(seconds)
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"
    return f"{seconds // 60}m{seconds % 60:02d}s"


def counted(n: int, noun: str) -> str:
    """'1 worker', '2 workers': a count with its noun's plural where it needs one."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def progress_mode(workers: int) -> str:
    return "bar" if workers == 1 and sys.stderr.isatty() else "lines"


class Progress:
    def __init__(self, title: str, budget: int, unit: str):
        self.title, self.budget, self.unit = title, budget, unit.replace("_", " ")
        self.mode = os.environ.get("BENCH_PROGRESS", "lines")
        self.start = time.time()

    def update(self, done: int, last_return: float) -> None:
        if self.mode == "off" or done <= 0:
            return
        elapsed = max(time.time() - self.start, 1e-9)
        rate = done / elapsed
        eta = format_duration(max(self.budget - done, 0) / rate)
        line = (f"  {self.title}: {done:,}/{self.budget:,} {self.unit} ({done / self.budget:.0%}), "
                f"{rate:,.0f}/s, ETA {eta}, last return {last_return:.1f}")
        if self.mode == "bar":
            end = "\n" if done >= self.budget else ""
            print(f"\r{line}\033[K", end=end, file=sys.stderr, flush=True)
        else:
            print(line, file=sys.stderr, flush=True)
