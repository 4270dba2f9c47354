"""Findings of a report: mapped defects, missing bolts and inspector pins, on their members, in report order.

A finding keeps its geometry in local ENU metres and its sizes in SI (metres, square metres, millimetres);
`size_text` writes them in the report's units. Pins confirm, correct, add or reject findings (seed 002: the
inspector verifies the detections and adds the missing ones in the viewer).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .elements import FT, SQFT, FloatArray, Inventory

CLASSES = ("crack", "spall", "exposed_rebar", "efflorescence", "corrosion", "missing_bolt")
CLASS_NAMES = {"crack": "Crack", "spall": "Spall", "exposed_rebar": "Exposed rebar",
               "efflorescence": "Efflorescence", "corrosion": "Corrosion", "missing_bolt": "Missing bolt"}
INCH_MM = 25.4


@dataclass
class Finding:
    """One finding; geometry in local ENU metres, sizes in SI."""

    source_id: str
    cls: str
    position: FloatArray
    element_id: str = ""  # the member it is reported on (a connection part's host)
    part_id: str = ""  # the element the source named, when that was a connection part
    outline: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    normal: FloatArray | None = None
    length_m: float = 0.0
    area_m2: float = 0.0
    width_mm: float = 0.0
    depth_mm: float = 0.0
    confidence: float = 1.0
    image_ids: tuple[str, ...] = ()
    connection_id: str = ""
    source: str = "defect"  # "defect", "missing_bolt" or "pin"
    condition_state: int = 0  # 0: from the rules (conditions.finding_state)
    note: str = ""
    reviewed_by: str = ""
    properties: dict[str, str] = field(default_factory=dict)
    wgs84: tuple[float, float, float] | None = None  # latitude deg, longitude deg, ellipsoidal height m
    finding_id: str = ""


@dataclass(frozen=True)
class PinEdit:
    """What one pin does: action "confirm", "correct", "add" or "reject"; zero/empty fields change nothing."""

    pin_id: str
    action: str
    finding_ref: str = ""
    cls: str = ""
    position: FloatArray | None = None
    element_id: str = ""
    condition_state: int = 0
    length_m: float = 0.0
    width_mm: float = 0.0
    area_m2: float = 0.0
    depth_mm: float = 0.0
    note: str = ""
    inspector: str = ""
    image_id: str = ""
    properties: dict[str, str] = field(default_factory=dict)


def apply_pins(findings: list[Finding], pins: list[PinEdit]) -> tuple[list[Finding], list[str]]:
    """Findings after the pins, and warnings naming the rejected ones. Unknown refs are the caller's check."""
    by_id = {f.source_id: f for f in findings}
    rejected: set[str] = set()
    added: list[Finding] = []
    for p in pins:
        who = p.inspector or p.pin_id
        if p.action == "add":
            assert p.position is not None
            added.append(Finding(
                source_id=p.pin_id, cls=p.cls, position=np.asarray(p.position, float), element_id=p.element_id,
                length_m=p.length_m, width_mm=p.width_mm, area_m2=p.area_m2, depth_mm=p.depth_mm, confidence=1.0,
                image_ids=(p.image_id,) if p.image_id else (), source="pin", condition_state=p.condition_state,
                note=p.note, reviewed_by=who, properties=dict(p.properties),
            ))  # fmt: skip
            continue
        f = by_id[p.finding_ref]
        if p.action == "reject":
            rejected.add(f.source_id)
            continue
        changes: dict[str, object] = {"confidence": 1.0, "reviewed_by": who}
        if p.action == "correct":
            for name in ("cls", "element_id", "condition_state", "length_m", "width_mm", "area_m2", "depth_mm"):
                value = getattr(p, name)
                if value:
                    changes[name] = value
            if p.position is not None:
                changes["position"] = np.asarray(p.position, float)
        if p.note:
            changes["note"] = f"{f.note}; {p.note}" if f.note else p.note
        if p.properties:
            changes["properties"] = {**f.properties, **p.properties}
        by_id[f.source_id] = replace(f, **changes)  # type: ignore[arg-type]
    kept = [by_id[f.source_id] for f in findings if f.source_id not in rejected]
    warnings = [f"{len(rejected)} finding(s) rejected by inspector pins: {', '.join(sorted(rejected))}"] if rejected else []
    return kept + added, warnings


def place_on_members(findings: list[Finding], inventory: Inventory) -> list[str]:
    """Set each finding's member (a connection part's host; the nearest member when none is named).

    Returns warnings for findings left on no member. Unknown element ids are the caller's check."""
    warnings = []
    for f in findings:
        named = f.element_id
        member = inventory.member_of(named) if named else inventory.nearest_member(f.position)
        if member is None:
            if inventory.elements:
                warnings.append(f"{f.source_id}: on no element of the inventory (nearest more than 0.5 m away)")
            continue
        if named and member.element_id != named:
            f.part_id = named
        f.element_id = member.element_id
    return warnings


def report_order(findings: list[Finding], inventory: Inventory, axis: FloatArray) -> list[Finding]:
    """Findings by span, element, class and position along the bridge axis; ids F-001, F-002, ... assigned."""

    def key(f: Finding) -> tuple:
        e = inventory.get(f.element_id)
        span = e.span if e is not None else 0
        return (span or 999, f.element_id, CLASSES.index(f.cls) if f.cls in CLASSES else 99,
                float(np.dot(f.position, axis)), f.source_id)

    ordered = sorted(findings, key=key)
    width = max(3, len(str(len(ordered))))
    for i, f in enumerate(ordered, start=1):
        f.finding_id = f"F-{i:0{width}d}"
    return ordered


def size_text(f: Finding, *, us: bool) -> str:
    """The finding's size as written in the report, in metric or US customary units."""

    def length(m: float) -> str:
        return f"{m / FT:.1f} ft" if us else f"{m:.2f} m"

    def small(mm: float) -> str:
        return f"{mm / INCH_MM:.3f} in" if us else f"{mm:.1f} mm"

    def area(m2: float) -> str:
        return f"{m2 / SQFT:.2f} ft2" if us else f"{m2:.3f} m2"

    if f.cls == "missing_bolt":
        hole = f"hole {small(f.width_mm)} across" if f.width_mm > 0 else "open hole"
        where = f" in {f.connection_id}" if f.connection_id else ""
        return f"missing bolt, {hole}{where}"
    if f.cls == "crack":
        text = f"{length(f.length_m)} long"
        return text + (f", {small(f.width_mm)} wide" if f.width_mm > 0 else "")
    parts = [area(f.area_m2)] if f.area_m2 > 0 else []
    if f.length_m > 0:
        parts.append(f"{length(f.length_m)} across")
    if f.depth_mm > 0:
        parts.append(f"{small(f.depth_mm)} deep")
    return ", ".join(parts) or "size not measured"


def outline_length(points: FloatArray, closed: bool) -> float:
    """Length of a polyline, or the longest extent (diameter) of a closed outline, metres."""
    p = np.asarray(points, float).reshape(-1, 3)
    if len(p) < 2:
        return 0.0
    if not closed:
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())
    d = p[:, None, :] - p[None, :, :]
    return float(np.sqrt((d**2).sum(-1)).max())


def polygon_area(points: FloatArray) -> float:
    """Area of a planar 3D polygon, square metres (half the norm of the vector area)."""
    p = np.asarray(points, float).reshape(-1, 3)
    if len(p) < 3:
        return 0.0
    return float(0.5 * np.linalg.norm(np.cross(p, np.roll(p, -1, axis=0)).sum(axis=0)))
