"""Missing bolts only where a region shows a bolted connection (issue #14): present bolts on the fitted grid.

Without the rule, a grid fitted to voids alone made every sampling void of a bolt-less surface a "missing
bolt": 410 on the concrete-beam twin's automatic split (bench/no_connections_study.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from bridgeinspect.bolt_tda.connections import NO_EVIDENCE_CONFIDENCE, AnalysisOptions, analyse_connection
from bridgeinspect.bolt_tda.requests import AUTO_SPLIT_EVIDENCE
from bridgeinspect.bolt_tda.synthetic import benchmark_connection

AUTO = replace(AnalysisOptions(), min_present_bolts=AUTO_SPLIT_EVIDENCE[0], min_site_occupancy=AUTO_SPLIT_EVIDENCE[1])


def pitted_surface(seed: int = 3, pits: int = 40) -> np.ndarray:
    """A 1.2 m x 0.8 m concrete-like face, 4 mm spacing, 1 mm noise, with hole-sized pits (22-30 mm) and no bolts."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform([0, 0], [1.2, 0.8], (60_000, 2))
    centres = rng.uniform([0.05, 0.05], [1.15, 0.75], (pits, 2))
    radii = rng.uniform(0.011, 0.015, pits)
    d = np.linalg.norm(xy[:, None, :] - centres[None], axis=2)
    keep = (d > radii[None]).all(axis=1)
    xy = xy[keep]
    z = rng.normal(0.0, 0.001, len(xy))
    return np.column_stack([xy, z])


def test_a_bolt_less_surface_yields_anomalies_only_and_the_rule_is_what_prevents_missing_bolts() -> None:
    pts = pitted_surface()
    res = analyse_connection(pts, connection_id="auto-000", options=AUTO)
    assert res.missing_bolts == [] and res.evidence is not None and not res.evidence.bolted
    assert "present bolts" in res.evidence.reason
    assert res.anomalies and max(h.confidence for h in res.anomalies) <= NO_EVIDENCE_CONFIDENCE
    # Switched off, the same voids become "missing bolts" on a grid fitted to them: the rule is load-bearing.
    loose = analyse_connection(pts, options=replace(AnalysisOptions(), min_present_bolts=0))
    assert len(loose.missing_bolts) > 0


def test_a_real_connection_keeps_its_missing_bolt_under_the_automatic_split_rule() -> None:
    conn = benchmark_connection()
    res = analyse_connection(conn.points, options=AUTO)
    assert res.evidence is not None and res.evidence.bolted and res.evidence.occupancy > 0.9
    (hole,) = res.missing_bolts
    truth = conn.hole_centres[conn.missing][0]
    assert np.linalg.norm(hole.position_enu - truth) < 0.005


def test_a_declared_region_without_any_present_bolt_has_no_missing_bolts() -> None:
    res = analyse_connection(pitted_surface(seed=11), connection_id="box-from-a-user", options=AnalysisOptions())
    assert res.missing_bolts == [] and res.evidence is not None and not res.evidence.bolted
