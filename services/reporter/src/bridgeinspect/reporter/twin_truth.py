"""The true condition of a digital twin: its ground truth (quality-sim's ground_truth.json, schema 1) read as
findings and put through the same condition-state rules as a report, so a report can be scored against it.

Element ids are the document's integer ids as text (the per-face element_id of the twin's mesh, as the
pipeline's services name them); a missing bolt lies on its connection's plate element and counts on the host
member (the girder of a splice, the cross-frame of a gusset).
"""

from __future__ import annotations

import numpy as np

from .conditions import CrackLimits, ElementState, element_states
from .elements import Inventory, elements_from_ground_truth
from .findings import Finding, outline_length, place_on_members


def true_findings(doc: dict) -> list[Finding]:
    """Every defect and missing bolt of the twin as a finding with its true geometry and sizes."""
    out = []
    for d in doc["defects"]:
        pts = np.asarray(d["points"], float).reshape(-1, 3)
        closed = d["geometry"] == "polygon"
        crack = d["class"] == "crack"
        out.append(Finding(
            source_id=f"defect-{d['id']}", cls=d["class"], position=pts.mean(axis=0), element_id=str(d["element_id"]),
            outline=pts, normal=np.asarray(d["surface_normal"], float),
            length_m=outline_length(pts, closed), area_m2=0.0 if crack else float(d["area_m2"]),
            width_mm=1e3 * float(d["width_m"]) if crack else 0.0,
            depth_mm=1e3 * float(d["depth_m"]) if d["class"] == "spall" else 0.0,
        ))  # fmt: skip
    conns = {c["id"]: c for c in doc.get("connections", [])}
    for b in doc.get("bolts", []):
        if b["present"]:
            continue
        c = conns.get(b["connection_id"], {})
        out.append(Finding(
            source_id=f"bolt-{b['id']}", cls="missing_bolt", position=np.asarray(b["centre"], float),
            element_id=str(c.get("element_id", "")), normal=np.asarray(b["axis"], float),
            width_mm=1e3 * float(b["diameter"]), connection_id=f"connection-{b['connection_id']}",
            source="missing_bolt",
        ))  # fmt: skip
    return out


def true_states(doc: dict, limits: CrackLimits | None = None) -> list[ElementState]:
    """Condition state quantities of every member of the twin from its ground truth (SI units)."""
    inventory = Inventory(elements_from_ground_truth(doc))
    findings = true_findings(doc)
    place_on_members(findings, inventory)
    return element_states(inventory, findings, limits or CrackLimits())


def compare_with_truth(reported: dict[str, list[float]], doc: dict, limits: CrackLimits | None = None) -> list[dict]:
    """Reported quantities per state (element id -> four SI quantities, e.g. a metric BuildReportResponse's
    elements) against the twin's true ones: one row per member with the worst error as a fraction of its total.
    A member the report leaves out counts as reported all in CS1."""
    rows = []
    for t in true_states(doc, limits):
        eid = t.element.element_id
        rep = list(reported.get(eid, [t.total, 0.0, 0.0, 0.0]))
        err = max(abs(a - b) for a, b in zip(rep, t.per_state, strict=True)) / max(t.total, 1e-9)
        rows.append({"element_id": eid, "name": t.element.name, "number": t.element.number,
                     "measure": t.element.kind.measure, "total": t.total, "reported": rep, "true": list(t.per_state),
                     "worst_error_fraction": err})
    return rows
