"""The plan connectivity measure (issue #15) on plain arrays: a strip of faces seen by groups of frames."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import sparse

from bridgeinspect.quality_sim import connectivity as cn

UP = np.array([0.0, 0.0, 1.0])


def _frames(starts: list[int], width: int, faces: int) -> sparse.csr_matrix:
    m = np.zeros((len(starts), faces), bool)
    for k, s in enumerate(starts):
        m[k, s : s + width] = True
    return sparse.csr_matrix(m)


def _tilted(deg: float) -> np.ndarray:
    t = np.radians(deg)
    return np.array([np.sin(t), 0.0, np.cos(t)])


def test_overlapping_lines_looking_alike_are_linked() -> None:
    faces = 100
    area = np.full(faces, 0.5)
    a = _frames([0, 5, 10, 15, 20], 10, faces)  # faces 0-29
    b = _frames([15, 20, 25, 30, 35], 10, faces)  # faces 15-44: 15 shared
    seen = sparse.vstack([a, b]).tocsr()
    axes = np.tile(UP, (10, 1))
    shared, smaller, n = cn.link(seen, axes, area, np.arange(5), np.arange(5, 10))
    assert shared == pytest.approx(15 * 0.5) and smaller == pytest.approx(30 * 0.5) and n > 0
    # The same frames, group b looking 60 degrees away: nothing matches.
    axes[5:] = _tilted(60)
    assert cn.link(seen, axes, area, np.arange(5), np.arange(5, 10))[0] == 0
    axes[5:] = _tilted(40)  # within the 45 degrees
    assert cn.link(seen, axes, area, np.arange(5), np.arange(5, 10))[0] == pytest.approx(7.5)


def test_a_sliver_of_overlap_does_not_link() -> None:
    faces = 100
    seen = sparse.vstack([_frames([0, 10], 10, faces), _frames([19, 30], 10, faces)]).tocsr()  # one face in common
    axes = np.tile(UP, (4, 1))
    assert cn.link(seen, axes, np.ones(faces), np.arange(2), np.arange(2, 4)) == (0.0, 20.0, 0)
    # ... unless the overlap asked for is as small.
    got = cn.link(seen, axes, np.ones(faces), np.arange(2), np.arange(2, 4), min_pair_overlap=0.05)
    assert got[0] == 1.0


def test_groups_are_consecutive_missions_and_neighbouring_rows() -> None:
    missions = ["m0"] * 6 + ["m1"] * 4
    rows = [0, 0, 1, 1, 2, 2, 0, 0, 1, 1]
    got = [(k, a, b, x.tolist(), y.tolist()) for k, a, b, x, y in cn.group_pairs(missions, rows)]
    assert got == [("consecutive_missions", "m0", "m1", [0, 1, 2, 3, 4, 5], [6, 7, 8, 9]),
                   ("neighbouring_lines", "m0/0", "m0/1", [0, 1], [2, 3]),
                   ("neighbouring_lines", "m0/1", "m0/2", [2, 3], [4, 5]),
                   ("neighbouring_lines", "m1/0", "m1/1", [6, 7], [8, 9])]
    seen = _frames([0, 5, 10, 15, 20, 25, 80, 85, 0, 5], 10, 100)
    links = cn.connectivity(seen, np.tile(UP, (10, 1)), np.ones(100), missions, rows)
    # m1 sees faces 80-94 and 0-14 (30), of which m0 (0-34) shares 0-14; rows share 5 of 15 faces.
    assert [round(x.share, 2) for x in links] == [0.5, 0.33, 0.33, 0.0]
    assert links[-1].frame_pairs == 0 and links[0].frame_pairs > 0


def test_other_missions_are_linked_where_they_see_common_surface() -> None:
    # Three missions flown m0, m1, m2: m0 and m2 share faces 0-9, m1 sees elsewhere.
    seen = _frames([0, 50, 0], 10, 100)
    missions, rows = ["m0", "m1", "m2"], [0, 0, 0]
    plain = cn.group_pairs(missions, rows)
    assert [(k, a, b) for k, a, b, _, _ in plain] == [("consecutive_missions", "m0", "m1"),
                                                      ("consecutive_missions", "m1", "m2")]
    more = cn.group_pairs(missions, rows, other_missions=True, seen=seen)
    assert [(k, a, b) for k, a, b, _, _ in more][2:] == [("other_missions", "m0", "m2")]
    links = cn.connectivity(seen, np.tile(UP, (3, 1)), np.ones(100), missions, rows, other_missions=True)
    assert [round(x.share, 2) for x in links] == [0.0, 0.0, 1.0]
    # Nothing in common: no other-missions link at all.
    apart = _frames([0, 50, 80], 10, 100)
    assert len(cn.group_pairs(missions, rows, other_missions=True, seen=apart)) == 2
