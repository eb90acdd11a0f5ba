"""What a measured figure (a throughput, a price) was measured on: one description, shared by
`bench perf` and the cost estimates, so they can tell whether they were made on the same machine."""
from __future__ import annotations

import os
import platform
from pathlib import Path

import torch


def cpu_model(cpuinfo: str) -> str | None:
    """The first processor's model name with its family and model numbers. A VM may name its CPU
    only by brand ("AMD EPYC" for a Zen 1 and a Zen 5 alike, whose matrix products run at ~28 and
    51-62 GFLOP/s), so the numbers are what keep one's runs and prices from standing for the other's."""
    fields: dict[str, str] = {}
    for line in cpuinfo.splitlines():
        if not line.strip():
            if fields:
                break  # the first processor's block is enough
            continue
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    name = fields.get("model name")
    if name is None:
        return None
    numbers = [f"{label} {fields[key]}" for key, label in (("cpu family", "family"), ("model", "model"))
               if key in fields]
    return f"{name} ({', '.join(numbers)})" if numbers else name


def machine() -> str:
    """The CPU model (from /proc/cpuinfo where there is one), core count, OS and torch: what a
    throughput figure was measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        cpu = cpu_model(Path("/proc/cpuinfo").read_text()) or cpu
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, {platform.system()}, torch {torch.__version__}, 1 thread"
