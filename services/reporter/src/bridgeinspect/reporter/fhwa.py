"""FHWA element data: element and defect-element totals per AASHTO number in whole US customary units, the
XML file states submit to FHWA, its schema check and a parser for round trips.

Record fields after FHWA's Specification for the National Bridge Inventory Bridge Elements (SNBIBE, 2014) with
the tag names of the 25 July 2014 revision: STATE (NBI item 1, three digits), STRUCNUM (NBI item 8, 15
characters), EN (element number), EPN (parent element number; 0 for a top-level element), TOTALQTY and CS1-CS4
(whole feet, square feet or each; CS1 + CS2 + CS3 + CS4 = TOTALQTY). The schema (schemas/fhwa_element_data.xsd)
is ours, written from that field list.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np
from lxml import etree

from .conditions import ElementState
from .elements import AGENCY_ELEMENT, si_to_units

ROOT = "FHWAED"
RECORD = "FHWAE"
FIELDS = ("STATE", "STRUCNUM", "EN", "EPN", "TOTALQTY", "CS1", "CS2", "CS3", "CS4")


@dataclass(frozen=True)
class FhwaRow:
    """One record: element (or defect element under its parent) with whole-unit quantities."""

    number: int
    parent: int
    total: int
    cs: tuple[int, int, int, int]


def whole_units(values: list[float]) -> list[int]:
    """Round to whole numbers keeping the rounded sum equal to the rounded total (largest remainder)."""
    v = np.maximum(np.asarray(values, float), 0.0)
    target = int(round(float(v.sum())))
    low = np.floor(v).astype(int)
    short = target - int(low.sum())
    order = np.argsort(-(v - low), kind="stable")
    for k in order[: max(short, 0)]:
        low[k] += 1
    return [int(x) for x in low]


def element_totals(states: list[ElementState]) -> tuple[list[FhwaRow], dict[int, tuple[float, list[float]]]]:
    """FHWA rows per element number and per (element, defect) number, and the unrounded US customary sums.

    Agency elements (no national number) are left out, as FHWA takes only national elements."""
    sums: dict[tuple[int, int], list[float]] = {}
    totals: dict[int, float] = {}
    for s in states:
        n = s.element.number
        if n == AGENCY_ELEMENT or s.total <= 0:
            continue
        measure = s.element.kind.measure
        conv = [si_to_units(q, measure, us=True) for q in s.per_state]
        totals[n] = totals.get(n, 0.0) + si_to_units(s.total, measure, us=True)
        acc = sums.setdefault((n, 0), [0.0] * 4)
        for k in range(4):
            acc[k] += conv[k]
        for d in s.defects:
            dacc = sums.setdefault((d.number, n), [0.0] * 4)
            for k in range(4):
                dacc[k] += si_to_units(d.per_state[k], measure, us=True)
    rows = []
    exact: dict[int, tuple[float, list[float]]] = {}
    for (number, parent), q in sorted(sums.items(), key=lambda kv: (kv[0][1] or kv[0][0], kv[0][1] != 0, kv[0][0])):
        if parent == 0:
            exact[number] = (totals[number], q)
            q = [max(totals[number] - sum(q[1:]), 0.0), *q[1:]]
        cs = whole_units(q)
        rows.append(FhwaRow(number, parent, sum(cs), (cs[0], cs[1], cs[2], cs[3])))
    return rows, exact


def to_xml(rows: list[FhwaRow], *, state: str, structure_number: str) -> bytes:
    """The element data file: one FHWAE record per row."""
    root = etree.Element(ROOT)
    strucnum = structure_number.rjust(15)
    for r in rows:
        rec = etree.SubElement(root, RECORD)
        for name, value in zip(FIELDS, (state, strucnum, r.number, r.parent, r.total, *r.cs), strict=True):
            etree.SubElement(rec, name).text = str(value)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


@lru_cache(maxsize=1)
def schema() -> etree.XMLSchema:
    text = resources.files("bridgeinspect.reporter").joinpath("schemas/fhwa_element_data.xsd").read_bytes()
    return etree.XMLSchema(etree.fromstring(text))


def validate(data: bytes) -> list[str]:
    """Schema violations of an element data file (empty when valid), plus the CS-sum rule XSD cannot state."""
    doc = etree.fromstring(data)
    s = schema()
    if not s.validate(doc):
        return [f"line {e.line}: {e.message}" for e in s.error_log]
    errors = []
    for i, rec in enumerate(doc.findall(RECORD)):
        total = int(rec.findtext("TOTALQTY"))
        cs = sum(int(rec.findtext(f"CS{k}")) for k in range(1, 5))
        if cs != total:
            errors.append(f"record {i + 1} (EN {rec.findtext('EN')}): CS1-CS4 sum to {cs}, TOTALQTY is {total}")
    return errors


def parse_xml(data: bytes) -> tuple[str, str, list[FhwaRow]]:
    """State, structure number and rows of an element data file (one structure)."""
    doc = etree.fromstring(data)
    rows, state, strucnum = [], "", ""
    for rec in doc.findall(RECORD):
        state, strucnum = rec.findtext("STATE") or "", (rec.findtext("STRUCNUM") or "").strip()
        cs = tuple(int(rec.findtext(f"CS{k}")) for k in range(1, 5))
        rows.append(FhwaRow(int(rec.findtext("EN")), int(rec.findtext("EPN")), int(rec.findtext("TOTALQTY")),
                            cs))  # type: ignore[arg-type]
    return state, strucnum, rows
