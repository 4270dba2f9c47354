"""Seed 001 §3.1's graph over supervoxels, as the SC-Transformer reads it: one node per supervoxel with its
multimodal feature vector, edges to its nearest supervoxels within the graph radius, each edge carrying the
neighbour's offset.

Node features (NODE_FEATURES, in this order) are in the bridge frame `estimate_frame` finds in the cloud (u along
the axis, v across, z up), and heights are relative to its levels, so a model trained on small bridges reads a
larger one in the same units: where the node sits (u / deck length, |v| / half width, z against the ground,
girder bottom, soffit and deck top), the PCA eigenvalues as square roots (metres) and their shape ratios
(linearity, planarity, scattering), the major and minor PCA axes and the mean oriented normal in the bridge
frame, the extent of its voxels along u, v, z, curvature, density, colour and log point count.

Edges: each node's K nearest supervoxel centroids within the radius, itself first; the rest of the K slots
repeat the node itself with `mask` False. Offsets are (neighbour - node) in the bridge frame, metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from .regiongrowing import BridgeFrame
from .supervoxels import FloatArray, IntArray, Supervoxels, VoxelCloud

NODE_FEATURES = (
    "u_rel", "v_rel", "z_ground", "z_girder", "z_soffit", "z_top", "z_span",
    "sqrt_ev1", "sqrt_ev2", "sqrt_ev3", "linearity", "planarity", "scattering",
    "major_u", "major_v", "major_z", "minor_u", "minor_v", "minor_z", "normal_u", "normal_v", "normal_z",
    "extent_u", "extent_v", "extent_z", "curvature", "density", "red", "green", "blue", "log_points",
)  # fmt: skip


@dataclass
class SupervoxelGraph:
    """Nodes, neighbours and offsets of a supervoxel graph (float32, as the model reads them)."""

    features: NDArray[np.float32]  # (S, F) NODE_FEATURES
    neighbors: IntArray  # (S, K) node indices, column 0 the node itself
    offsets: NDArray[np.float32]  # (S, K, 3) neighbour minus node centroid, bridge frame, metres
    mask: NDArray[np.bool_]  # (S, K) True where the slot is a real neighbour
    positions: NDArray[np.float32]  # (S, 3) centroid (u, v, z - ground) over the frame's extents (seed 001 eq. 20)

    def __len__(self) -> int:
        return int(self.features.shape[0])


def _extent(vc: VoxelCloud, label: IntArray, local: FloatArray, n: int) -> FloatArray:
    lo = np.full((n, 3), np.inf)
    hi = np.full((n, 3), -np.inf)
    for j in range(3):
        np.minimum.at(lo[:, j], label, local[:, j])
        np.maximum.at(hi[:, j], label, local[:, j])
    return hi - lo


def node_features(vc: VoxelCloud, sv: Supervoxels, frame: BridgeFrame) -> FloatArray:
    """(S, F) NODE_FEATURES of the supervoxels (module docstring)."""
    f = frame
    loc = f.local(sv.centroids)
    u, v, z = loc.T
    girder_depth = max(f.soffit_z - f.girder_bottom_z, 0.2)
    clearance = max(f.girder_bottom_z - f.ground_z, 0.5)
    ev = np.clip(sv.eigenvalues, 0.0, None)
    l1 = ev[:, 0] + 1e-12
    rot = np.stack([f.axis, f.across, np.array([0.0, 0.0, 1.0])])  # rows: u, v, z

    def in_frame(vec: FloatArray) -> FloatArray:
        return vec @ rot.T

    major = np.abs(in_frame(sv.axes[:, :, 0]))
    minor = np.abs(in_frame(sv.axes[:, :, 2]))
    nrm = in_frame(sv.normals)
    nrm[:, :2] = np.abs(nrm[:, :2])  # the bridge is symmetric across and along; z keeps up from down
    ext = _extent(vc, sv.voxel_label, f.local(vc.centres), len(sv))
    cols = [
        u / max(f.deck_length, 1.0) - 0.5, np.abs(v) / max(f.half_width, 0.5),
        (z - f.ground_z) / (clearance + girder_depth), (z - f.girder_bottom_z) / girder_depth,
        z - f.soffit_z, z - f.deck_top_z, (z - f.girder_bottom_z) / clearance,
        np.sqrt(ev[:, 0]), np.sqrt(ev[:, 1]), np.sqrt(ev[:, 2]),
        (ev[:, 0] - ev[:, 1]) / l1, (ev[:, 1] - ev[:, 2]) / l1, ev[:, 2] / l1,
        *major.T, *minor.T, *nrm.T, *ext.T, sv.curvature / (1.0 / 3.0), sv.density, *sv.colors.T,
        np.log1p(sv.point_counts.astype(np.float64)) / 10.0,
    ]  # fmt: skip
    out = np.stack(cols, 1)
    assert out.shape[1] == len(NODE_FEATURES)
    return out


def build_graph(vc: VoxelCloud, sv: Supervoxels, frame: BridgeFrame, *, radius_m: float, k: int) -> SupervoxelGraph:
    """The supervoxel graph (module docstring): K nearest within radius_m, itself first."""
    n = len(sv)
    loc = frame.local(sv.centroids)
    kk = min(k, n)
    dist, idx = cKDTree(sv.centroids).query(sv.centroids, k=kk, distance_upper_bound=radius_m)
    dist, idx = dist.reshape(n, kk), idx.reshape(n, kk)
    own = np.arange(n)[:, None]
    ok = np.isfinite(dist)
    # cKDTree puts the node itself first (distance 0); ties at 0 (duplicate centroids) may swap it, so force it
    idx[:, 0], ok[:, 0] = own[:, 0], True
    idx = np.where(ok, idx, own)
    if kk < k:  # a graph smaller than K nodes: pad with the node itself
        idx = np.c_[idx, np.repeat(own, k - kk, 1)]
        ok = np.c_[ok, np.zeros((n, k - kk), bool)]
    off = (loc[idx] - loc[:, None, :]).astype(np.float32)
    span = np.array([max(frame.deck_length, 1.0), max(2 * frame.half_width, 1.0),
                     max(frame.deck_top_z - frame.ground_z, 1.0)])
    pos = ((loc - np.array([0.0, 0.0, frame.ground_z])) / span).astype(np.float32)
    feats = node_features(vc, sv, frame).astype(np.float32)
    return SupervoxelGraph(feats, idx.astype(np.int64), np.where(ok[:, :, None], off, 0.0).astype(np.float32), ok, pos)


def supervoxel_targets(sv: Supervoxels, point_voxel: IntArray, point_class: IntArray, valid: np.ndarray,
                       classes: tuple[int, ...]) -> IntArray:
    """Training label per supervoxel: the index in `classes` of its points' majority class (-1: no valid point or
    a class outside `classes`)."""
    lut = np.full(max(max(classes), int(point_class.max(initial=0))) + 1, -1, np.int64)
    lut[list(classes)] = np.arange(len(classes))
    node = sv.voxel_label[point_voxel]
    c = lut[np.clip(point_class, 0, lut.size - 1)]
    keep = valid & (c >= 0)
    votes = np.zeros((len(sv), len(classes)), np.int64)
    np.add.at(votes, (node[keep], c[keep]), 1)
    return np.where(votes.sum(1) > 0, votes.argmax(1), -1)


@dataclass
class Tile:
    """A part of a graph the model runs on at once: its core nodes and the halo they need."""

    nodes: IntArray  # (T,) graph node indices, core first
    core: int  # nodes[:core] are the core
    graph: SupervoxelGraph  # the subgraph over `nodes`, neighbours renumbered (outside ones masked)


def subgraph(g: SupervoxelGraph, nodes: IntArray, core: int) -> Tile:
    """The graph restricted to `nodes` (neighbours outside them become masked self slots)."""
    where = np.full(len(g), -1, np.int64)
    where[nodes] = np.arange(nodes.size)
    nb = where[g.neighbors[nodes]]
    own = np.arange(nodes.size)[:, None]
    ok = g.mask[nodes] & (nb >= 0)
    nb = np.where(ok, nb, own)
    off = np.where(ok[:, :, None], g.offsets[nodes], 0.0).astype(np.float32)
    sub = SupervoxelGraph(g.features[nodes], nb, off, ok, g.positions[nodes])
    return Tile(nodes, core, sub)


def tiles(g: SupervoxelGraph, *, core_nodes: int, hops: int) -> list[Tile]:
    """Cover the graph with tiles of about `core_nodes` nodes, contiguous along the bridge axis, each with every
    node within `hops` graph hops of its core: an L-layer model gives each core node the same result as on the
    whole graph, in bounded memory."""
    order = np.argsort(g.positions[:, 0], kind="stable")
    out = []
    for start in range(0, len(g), core_nodes):
        core = order[start:start + core_nodes]
        have = np.zeros(len(g), bool)
        have[core] = True
        front = core
        for _ in range(hops):
            nxt = g.neighbors[front][g.mask[front]]
            nxt = np.unique(nxt[~have[nxt]])
            have[nxt] = True
            front = nxt
        halo = np.flatnonzero(have)
        halo = halo[~np.isin(halo, core)]
        out.append(subgraph(g, np.r_[core, halo], core.size))
    return out
