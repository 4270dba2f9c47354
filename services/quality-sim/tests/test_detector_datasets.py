"""Detector datasets: class-balanced views that see what they are aimed at, deterministic, val apart from train."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from bridgeinspect.quality_sim.datasets import (
    CLASSES,
    DETECTOR_DEFECT_COUNTS,
    Shot,
    detector_poses,
    detector_shots,
    detector_targets,
)
from bridgeinspect.quality_sim.render.cameras import camera_from_preset
from bridgeinspect.quality_sim.render.labels import frame_labels
from bridgeinspect.quality_sim.render.raycaster import Renderer, RenderSettings
from bridgeinspect.quality_sim.twin.bridges import Bridge, build_bridge


@pytest.fixture(scope="module")
def train_shots() -> list[Shot]:
    return detector_shots("train", bridges=[0], per=60, width=512, height=384)


@pytest.fixture(scope="module")
def bridge(train_shots: list[Shot]) -> Bridge:
    return build_bridge(train_shots[0].params, train_shots[0].bridge_seed)


def test_views_aim_at_every_class_of_the_bridge(train_shots, bridge) -> None:
    assert train_shots[0].params.structure == "steel_plate_girder"  # has bolts
    assert train_shots[0].params.defect_counts == DETECTOR_DEFECT_COUNTS
    targets = detector_targets(bridge)
    assert set(targets) == set(CLASSES)
    aims = Counter(s.aim[0] for s in train_shots)
    assert set(aims) == set(CLASSES)
    # class first: a class with few objects still gets views (rebar: ~8 of ~100 aim points, ~24% of views)
    assert aims["exposed_rebar"] >= 6
    for cls, oid in (s.aim for s in train_shots):
        assert any(t.object_id == oid for t in targets[cls])
        if cls != "bolt":
            assert bridge.defects[oid].cls == cls


def test_same_rng_same_views(bridge) -> None:
    a, aims_a = detector_poses(bridge, np.random.default_rng(3), 10, with_aims=True)
    b, aims_b = detector_poses(bridge, np.random.default_rng(3), 10, with_aims=True)
    assert aims_a == aims_b
    assert all(np.array_equal(p.R, q.R) and np.array_equal(p.t, q.t) for p, q in zip(a, b, strict=True))


def test_aimed_objects_are_labelled(train_shots, bridge) -> None:
    r = Renderer(bridge)
    st = RenderSettings(shadows=False, sky_visibility=False, antialias=False, noise=0.0, exposure_ev=0.0)
    first = {}  # the first view aimed at each class
    for s in train_shots:
        first.setdefault(s.aim[0], s)
    seen = []
    for cls, s in first.items():
        labels = frame_labels(bridge, s.camera, s.pose, r.render(s.camera, s.pose, st))
        if any(i.kind == cls and i.object_id == s.aim[1] for i in labels):
            seen.append(cls)
    assert len(seen) >= 5, f"aimed object labelled only for {seen}"


def test_val_uses_other_bridges(train_shots) -> None:
    val = detector_shots("val", bridges=[0], per=2, width=64, height=48)
    assert val[0].bridge_seed != train_shots[0].bridge_seed
    assert val[0].params != train_shots[0].params
    assert camera_from_preset("phantom4pro", width=64, height=48).width == val[0].camera.width
