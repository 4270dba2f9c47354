"""The report as an Excel workbook (openpyxl), one sheet per form (seed 002: "several excel sheets with
hyperlinks that directly connect to the 3D location in the viewer"): Identification, Element conditions, FHWA
totals, Findings (with viewer and photo hyperlinks), Damage photographs (the photos embedded), Comparison.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import Any

from openpyxl import Workbook
from openpyxl.drawing.image import Image as XlImage
from openpyxl.styles import Alignment, Font, PatternFill
from openpyxl.utils import get_column_letter
from openpyxl.worksheet.worksheet import Worksheet
from PIL import Image

from .comparison import growth_text
from .document import Report
from .elements import DEFECT_KINDS, ELEMENT_KINDS
from .findings import CLASS_NAMES

HEAD_FILL = PatternFill("solid", fgColor="DDE3EA")
PHOTO_PX = 260


def _sheet(wb: Workbook, title: str, head: list[str], rows: Sequence[Sequence[object]], widths: list[int],
           ) -> Worksheet:
    ws = wb.create_sheet(title)
    ws.append(head)
    for cell in ws[1]:
        cell.font = Font(bold=True)
        cell.fill = HEAD_FILL
    for row in rows:
        ws.append(row)
    for k, w in enumerate(widths, start=1):
        ws.column_dimensions[get_column_letter(k)].width = w
    ws.freeze_panes = "A2"
    return ws


def render_xlsx(r: Report, photo_links: dict[str, list[str]] | None = None) -> bytes:
    """The workbook; photo_links: per finding id the links to its stored photos (relative to the workbook),
    the first linked from the Findings sheet."""
    wb = Workbook()
    wb.remove(wb.active)
    b, i = r.bridge, r.inspection_info
    ident: list[list[Any]] = [["Bridge ID", b.get("bridge_id")], ["Bridge name", b.get("name")], ["Road name", b.get("road_name")],
             ["Jurisdiction", b.get("jurisdiction")], ["Bridge code", b.get("bridge_code")],
             ["FHWA state code", b.get("state_code")], ["Spans", b.get("span_count")], ["Year built", b.get("year_built")],
             ["Start point (lat, lon)", ", ".join(f"{x:.6f}" for x in b["start_point"][:2]) if b.get("start_point") else ""],
             ["End point (lat, lon)", ", ".join(f"{x:.6f}" for x in b["end_point"][:2]) if b.get("end_point") else ""],
             ["Inspection", r.inspection], ["Inspection type", i.get("type_name")], ["Inspection date", i.get("time_text")],
             ["Inspectors", ", ".join(i.get("inspectors") or [])], ["Conditions", i.get("conditions")],
             ["Remarks", i.get("remarks")], ["Units", "US customary" if r.us else "metric"],
             ["Generated", r.generated.isoformat()]]  # fmt: skip
    _sheet(wb, "Identification", ["Field", "Value"], [[k, "" if v is None else v] for k, v in ident], [24, 70])

    rows = []
    for row in r.quantity_rows():
        rows.append([row["element_id"], row["number"] or "", ("    " if row["level"] else "") + str(row["name"]),
                     row["span"] or "", row["unit"], round(float(row["total"]), 3),
                     *[round(float(q), 3) for q in row["cs"]], row["soundness"]])
    _sheet(wb, "Element conditions", ["Element id", "Element #", "Member / defect", "Span", "Unit", "Total",
                                      "CS1", "CS2", "CS3", "CS4", "MLIT"], rows, [11, 10, 40, 6, 6, 10, 10, 10, 10, 10, 6])
    fh = []
    for fr in r.fhwa_rows:
        name = DEFECT_KINDS[fr.number].name if fr.number in DEFECT_KINDS else ELEMENT_KINDS[fr.number].name
        fh.append([fr.number, fr.parent or "", name, fr.total, *fr.cs])
    _sheet(wb, "FHWA totals", ["EN", "EPN", "Name", "TOTALQTY", "CS1", "CS2", "CS3", "CS4"], fh,
           [8, 8, 36, 11, 9, 9, 9, 9])

    frows = []
    for f in r.findings:
        m = r.change(f)
        e = r.element_of(f)
        frows.append([f.finding_id, CLASS_NAMES.get(f.cls, f.cls), r.element_name(f.element_id), f.element_id,
                      (e.element.span if e else 0) or "", r.defect_number(f) or "",
                      f.wgs84[0] if f.wgs84 else "", f.wgs84[1] if f.wgs84 else "", r.size(f), f.condition_state,
                      round(f.confidence, 3), f.reviewed_by, m.change if m else "", m.previous_id if m else "",
                      growth_text(m.growth, us=r.us) if m else "", f.note, "", ""])
    ws = _sheet(wb, "Findings", ["Finding", "Class", "Member", "Element id", "Span", "Defect #", "Latitude",
                                 "Longitude", "Size", "CS", "Confidence", "Reviewed by", "Change", "Previous",
                                 "Growth", "Note", "Viewer", "Photos"], frows,
                [9, 14, 28, 10, 6, 9, 12, 12, 34, 5, 10, 14, 10, 10, 24, 24, 10, 10])
    for k, f in enumerate(r.findings, start=2):
        url = r.viewer_urls.get(f.finding_id)
        if url:
            c = ws.cell(row=k, column=17, value="open in 3D")
            c.hyperlink = url
            c.style = "Hyperlink"
        links = (photo_links or {}).get(f.finding_id) or []
        if links:
            c = ws.cell(row=k, column=18, value=f"{len(links)} photo(s)")
            c.hyperlink = links[0]
            c.style = "Hyperlink"

    ws = _sheet(wb, "Damage photographs", ["Finding", "Member", "Damage type", "Damage level", "Size", "Memo",
                                           "Photo 1", "Photo 2"], [], [9, 26, 14, 12, 30, 24, 38, 38])
    line = 2
    for f in r.findings:
        ws.append([f.finding_id, r.element_name(f.element_id), CLASS_NAMES.get(f.cls, f.cls), f"CS{f.condition_state}",
                   r.size(f), f.note])
        for k in range(1, 7):
            ws.cell(row=line, column=k).alignment = Alignment(vertical="top", wrap_text=True)
        photos = r.photos.get(f.finding_id, [])[:2]
        height_px = 40
        for j, p in enumerate(photos):
            im = Image.open(io.BytesIO(p.jpeg))
            scale = PHOTO_PX / max(im.width, im.height)
            xl = XlImage(io.BytesIO(p.jpeg))
            xl.width, xl.height = int(im.width * scale), int(im.height * scale)
            ws.add_image(xl, f"{get_column_letter(7 + j)}{line}")
            height_px = max(height_px, xl.height + 6)
        ws.row_dimensions[line].height = height_px * 0.75  # points
        line += 1

    if r.comparison is not None:
        c = r.comparison
        crows = [[ch.element_id, ch.number, r.element_name(ch.element_id), *[round(q, 3) for q in ch.previous],
                  *[round(q, 3) for q in ch.current], ch.previous_soundness, ch.soundness, "yes" if ch.worsened else ""]
                 for ch in c.changes]
        _sheet(wb, "Comparison", ["Element id", "Element #", "Member", "CS1 before (SI)", "CS2 before", "CS3 before",
                                  "CS4 before", "CS1 now (SI)", "CS2 now", "CS3 now", "CS4 now", "MLIT before",
                                  "MLIT now", "Worsened"], crows, [11, 10, 28] + [11] * 11)
    buf = io.BytesIO()
    wb.save(buf)
    return buf.getvalue()
