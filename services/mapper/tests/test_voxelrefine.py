"""The per-voxel refiner on plain arrays: its features on the box bridge (the supervoxels' probabilities and the
geometry that tells a bearing pad from the pier top it sits on), and a model file that carries a refiner
(tests/data/sc-tiny-refined.onnx: the tiny graph network packed with a seeded untrained refiner) run through
recognition, bitwise repeatable; a refiner built on other features is refused."""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from box_bridge import box_cloud

from bridgeinspect.mapper.recognition import RecognitionParams, recognise
from bridgeinspect.mapper.regiongrowing import BEARING, PIER, BridgeFrame, estimate_frame
from bridgeinspect.mapper.scmodel import (
    CLASSES,
    META_KEY,
    ModelError,
    SCModel,
    refine_voxels,
    supervoxel_probabilities,
)
from bridgeinspect.mapper.supervoxelgraph import build_graph, supervoxel_targets
from bridgeinspect.mapper.supervoxels import SupervoxelParams, Supervoxels, VoxelCloud, supervoxels, voxelize
from bridgeinspect.mapper.voxelrefine import REFINE_FEATURES, voxel_features

DATA = Path(__file__).parent / "data"
TINY, REFINED = DATA / "sc-tiny.onnx", DATA / "sc-tiny-refined.onnx"
PARAMS = SupervoxelParams(voxel_size_m=0.04, seed_resolution_m=0.2)


@lru_cache(maxsize=1)
def _scene() -> tuple[VoxelCloud, Supervoxels, BridgeFrame, np.ndarray]:
    p, n, c, cls, _ = box_cloud(spacing_m=0.05, seed=3)
    vc = voxelize(p, normals=n, colors=c, params=PARAMS)
    vcls = np.zeros(len(vc), np.int64)
    vcls[vc.point_voxel] = cls  # a voxel's class: one of its points' (the box faces do not share voxels much)
    return vc, supervoxels(vc, PARAMS), estimate_frame(vc), vcls


def test_features_carry_the_supervoxels_and_the_geometry() -> None:
    vc, sv, frame, vcls = _scene()
    y = supervoxel_targets(sv, np.arange(len(vc)), vcls, np.ones(len(vc), bool), CLASSES)
    probs = np.full((len(sv), len(CLASSES)), 0.02)
    probs[np.arange(len(sv)), np.maximum(y, 0)] = 1.0
    probs /= probs.sum(1, keepdims=True)
    f = voxel_features(vc, sv.voxel_label, probs, sv.centroids, frame)
    col = {name: f[:, i] for i, name in enumerate(REFINE_FEATURES)}
    assert f.shape == (len(vc), len(REFINE_FEATURES)) and np.isfinite(f).all()
    assert np.allclose(f[:, :len(CLASSES)], probs[sv.voxel_label], atol=1e-6)
    assert np.allclose(f[:, len(CLASSES):2 * len(CLASSES)].sum(1), 1.0, atol=1e-5)
    z = vc.centres[:, 2]
    pad = vcls == BEARING
    # the pier's top under and around the pads (z 2.9): horizontal, nothing of the cloud below it nearby
    top = (vcls == PIER) & (np.abs(z - 2.9) < 0.02)
    assert pad.sum() > 20 and top.sum() > 100
    assert np.median(col["pca_normal_z"][top]) > 0.9
    # the pads' sides stand vertical; the pads sit between the pier top and the girders' bottom (3.0 m)
    side = pad & (z > 2.92) & (z < 2.98)
    assert np.median(col["pca_normal_z"][side]) < np.median(col["pca_normal_z"][top]) - 0.3
    assert np.all(np.abs(col["z_girder_m"][pad] - (z[pad] - frame.girder_bottom_z)) < 1e-5)
    assert abs(frame.girder_bottom_z - 3.0) < 0.05
    assert np.median(col["reach_below"][side]) > 0.0


def test_a_model_file_with_a_refiner_runs_it_repeatably() -> None:
    plain, refined = SCModel.load(TINY.read_bytes()), SCModel.load(REFINED.read_bytes())
    assert plain.refiner is None and refined.refiner is not None
    assert refined.recipe["name"] == "sc-tiny-refined" and refined.graph == plain.graph
    vc, sv, frame, _ = _scene()
    g = build_graph(vc, sv, frame, radius_m=plain.graph.radius_m, k=plain.graph.neighbors)
    probs = supervoxel_probabilities(plain, g)
    assert np.array_equal(refine_voxels(plain, vc, sv.voxel_label, probs, sv.centroids, frame), probs[sv.voxel_label])
    pv = refine_voxels(refined, vc, sv.voxel_label, probs, sv.centroids, frame)
    assert pv.shape == (len(vc), len(CLASSES)) and np.allclose(pv.sum(1), 1.0)
    assert not np.allclose(pv, probs[sv.voxel_label], atol=1e-3)  # the refiner, not the supervoxels, decided
    assert np.array_equal(pv, refine_voxels(refined, vc, sv.voxel_label, probs, sv.centroids, frame))
    p, n, c, _, _ = box_cloud(spacing_m=0.05, seed=3)
    rec = recognise(p, n, c, params=RecognitionParams(supervoxels=refined.graph.supervoxels, model=refined))
    assert "refine" in rec.seconds and rec.point_class.shape == (len(p),)
    assert set(np.unique(rec.point_class)) <= set(CLASSES)


def test_a_refiner_on_other_features_is_refused() -> None:
    onnx = pytest.importorskip("onnx")  # in mapper's train group only
    m = onnx.load_from_string(REFINED.read_bytes())
    for prop in m.metadata_props:
        if prop.key == META_KEY:
            recipe = json.loads(prop.value)
            prop.value = json.dumps({**recipe, "refiner_features": recipe["refiner_features"][:-1]})
    with pytest.raises(ModelError, match="voxel refiner"):
        SCModel.load(m.SerializeToString())
