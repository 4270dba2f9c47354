"""AASHTO MBEI elements and defect elements the reporter knows, and a bridge's element inventory.

Element numbers and quantity units follow the AASHTO Manual for Bridge Element Inspection (MBEI, 2nd ed. 2019,
with the 2022 interim revisions): girders, caps, walls, abutments and railings are measured in length along the
member, decks and wearing surfaces in area, columns and bearings each. Geometry is local ENU metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
FT = 0.3048  # metres per foot
SQFT = FT * FT
AGENCY_ELEMENT = 0  # an element with no national (NBE/BME) number: listed in the report, never sent to FHWA


@dataclass(frozen=True)
class ElementKind:
    """One AASHTO element: number, name, how it is measured ("length", "area" or "each") and material."""

    number: int
    name: str
    measure: str
    material: str
    parent: int = 0


ELEMENT_KINDS: dict[int, ElementKind] = {k.number: k for k in (
    ElementKind(12, "Reinforced Concrete Deck", "area", "concrete"),
    ElementKind(38, "Reinforced Concrete Slab", "area", "concrete"),
    ElementKind(107, "Steel Open Girder/Beam", "length", "steel"),
    ElementKind(109, "Prestressed Concrete Open Girder/Beam", "length", "concrete"),
    ElementKind(110, "Reinforced Concrete Open Girder/Beam", "length", "concrete"),
    ElementKind(113, "Steel Stringer", "length", "steel"),
    ElementKind(162, "Steel Gusset Plate", "each", "steel"),
    ElementKind(205, "Reinforced Concrete Column", "each", "concrete"),
    ElementKind(210, "Reinforced Concrete Pier Wall", "length", "concrete"),
    ElementKind(215, "Reinforced Concrete Abutment", "length", "concrete"),
    ElementKind(234, "Reinforced Concrete Pier Cap", "length", "concrete"),
    ElementKind(310, "Elastomeric Bearing", "each", "elastomer"),
    ElementKind(311, "Movable Bearing", "each", "steel"),
    ElementKind(313, "Fixed Bearing", "each", "steel"),
    ElementKind(331, "Reinforced Concrete Bridge Railing", "length", "concrete"),
    ElementKind(510, "Wearing Surfaces", "area", "other", parent=12),
    ElementKind(AGENCY_ELEMENT, "Agency element (no NBE number)", "each", "steel"),
)}  # fmt: skip


@dataclass(frozen=True)
class DefectKind:
    """One AASHTO defect element with what each condition state means for it (our paraphrase of the MBEI)."""

    number: int
    name: str
    states: tuple[str, str, str, str]


DEFECT_KINDS: dict[int, DefectKind] = {k.number: k for k in (
    DefectKind(1000, "Corrosion", (
        "None.", "Freckled rust: corrosion of the steel has started.",
        "Section loss is evident, or pack rust, not warranting a structural review.",
        "Warrants a structural review, or section loss that affects strength or serviceability.")),
    DefectKind(1010, "Cracking (steel)", (
        "None.", "Crack arrested (self-arrested, or by arrest holes or doubling plates).",
        "Crack not arrested, not warranting a structural review.",
        "Warrants a structural review.")),
    DefectKind(1020, "Connection", (
        "Connection in place and working as intended.",
        "Loose fasteners, or pack rust without distortion; the connection works as intended.",
        "Missing bolts, rivets or fasteners; broken welds; or pack rust with distortion; not warranting a "
        "structural review.",
        "Warrants a structural review.")),
    DefectKind(1080, "Delamination/Spall/Patched Area", (
        "None.", "Delaminated; spall 1 in. (25 mm) deep or less and 6 in. (150 mm) across or less; sound patch.",
        "Spall deeper than 1 in. or wider than 6 in.; unsound patch; not warranting a structural review.",
        "Warrants a structural review.")),
    DefectKind(1090, "Exposed Rebar", (
        "None.", "Exposed reinforcement without measurable section loss.",
        "Exposed reinforcement with measurable section loss, not warranting a structural review.",
        "Warrants a structural review.")),
    DefectKind(1120, "Efflorescence/Rust Staining", (
        "None.", "Surface white without build-up, or leaching without rust staining.",
        "Heavy build-up, or rust staining.", "Warrants a structural review.")),
    DefectKind(1130, "Cracking (RC and Other)", (
        "Insignificant cracks (narrower than the CS2 limit), or moderate cracks that are sealed.",
        "Unsealed moderate-width cracks (from the CS2 limit to the CS3 limit).",
        "Wide cracks (the CS3 limit or wider).", "Warrants a structural review.")),
)}  # fmt: skip

# Component types (the twin's names and the contract's ComponentType names) to AASHTO element numbers.
TYPE_NUMBERS: dict[str, int] = {
    "deck": 12, "steel_girder": 107, "girder": 107, "concrete_beam": 110, "pier_column": 205, "pier": 205,
    "pier_wall": 210, "abutment": 215, "pier_cap": 234, "bearing": 310, "barrier": 331, "railing": 331,
    "wearing_surface": 510, "gusset_plate": 162, "cross_frame": AGENCY_ELEMENT, "diaphragm": AGENCY_ELEMENT,
}  # fmt: skip
# Parts that are not elements themselves: their findings belong to the member they connect (MBEI: a splice is
# part of its girder; its fasteners are that girder's 1020 connection defect).
CONNECTION_PARTS = ("splice_plate", "bolt", "shear_key")
NOT_INSPECTED = ("ground", "other")


@dataclass
class Element:
    """One member of the inventory, with its oriented box (centre, unit axes as columns, half extents)."""

    element_id: str
    number: int
    name: str
    type: str
    span: int = 0  # one-based; 0 when not in one span
    centre: FloatArray = field(default_factory=lambda: np.zeros(3))
    axes: FloatArray = field(default_factory=lambda: np.eye(3))
    half: FloatArray = field(default_factory=lambda: np.zeros(3))
    area_m2: float = 0.0
    aliases: tuple[str, ...] = ()
    host_id: str = ""  # connection parts: the member they belong to

    @property
    def kind(self) -> ElementKind:
        return ELEMENT_KINDS.get(self.number, ELEMENT_KINDS[AGENCY_ELEMENT])

    @property
    def has_geometry(self) -> bool:
        return bool(np.any(self.half > 0))

    @property
    def order(self) -> FloatArray:
        """Axis indices by decreasing half extent."""
        return np.argsort(-self.half, kind="stable").astype(np.int64)

    @property
    def axis(self) -> FloatArray:
        """Unit direction of the member's length (its longest box axis)."""
        return self.axes[:, int(self.order[0])]

    @property
    def length_m(self) -> float:
        return float(2 * self.half[int(self.order[0])])

    @property
    def plane(self) -> tuple[FloatArray, FloatArray, float, float]:
        """The two longest box axes and their full extents, metres: the face an area element is measured on."""
        i, j = (int(k) for k in self.order[:2])
        return self.axes[:, i], self.axes[:, j], float(2 * self.half[i]), float(2 * self.half[j])

    @property
    def total_si(self) -> float:
        """Total quantity in metres, square metres or each."""
        measure = self.kind.measure
        if measure == "length":
            return self.length_m
        if measure == "area":
            if self.area_m2 > 0:
                return self.area_m2
            _, _, a, b = self.plane
            return a * b
        return 1.0

    def local(self, points: FloatArray) -> FloatArray:
        """ENU points (N,3) to box coordinates measured from the box's minimum corner, metres."""
        return (np.atleast_2d(points) - self.centre) @ self.axes + self.half

    def distance(self, point: FloatArray) -> float:
        """Distance from an ENU point to the box, metres (0 inside)."""
        q = np.abs((np.asarray(point, float) - self.centre) @ self.axes) - self.half
        return float(np.linalg.norm(np.maximum(q, 0.0)))


class Inventory:
    """The bridge's elements by id and alias, with the member each connection part belongs to."""

    def __init__(self, elements: list[Element]) -> None:
        self.elements = [e for e in elements if e.type not in NOT_INSPECTED]
        self._by_id: dict[str, Element] = {}
        for e in self.elements:
            for key in (e.element_id, *e.aliases):
                self._by_id.setdefault(key, e)

    def __contains__(self, element_id: str) -> bool:
        return element_id in self._by_id

    def get(self, element_id: str) -> Element | None:
        return self._by_id.get(element_id)

    @property
    def members(self) -> list[Element]:
        """Elements that carry condition states: every element but connection parts."""
        return [e for e in self.elements if e.type not in CONNECTION_PARTS]

    def member_of(self, element_id: str) -> Element | None:
        """The member a finding on `element_id` is reported on: the element itself, or a part's host."""
        e = self.get(element_id)
        if e is None or e.type not in CONNECTION_PARTS:
            return e
        if e.host_id and e.host_id in self._by_id:
            return self._by_id[e.host_id]
        return self.host_by_geometry(e)

    def host_by_geometry(self, part: Element) -> Element | None:
        """The numbered member whose box is nearest the part's centre (within 0.1 m), girders first."""
        best: tuple[float, int, Element] | None = None
        for e in self.members:
            if not e.has_geometry or e.number == AGENCY_ELEMENT:
                continue
            d = e.distance(part.centre)
            if d > 0.1:
                continue
            rank = 0 if e.kind.measure == "length" and e.number in (107, 109, 110, 113) else 1
            if best is None or (rank, d) < (best[1], best[0]):
                best = (d, rank, e)
        return None if best is None else best[2]

    def nearest_member(self, point: FloatArray, max_distance_m: float = 0.5) -> Element | None:
        """The member whose box is nearest an ENU point, within max_distance_m."""
        found = [(e.distance(point), e.element_id, e) for e in self.members if e.has_geometry]
        found = [f for f in found if f[0] <= max_distance_m]
        return min(found, key=lambda f: (f[0], f[1]))[2] if found else None


def box_from_corners(lo: FloatArray, hi: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Centre, axes and half extents of an axis-aligned ENU box."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return (lo + hi) / 2, np.eye(3), (hi - lo) / 2


def elements_from_ground_truth(doc: dict) -> list[Element]:
    """The element inventory of a twin's ground_truth.json (schema 1): ids, types, numbers, spans, boxes.

    Only the inventory is read, never the defects or bolts. Boxes are the document's ENU axis-aligned boxes,
    exact for a twin whose heading is a multiple of 90 degrees. Connection plates name their host member.
    """
    hosts = {str(c["element_id"]): str(c["host_element_id"]) for c in doc.get("connections", [])}
    out = []
    for e in doc["elements"]:
        if e["type"] in NOT_INSPECTED:
            continue
        number = e.get("aashto_element")
        if number is None:
            number = TYPE_NUMBERS.get(e["type"], AGENCY_ELEMENT)
        centre, axes, half = box_from_corners(e["bbox_min"], e["bbox_max"])
        span = e.get("span")
        eid = str(e["id"])
        out.append(Element(element_id=eid, number=int(number), name=str(e["name"]), type=str(e["type"]),
                           span=0 if span is None else int(span) + 1, centre=centre, axes=axes, half=half,
                           aliases=(str(e["name"]),), host_id=hosts.get(eid, "")))
    return out


def si_to_units(value: float, measure: str, *, us: bool) -> float:
    """A quantity in metres (length), square metres (area) or each, in feet / square feet when us."""
    if not us or measure == "each":
        return value
    return value / (FT if measure == "length" else SQFT)


def unit_name(measure: str, *, us: bool) -> str:
    return {"length": "ft" if us else "m", "area": "ft2" if us else "m2"}.get(measure, "each")
