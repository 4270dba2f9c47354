"""Comparison with a previous inspection of the same bridge: findings matched in 3D by class and position
(one-to-one, nearest first, Hungarian assignment), marked new, unchanged or grown with their growth; and the
change of each element's condition-state quantities and soundness.

Both inspections' positions are local ENU metres of the current report's frame (the caller converts the
previous record's WGS84 positions when the two frames differ).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from .elements import ELEMENT_KINDS, FT, SQFT
from .findings import INCH_MM, Finding

DEFAULT_MATCH_M = 0.5
DEFAULT_GROWTH = 0.2
# Below these absolute changes a size is unchanged whatever the fraction (measurement resolution).
MIN_GROWTH = {"length_m": 0.05, "width_mm": 0.1, "area_m2": 0.002}
# Crack widths are a few pixels across in the images, measured about twice as coarsely as lengths: a width must
# grow WIDTH_FACTOR times the growth fraction to count.
WIDTH_FACTOR = 2.5
# Smallest change of an element's quantity in worse states that counts (SI: metres, square metres, each).
QUANTITY_RESOLUTION = {"length": 0.1, "area": 0.05, "each": 0.5}


@dataclass(frozen=True)
class PriorFinding:
    """A finding of the previous inspection (from its report record)."""

    finding_id: str
    cls: str
    position: np.ndarray
    length_m: float = 0.0
    width_mm: float = 0.0
    area_m2: float = 0.0
    depth_mm: float = 0.0
    condition_state: int = 0
    element_id: str = ""


@dataclass
class Match:
    """What one current finding is relative to the previous inspection."""

    change: str  # "new", "unchanged" or "grown"
    previous_id: str = ""
    growth: dict[str, tuple[float, float]] = field(default_factory=dict)  # size -> (previous, current)


def _sizes(cls: str) -> tuple[str, ...]:
    """Sizes whose growth marks a finding grown. Depth is left out: from photogrammetry it is too noisy to
    tell growth from measurement error (a pin's measured depth still shows in the finding)."""
    if cls == "crack":
        return ("length_m", "width_mm")
    if cls == "missing_bolt":
        return ()
    return ("area_m2", "length_m")


def _relative(name: str, before: float, now: float) -> float:
    """Relative growth of a size as a linear measure (an area by its square root)."""
    if name == "area_m2":
        return float(np.sqrt(now / before) - 1)
    return now / before - 1


def compare_findings(current: list[Finding], previous: list[PriorFinding], *, match_m: float = DEFAULT_MATCH_M,
                     growth_fraction: float = DEFAULT_GROWTH) -> tuple[dict[str, Match], list[str]]:
    """Per current finding id its Match, and the previous ids found in no current finding.

    Two findings can match when their classes agree and their centroids lie within max(match_m, half the
    previous finding's length); a finding grew when a linear size (crack length, the square root of an area,
    the longest extent) rose by more than growth_fraction, or a crack's width by more than WIDTH_FACTOR times
    it, and by more than the measurement resolution MIN_GROWTH. A changed condition state alone shows in the
    element condition changes, not as growth."""
    out = {f.finding_id: Match("new") for f in current}
    used: set[int] = set()
    for cls in sorted({f.cls for f in current} | {p.cls for p in previous}):
        cur = [f for f in current if f.cls == cls]
        prev = [(k, p) for k, p in enumerate(previous) if p.cls == cls]
        if not cur or not prev:
            continue
        a = np.array([f.position for f in cur], float)
        b = np.array([p.position for _, p in prev], float)
        dist = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
        gate = np.array([max(match_m, 0.5 * p.length_m) for _, p in prev])
        cost = np.where(dist <= gate[None, :], dist, 1e6)
        rows, cols = linear_sum_assignment(cost)
        for r, c in zip(rows, cols, strict=True):
            if cost[r, c] >= 1e6:
                continue
            k, p = prev[c]
            used.add(k)
            out[cur[r].finding_id] = _judge(cur[r], p, growth_fraction)
    missing = [p.finding_id for k, p in enumerate(previous) if k not in used]
    return out, missing


def _judge(f: Finding, p: PriorFinding, growth_fraction: float) -> Match:
    grown: dict[str, tuple[float, float]] = {}
    for name in _sizes(f.cls):
        before, now = float(getattr(p, name)), float(getattr(f, name))
        if before <= 0 or now <= 0:
            continue
        needed = growth_fraction * (WIDTH_FACTOR if name == "width_mm" else 1.0)
        if _relative(name, before, now) > needed and now - before > MIN_GROWTH[name]:
            grown[name] = (before, now)
    return Match("grown" if grown else "unchanged", p.finding_id, grown)


def growth_text(growth: dict[str, tuple[float, float]], *, us: bool) -> str:
    """The growth as written in the report, for example "length +0.42 m (+35 %)"."""
    parts = []
    for name, (before, now) in growth.items():
        pct = f" (+{100 * (now - before) / before:.0f} %)" if before > 0 else ""
        delta = now - before
        if name == "length_m":
            parts.append(f"length +{delta / FT:.2f} ft{pct}" if us else f"length +{delta:.2f} m{pct}")
        elif name == "width_mm":
            parts.append(f"width +{delta / INCH_MM:.3f} in{pct}" if us else f"width +{delta:.2f} mm{pct}")
        elif name == "area_m2":
            parts.append(f"area +{delta / SQFT:.2f} ft2{pct}" if us else f"area +{delta:.3f} m2{pct}")
    return ", ".join(parts)


@dataclass(frozen=True)
class ConditionChange:
    """One element's quantities per state (report units) and soundness, before and now."""

    element_id: str
    number: int
    previous: tuple[float, ...]
    current: tuple[float, ...]
    previous_soundness: int
    soundness: int

    growth_fraction: float = DEFAULT_GROWTH

    @property
    def worsened(self) -> bool:
        """True when the quantity in CS2-CS4, CS3-CS4 or CS4 rose by more than growth_fraction of what it was
        (and more than the measurement resolution of the element's unit), or the soundness level rose."""
        resolution = QUANTITY_RESOLUTION[ELEMENT_KINDS.get(self.number, ELEMENT_KINDS[0]).measure]
        for k in (1, 2, 3):
            before, now = sum(self.previous[k:]), sum(self.current[k:])
            if now - before > max(self.growth_fraction * before, resolution):
                return True
        return self.soundness > self.previous_soundness


def compare_conditions(current: dict[str, tuple[int, tuple[float, ...], int]],
                       previous: dict[str, tuple[int, tuple[float, ...], int]], *,
                       growth_fraction: float = DEFAULT_GROWTH) -> list[ConditionChange]:
    """Per element id (number, quantities per state, soundness) now and before, one change per element."""
    zero = (0.0, 0.0, 0.0, 0.0)
    out = []
    for eid in sorted(set(current) | set(previous)):
        n_now, q_now, s_now = current.get(eid, (0, zero, 0))
        n_before, q_before, s_before = previous.get(eid, (n_now, zero, 0))
        out.append(ConditionChange(eid, n_now or n_before, tuple(q_before), tuple(q_now), s_before, s_now,
                                   growth_fraction))
    return out
