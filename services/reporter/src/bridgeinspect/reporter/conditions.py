"""Condition states (AASHTO MBEI CS1-CS4) of findings and element quantities, and MLIT soundness per member.

Rules per defect element (README, "Condition states"): 1130 RC cracking by width against the crack-width limits;
1080 spalls by depth (25 mm, 1 in.) and extent (150 mm, 6 in.); 1020 a missing fastener is CS3; 1000 steel
corrosion is CS2 (freckled rust) unless a section loss depth is measured (CS3); 1120 efflorescence CS2, rust
staining on concrete CS3; 1090 exposed rebar CS2 (section loss is not measurable from images); 1010 a crack in
steel is CS3 (not known to be arrested). A pin's condition state replaces the rule's.

Quantities, in the element's measure: a defect on a linear member affects the length of its footprint along
the member (at least 0.3 m, 1 ft; a connection defect the length of the connection's plates); on an area
element its footprint area (a crack a band 0.3 m wide, 1 ft); a member counted each goes whole to its worst
state. Where defects overlap, the worst state wins, so CS1 + CS2 + CS3 + CS4 equals the total quantity.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import LineString, Point, Polygon, box
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from .elements import DEFECT_KINDS, Element, Inventory
from .findings import Finding

MIN_LINEAR_M = 0.3048  # 1 ft: the least length of a member a defect affects
CRACK_BAND_M = 0.3048  # 1 ft: the width of deck area a crack affects
SPALL_CS3_DEPTH_MM = 25.4  # 1 in.
SPALL_CS3_EXTENT_MM = 152.4  # 6 in.


@dataclass(frozen=True)
class CrackLimits:
    """RC crack widths, millimetres: below cs2_min_mm is CS1, from cs3_min_mm CS3 (MBEI 1130: 0.012 in, 0.05 in)."""

    cs2_min_mm: float = 0.3
    cs3_min_mm: float = 1.3


def defect_number(cls: str, material: str) -> int:
    """The AASHTO defect element of a finding class on a member of this material."""
    steel = material == "steel"
    if cls == "missing_bolt":
        return 1020
    if cls == "crack":
        return 1010 if steel else 1130
    if cls == "corrosion":
        return 1000 if steel or material == "elastomer" else 1120
    return {"spall": 1080, "exposed_rebar": 1090, "efflorescence": 1120}[cls]


def finding_state(f: Finding, number: int, limits: CrackLimits) -> int:
    """Condition state 1-4 of one finding by the rules above; a pin's state wins."""
    if f.condition_state:
        return f.condition_state
    if number == 1130:
        if f.width_mm >= limits.cs3_min_mm:
            return 3
        return 2 if f.width_mm >= limits.cs2_min_mm else 1
    if number == 1080:
        deep = f.depth_mm > SPALL_CS3_DEPTH_MM
        wide = f.length_m * 1e3 > SPALL_CS3_EXTENT_MM
        return 3 if deep or wide else 2
    if number in (1020, 1010):
        return 3
    if number == 1000:
        return 3 if f.depth_mm > 0 else 2
    if number == 1120:
        return 3 if f.cls == "corrosion" else 2
    return 2  # 1090: exposed, no measurable section loss


@dataclass
class DefectState:
    """Quantities of one defect element of a member per condition state (SI), and its findings."""

    number: int
    per_state: list[float] = field(default_factory=lambda: [0.0] * 4)
    finding_ids: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return DEFECT_KINDS[self.number].name


@dataclass
class ElementState:
    """A member's total quantity and its quantities per condition state (SI), defect elements, soundness."""

    element: Element
    total: float
    per_state: list[float]
    defects: list[DefectState]
    soundness: int  # MLIT I-IV as 1-4


def _interval(f: Finding, e: Element, connection_extent: dict[str, tuple[float, float]]) -> tuple[float, float]:
    """Interval along a linear member that a finding affects, metres from the member's start."""
    if f.cls == "missing_bolt" and f.part_id in connection_extent:
        a, b = connection_extent[f.part_id]
    else:
        pts = f.outline if len(f.outline) else f.position[None, :]
        s = e.local(pts)[:, int(e.order[0])]
        a, b = float(s.min()), float(s.max())
    if b - a < MIN_LINEAR_M:
        mid = (a + b) / 2
        a, b = mid - MIN_LINEAR_M / 2, mid + MIN_LINEAR_M / 2
    length = e.length_m
    a, b = max(a, 0.0), min(b, length)
    if b - a < MIN_LINEAR_M and length >= MIN_LINEAR_M:  # a footprint at a member's end still affects 1 ft
        a, b = (0.0, MIN_LINEAR_M) if a <= 0.0 else (length - MIN_LINEAR_M, length)
    return a, b


def _footprint(f: Finding, e: Element) -> BaseGeometry:
    """Area of an area element that a finding affects, in the element's face (u, v) coordinates (metres)."""
    i, j = (int(k) for k in e.order[:2])
    pts = f.outline if len(f.outline) else f.position[None, :]
    local = e.local(pts)
    uv = local[:, [i, j]]
    if f.cls == "crack" or len(uv) < 3:
        geom = LineString(uv) if len(uv) >= 2 else Point(uv[0])
        return geom.buffer(CRACK_BAND_M / 2)
    poly = Polygon(uv)
    return poly if poly.is_valid else poly.buffer(0)


def _union_length(intervals: Iterable[tuple[float, float]]) -> float:
    total, end = 0.0, -np.inf
    for a, b in sorted(intervals):
        if b <= end:
            continue
        total += b - max(a, end)
        end = b
    return total


def _split_by_state(items: list[tuple[int, object]], e: Element) -> list[float]:
    """Quantity per state (index 0-3) of geometries tagged with states, worst state winning overlaps."""
    measure = e.kind.measure
    out = [0.0] * 4
    if measure == "each":
        worst = max((s for s, _ in items), default=0)
        if worst:
            out[worst - 1] = 1.0
        return out
    if measure == "length":
        covered: list[tuple[float, float]] = []
        for state in (4, 3, 2, 1):
            mine = [g for s, g in items if s == state]
            before = _union_length(covered)
            covered += mine  # type: ignore[arg-type]
            out[state - 1] = _union_length(covered) - before
        return out
    _, _, a, b = e.plane
    face = box(0.0, 0.0, a, b)
    scale = e.total_si / (a * b) if a * b > 0 else 1.0  # a given area_m2 scales the face's footprints
    covered_geom = None
    for state in (4, 3, 2, 1):
        mine = [g for s, g in items if s == state]
        if not mine:
            continue
        geom = unary_union(mine).intersection(face)
        if covered_geom is not None:
            geom = geom.difference(covered_geom)
        out[state - 1] = geom.area * scale
        covered_geom = geom if covered_geom is None else unary_union([covered_geom, geom])
    return out


def element_states(inventory: Inventory, findings: list[Finding], limits: CrackLimits,
                   connection_extent: dict[str, tuple[float, float]] | None = None) -> list[ElementState]:
    """Condition state quantities of every member of the inventory (SI units), and each finding's state.

    connection_extent: per connection part id, the interval its plates cover along the host member (metres
    from the member's start), the quantity a connection defect affects. Sets each finding's condition_state
    to the state it counts in (its pin's, or the rule's)."""
    extent = connection_extent if connection_extent is not None else connection_extents(inventory)
    by_member: dict[str, list[Finding]] = {}
    for f in findings:
        by_member.setdefault(f.element_id, []).append(f)
    out = []
    for e in inventory.members:
        total = e.total_si if e.has_geometry or e.kind.measure == "each" else 0.0
        tagged: dict[int, list[tuple[int, object]]] = {}
        defects: dict[int, DefectState] = {}
        for f in by_member.get(e.element_id, []):
            number = defect_number(f.cls, e.kind.material)
            f.condition_state = finding_state(f, number, limits)
            if e.kind.measure == "length" and e.has_geometry:
                geom: object = _interval(f, e, extent)
            elif e.kind.measure == "area" and e.has_geometry:
                geom = _footprint(f, e)
            else:
                geom = None
            tagged.setdefault(number, []).append((f.condition_state, geom))
            defects.setdefault(number, DefectState(number)).finding_ids.append(f.finding_id or f.source_id)
        if total > 0:
            for number, items in tagged.items():
                defects[number].per_state = _split_by_state(items, e)
            per = _split_by_state([item for items in tagged.values() for item in items], e)
            per[0] = max(total - sum(per[1:]), 0.0)
        else:
            per = [0.0] * 4
        worst = max((s for items in tagged.values() for s, _ in items), default=1)
        out.append(ElementState(e, total, per, [defects[n] for n in sorted(defects)], soundness(worst)))
    # report order: by span (whole-bridge members last), national elements by number, agency elements after
    return sorted(out, key=lambda s: (s.element.span or 99, s.element.number == 0, s.element.number, s.element.name))


def connection_extents(inventory: Inventory) -> dict[str, tuple[float, float]]:
    """Interval along its host member that each connection part's box covers, metres from the host's start."""
    out = {}
    for part in inventory.elements:
        host = inventory.member_of(part.element_id)
        if host is None or host is part or not part.has_geometry or host.kind.measure != "length":
            continue
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        pts = part.centre + (corners * part.half) @ part.axes.T
        s = host.local(pts)[:, int(host.order[0])]
        out[part.element_id] = (float(s.min()), float(s.max()))
    return out


def soundness(worst_state: int) -> int:
    """MLIT soundness level (1-4 for I-IV) of a member from the worst condition state of its findings.

    Our mapping, the system's proposal for the inspector's judgement: no defect beyond CS1 is I (sound), CS2
    II (preventive maintenance), CS3 III (early action), CS4 IV (emergency action)."""
    return int(min(max(worst_state, 1), 4))
