"""Condition-state rules and quantities on plain findings and boxes (AASHTO MBEI, README "Condition states")."""

from __future__ import annotations

import numpy as np
import pytest

from bridgeinspect.reporter.conditions import CrackLimits, element_states, finding_state
from bridgeinspect.reporter.elements import Element, Inventory
from bridgeinspect.reporter.findings import Finding, PinEdit, apply_pins, place_on_members, size_text


def girder(eid: str = "g1", length: float = 20.0) -> Element:
    return Element(eid, 107, f"Girder {eid}", "steel_girder", 1, centre=np.array([length / 2, 0.0, 5.0]),
                   half=np.array([length / 2, 0.2, 0.7]))


def deck() -> Element:
    return Element("deck", 12, "Deck", "deck", 0, centre=np.array([10.0, 0.0, 6.1]), half=np.array([10.0, 5.0, 0.1]))


def crack(x: float, y: float, length: float, width_mm: float, sid: str = "c") -> Finding:
    pts = np.array([[x, y, 6.0], [x + length, y, 6.0]])
    return Finding(sid, "crack", pts.mean(axis=0), "deck", outline=pts, length_m=length, width_mm=width_mm)


def test_crack_width_limits() -> None:
    lim = CrackLimits()
    assert [finding_state(crack(0, 0, 1, w), 1130, lim) for w in (0.1, 0.29, 0.3, 1.0, 1.3, 3.0)] == [1, 1, 2, 2, 3, 3]
    assert finding_state(crack(0, 0, 1, 0.5), 1130, CrackLimits(0.6, 2.0)) == 1
    assert finding_state(crack(0, 0, 1, 0.1), 1010, lim) == 3  # a crack in steel, not known to be arrested


def test_spall_depth_and_extent() -> None:
    lim = CrackLimits()
    small = Finding("s", "spall", np.zeros(3), length_m=0.12, depth_mm=20)
    assert finding_state(small, 1080, lim) == 2
    assert finding_state(Finding("s", "spall", np.zeros(3), length_m=0.12, depth_mm=30), 1080, lim) == 3
    assert finding_state(Finding("s", "spall", np.zeros(3), length_m=0.2, depth_mm=10), 1080, lim) == 3
    pinned = Finding("s", "spall", np.zeros(3), length_m=0.2, depth_mm=10, condition_state=4)
    assert finding_state(pinned, 1080, lim) == 4


def test_area_quantities_union_worst_state_wins() -> None:
    inv = Inventory([deck()])
    a = crack(2.0, 0.0, 4.0, 0.5, "a")  # CS2 band 4 x 0.3048 (+ round caps)
    b = crack(4.0, 0.0, 4.0, 2.0, "b")  # CS3, overlaps a on 2 m
    (s,) = element_states(inv, [a, b], CrackLimits())
    band = 0.3048
    cap = np.pi * (band / 2) ** 2
    assert s.total == pytest.approx(200.0)
    assert s.per_state[2] == pytest.approx(4 * band + cap, rel=0.01)  # all of b
    assert s.per_state[1] == pytest.approx(2 * band, rel=0.02)  # what of a is not under b
    assert sum(s.per_state) == pytest.approx(s.total)
    (d,) = s.defects
    assert d.number == 1130 and d.per_state[2] == pytest.approx(s.per_state[2])


def test_linear_quantities_and_connection_defects() -> None:
    g = girder()
    plate = Element("p1", 0, "web splice", "splice_plate", 1, centre=np.array([6.0, 0.02, 5.0]),
                    half=np.array([0.18, 0.01, 0.4]), host_id="g1")
    inv = Inventory([g, plate])
    stain = Finding("k", "corrosion", np.array([3.0, -0.21, 4.8]), "g1",
                    outline=np.array([[2.9, -0.21, 4.8], [3.05, -0.21, 4.9], [3.0, -0.21, 4.7]]))
    bolts = [Finding(f"b{k}", "missing_bolt", np.array([5.9 + 0.1 * k, 0.03, 5.0]), "p1", source="missing_bolt")
             for k in range(2)]
    warnings = place_on_members([stain, *bolts], inv)
    assert not warnings and all(b.element_id == "g1" and b.part_id == "p1" for b in bolts)
    (s,) = element_states(inv, [stain, *bolts], CrackLimits())
    assert s.total == pytest.approx(20.0)
    assert s.per_state[1] == pytest.approx(0.3048)  # a 0.15 m stain affects at least 1 ft of girder
    assert s.per_state[2] == pytest.approx(0.36)  # both missing bolts: the splice's length, counted once
    assert [d.number for d in s.defects] == [1000, 1020] and s.soundness == 3
    assert all(b.condition_state == 3 for b in bolts)


def test_each_elements_go_whole_to_the_worst_state() -> None:
    col = Element("c1", 205, "Column", "pier_column", 0, centre=np.array([0.0, 0.0, 2.0]), half=np.array([0.5, 0.5, 2]))
    inv = Inventory([col])
    f = [Finding("a", "efflorescence", np.array([0.5, 0, 1]), "c1"),
         Finding("b", "spall", np.array([0.5, 0, 2]), "c1", length_m=0.4, depth_mm=30)]
    (s,) = element_states(inv, f, CrackLimits())
    assert s.per_state == [0.0, 0.0, 1.0, 0.0]
    assert {d.number: d.per_state for d in s.defects} == {1080: [0, 0, 1, 0], 1120: [0, 1, 0, 0]}


def test_pins_confirm_correct_add_reject() -> None:
    f = [Finding("d1", "crack", np.zeros(3), "deck", width_mm=0.2, confidence=0.6),
         Finding("d2", "spall", np.ones(3), "deck", confidence=0.7),
         Finding("d3", "corrosion", np.ones(3), "deck", confidence=0.55)]
    pins = [PinEdit("p1", "confirm", "d1", inspector="A. Inspector", note="seen on site"),
            PinEdit("p2", "correct", "d2", cls="exposed_rebar", condition_state=3, depth_mm=40, inspector="B"),
            PinEdit("p3", "add", cls="efflorescence", position=np.array([2.0, 0, 6]), area_m2=0.4, inspector="B"),
            PinEdit("p4", "reject", "d3")]
    out, warnings = apply_pins(f, pins)
    by = {x.source_id: x for x in out}
    assert set(by) == {"d1", "d2", "p3"} and "d3" in warnings[0]
    assert by["d1"].confidence == 1.0 and by["d1"].reviewed_by == "A. Inspector" and by["d1"].note == "seen on site"
    assert (by["d2"].cls, by["d2"].condition_state, by["d2"].depth_mm) == ("exposed_rebar", 3, 40)
    assert by["p3"].source == "pin" and by["p3"].area_m2 == 0.4


def test_size_text_units() -> None:
    c = crack(0, 0, 1.2, 0.4)
    assert size_text(c, us=False) == "1.20 m long, 0.4 mm wide"
    assert size_text(c, us=True) == "3.9 ft long, 0.016 in wide"
