"""Component segmentation on plain arrays: supervoxel features, the bridge frame, region growing with its
rules, instances and boxes, and the evaluation against known labels (a small box bridge, `box_bridge`)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
from box_bridge import TYPES, box_cloud

from bridgeinspect.mapper.components import Box, Instance, box_iou, nms, upright_box
from bridgeinspect.mapper.recognition import RecognitionParams, recognise
from bridgeinspect.mapper.regiongrowing import BEARING, DECK, GIRDER, PIER, estimate_frame
from bridgeinspect.mapper.segmentation_eval import evaluate, truth_from_twin
from bridgeinspect.mapper.supervoxels import SupervoxelParams, local_geometry, supervoxels, voxelize

COARSE = SupervoxelParams(voxel_size_m=0.04, seed_resolution_m=0.2)


def _rotate(p: np.ndarray, deg: float) -> np.ndarray:
    a = np.radians(deg)
    r = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    return p @ r.T


@lru_cache(maxsize=2)
def _bridge(yaw_deg: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    p, n, c, cl, e = box_cloud(spacing_m=0.05, seed=3)
    return _rotate(p, yaw_deg), _rotate(n, yaw_deg), c, cl, e


def test_plane_geometry_is_flat_with_vertical_normals() -> None:
    rng = np.random.default_rng(0)
    p = np.c_[rng.random((4000, 2)) * 2.0, rng.normal(0, 0.001, 4000)]
    n, curv = local_geometry(p, 20)
    assert np.abs(n[:, 2]).min() > 0.98
    assert np.median(curv) < 0.01


def test_supervoxels_keep_to_one_face_of_a_fold() -> None:
    rng = np.random.default_rng(1)
    floor = np.c_[rng.random((6000, 2)) * [2.0, 1.0], np.zeros(6000)]
    wall = np.c_[rng.random(6000) * 2.0, np.ones(6000), rng.random(6000)]  # y = 1, rising from the floor's edge
    p = np.r_[floor, wall]
    nrm = np.r_[np.tile([0, 0, 1.0], (6000, 1)), np.tile([0, -1.0, 0], (6000, 1))]
    params = SupervoxelParams(voxel_size_m=0.03, seed_resolution_m=0.2)
    vc = voxelize(p, normals=nrm, params=params)
    sv = supervoxels(vc, params)
    face = vc.centres[:, 2] > 0.03  # voxels of the wall
    lab = sv.voxel_label
    purity = _purity(lab, face)
    assert purity > 0.97
    assert 30 <= len(sv) <= 400  # about (2 x 1 + 2 x 1) m^2 / 0.2^2 m^2 = 100 seeds
    again = supervoxels(voxelize(p, normals=nrm, params=params), params)
    assert np.array_equal(again.voxel_label, lab)  # deterministic


def _purity(label: np.ndarray, face: np.ndarray) -> float:
    """Voxel-weighted share of each supervoxel's voxels on its majority face."""
    share = np.bincount(label, weights=face) / np.bincount(label)
    return float(np.mean(np.maximum(share, 1 - share)[label]))


@pytest.mark.parametrize("yaw", [0.0, 33.0])
def test_bridge_frame_levels_and_axis(yaw: float) -> None:
    p, n, c, _, _ = _bridge(yaw)
    f = estimate_frame(voxelize(p, normals=n, colors=c, params=COARSE))
    assert abs(f.soffit_z - 4.0) < 0.03 and abs(f.girder_bottom_z - 3.0) < 0.03 and abs(f.deck_top_z - 4.22) < 0.03
    assert abs(f.ground_z) < 0.03
    a = np.radians(yaw)
    assert abs(float(f.axis @ [np.cos(a), np.sin(a), 0.0])) > np.cos(np.radians(1.5))
    assert abs(f.deck_length - 16.0) < 0.5


def test_region_growing_recognises_the_box_bridge() -> None:
    p, n, c, _, e = _bridge(33.0)
    r = recognise(p, n, c, params=RecognitionParams(supervoxels=COARSE))
    ev = evaluate(r.point_class, r.instances, truth_from_twin(e, TYPES), p)
    assert ev.iou[DECK] > 0.9 and ev.iou[GIRDER] > 0.7 and ev.iou[PIER] > 0.8
    girders = [k for k, ins in enumerate(r.instances) if ins.cls == GIRDER]
    assert sorted(ev.matched[k] for k in girders if k in ev.matched) == [1, 2]
    assert ev.position_rmse_m < 0.2
    pier = next(ins for ins in r.instances if ins.cls == PIER)
    assert np.allclose(pier.box.half, [2.0, 0.5, 1.45], atol=0.1)  # the wall's half extents, major axis first
    assert r.point_class.shape == (len(p),) and r.point_instance.max() == len(r.instances) - 1
    assert len(r.supervoxels) > 100


def test_evaluation_scores_a_perfect_and_a_wrong_labelling() -> None:
    p, n, c, cl, e = _bridge(0.0)
    truth = truth_from_twin(e, TYPES)
    inst = [Instance(int(cl[e == k][0]), np.flatnonzero(e == k), np.zeros(0, np.int64), upright_box(p[e == k]), 1.0)
            for k in range(8)]
    ev = evaluate(cl, inst, truth, p)
    assert ev.miou == pytest.approx(1.0) and ev.precision == 1.0 and ev.recall == 1.0 and ev.position_rmse_m == 0.0
    wrong = np.where(cl == BEARING, PIER, cl)
    ev2 = evaluate(wrong, inst[:5], truth, p)
    assert ev2.iou[BEARING] == 0.0 and ev2.recall == pytest.approx(5 / 8)


def test_box_iou_and_nms() -> None:
    a = Box(np.zeros(3), np.array([1.0, 0.5, 0.5]), 0.0)
    b = Box(np.zeros(3), np.array([1.0, 0.5, 0.5]), np.pi)  # the same box turned half round
    far = Box(np.array([5.0, 0, 0]), np.array([1.0, 0.5, 0.5]), 0.3)
    assert box_iou(a, b) == pytest.approx(1.0, abs=1e-6) and box_iou(a, far) == 0.0
    half = Box(np.array([1.0, 0, 0]), np.array([1.0, 0.5, 0.5]), 0.0)
    assert box_iou(a, half) == pytest.approx(1 / 3, abs=0.02)
    ins = [Instance(GIRDER, np.arange(k + 1), np.zeros(0, np.int64), bx, 0.9) for k, bx in enumerate((a, b, far))]
    kept = nms(ins, 0.6)
    assert len(kept) == 2 and kept[0].box is far and kept[1].box is b  # at equal confidence, more points first


def test_small_fragments_take_their_neighbours_class() -> None:
    from bridgeinspect.mapper.components import reassign_fragments

    rng = np.random.default_rng(4)
    plate = np.c_[rng.random((3000, 2)) * [3.0, 1.0], np.zeros(3000)]  # a 3 m x 1 m plate of class 1
    cls = np.ones(3000, np.int64)
    cls[np.linalg.norm(plate[:, :2] - [1.5, 0.5], axis=1) < 0.1] = 2  # a 10 cm blot of class 2 inside it
    far = np.c_[rng.random((400, 2)) * 0.3 + [5.0, 0.0], np.zeros(400)]  # a separate small class-2 part
    p = np.r_[plate, far]
    c = np.r_[cls, np.full(400, 2)]
    out = reassign_fragments(p, c, np.ones(p.shape[0], np.int64), link_m=0.1, share=0.5)
    assert (out[:3000] == 1).all()  # the blot (touching class 1) joins the plate
    assert (out[3000:] == 2).all()  # the separate part touches nothing else: kept, though smaller
    assert np.array_equal(reassign_fragments(p, c, np.ones(p.shape[0], np.int64), link_m=0.1, share=0.0), c)
