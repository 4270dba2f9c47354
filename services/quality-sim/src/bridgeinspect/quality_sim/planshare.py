"""A share of a flight plan to fly (issue #15): the photo waypoints over chosen spans of the bridge and/or in chosen
missions, so that a capture of one span of the planned flight keeps the pipeline's demo in its time budget while
flying what the planner planned (missions, 45-degree rows, heading transitions, repair's tie photos).

Pure numpy: positions along the bridge axis in metres from the bridge's start (the twin's bridge frame u).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def span_edges(span_lengths: tuple[float, ...] | list[float]) -> NDArray[np.float64]:
    """(spans + 1,) positions along the axis of the bridge's start, each pier and its end, metres."""
    return np.r_[0.0, np.cumsum(np.asarray(span_lengths, float))]


def over_spans(along_m: NDArray[np.float64], edges: NDArray[np.float64], spans: list[int],
               margin_m: float = 0.0) -> NDArray[np.bool_]:
    """Which positions lie over the 1-based `spans` (the first span open towards the start, the last towards the
    end), each widened by `margin_m` at both ends."""
    u = np.asarray(along_m, float)
    keep = np.zeros(len(u), bool)
    last = len(edges) - 1
    for s in spans:
        lo = -np.inf if s == 1 else edges[s - 1] - margin_m
        hi = np.inf if s == last else edges[s] + margin_m
        keep |= (u >= lo) & (u <= hi)
    return keep


def share_mask(along_m: NDArray[np.float64], missions: list[str], edges: NDArray[np.float64], *,
               spans: list[int], mission_ids: list[str], margin_m: float = 0.0,
               surfaces: list[int] | None = None, surface_of: list[int] | None = None) -> NDArray[np.bool_]:
    """Photo waypoints in the share: over one of `spans`, in one of `mission_ids` and on one of `surfaces`
    (`surface_of`: each waypoint's); an empty choice allows any."""
    keep = np.ones(len(missions), bool)
    if spans:
        keep &= over_spans(along_m, edges, spans, margin_m)
    if mission_ids:
        keep &= np.isin(np.asarray(missions, dtype=object), list(mission_ids))
    if surfaces:
        keep &= np.isin(np.asarray(surface_of, dtype=np.int64), list(surfaces))
    return keep
