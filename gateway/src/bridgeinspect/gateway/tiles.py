"""Level-of-detail tiles of an inspection's point clouds, built once per cloud and read back for the viewer.

Building is the gateway's own long-running operation (BuildCloudTilesRequest on the shared OperationManager):
progress per stage, cancellation between tiles, and the tiles under the operation's prefix
(`{inspection}/gateway/{op}/viewer-tiles/{node}.bin`, the hierarchy in `octree.json`), deleted if the build
fails. The operation's request id is derived from the cloud's key and size, so every viewer that opens the
cloud gets the same operation and the cloud is tiled once. Reading: hierarchy documents and decoded tiles
are cached in memory (bounded), and picks walk only the nodes the pick volume meets, nearest first.
"""

from __future__ import annotations

import threading
import time
import uuid
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from google.longrunning import operations_proto_pb2 as lro
from google.protobuf import duration_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.core.operations import OperationContext, OperationManager
from bridgeinspect.gateway import octree, plyio, storage_usage
from bridgeinspect.gateway.picking import Pick, Ray, in_volume, pick_points
from bridgeinspect.gateway.resources import GatewayContext
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

TILE_DIR = "viewer-tiles/"
FORMAT = "bridgeinspect-octree/1"
CACHE_POINTS = 6_000_000
UPLOAD_THREADS = 8


def request_id_of(cloud: common_pb2.ArtifactRef) -> str:
    """The build's idempotency key: one per cloud object (key and size)."""
    return str(uuid.uuid5(uuid.NAMESPACE_URL, f"bridgeinspect:viewer-tiles:{cloud.key}:{cloud.size_bytes}"))


def start_build(ops: OperationManager, inspection: str, cloud: common_pb2.ArtifactRef) -> lro.Operation:
    """The tile build of a cloud: started on first call, the same operation afterwards."""
    return ops.start(gw.BuildCloudTilesRequest(inspection=inspection, cloud=cloud), inspection=inspection,
                     request_id=request_id_of(cloud))


def read_cloud(data: bytes) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(points, rgb uint8 or None, element ids or None) of a PLY cloud."""
    vertex = plyio.read_ply(data).get("vertex")
    if vertex is None:
        raise ValueError("the PLY has no vertex element")
    pts = plyio.vertex_columns(vertex, "x", "y", "z")
    if pts is None:
        raise ValueError("the PLY has no x, y, z vertex properties")
    rgb = plyio.vertex_columns(vertex, "red", "green", "blue")
    if rgb is not None and rgb.dtype.kind == "f":
        rgb = np.clip(rgb * (255.0 if rgb.max(initial=0) <= 1.0 else 1.0), 0, 255)
    names = vertex.dtype.names or ()
    elements = np.asarray(vertex["element_id"]) if "element_id" in names else None
    return pts.astype(np.float64), None if rgb is None else rgb.astype(np.uint8), elements


def octree_document(tree: octree.Octree, pts: np.ndarray, *, has_rgb: bool, has_elements: bool,
                    tile_prefix: str, source: str, build_s: float) -> dict[str, Any]:
    """The hierarchy the viewer and the picker read: bounds and every node's box, spacing and count."""
    return {"format": FORMAT, "source": source, "point_count": tree.point_count,
            "bounds_min": pts.min(axis=0).tolist(), "bounds_max": pts.max(axis=0).tolist(),
            "root_min": tree.box_min.tolist(), "root_size": tree.size, "grid": 1 << tree.grid_bits,
            "depth": tree.depth, "has_rgb": has_rgb, "has_elements": has_elements, "tile_prefix": tile_prefix,
            "bytes_per_point": octree.TILE_BYTES_PER_POINT, "build_seconds": round(build_s, 3),
            "nodes": [{"name": n.name, "level": n.level, "count": int(len(n.indices)), "min": n.box_min.tolist(),
                       "size": n.size, "spacing": n.spacing} for n in tree.nodes]}


class TileBuilder:
    """The handler of BuildCloudTilesRequest operations."""

    def __call__(self, ctx: OperationContext, request: gw.BuildCloudTilesRequest) -> gw.CloudTiles:
        started = time.perf_counter()
        ctx.progress("read", 1, f"reading {request.cloud.key.rsplit('/', 1)[-1]}")
        pts, rgb, elements = read_cloud(ctx.store.get_bytes(request.cloud.key))
        meta = ctx.metadata
        assert isinstance(meta, gw.BuildCloudTilesMetadata), type(meta)
        meta.points_read = len(pts)
        ctx.progress("octree", 15, f"sorting {len(pts):,} points into the octree")
        tree = octree.build_octree(pts)
        ctx.check_cancelled()
        prefix = ctx.artifact_key(TILE_DIR)
        total = len(tree.nodes)

        def write(node: octree.Node) -> None:
            idx = node.indices
            tile = octree.encode_tile(pts[idx], node.box_min, node.size, colors=None if rgb is None else rgb[idx],
                                      elements=None if elements is None else elements[idx])
            ctx.store.put_bytes(tile, f"{prefix}{node.name}.bin", media_type="application/octet-stream",
                                role="cloud_tile")

        with ThreadPoolExecutor(UPLOAD_THREADS, thread_name_prefix="tiles") as pool:
            for done, _ in enumerate(pool.map(write, tree.nodes), start=1):
                if done % 16 == 0 or done == total:
                    ctx.check_cancelled()
                    meta.nodes_written = done
                    ctx.progress("tiles", 30 + 68 * done / total, f"tile {done} of {total}", done=done,
                                 total=total)
        elapsed = time.perf_counter() - started
        doc = octree_document(tree, pts, has_rgb=rgb is not None, has_elements=elements is not None,
                              tile_prefix=prefix, source=request.cloud.key, build_s=elapsed)
        ref = ctx.put_json(doc, "octree.json", role="cloud_octree")
        storage_usage.record(ctx.store, ctx.inspection, [ref])  # the tiles it names are all written by now
        ctx.progress("done", 100, f"{total} tiles of {len(pts):,} points")
        return gw.CloudTiles(octree=ref, point_count=len(pts), node_count=total, depth=tree.depth,
                             build_duration=duration_pb2.Duration(seconds=int(elapsed),
                                                                  nanos=int((elapsed % 1) * 1e9)))


@dataclass
class LoadedNode:
    points: np.ndarray
    elements: np.ndarray


class TileReader:
    """Hierarchies and decoded tiles in memory, bounded by CACHE_POINTS points."""

    def __init__(self, gctx: GatewayContext) -> None:
        self.gctx = gctx
        self.docs: OrderedDict[str, dict[str, Any]] = OrderedDict()
        self.nodes: OrderedDict[str, LoadedNode] = OrderedDict()
        self.cached_points = 0
        self.lock = threading.Lock()

    def document(self, key: str) -> dict[str, Any]:
        with self.lock:
            if key in self.docs:
                return self.docs[key]
        doc = self.gctx.store.get_json(key)
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise ValueError(f"{key} is not a {FORMAT} document")
        doc["by_name"] = {n["name"]: n for n in doc["nodes"]}
        with self.lock:
            self.docs[key] = doc
            while len(self.docs) > 32:
                self.docs.popitem(last=False)
        return doc

    def tile_bytes(self, doc: dict[str, Any], name: str) -> bytes:
        return self.gctx.store.get_bytes(f"{doc['tile_prefix']}{name}.bin")

    def node(self, doc: dict[str, Any], name: str) -> LoadedNode:
        key = f"{doc['tile_prefix']}{name}.bin"
        with self.lock:
            if key in self.nodes:
                self.nodes.move_to_end(key)
                return self.nodes[key]
        info = doc["by_name"][name]
        pts, el, _ = octree.decode_tile(self.gctx.store.get_bytes(key), int(info["count"]),
                                        np.asarray(info["min"], float), float(info["size"]))
        loaded = LoadedNode(pts, el)
        with self.lock:
            self.nodes[key] = loaded
            self.cached_points += len(pts)
            while self.cached_points > CACHE_POINTS and len(self.nodes) > 1:
                _, old = self.nodes.popitem(last=False)
                self.cached_points -= len(old.points)
        return loaded

    def neighbours(self, doc: dict[str, Any], point: np.ndarray, radius: float) -> np.ndarray:
        """Every point of the cloud within `radius` metres of `point` (full resolution)."""
        out = []
        for n in doc["nodes"]:
            lo = np.asarray(n["min"], float)
            if np.all(point + radius >= lo) and np.all(point - radius <= lo + n["size"]):
                pts = self.node(doc, n["name"]).points
                out.append(pts[np.linalg.norm(pts - point, axis=1) <= radius])
        return np.concatenate(out) if out else np.empty((0, 3))

    def pick(self, doc: dict[str, Any], ray: Ray, *, r0: float, slope: float, t_max: float = np.inf
             ) -> tuple[Pick | None, int]:
        """The first surface of the cloud in the pick volume (full resolution); also the nodes read."""
        nodes = doc["nodes"]
        lo = np.array([n["min"] for n in nodes], float)
        size = np.array([n["size"] for n in nodes], float)
        hi = lo + size[:, None]
        # Slab test against each node's box grown by the pick radius at its far side (conservative).
        far = np.linalg.norm(np.maximum(np.abs(lo - ray.origin), np.abs(hi - ray.origin)), axis=1)
        grow = (r0 + slope * np.minimum(far, t_max))[:, None]
        d = np.where(np.abs(ray.direction) < 1e-12, 1e-12, ray.direction)
        t1, t2 = (lo - grow - ray.origin) / d, (hi + grow - ray.origin) / d
        t_in = np.minimum(t1, t2).max(axis=1)
        t_out = np.maximum(t1, t2).min(axis=1)
        hit = (t_out >= np.maximum(t_in, 0.0)) & (t_in <= t_max)
        order = np.flatnonzero(hit)[np.argsort(t_in[hit])]
        gathered: list[np.ndarray] = []
        best, read = np.inf, 0
        for i in order:
            if t_in[i] > best:
                break
            pts = self.node(doc, nodes[i]["name"]).points
            read += 1
            inside, t, _ = in_volume(pts, ray, r0=r0, slope=slope)
            inside &= t <= t_max
            if inside.any():
                gathered.append(pts[inside])
                first = float(t[inside].min())
                # Nodes entered beyond the first hit plus a front-surface window cannot hold a nearer surface.
                best = min(best, first + max(4 * (r0 + slope * first), 0.02))
        if not gathered:
            return None, read
        found = pick_points(np.concatenate(gathered), ray, r0=r0, slope=slope)
        return found, read
