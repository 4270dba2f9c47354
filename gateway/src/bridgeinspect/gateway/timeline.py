"""A bridge's inspections side by side (seed 002: the 4D timeline, each capture analysed against the previous
one), with every finding marked new, unchanged or grown.

Findings are the inspection's missing bolts (bolt-tda), 3D defects (mapper) and pins. A finding matches the
nearest finding of the same class in the previous inspection within a class tolerance (a hole stays where it
is; a defect's centroid moves as it grows); a match whose size (defect area or length, pin condition state)
grew by more than `GROWTH` is "grown", else "unchanged"; no match is "new". The previous inspection is the one
the inspection names (previous_inspection), else the one before it in time.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.gateway import records
from bridgeinspect.gateway.inventory import inventory, read_json_object
from bridgeinspect.gateway.resources import GatewayContext, get_bridge_doc
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

GROWTH = 0.10  # relative size increase that counts as grown
TOLERANCE_M = {"missing_bolt": 0.025, "anomaly": 0.025, "pin": 0.05}
DEFECT_TOLERANCE_M = 0.25


@dataclass(frozen=True)
class Finding:
    """One finding: id, kind (missing_bolt, anomaly, defect, pin), class, ENU position (m) and size."""

    finding_id: str
    kind: str
    object_class: str
    position: tuple[float, float, float]
    size: float = 0.0


def compare(current: list[Finding], previous: list[Finding]) -> list[dict[str, Any]]:
    """Each current finding with its change and the previous finding it matched (greedy, nearest first)."""
    pairs = []
    for i, f in enumerate(current):
        for j, g in enumerate(previous):
            if f.kind == g.kind and f.object_class == g.object_class:
                d = float(np.linalg.norm(np.subtract(f.position, g.position)))
                if d <= TOLERANCE_M.get(f.kind, DEFECT_TOLERANCE_M):
                    pairs.append((d, i, j))
    pairs.sort()
    matched: dict[int, tuple[int, float]] = {}
    used: set[int] = set()
    for d, i, j in pairs:
        if i not in matched and j not in used:
            matched[i] = (j, d)
            used.add(j)
    out = []
    for i, f in enumerate(current):
        entry: dict[str, Any] = {"finding_id": f.finding_id, "kind": f.kind, "object_class": f.object_class,
                                 "position": list(f.position), "size": f.size}
        if i not in matched:
            entry["change"] = "new"
        else:
            j, d = matched[i]
            g = previous[j]
            grown = g.size > 0 and f.size > g.size * (1 + GROWTH)
            entry.update(change="grown" if grown else "unchanged", previous_finding_id=g.finding_id,
                         moved_m=d, previous_size=g.size)
        out.append(entry)
    return out


def _vec(d: dict[str, Any]) -> tuple[float, float, float]:
    return float(d.get("x", 0.0)), float(d.get("y", 0.0)), float(d.get("z", 0.0))


def findings_of(ctx: GatewayContext, inspection: str) -> list[Finding]:
    """The findings an inspection's artifacts and pins hold."""
    inv = inventory(ctx, inspection)
    out: list[Finding] = []
    bolts = read_json_object(ctx, inv.first("missing_bolts"))
    for kind, key in (("missing_bolt", "missing_bolts"), ("anomaly", "anomalies")):
        for h in bolts.get(key, []):
            out.append(Finding(str(h.get("missing_bolt_id", "")), kind, "OBJECT_CLASS_MISSING_BOLT",
                               _vec(h.get("position_enu", {})), float(h.get("hole_diameter_mm", 0.0)) / 1000))
    defects = read_json_object(ctx, inv.first("defects_3d"))
    for d in defects.get("defects", []):
        size = float(d.get("area_m2", 0.0)) or float(d.get("length_m", 0.0))
        out.append(Finding(str(d.get("defect_id", "")), "defect", str(d.get("object_class", "")),
                           _vec(d.get("centroid_enu", {})), size))
    for name in records.child_names(ctx.store, inspection, "pins"):
        pin = records.load(ctx.store, gw.Pin, name)
        if pin is not None:
            out.append(Finding(name.rsplit("/", 1)[-1], "pin", common_pb2.ObjectClass.Name(pin.object_class),
                               (pin.position_enu.x, pin.position_enu.y, pin.position_enu.z),
                               float(pin.condition_state)))
    return out


def bridge_timeline(ctx: GatewayContext, tenant: str, bridge: str) -> dict[str, Any]:
    """Every inspection of a bridge in time order with its findings and their changes."""
    get_bridge_doc(ctx, tenant, bridge)
    inspections = [i for i in (records.load(ctx.store, gw.Inspection, n)
                               for n in records.child_names(ctx.store, bridge, "inspections")) if i is not None]

    def when(i: gw.Inspection) -> tuple[int, int]:
        t = i.inspection_time if i.HasField("inspection_time") else i.create_time
        return t.seconds, t.nanos

    inspections.sort(key=when)
    found = {i.name: findings_of(ctx, i.name) for i in inspections}
    columns = []
    for k, insp in enumerate(inspections):
        previous = insp.previous_inspection if insp.previous_inspection in found else (
            inspections[k - 1].name if k else "")
        marked = compare(found[insp.name], found.get(previous, []))
        counts = {c: sum(1 for m in marked if m["change"] == c) for c in ("new", "unchanged", "grown")}
        t = insp.inspection_time if insp.HasField("inspection_time") else insp.create_time
        columns.append({"inspection": insp.name, "display_name": insp.display_name, "time": t.ToJsonString(),
                        "state": gw.InspectionState.Name(insp.state), "previous_inspection": previous,
                        "findings": marked, "counts": counts})
    return {"bridge": bridge, "inspections": columns}
