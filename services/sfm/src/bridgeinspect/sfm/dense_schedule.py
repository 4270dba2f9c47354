"""Which stereo pairs CPU dense computes, and the depth maps each reference view collects from them.

One SGBM pair yields a depth map for both of its views (the matcher runs in both directions for the left-right
check anyway), so a pair two reference views both chose is matched once instead of twice."""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence

import numpy as np


def pair_plan(refs: Sequence[int], neighbors: Mapping[int, Sequence[int]], share: bool = True,
              ) -> dict[tuple[int, int], tuple[int, ...]]:
    """The pairs to match and the reference views that want each one's depth map, in a fixed order. With `share`,
    unordered pairs (a < b), a pair both views chose wanted by both; without, one (reference, source) pair per
    choice, wanted by its reference alone (the matching before pairs were shared). Ordered by view, so the views a
    pair serves are finished early and few views hold maps at once."""
    if not share:
        return {(r, s): (r,) for r in sorted(refs) for s in neighbors[r]}
    plan: dict[tuple[int, int], list[int]] = {}
    for r in refs:
        for s in neighbors[r]:
            plan.setdefault((min(r, s), max(r, s)), []).append(r)
    return {k: tuple(sorted(plan[k])) for k in sorted(plan)}


class DepthSlots:
    """Each reference view's source depth maps as the pairs finish (from any thread); a view is ready once every
    source has answered, and its maps come out in its own source order, so fusion does not depend on timing."""

    def __init__(self, sources: Mapping[int, Sequence[int]]) -> None:
        self._sources = {v: list(s) for v, s in sources.items()}
        self._got: dict[int, dict[int, tuple[np.ndarray, float] | None]] = {v: {} for v in sources}
        self._lock = threading.Lock()

    def put(self, view: int, source: int, depth: np.ndarray | None, weight: float) -> bool:
        """Store one source's answer (None: the pair gave nothing); True when this completed the view."""
        with self._lock:
            got = self._got[view]
            got[source] = None if depth is None else (depth, weight)
            return len(got) == len(self._sources[view])

    def take(self, view: int) -> tuple[list[np.ndarray], list[float]]:
        """The view's maps and weights in source order, released from the store."""
        with self._lock:
            got = self._got.pop(view)
        kept = [pair for s in self._sources[view] if (pair := got[s]) is not None]
        return [m for m, _ in kept], [w for _, w in kept]
