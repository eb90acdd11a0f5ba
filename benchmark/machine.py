"""What a measured figure (a throughput, a price) was measured on: one description, shared by
`bench perf` and the cost estimates, so they can tell whether they were made on the same machine."""
from __future__ import annotations

import os
import platform
from pathlib import Path

import torch


def machine() -> str:
    """The CPU model (from /proc/cpuinfo where there is one), core count, OS and torch: what a
    throughput figure was measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        names = [line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                 if line.startswith("model name")]
        cpu = names[0] if names else cpu
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()}, torch {torch.__version__}, 1 thread"
