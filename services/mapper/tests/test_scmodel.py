"""The SC-Transformer's graph and runtime on plain arrays: the supervoxel graph of a small box bridge (self first,
neighbours within the radius, offsets in the bridge frame, finite features), tiles that give each node the whole
graph's answer, the ONNX runner with a tiny untrained model (tests/data/sc-tiny.onnx: bitwise repeatable,
refuses what is not its graph), and the bundled model on the box bridge."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from box_bridge import box_cloud

from bridgeinspect.mapper.recognition import RecognitionParams, recognise
from bridgeinspect.mapper.regiongrowing import DECK, GIRDER, PIER, BridgeFrame, estimate_frame
from bridgeinspect.mapper.scmodel import BUILTIN, CLASSES, ModelError, SCModel, classify_supervoxels
from bridgeinspect.mapper.segmentation_eval import evaluate, truth_from_twin
from bridgeinspect.mapper.supervoxelgraph import (
    NODE_FEATURES,
    SupervoxelGraph,
    build_graph,
    supervoxel_targets,
    tiles,
)
from bridgeinspect.mapper.supervoxels import SupervoxelParams, Supervoxels, VoxelCloud, supervoxels, voxelize

TINY = Path(__file__).parent / "data" / "sc-tiny.onnx"
PARAMS = SupervoxelParams(voxel_size_m=0.04, seed_resolution_m=0.2)


@lru_cache(maxsize=1)
def _scene() -> tuple[VoxelCloud, Supervoxels, BridgeFrame, np.ndarray, np.ndarray]:
    p, n, c, cls, _ = box_cloud(spacing_m=0.05, seed=3)
    vc = voxelize(p, normals=n, colors=c, params=PARAMS)
    return vc, supervoxels(vc, PARAMS), estimate_frame(vc), cls, p


def _graph(k: int = 12, radius: float = 0.5) -> SupervoxelGraph:
    vc, sv, frame, _, _ = _scene()
    return build_graph(vc, sv, frame, radius_m=radius, k=k)


def test_graph_nodes_edges_and_offsets() -> None:
    vc, sv, frame, _, _ = _scene()
    g = _graph()
    s = len(sv)
    assert g.features.shape == (s, len(NODE_FEATURES)) and np.isfinite(g.features).all()
    assert g.neighbors.shape == g.mask.shape == (s, 12) and g.offsets.shape == (s, 12, 3)
    assert np.array_equal(g.neighbors[:, 0], np.arange(s)) and g.mask[:, 0].all()
    loc = frame.local(sv.centroids)
    want = loc[g.neighbors] - loc[:, None, :]
    assert np.allclose(g.offsets[g.mask], want[g.mask], atol=1e-4)  # neighbour minus node, bridge frame
    assert np.linalg.norm(want[g.mask], axis=1).max() <= 0.5 + 1e-9  # within the radius
    assert (g.offsets[~g.mask] == 0).all() and (g.neighbors[~g.mask] == np.arange(s)[:, None].repeat(12, 1)[~g.mask]).all()
    assert 4 < g.mask.sum(1).mean() <= 12
    # heights are relative to the frame's levels: the deck's nodes sit above the soffit, the pier's below girders
    z_girder = g.features[:, NODE_FEATURES.index("z_girder")]
    deckish = sv.centroids[:, 2] > 4.1
    assert (z_girder[deckish] > 1.0).all() and (z_girder[sv.centroids[:, 2] < 2.5] < 0).all()


def test_supervoxel_targets_take_the_majority_class() -> None:
    vc, sv, _, cls, _ = _scene()
    y = supervoxel_targets(sv, vc.point_voxel, cls, np.ones(cls.size, bool), CLASSES)
    assert y.shape == (len(sv),) and (y >= 0).all()
    node = sv.voxel_label[vc.point_voxel]
    agree = np.asarray(CLASSES)[y][node] == cls
    assert agree.mean() > 0.9  # supervoxels keep to one component
    none = supervoxel_targets(sv, vc.point_voxel, cls, np.zeros(cls.size, bool), CLASSES)
    assert (none == -1).all()


def test_tiles_cover_every_node_once_with_its_reach() -> None:
    g = _graph()
    ts = tiles(g, core_nodes=300, hops=2)
    cores = np.concatenate([t.nodes[:t.core] for t in ts])
    assert len(ts) > 2 and np.array_equal(np.sort(cores), np.arange(len(g)))
    for t in ts:
        inside = np.zeros(len(g), bool)
        inside[t.nodes] = True
        one = g.neighbors[t.nodes[:t.core]][g.mask[t.nodes[:t.core]]]
        two = g.neighbors[one][g.mask[one]]
        assert inside[one].all() and inside[two].all()


def test_tiny_model_tiles_match_the_whole_graph_and_repeat_bitwise() -> None:
    m = SCModel.load(TINY.read_bytes())
    g = _graph(k=m.graph.neighbors, radius=m.graph.radius_m)
    whole = m.logits(g)
    assert whole.shape == (len(g), len(CLASSES)) and np.isfinite(whole).all()
    import bridgeinspect.mapper.scmodel as scm

    old = scm.TILE_NODES
    scm.TILE_NODES = 250
    try:
        cls, conf = classify_supervoxels(m, g)
        again = classify_supervoxels(m, g)
    finally:
        scm.TILE_NODES = old
    assert np.array_equal(cls, np.asarray(CLASSES)[whole.argmax(1)])
    assert np.allclose(conf, scm.softmax(whole).max(1), atol=1e-5)
    assert np.array_equal(cls, again[0]) and np.array_equal(conf, again[1])  # bitwise
    assert np.array_equal(m.logits(g), whole)


def test_runner_refuses_what_is_not_its_graph() -> None:
    with pytest.raises(ModelError, match="not an ONNX graph"):
        SCModel.load(b"not a model")
    onnx = pytest.importorskip("onnx")  # in mapper's train group only; the garbage case above runs without it
    bare = onnx.load_from_string(TINY.read_bytes())
    del bare.metadata_props[:]
    with pytest.raises(ModelError, match="recipe"):
        SCModel.load(bare.SerializeToString())


@pytest.mark.skipif(not BUILTIN.exists(), reason="no bundled model in this checkout")
def test_bundled_model_labels_the_box_bridge() -> None:
    p, n, c, cls, eid = box_cloud(spacing_m=0.05, seed=3)
    m = SCModel.load(BUILTIN.read_bytes())
    rec = recognise(p, n, c, params=RecognitionParams(supervoxels=m.graph.supervoxels, model=m))
    truth = truth_from_twin(eid, {0: "deck", 1: "steel_girder", 2: "steel_girder", 3: "cross_frame",
                                  4: "cross_frame", 5: "pier_wall", 6: "bearing", 7: "bearing", 8: "ground"})
    ev = evaluate(rec.point_class, rec.instances, truth, p)
    assert ev.iou[DECK] > 0.8 and ev.iou[GIRDER] > 0.6 and ev.iou[PIER] > 0.6
    assert all(0.5 <= i.confidence <= 1.0 for i in rec.instances)
    again = recognise(p, n, c, params=RecognitionParams(supervoxels=m.graph.supervoxels, model=m))
    assert np.array_equal(rec.point_class, again.point_class)
