"""Per-voxel refinement of the SC-Transformer's supervoxel classes: a small network (an MLP, trained in
`services/mapper/training/train_refiner.py`, run here as ONNX) that reads, for each voxel, its supervoxel's class
probabilities, those of the supervoxels around it, and the voxel's own geometry, and gives the voxel's class.

Why: a supervoxel is 15 cm across and the twin's bearing pads are 5-11 cm tall, so a pad shares supervoxels with
the seat below it and the girder above; with every supervoxel labelled perfectly a bearing still reaches only
about 0.69 IoU. Seed 001 classifies supervoxels and stops there; its own limit is where a supervoxel straddles
two components. The voxel keeps what tells them apart: its normal (a pad's sides stand vertical, the seat's top
faces up), its height against its neighbours and the bridge's levels, and its colour.

REFINE_FEATURES, in this order (metres where not said): own supervoxel's probabilities (one per scmodel class),
the mean probabilities of the supervoxels of its K nearest voxels, |normal u|, |normal v|, normal z (bridge
frame, oriented), |PCA normal z|, curvature (x 3, in [0, 1]), density, colour, height over and horizontal distance
from its supervoxel's centroid, heights against the girder bottom and the soffit, its height above the ground
over the clearance plus girder depth, how far the K nearest voxels reach below and above it, and the share of
them whose normal is vertical.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .regiongrowing import BridgeFrame
from .supervoxels import FloatArray, IntArray, VoxelCloud

NEAR_VOXELS = 12  # voxels whose supervoxels give a voxel its context (about 10 cm at 3 cm voxels, 5 cm points)
N_CLASSES = 9  # len(scmodel.CLASSES); kept here so this module does not import scmodel (scmodel imports it)
GEOMETRY_FEATURES = (
    "normal_u", "normal_v", "normal_z", "pca_normal_z", "curvature", "density", "red", "green", "blue",
    "dz_centroid", "dh_centroid", "z_girder_m", "z_soffit_m", "z_ground", "reach_below", "reach_above",
    "vertical_share",
)  # fmt: skip
REFINE_FEATURES = (*(f"p_own_{i}" for i in range(N_CLASSES)), *(f"p_near_{i}" for i in range(N_CLASSES)),
                   *GEOMETRY_FEATURES)


def voxel_features(vc: VoxelCloud, voxel_label: IntArray, node_probs: FloatArray, centroids: FloatArray,
                   frame: BridgeFrame) -> NDArray[np.float32]:
    """(V, F) REFINE_FEATURES of every voxel (module docstring); node_probs (S, C) per supervoxel, centroids
    (S, 3) metres."""
    n = len(vc)
    k = min(NEAR_VOXELS, n)
    _, idx = cKDTree(vc.centres).query(vc.centres, k=k)
    idx = np.asarray(idx).reshape(n, k)
    own = node_probs[voxel_label]
    near = node_probs[voxel_label[idx]].mean(1)
    rot = np.stack([frame.axis, frame.across, np.array([0.0, 0.0, 1.0])])
    nrm = vc.normals @ rot.T
    vertical = np.abs(vc.pca_normals[:, 2]) > 0.8
    z = vc.centres[:, 2]
    zn = z[idx]
    d = vc.centres - centroids[voxel_label]
    girder_depth = max(frame.soffit_z - frame.girder_bottom_z, 0.2)
    clearance = max(frame.girder_bottom_z - frame.ground_z, 0.5)
    geo = np.stack([
        np.abs(nrm[:, 0]), np.abs(nrm[:, 1]), nrm[:, 2], np.abs(vc.pca_normals[:, 2]), vc.curvature * 3.0,
        vc.density, *vc.colors.T, d[:, 2], np.linalg.norm(d[:, :2], axis=1), z - frame.girder_bottom_z,
        z - frame.soffit_z, (z - frame.ground_z) / (clearance + girder_depth), z - zn.min(1), zn.max(1) - z,
        vertical[idx].mean(1),
    ], 1)  # fmt: skip
    out = np.concatenate([own, near, geo], 1).astype(np.float32)
    assert out.shape[1] == len(REFINE_FEATURES)
    return out


class Refiner:
    """The per-voxel refiner's onnxruntime session (input `features` (V, F) float32, output `logits` (V, C))."""

    def __init__(self, data: bytes) -> None:
        import onnxruntime as ort

        opts = ort.SessionOptions()
        opts.intra_op_num_threads = 1  # one thread: the same bits every run
        opts.inter_op_num_threads = 1
        opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        self.session = ort.InferenceSession(data, sess_options=opts, providers=["CPUExecutionProvider"])

    def logits(self, features: NDArray[np.float32], batch: int = 200_000) -> NDArray[np.float32]:
        """(V, C) logits, in batches (bounded memory)."""
        parts = [np.asarray(self.session.run(["logits"], {"features": features[i:i + batch]})[0], np.float32)
                 for i in range(0, features.shape[0], batch)]
        return np.concatenate(parts) if parts else np.zeros((0, N_CLASSES), np.float32)
