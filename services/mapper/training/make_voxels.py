"""Training data for the per-voxel refiner (`bridgeinspect.mapper.voxelrefine`): for each cached supervoxel graph
(`make_graphs.py`) of a twin the graph network was NOT trained on, the twin's cloud again (deterministic: the same
points), its voxels, the graph network's supervoxel probabilities, the refiner's voxel features and each voxel's
ground-truth class (its valid points' majority, as an index into scmodel.CLASSES; -1 when none). One npz per twin.

    python services/mapper/training/make_voxels.py --graphs .data/refiner-graphs/train --model MODEL.onnx \
        --out .data/refiner-voxels

Only twins the graph network never saw: on its own training twins its probabilities are surer than on a new
bridge, and a refiner trained on them would learn to trust them too much.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from make_graphs import seeds_arg  # noqa: E402
from twin_cloud import twin_cloud  # noqa: E402

from bridgeinspect.mapper.regiongrowing import estimate_frame  # noqa: E402
from bridgeinspect.mapper.scmodel import CLASSES, SCModel, supervoxel_probabilities  # noqa: E402
from bridgeinspect.mapper.segmentation_eval import truth_from_twin  # noqa: E402
from bridgeinspect.mapper.supervoxelgraph import SupervoxelGraph  # noqa: E402
from bridgeinspect.mapper.supervoxels import describe, voxelize  # noqa: E402
from bridgeinspect.mapper.voxelrefine import voxel_features  # noqa: E402


def one(path: Path, family: str, model: SCModel, spacing_m: float) -> dict[str, np.ndarray]:
    from bridgeinspect.quality_sim.twin.bridges import random_params

    seed = int(path.stem.split("-")[1])
    with np.load(path) as z:
        d = {k: z[k] for k in z.files}
    p = random_params(np.random.default_rng(seed), family=family)
    pts, nrm, col, eid, bridge = twin_cloud(p, seed, spacing_m=spacing_m)
    if pts.shape[0] != d["point_node"].size:
        raise SystemExit(f"{path.name}: the cloud has {pts.shape[0]} points, the cached graph {d['point_node'].size}")
    vc = voxelize(pts, normals=nrm, colors=col, params=model.graph.supervoxels)
    label = np.zeros(len(vc), np.int64)
    label[vc.point_voxel] = d["point_node"]
    if not np.array_equal(label[vc.point_voxel], d["point_node"]):
        raise SystemExit(f"{path.name}: the cached supervoxels do not follow the voxels")
    sv = describe(vc, label)
    g = SupervoxelGraph(d["features"], d["neighbors"].astype(np.int64), d["offsets"], d["mask"], d["positions"])
    probs = supervoxel_probabilities(model, g)
    feats = voxel_features(vc, label, probs, sv.centroids, estimate_frame(vc))
    truth = truth_from_twin(eid, {e.id: e.type for e in bridge.elements})
    lut = np.full(max(CLASSES) + 1, -1, np.int64)
    lut[list(CLASSES)] = np.arange(len(CLASSES))
    c = lut[np.clip(truth.point_class, 0, lut.size - 1)]
    keep = truth.valid & (c >= 0)
    votes = np.zeros((len(vc), len(CLASSES)), np.int64)
    np.add.at(votes, (vc.point_voxel[keep], c[keep]), 1)
    target = np.where(votes.sum(1) > 0, votes.argmax(1), -1)
    return {"features": feats, "target": target.astype(np.int8), "counts": vc.counts.astype(np.int32),
            "node_class": probs.argmax(1)[label].astype(np.int8)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--graphs", default=".data/refiner-graphs/train")
    ap.add_argument("--family", default="train", choices=["train", "val"])
    ap.add_argument("--model", required=True, help="the graph network (ONNX) whose probabilities are refined")
    ap.add_argument("--out", default=".data/refiner-voxels")
    ap.add_argument("--spacing", type=float, default=0.05)
    ap.add_argument("--seeds", default="", help="only these twins (make_graphs' --seeds form); default all")
    a = ap.parse_args()
    only = set(seeds_arg(a.seeds)) if a.seeds else None
    model = SCModel.load(Path(a.model).read_bytes())
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    for f in sorted(Path(a.graphs).glob("twin-*.npz")):
        dst = out / f.name
        if ".tmp" in f.name or dst.exists() or (only is not None and int(f.stem.split("-")[1]) not in only):
            continue
        t0 = time.perf_counter()
        d = one(f, a.family, model, a.spacing)
        np.savez_compressed(dst.with_suffix(".tmp.npz"), **d)
        dst.with_suffix(".tmp.npz").rename(dst)
        print(json.dumps({"twin": f.stem, "voxels": int(d["target"].size),
                          "seconds": round(time.perf_counter() - t0, 1)}), flush=True)


if __name__ == "__main__":
    main()
