"""The SC-Transformer's runtime: the class list and graph recipe a model was trained with, and its ONNX graph run
with onnxruntime over a supervoxel graph (no PyTorch here; training is `services/mapper/training/`).

A model file is the ONNX graph; its recipe (classes, feature names, graph radius, neighbours, supervoxel
parameters) travels inside it as metadata_props["bridgeinspect"] (JSON), so a model never meets a graph built
another way: `SCModel` refuses one whose features or classes differ from this code's.

Inputs: features (S, F) float32, neighbors (S, K) int64, offsets (S, K, 3) float32, mask (S, K) bool as float32,
positions (S, 3) float32; output logits (S, C) float32. Runs single-threaded with graph optimisations on and
deterministic kernels, so the same graph gives the same bits every time.
"""

from __future__ import annotations

import base64
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .regiongrowing import (
    ABUTMENT,
    BEARING,
    CROSS_FRAME,
    DECK,
    GIRDER,
    GROUND,
    PIER,
    RAILING,
    UNSPECIFIED,
    BridgeFrame,
)
from .supervoxelgraph import NODE_FEATURES, SupervoxelGraph, tiles
from .supervoxels import FloatArray, IntArray, SupervoxelParams, VoxelCloud
from .voxelrefine import REFINE_FEATURES, Refiner, voxel_features

# The model's output classes, in logit order (ComponentType values; UNSPECIFIED: twin parts outside them).
CLASSES = (UNSPECIFIED, DECK, GIRDER, CROSS_FRAME, PIER, BEARING, ABUTMENT, RAILING, GROUND)
BUILTIN = Path(__file__).resolve().parent / "models" / "sc-transformer-v2.onnx"
META_KEY = "bridgeinspect"
REFINER_KEY = "bridgeinspect.refiner"  # the per-voxel refiner's ONNX graph, base64, inside the same model file


@dataclass(frozen=True)
class GraphParams:
    """How the graph a model reads is built (the training recipe; a model carries its own)."""

    supervoxels: SupervoxelParams = field(default_factory=lambda: SupervoxelParams(voxel_size_m=0.03))
    radius_m: float = 0.6
    neighbors: int = 16

    def describe(self) -> dict:
        return {"supervoxels": asdict(self.supervoxels), "radius_m": self.radius_m, "neighbors": self.neighbors,
                "features": list(NODE_FEATURES), "classes": list(CLASSES)}


class ModelError(ValueError):
    """A model file that is not an SC-Transformer graph this code can run."""


@dataclass
class SCModel:
    """A loaded SC-Transformer: its onnxruntime session and recipe."""

    session: object
    recipe: dict
    graph: GraphParams
    refiner: Refiner | None = None  # per-voxel refinement (`voxelrefine`), when the file carries one

    @classmethod
    def load(cls, data: bytes) -> SCModel:
        import onnxruntime as ort

        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1  # one thread: reductions in a fixed order, the same bits every run
        opts.inter_op_num_threads = 1
        opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        try:
            sess = ort.InferenceSession(data, sess_options=opts, providers=["CPUExecutionProvider"])
        except Exception as exc:  # noqa: BLE001  onnxruntime raises its own untyped errors for a bad graph
            raise ModelError(f"is not an ONNX graph onnxruntime can load: {str(exc)[:200]}") from None
        raw = sess.get_modelmeta().custom_metadata_map.get(META_KEY)
        if raw is None:
            raise ModelError(f"has no '{META_KEY}' recipe in its metadata (not an SC-Transformer export)")
        recipe = json.loads(raw)
        if recipe.get("features") != list(NODE_FEATURES):
            raise ModelError("was trained on other node features than this service builds")
        if recipe.get("classes") != list(CLASSES):
            raise ModelError("predicts other classes than this service reports")
        names = {i.name for i in sess.get_inputs()}
        if names != {"features", "neighbors", "offsets", "mask", "positions"}:
            raise ModelError(f"has inputs {sorted(names)}, not the SC-Transformer's")
        gp = GraphParams(SupervoxelParams(**recipe["supervoxels"]), float(recipe["radius_m"]), int(recipe["neighbors"]))
        refiner = None
        packed = sess.get_modelmeta().custom_metadata_map.get(REFINER_KEY)
        if packed is not None:
            if recipe.get("refiner_features") != list(REFINE_FEATURES):
                raise ModelError("carries a voxel refiner trained on other voxel features than this service builds")
            try:
                refiner = Refiner(base64.b64decode(packed))
            except Exception as exc:  # noqa: BLE001  onnxruntime's own untyped errors
                raise ModelError(f"carries a voxel refiner onnxruntime cannot load: {str(exc)[:200]}") from None
        return cls(sess, recipe, gp, refiner)

    def logits(self, g: SupervoxelGraph) -> NDArray[np.float32]:
        """(S, C) class logits of the graph's nodes."""
        feeds = {"features": g.features, "neighbors": g.neighbors.astype(np.int64), "offsets": g.offsets,
                 "mask": g.mask.astype(np.float32), "positions": g.positions}
        return np.asarray(self.session.run(["logits"], feeds)[0], np.float32)  # type: ignore[attr-defined]


def softmax(logits: NDArray[np.float32]) -> NDArray[np.float64]:
    z = logits.astype(np.float64) - logits.max(1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(1, keepdims=True)


TILE_NODES = 20_000  # core nodes per run of the graph: bounds memory (a tile holds its halo too)


def supervoxel_probabilities(model: SCModel, g: SupervoxelGraph) -> NDArray[np.float64]:
    """(S, C) class probabilities per node, in CLASSES order. The graph runs in tiles with every node within the
    model's layers' reach of their core, so each node's result is the one the whole graph would give."""
    logits = np.zeros((len(g), len(CLASSES)), np.float32)
    for t in tiles(g, core_nodes=TILE_NODES, hops=int(model.recipe.get("layers", 3))):
        logits[t.nodes[:t.core]] = model.logits(t.graph)[:t.core]
    return softmax(logits)


def best_class(p: NDArray[np.float64]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """ComponentType value of each row's most likely class and its probability."""
    best = p.argmax(1)
    return np.asarray(CLASSES, np.int64)[best], p[np.arange(p.shape[0]), best]


def classify_supervoxels(model: SCModel, g: SupervoxelGraph) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Per node: ComponentType value of the most likely class and its softmax probability."""
    return best_class(supervoxel_probabilities(model, g))


def refine_voxels(model: SCModel, vc: VoxelCloud, voxel_label: IntArray, node_probs: FloatArray,
                  centroids: FloatArray, frame: BridgeFrame) -> NDArray[np.float64]:
    """(V, C) class probabilities per voxel: the model's voxel refiner where it carries one, else each voxel's
    supervoxel's."""
    if model.refiner is None:
        return node_probs[voxel_label]
    return softmax(model.refiner.logits(voxel_features(vc, voxel_label, node_probs, centroids, frame)))
