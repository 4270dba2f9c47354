"""The component each defect lies on, from a labelled cloud (plain arrays)."""

from __future__ import annotations

import numpy as np

from bridgeinspect.mapper.defectcomponents import Components, defect_points


def _cloud() -> Components:
    # Two plates 0.5 m apart: instance 0 at z = 0, instance 1 at z = 0.5; a stray unlabelled patch at z = 0.2.
    g = np.stack(np.meshgrid(np.arange(0, 2, 0.05), np.arange(0, 2, 0.05)), -1).reshape(-1, 2)
    pts = np.vstack([np.c_[g, np.zeros(len(g))], np.c_[g, np.full(len(g), 0.5)], np.c_[g[:50], np.full(50, 0.2)]])
    inst = np.r_[np.zeros(len(g)), np.ones(len(g)), -np.ones(50)].astype(np.int64)
    return Components(pts, inst, ["deck-001", "girder-002"], [1, 2])


def test_a_defect_takes_the_instance_most_of_its_points_lie_on() -> None:
    comps = _cloud()
    ring = np.c_[1 + 0.2 * np.cos(np.linspace(0, 6.2, 40)), 1 + 0.2 * np.sin(np.linspace(0, 6.2, 40)), np.full(40, 0.48)]
    assert comps.instance_at(defect_points(ring, ring.mean(axis=0))) == 1
    # Straddling the plates' edge of instance 0 with most points nearer instance 0.
    line = np.c_[np.linspace(1.5, 2.3, 30), np.full(30, 1.0), np.full(30, 0.02)]
    assert comps.instance_at(line) == 0


def test_far_from_every_labelled_point_no_instance() -> None:
    comps = _cloud()
    assert comps.instance_at(np.array([[5.0, 5.0, 3.0]])) == -1
    assert comps.instance_at(np.zeros((0, 3))) == -1
    # Labels beyond the instances named are ignored, not indexed past the ids.
    c = Components(np.zeros((3, 3)), np.array([5, 5, 5]), ["a"], [1])
    assert c.instance_at(np.zeros((1, 3))) == -1
