"""The report on the digital twin against its ground truth: condition-state quantities per element, the
comparison with a second inspection of grown and new defects, FHWA element data round trip and schema."""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np
import pytest
import twin_inputs as ti

from bridgeinspect.reporter import fhwa, requests
from bridgeinspect.reporter.assemble import Prior, ReportInputs, assemble
from bridgeinspect.reporter.document import Report, read_record, to_record
from bridgeinspect.reporter.elements import Inventory
from bridgeinspect.reporter.twin_truth import compare_with_truth, true_states

INSPECTION = "tenants/acme/bridges/br-1/inspections/in-1"


def _report(doc: dict, seed: int, prior: Prior | None = None, inspection: str = INSPECTION) -> Report:
    findings = [requests.defect_finding(d) for d in ti.reported_defects(doc, seed)]
    findings += [requests.missing_bolt_finding(b) for b in ti.reported_missing_bolts(doc, seed)]
    inventory = Inventory([requests.element(e) for e in ti.elements(doc)])
    inp = ReportInputs(inspection=inspection, bridge={"bridge_id": "TWIN-0001"}, inspection_info={},
                       inventory=inventory, findings=findings, prior=prior)
    return assemble(inp, datetime(2026, 1, 1, tzinfo=UTC))


def condition_table(doc: dict, seed: int) -> list[dict]:
    """Reported vs true quantities per member: the acceptance table (bench prints it)."""
    report = _report(doc, seed)
    return compare_with_truth({s.element.element_id: list(s.per_state) for s in report.states}, doc)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_condition_states_within_ten_percent_of_the_truth(seed: int) -> None:
    doc = ti.ground_truth(0)
    rows = condition_table(doc, seed)
    truth = {s.element.element_id: s for s in true_states(doc)}
    assert len(rows) == len(truth) > 50
    report = _report(doc, seed)
    assert {s.element.element_id for s in report.states} == set(truth)
    for r in rows:
        assert abs(sum(r["reported"]) - r["total"]) < 1e-6 * max(r["total"], 1), r  # CS1+..+CS4 = total
        assert r["worst_error_fraction"] <= 0.10, r
    damaged = [r for r in rows if sum(r["true"][1:]) > 0]
    assert len(damaged) >= 10  # the check is not only on sound members
    # every member the truth puts in CS2-CS4 is reported damaged, and the other way round
    assert {r["element_id"] for r in damaged} == {r["element_id"] for r in rows if sum(r["reported"][1:]) > 0}


def test_true_condition_follows_the_rules() -> None:
    doc = ti.ground_truth(0)
    states = {s.element.element_id: s for s in true_states(doc)}
    missing = [b for b in doc["bolts"] if not b["present"]]
    conns = {c["id"]: c for c in doc["connections"]}
    for b in missing:  # a missing bolt is a connection defect, CS3, on the member the plate belongs to
        host = str(conns[b["connection_id"]]["host_element_id"])
        s = states[host]
        d = next(d for d in s.defects if d.number == 1020)
        assert d.per_state[2] > 0 and s.per_state[2] > 0
    deck = next(s for s in states.values() if s.element.number == 12)
    assert deck.total == pytest.approx(600.0, rel=1e-3)  # 60 m x 10 m
    girders = [s for s in states.values() if s.element.number == 107]
    assert len(girders) == 8 and all(s.total == pytest.approx(29.4, abs=0.01) for s in girders)


def test_comparison_reports_grown_and_new_and_no_unchanged_as_grown() -> None:
    first_doc = ti.ground_truth(0)
    first = _report(first_doc, seed=11)
    record = to_record(first)
    prior_findings, prior_states, _ = read_record(record)
    second_doc, grown_ids, new_ids = ti.second_inspection(0)
    assert len(grown_ids) >= 4 and len(new_ids) >= 5
    second = _report(second_doc, seed=12, prior=Prior(INSPECTION, prior_findings, prior_states),
                     inspection="tenants/acme/bridges/br-1/inspections/in-2")
    assert second.comparison is not None
    by_source = {f.source_id: second.comparison.matches[f.finding_id] for f in second.findings}
    for d in second_doc["defects"]:
        m = by_source[f"defect3d-{d['id']:04d}"]
        if d["id"] in new_ids:
            assert m.change == "new", (d["id"], d["class"], m)
        elif d["id"] in grown_ids:
            assert m.change == "grown", (d["id"], d["class"], m)
        else:
            assert m.change == "unchanged", (d["id"], d["class"], m)
    bolts = [m for sid, m in by_source.items() if sid.startswith("connection-")]
    assert bolts and all(m.change == "unchanged" for m in bolts)
    assert not second.comparison.not_found
    worse = {c.element_id for c in second.comparison.changes if c.worsened}
    grown_elements = {str(d["element_id"]) for d in second_doc["defects"] if d["id"] in grown_ids | new_ids}
    assert worse and worse <= grown_elements | {s.element.element_id for s in second.states if s.element.number == 0}


def test_fhwa_element_data_round_trip_and_schema() -> None:
    doc = ti.ground_truth(0)
    report = _report(doc, seed=1)
    xml = fhwa.to_xml(report.fhwa_rows, state="173", structure_number="TWIN-0001")
    assert fhwa.validate(xml) == []
    state, strucnum, rows = fhwa.parse_xml(xml)
    assert (state, strucnum) == ("173", "TWIN-0001") and rows == report.fhwa_rows
    numbers = {(r.number, r.parent) for r in rows}
    assert {(12, 0), (107, 0), (1020, 107), (1130, 12)} <= numbers
    for r in rows:
        assert sum(r.cs) == r.total
    deck = next(r for r in rows if r.number == 12)
    assert deck.total == round(600.0 / 0.3048**2)  # square feet
    bad = xml.replace(b"<EN>12</EN>", b"<EN>12.5</EN>", 1)
    assert fhwa.validate(bad)
    unbalanced = xml.replace(f"<CS1>{deck.cs[0]}</CS1>".encode(), f"<CS1>{deck.cs[0] + 1}</CS1>".encode(), 1)
    assert any("sum to" in e for e in fhwa.validate(unbalanced))


def test_whole_units_keep_the_total() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        q = list(rng.uniform(0, 50, 4))
        w = fhwa.whole_units(q)
        assert sum(w) == round(sum(q)) and all(abs(a - b) < 1 for a, b in zip(w, q, strict=True))
