"""Algorithm 1 (seed 002) on a synthetic plane seen by a line of cameras: kept, added, removed, occlusion,
ground truth kept whole, 3D groups, AP before and after."""

from __future__ import annotations

import numpy as np
from simulated_detector import DetectorErrors, simulate
from synthetic_scenes import camera_line

from bridgeinspect.mapper.boxes import SOURCE_ADDED, Detections
from bridgeinspect.mapper.cameras import Intrinsics, Views
from bridgeinspect.mapper.evaluation import average_precision
from bridgeinspect.mapper.mapping import MappingOptions, map_set
from bridgeinspect.mapper.surface import Surface

SPALL = 2
LENS = Intrinsics(800, 600, 600.0, 600.0, 400.0, 300.0)
OPTS = MappingOptions(classes=(SPALL,))


def _wall(y: float = 0.0, x0: float = -10.0, x1: float = 10.0) -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[x0, y, -2.0], [x1, y, -2.0], [x1, y, 5.0], [x0, y, 5.0]])
    return v, np.array([[0, 1, 2], [0, 2, 3]], np.int32)


def _scene(extra: tuple[np.ndarray, np.ndarray] | None = None, *, count: int = 10, step: float = 0.6) -> tuple[Views, Surface]:
    views = camera_line(count, start=np.array([-0.5 * step * (count - 1), -3.0, 1.5]), step=np.array([step, 0.0, 0.0]),
                        target_offset=np.array([0.0, 3.0, 0.0]), lens=LENS)
    v, f = _wall()
    if extra is not None:
        v2, f2 = extra
        f = np.vstack([f, f2 + len(v)])
        v = np.vstack([v, v2])
    return views, Surface(v, f.astype(np.int32))


def _truth_boxes(views, squares: list[tuple[float, float, float]], surface: Surface | None = None
                 ) -> Detections:
    """Ground-truth boxes of square defects (centre x, centre z, half size) on the wall in every view that sees
    their centre."""
    rows = []
    for vi in range(len(views)):
        for k, (cx, cz, h) in enumerate(squares):
            if surface is not None and not surface.visible(views.centres[vi][None], np.array([[cx, 0.0, cz]]),
                                                           0.05)[0]:
                continue
            corners = np.array([[cx + a, 0.0, cz + b] for a in (-h, h) for b in (-h, h)])
            uv, z = views.project(np.full(4, vi), corners)
            if (z > 0).all() and views.inside(np.full(4, vi), uv).any():
                w, h = views.sizes[vi]
                lo, hi = np.clip(uv.min(0), 0, [w, h]), np.clip(uv.max(0), 0, [w, h])
                if (hi - lo).min() >= 4:
                    rows.append((vi, *lo, *hi, k))
    r = np.array(rows)
    det = Detections(r[:, 0], np.full(len(r), SPALL), r[:, 1:5], np.ones(len(r)), [f"gt-{i}" for i in range(len(r))])
    det.truth = r[:, 5].astype(int)  # type: ignore[attr-defined]
    return det


def test_dropped_box_added_false_box_removed_true_boxes_kept() -> None:
    views, surface = _scene()
    gt = _truth_boxes(views, [(-0.4, 1.3, 0.15), (0.8, 1.9, 0.1)])
    drop = 3  # one true box goes missing
    det = gt.subset(np.r_[0:drop, drop + 1:len(gt)])
    det.score = np.full(len(det), 0.8)
    false = Detections([5], [SPALL], [[600.0, 50.0, 660.0, 110.0]], [0.9], ["false"])
    res = map_set(views, Detections.concat([det, false]), surface, OPTS, ground_truth=False)
    added = res.final.subset(res.final.source == SOURCE_ADDED)
    assert len(added) == 1 and added.view[0] == gt.view[drop]
    from bridgeinspect.mapper.boxes import iou

    assert iou(added.box, gt.box[drop][None])[0, 0] > 0.85
    assert not res.kept[-1], "the false box survived"
    assert res.kept[:-1].all(), "a true box was removed"
    assert res.counts[SPALL] == (len(det), 1, 1)
    # Two physical defects: every final box of one square in one group.
    truth_of_final = np.r_[gt.truth[np.r_[0:drop, drop + 1:len(gt)]][res.origin[res.origin >= 0]], gt.truth[drop]]
    for g in np.unique(res.groups):
        assert len(set(truth_of_final[res.groups == g].tolist())) == 1
    assert len(np.unique(res.groups)) == 2


def test_ground_truth_kept_whole_and_occluded_views_not_used() -> None:
    # A pillar in front of the wall hides the square from the cameras right of x = 0.3 m.
    pillar = np.array([[-0.3, -0.5, -2.0], [0.5, -0.5, -2.0], [0.5, -0.5, 5.0], [-0.3, -0.5, 5.0]])
    views, surface = _scene((pillar, np.array([[0, 1, 2], [0, 2, 3]])))
    square = np.array([[-0.4 + a, 0.0, 1.3 + b] for a in (-0.15, 0, 0.15) for b in (-0.15, 0, 0.15)])
    hidden = [v for v in range(len(views))
              if not surface.visible(np.repeat(views.centres[v][None], len(square), 0), square, 0.05).any()]
    assert len(hidden) >= 3, "the pillar hides the square from too few views: the test proves little"
    gt = _truth_boxes(views, [(-0.4, 1.3, 0.15)], surface)
    lone = Detections([9], [SPALL], [[20.0, 20.0, 40.0, 40.0]], [1.0], ["lone"])
    res = map_set(views, Detections.concat([gt, lone]), surface, OPTS, ground_truth=True)
    assert res.kept.all(), "ground truth is always kept"
    added = res.final.subset(res.final.source == SOURCE_ADDED)
    assert not np.isin(added.view, hidden).any(), "a box was added where the square is hidden"
    assert not np.isin(res.projections.view[res.projections.source < len(gt)], hidden).any()


def test_mapping_raises_ap_of_a_noisy_detector() -> None:
    # 80 % overlap: each square in about 8 views, so a dropped box has more than t_rp = 2 supporters.
    views, surface = _scene(count=20, step=0.3)
    rng = np.random.default_rng(5)
    squares = [(float(x), float(z), float(h)) for x, z, h in zip(rng.uniform(-3, 3, 8), rng.uniform(0.5, 2.5, 8),
                                                                   rng.uniform(0.08, 0.2, 8), strict=True)]
    gt = _truth_boxes(views, squares)
    det, dropped, _ = simulate(gt, views.sizes, DetectorErrors(drop=0.3, false_rate=0.15), seed=11)
    res = map_set(views, det, surface, OPTS, ground_truth=False)
    before = average_precision(det, gt, SPALL)
    after = average_precision(res.final, gt, SPALL)
    assert after.ap > before.ap + 0.1, (before, after)
    assert after.recall > before.recall and after.precision > before.precision
