"""From findings and the inventory to the report: confidence filter, pins, members, WGS84 positions, report
order, condition states, FHWA totals, comparison and viewer links. No storage, no gRPC; photos and page images
are added by the caller.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any
from urllib.parse import urlencode

import numpy as np

from .comparison import DEFAULT_GROWTH, DEFAULT_MATCH_M, PriorFinding, compare_conditions, compare_findings
from .conditions import CrackLimits, element_states
from .document import Comparison, Report, state_tuples
from .elements import FloatArray, Inventory
from .fhwa import element_totals
from .findings import Finding, PinEdit, apply_pins, place_on_members, report_order


@dataclass
class Prior:
    """The previous inspection: its name, findings (current ENU frame) and per-member states."""

    inspection: str
    findings: list[PriorFinding]
    states: dict[str, tuple[int, tuple[float, ...], int]]


@dataclass
class ReportInputs:
    """Everything the report is built from, as library values."""

    inspection: str
    bridge: dict[str, Any]
    inspection_info: dict[str, Any]
    inventory: Inventory
    findings: list[Finding]
    pins: list[PinEdit] = field(default_factory=list)
    limits: CrackLimits = field(default_factory=CrackLimits)
    us: bool = False
    min_confidence: float = 0.5
    to_wgs84: Callable[[FloatArray], FloatArray] | None = None  # (N,3) ENU -> (N,3) lat, lon, h
    frame_origin: tuple[float, float, float] | None = None
    axis: FloatArray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    viewer_base_url: str = ""
    prior: Prior | None = None
    match_m: float = DEFAULT_MATCH_M
    growth_fraction: float = DEFAULT_GROWTH
    appendix: dict[str, dict] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def viewer_url(base: str, inspection: str, f: Finding) -> str:
    """Hyperlink to the finding's 3D location: the viewer base URL with inspection, finding and ENU query."""
    if not base:
        return ""
    x, y, z = (round(float(v), 3) for v in f.position)
    query = urlencode({"inspection": inspection, "finding": f.finding_id, "x": x, "y": y, "z": z})
    return f"{base}{'&' if '?' in base else '?'}{query}"


def assemble(inp: ReportInputs, now: datetime) -> Report:
    """The report without photos and page images."""
    warnings = list(inp.warnings)
    pinned = {p.finding_ref for p in inp.pins if p.finding_ref}
    kept = [f for f in inp.findings if f.confidence >= inp.min_confidence or f.source_id in pinned]
    if len(kept) < len(inp.findings):
        warnings.append(f"{len(inp.findings) - len(kept)} finding(s) below min_confidence {inp.min_confidence:g} "
                        "left out")
    findings, pin_warnings = apply_pins(kept, inp.pins)
    warnings += pin_warnings
    warnings += place_on_members(findings, inp.inventory)
    if inp.to_wgs84 is not None and findings:
        missing = [f for f in findings if f.wgs84 is None]
        if missing:
            geo = inp.to_wgs84(np.array([f.position for f in missing]))
            for f, g in zip(missing, geo, strict=True):
                f.wgs84 = (float(g[0]), float(g[1]), float(g[2]))
    findings = report_order(findings, inp.inventory, inp.axis)
    states = element_states(inp.inventory, findings, inp.limits)
    if not inp.inventory.members:
        warnings.append("no element inventory: condition states need elements with AASHTO numbers and bounds")
    rows, _ = element_totals(states)
    report = Report(inspection=inp.inspection, bridge=inp.bridge, inspection_info=inp.inspection_info, us=inp.us,
                    findings=findings, states=states, fhwa_rows=rows, limits=inp.limits, generated=now,
                    appendix=inp.appendix, warnings=warnings, frame_origin=inp.frame_origin)
    report.viewer_urls = {f.finding_id: url for f in findings if (url := viewer_url(inp.viewer_base_url, inp.inspection, f))}
    if inp.prior is not None:
        matches, not_found = compare_findings(findings, inp.prior.findings, match_m=inp.match_m,
                                              growth_fraction=inp.growth_fraction)
        changes = compare_conditions(state_tuples(states), inp.prior.states, growth_fraction=inp.growth_fraction)
        report.comparison = Comparison(inp.prior.inspection, matches, not_found, changes)
    return report
