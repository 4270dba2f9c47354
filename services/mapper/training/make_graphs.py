"""Training data for the SC-Transformer: quality-sim twins of the TRAIN family (`random_params(family="train")`,
never the val family the study scores on), each sampled on its faces like the segmentation study
(`twin_cloud`: 5 cm spacing, 2 mm noise), voxelised (3 cm), grown into multimodal supervoxels, framed and turned
into a supervoxel graph (`supervoxelgraph.build_graph`) with per-supervoxel class targets; one npz per twin.

    python services/mapper/training/make_graphs.py --out .data/segmenter-graphs --family train --seeds 1-48
    python services/mapper/training/make_graphs.py --out .data/segmenter-graphs --family val --seeds 1001-1004

A twin whose npz exists is skipped (the cache is keyed by family, seed and the recipe's parameters).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from twin_cloud import twin_cloud  # noqa: E402

from bridgeinspect.mapper.regiongrowing import estimate_frame  # noqa: E402
from bridgeinspect.mapper.scmodel import CLASSES, GraphParams  # noqa: E402
from bridgeinspect.mapper.segmentation_eval import truth_from_twin  # noqa: E402
from bridgeinspect.mapper.supervoxelgraph import build_graph, supervoxel_targets  # noqa: E402
from bridgeinspect.mapper.supervoxels import describe, grow_supervoxels, voxelize  # noqa: E402


def seeds_arg(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.partition("-")
        out += list(range(int(a), int(b or a) + 1))
    return out


def one(seed: int, family: str, gp: GraphParams, spacing_m: float) -> dict[str, np.ndarray]:
    from bridgeinspect.quality_sim.twin.bridges import random_params

    p = random_params(np.random.default_rng(seed), family=family)
    pts, nrm, col, eid, bridge = twin_cloud(p, seed, spacing_m=spacing_m)
    truth = truth_from_twin(eid, {e.id: e.type for e in bridge.elements})
    vc = voxelize(pts, normals=nrm, colors=col, params=gp.supervoxels)
    sv = describe(vc, grow_supervoxels(vc, gp.supervoxels))
    frame = estimate_frame(vc)
    g = build_graph(vc, sv, frame, radius_m=gp.radius_m, k=gp.neighbors)
    y = supervoxel_targets(sv, vc.point_voxel, truth.point_class, truth.valid, CLASSES)
    return {"features": g.features, "neighbors": g.neighbors.astype(np.int32), "offsets": g.offsets,
            "mask": g.mask, "positions": g.positions, "target": y.astype(np.int8),
            "point_counts": sv.point_counts.astype(np.int32),
            "point_node": sv.voxel_label[vc.point_voxel].astype(np.int32),
            "point_class": truth.point_class.astype(np.int8), "point_valid": truth.valid}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=".data/segmenter-graphs")
    ap.add_argument("--family", default="train", choices=["train", "val"])
    ap.add_argument("--seeds", default="1-48")
    ap.add_argument("--spacing", type=float, default=0.05)
    a = ap.parse_args()
    gp = GraphParams()
    out = Path(a.out) / a.family
    out.mkdir(parents=True, exist_ok=True)
    (out / "recipe.json").write_text(json.dumps({"family": a.family, "spacing_m": a.spacing, **gp.describe()}))
    for s in seeds_arg(a.seeds):
        f = out / f"twin-{s:05d}.npz"
        if f.exists():
            continue
        t0 = time.perf_counter()
        d = one(s, a.family, gp, a.spacing)
        np.savez_compressed(f.with_suffix(".tmp.npz"), **d)
        f.with_suffix(".tmp.npz").rename(f)
        print(json.dumps({"seed": s, "nodes": int(d["features"].shape[0]), "points": int(d["point_node"].size),
                          "seconds": round(time.perf_counter() - t0, 1)}), flush=True)


if __name__ == "__main__":
    main()
