"""Occlusion through boxes and the off-surface test (plain arrays, a plate and one camera)."""

from __future__ import annotations

import numpy as np

from bridgeinspect.mapper.cameras import Intrinsics
from bridgeinspect.mapper.occlusion import box_sample_rays, floating, seen_through_boxes
from bridgeinspect.mapper.surface import Surface
from bridgeinspect.mapper.synthetic import camera_line, wall_mesh

LENS = Intrinsics(640, 480, 500.0, 500.0, 320.0, 240.0)


def _scene() -> tuple:
    # A plate y = 0, x in [-1, 1], z in [0, 1]; one camera 3 m in front of it at z = 0.9, looking along +y.
    v, f = wall_mesh(x=(-1.0, 1.0), z=(0.0, 1.0))
    views = camera_line(1, start=np.array([0.0, -3.0, 0.9]), step=np.zeros(3), target_offset=np.array([0.0, 3.0, 0.0]),
                        lens=LENS)
    return views, Surface(v, f)


def _box(views, pts: np.ndarray) -> np.ndarray:
    uv, _ = views.project(np.zeros(len(pts), np.int64), pts)
    return np.r_[uv.min(axis=0), uv.max(axis=0)][None]


def test_hidden_behind_the_plate_unless_the_box_reaches_past_it() -> None:
    views, surf = _scene()
    v0 = np.zeros(1, np.int64)
    behind = np.array([0.0, 0.2, 0.5])
    assert not seen_through_boxes(views, surf, v0, _box(views, behind[None] + [[-0.02, 0, -0.02], [0.02, 0, 0.02]]),
                                  behind, 0.05)[0]
    assert seen_through_boxes(views, surf, v0, _box(views, np.array([[0.0, 0.02, 0.5]])) + [-3, -3, 3, 3],
                              np.array([0.0, 0.02, 0.5]), 0.05)[0]
    # Behind the plate's top edge, boxed with what stands above it (a bolt over the edge of a flange): the
    # point's own ray is stopped, a ray through the box's upper half passes over the edge and reaches it.
    under_edge = np.array([0.0, 0.2, 0.99])
    box = _box(views, np.array([[-0.02, 0.2, 0.96], [0.02, 0.2, 1.08]]))
    assert seen_through_boxes(views, surf, v0, box, under_edge, 0.05)[0]
    # The same point boxed tightly on the plate's face: every ray through the box is stopped.
    tight = _box(views, np.array([[-0.02, 0.2, 0.9], [0.02, 0.2, 0.97]]))
    assert not seen_through_boxes(views, surf, v0, tight, np.array([0.0, 0.2, 0.935]), 0.05)[0]


def test_precomputed_box_rays_give_the_same_answers() -> None:
    # LocateObjects undistorts every box's sample rays once per run; the answers must be those of rays made per
    # call, for points in front of, on, behind and over the edge of the plate, boxes tight and loose.
    views, surf = _scene()
    rng = np.random.default_rng(8)
    pts = np.column_stack([rng.uniform(-0.8, 0.8, 60), rng.uniform(-0.3, 0.3, 60), rng.uniform(0.6, 1.1, 60)])
    boxes = np.vstack([_box(views, p[None] + rng.uniform(0.01, 0.08) * np.array([[-1, 0, -1], [1, 0, 1.5]]))
                       for p in pts])
    v = np.zeros(len(pts), np.int64)
    rays = box_sample_rays(views, v, boxes)
    answers = []
    for k, p in enumerate(pts):
        a = seen_through_boxes(views, surf, v[k:k + 1], boxes[k:k + 1], p, 0.05)
        b = seen_through_boxes(views, surf, v[k:k + 1], boxes[k:k + 1], p, 0.05, sample_rays=rays[k:k + 1])
        assert a[0] == b[0]
        answers.append(a[0])
    assert 10 <= sum(answers) <= 50  # both kinds of answer were checked


def test_floating_in_front_of_the_plate() -> None:
    views, surf = _scene()
    v0 = np.zeros(1, np.int64)
    assert floating(views, surf, v0, np.array([0.0, -0.5, 0.5]), 0.02, 0.05)
    assert not floating(views, surf, v0, np.array([0.0, -0.03, 0.5]), 0.02, 0.05)
    # Beside the plate its rays meet nothing: a hole says nothing, the point is not called floating.
    assert not floating(views, surf, v0, np.array([1.5, -0.5, 0.5]), 0.02, 0.05)
