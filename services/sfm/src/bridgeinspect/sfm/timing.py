"""Wall-clock time and peak resident memory per pipeline step."""

from __future__ import annotations

import os
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096


def rss_bytes() -> int:
    """Resident memory of this process, bytes (0 where /proc is absent)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * _PAGE
    except OSError:
        return 0


@dataclass
class StepTime:
    step: str
    seconds: float
    peak_memory_bytes: int


@dataclass
class Timings:
    """Steps in the order they ran; a sampler thread records each step's peak RSS every 50 ms."""

    steps: list[StepTime] = field(default_factory=list)

    @contextmanager
    def step(self, name: str) -> Iterator[None]:
        peak = [rss_bytes()]
        stop = threading.Event()

        def sample() -> None:
            while not stop.wait(0.05):
                peak[0] = max(peak[0], rss_bytes())

        t = threading.Thread(target=sample, daemon=True)
        t.start()
        t0 = time.perf_counter()
        try:
            yield
        finally:
            stop.set()
            t.join()
            peak[0] = max(peak[0], rss_bytes())
            self.steps.append(StepTime(name, time.perf_counter() - t0, peak[0]))

    def as_dict(self) -> dict[str, dict[str, float]]:
        out: dict[str, dict[str, float]] = {}
        for s in self.steps:
            d = out.setdefault(s.step, {"seconds": 0.0, "peak_memory_bytes": 0})
            d["seconds"] += s.seconds
            d["peak_memory_bytes"] = max(d["peak_memory_bytes"], s.peak_memory_bytes)
        return out
