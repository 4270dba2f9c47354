"""The report as one object every format renders (PDF, XLSX, HTML, JSON), and its JSON record, which a later
inspection of the same bridge reads back to compare with.

Quantities are kept in SI in the states and converted to the report's units (`Report.us`) by `quantity_rows`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

import numpy as np

from .comparison import ConditionChange, Match, PriorFinding
from .conditions import CrackLimits, ElementState
from .elements import DEFECT_KINDS, si_to_units, unit_name
from .fhwa import FhwaRow
from .findings import CLASS_NAMES, Finding, size_text

RECORD_VERSION = 1
SOUNDNESS_NAMES = {1: "I", 2: "II", 3: "III", 4: "IV"}
CHANGE_NAMES = {"new": "new", "unchanged": "unchanged", "grown": "grown"}


@dataclass
class ReportPhoto:
    """One cropped photo of a finding."""

    image_id: str
    jpeg: bytes
    gsd_mm_per_px: float
    angle_deg: float


@dataclass
class ReportImage:
    """A page image: an orthoview with the findings drawn, or a schematic view."""

    title: str
    png: bytes
    caption: str = ""


@dataclass
class Comparison:
    """What the comparison with the previous inspection found."""

    previous_inspection: str
    matches: dict[str, Match]
    not_found: list[str]
    changes: list[ConditionChange]


@dataclass
class Report:
    """Everything a report shows."""

    inspection: str
    bridge: dict[str, Any]
    inspection_info: dict[str, Any]
    us: bool
    findings: list[Finding]
    states: list[ElementState]
    fhwa_rows: list[FhwaRow]
    limits: CrackLimits
    generated: datetime
    photos: dict[str, list[ReportPhoto]] = field(default_factory=dict)
    viewer_urls: dict[str, str] = field(default_factory=dict)
    images: list[ReportImage] = field(default_factory=list)
    comparison: Comparison | None = None
    appendix: dict[str, dict] = field(default_factory=dict)  # "flight_plan_quality", "sfm_quality"
    warnings: list[str] = field(default_factory=list)
    frame_origin: tuple[float, float, float] | None = None  # WGS84 origin of the local ENU frame

    def size(self, f: Finding) -> str:
        return size_text(f, us=self.us)

    def change(self, f: Finding) -> Match | None:
        return None if self.comparison is None else self.comparison.matches.get(f.finding_id)

    def element_name(self, element_id: str) -> str:
        for s in self.states:
            if s.element.element_id == element_id:
                return s.element.name
        return element_id or "-"

    def element_of(self, f: Finding) -> ElementState | None:
        return next((s for s in self.states if s.element.element_id == f.element_id), None)

    def defect_number(self, f: Finding) -> int:
        s = self.element_of(f)
        if s is None:
            return 0
        return next((d.number for d in s.defects if (f.finding_id or f.source_id) in d.finding_ids), 0)

    def quantity_rows(self) -> list[dict[str, Any]]:
        """The element condition table in report units: one row per member, its defect rows after it."""
        rows = []
        for s in self.states:
            m = s.element.kind.measure
            unit = unit_name(m, us=self.us)
            rows.append({"level": 0, "element_id": s.element.element_id, "number": s.element.number,
                         "name": s.element.name, "span": s.element.span, "unit": unit,
                         "total": si_to_units(s.total, m, us=self.us),
                         "cs": [si_to_units(q, m, us=self.us) for q in s.per_state],
                         "soundness": SOUNDNESS_NAMES[s.soundness]})
            for d in s.defects:
                rows.append({"level": 1, "element_id": s.element.element_id, "number": d.number, "name": d.name,
                             "span": s.element.span, "unit": unit,
                             "total": si_to_units(sum(d.per_state), m, us=self.us),
                             "cs": [si_to_units(q, m, us=self.us) for q in d.per_state], "soundness": "",
                             "findings": list(d.finding_ids)})
        return rows

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for f in self.findings:
            out[f.cls] = out.get(f.cls, 0) + 1
        return out


def finding_record(f: Finding, r: Report) -> dict[str, object]:
    m = r.change(f)
    return {
        "finding_id": f.finding_id, "source_id": f.source_id, "source": f.source, "class": f.cls,
        "class_name": CLASS_NAMES.get(f.cls, f.cls), "element_id": f.element_id, "part_id": f.part_id,
        "element_name": r.element_name(f.element_id), "defect_element": r.defect_number(f),
        "span": state.element.span if (state := r.element_of(f)) is not None else 0,
        "position_enu": [round(float(x), 4) for x in f.position],
        "position_wgs84": None if f.wgs84 is None else dict(zip(("latitude_deg", "longitude_deg", "altitude_m"),
                                                                (float(x) for x in f.wgs84), strict=True)),
        "length_m": f.length_m, "area_m2": f.area_m2, "width_mm": f.width_mm, "depth_mm": f.depth_mm,
        "size_text": r.size(f), "condition_state": f.condition_state, "confidence": round(f.confidence, 4),
        "connection_id": f.connection_id, "note": f.note, "reviewed_by": f.reviewed_by,
        "photos": [p.image_id for p in r.photos.get(f.finding_id, [])], "viewer_url": r.viewer_urls.get(f.finding_id, ""),
        "change": m.change if m else "", "previous_finding_id": m.previous_id if m else "",
    }  # fmt: skip


def to_record(r: Report) -> dict[str, object]:
    """The report as JSON: every finding and table; a later inspection compares with it (`read_record`)."""
    states = [{"element_id": s.element.element_id, "number": s.element.number, "name": s.element.name,
               "span": s.element.span, "measure": s.element.kind.measure, "total_si": s.total,
               "per_state_si": list(s.per_state), "soundness": s.soundness,
               "defects": [{"number": d.number, "name": d.name, "per_state_si": list(d.per_state),
                            "finding_ids": list(d.finding_ids)} for d in s.defects]} for s in r.states]  # fmt: skip
    out: dict[str, object] = {
        "record_version": RECORD_VERSION, "inspection": r.inspection, "bridge": r.bridge,
        "inspection_info": r.inspection_info, "units": "us_customary" if r.us else "metric",
        "generated": r.generated.isoformat(), "frame_origin_wgs84": r.frame_origin,
        "crack_width_limits_mm": {"cs2_min_mm": r.limits.cs2_min_mm, "cs3_min_mm": r.limits.cs3_min_mm},
        "findings": [finding_record(f, r) for f in r.findings], "elements": states,
        "element_table": r.quantity_rows(),
        "fhwa_totals": [{"element": row.number, "parent": row.parent, "total": row.total, "cs": list(row.cs)}
                        for row in r.fhwa_rows],
        "defect_elements": {str(k): {"name": v.name, "states": list(v.states)} for k, v in DEFECT_KINDS.items()},
        "appendix": r.appendix, "warnings": r.warnings,
    }  # fmt: skip
    if r.comparison is not None:
        c = r.comparison
        out["comparison"] = {"previous_inspection": c.previous_inspection, "not_found_previous_ids": c.not_found,
                             "elements": [{"element_id": ch.element_id, "number": ch.number,
                                           "previous": list(ch.previous), "current": list(ch.current),
                                           "previous_soundness": ch.previous_soundness, "soundness": ch.soundness,
                                           "worsened": ch.worsened} for ch in c.changes]}  # fmt: skip
    return out


def read_record(doc: dict, to_enu: Callable[[np.ndarray], np.ndarray] | None = None) -> tuple[list[PriorFinding], dict[str, tuple[int, tuple[float, ...], int]], dict]:
    """Findings, per-member (number, SI quantities per state, soundness) and bridge of a report record.

    to_enu: maps (N,3) latitude, longitude, height to the current frame's ENU; None keeps the record's ENU."""
    if doc.get("record_version") != RECORD_VERSION:
        raise ValueError(f"record_version {doc.get('record_version')!r} is not {RECORD_VERSION}")
    prior = []
    for f in doc["findings"]:
        pos = np.asarray(f["position_enu"], float)
        geo = f.get("position_wgs84")
        if to_enu is not None and geo:
            pos = to_enu(np.array([[geo["latitude_deg"], geo["longitude_deg"], geo["altitude_m"]]]))[0]
        prior.append(PriorFinding(f["finding_id"], f["class"], pos, float(f["length_m"]), float(f["width_mm"]),
                                  float(f["area_m2"]), float(f["depth_mm"]), int(f["condition_state"]),
                                  f["element_id"]))
    elements = {e["element_id"]: (int(e["number"]), tuple(float(q) for q in e["per_state_si"]), int(e["soundness"]))
                for e in doc["elements"]}
    return prior, elements, dict(doc.get("bridge", {}))


def state_tuples(states: list[ElementState]) -> dict[str, tuple[int, tuple[float, ...], int]]:
    """Per member id its (number, SI quantities per state, soundness), as `read_record` returns them."""
    return {s.element.element_id: (s.element.number, tuple(s.per_state), s.soundness) for s in states}
