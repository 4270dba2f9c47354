"""Train the SC-Transformer on cached supervoxel graphs (`make_graphs.py`) and export it to ONNX with its recipe.

    python services/mapper/training/train.py --graphs .data/segmenter-graphs/train --holdout 2 --steps 1500 \
        --out .data/segmenter-run

Each step is one crop: a window of --crop nodes contiguous along the bridge axis of a random training twin,
neighbours outside it masked. Loss: cross-entropy weighted per node by sqrt(points) (the metric is point IoU)
and per class by 1 / sqrt(its share of points), so bearings (a fraction of a per cent of the points) count.
AdamW, cosine learning rate, everything seeded; the last --holdout twins (by seed) are not trained on and
scored after training (supervoxel labels -> per-point IoU), for the log only: the model is the last step's.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from network import SCTransformer  # noqa: E402

from bridgeinspect.mapper.scmodel import CLASSES, META_KEY, GraphParams  # noqa: E402
from bridgeinspect.mapper.supervoxelgraph import NODE_FEATURES, SupervoxelGraph, subgraph, tiles  # noqa: E402

EVAL = (1, 2, 3, 4, 5)  # indices in CLASSES of deck, girder, cross-frame, pier, bearing


def load(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as d:
        return {k: d[k] for k in d.files}


def graph_of(d: dict[str, np.ndarray]) -> SupervoxelGraph:
    return SupervoxelGraph(d["features"], d["neighbors"].astype(np.int64), d["offsets"], d["mask"], d["positions"])


def tensors(g: SupervoxelGraph) -> tuple[torch.Tensor, ...]:
    return (torch.from_numpy(g.features), torch.from_numpy(g.neighbors), torch.from_numpy(g.offsets),
            torch.from_numpy(g.mask.astype(np.float32)), torch.from_numpy(g.positions))


def predict(model: SCTransformer, g: SupervoxelGraph, hops: int) -> np.ndarray:
    out = np.zeros((len(g), len(CLASSES)), np.float32)
    with torch.no_grad():
        for t in tiles(g, core_nodes=20000, hops=hops):
            out[t.nodes[:t.core]] = model(*tensors(t.graph))[:t.core].numpy()
    return out


def point_iou(d: dict[str, np.ndarray], node_class: np.ndarray) -> dict[str, float]:
    pc = node_class[d["point_node"]]
    lut = np.full(16, -1)
    lut[list(CLASSES)] = np.arange(len(CLASSES))
    gc = lut[d["point_class"].astype(np.int64)]
    v = d["point_valid"]
    out = {}
    for c in EVAL:
        inter, union = np.sum((pc == c) & (gc == c) & v), np.sum(((pc == c) | (gc == c)) & v)
        if np.sum((gc == c) & v):
            out[str(CLASSES[c])] = float(inter / union) if union else 0.0
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--graphs", default=".data/segmenter-graphs/train")
    ap.add_argument("--out", default=".data/segmenter-run")
    ap.add_argument("--holdout", type=int, default=2)
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--crop", type=int, default=6000)
    ap.add_argument("--lr", type=float, default=2e-3)
    ap.add_argument("--seed", type=int, default=19)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--d", type=int, default=64)
    ap.add_argument("--layers", type=int, default=3)
    ap.add_argument("--name", default="sc-transformer-v1", help="the model's name in its recipe")
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    torch.set_num_threads(a.threads)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(a.seed)
    files = sorted(Path(a.graphs).glob("twin-*.npz"))
    train_files, hold_files = files[:len(files) - a.holdout], files[len(files) - a.holdout:]
    data = [load(f) for f in train_files]
    feats = np.concatenate([d["features"] for d in data])
    mean, std = feats.mean(0), feats.std(0) + 1e-3
    pts = np.zeros(len(CLASSES))
    for d in data:
        y = d["target"].astype(np.int64)
        np.add.at(pts, y[y >= 0], d["point_counts"][y >= 0])
    share = pts / pts.sum()
    cw = np.where(share > 0, 1.0 / np.sqrt(np.maximum(share, 1e-6)), 0.0)
    cw = cw / np.sum(cw * share)
    print(json.dumps({"train_twins": [f.stem for f in train_files], "holdout": [f.stem for f in hold_files],
                      "nodes": int(feats.shape[0]), "class_point_share": share.round(4).tolist(),
                      "class_weight": cw.round(3).tolist()}), flush=True)
    model = SCTransformer(len(NODE_FEATURES), len(CLASSES), d=a.d, layers=a.layers)
    model.mean.copy_(torch.from_numpy(mean.astype(np.float32)))
    model.std.copy_(torch.from_numpy(std.astype(np.float32)))
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=a.lr, total_steps=a.steps, pct_start=0.1)
    orders = [np.argsort(d["positions"][:, 0], kind="stable") for d in data]
    cwt = torch.from_numpy(cw.astype(np.float32))
    t0 = time.perf_counter()
    run = 0.0
    for step in range(a.steps):
        i = int(rng.integers(len(data)))
        d, order = data[i], orders[i]
        s0 = int(rng.integers(max(1, order.size - a.crop)))
        nodes = order[s0:s0 + a.crop]
        t = subgraph(graph_of(d), nodes, nodes.size).graph
        y = torch.from_numpy(d["target"][nodes].astype(np.int64))
        w = torch.from_numpy(np.sqrt(d["point_counts"][nodes]).astype(np.float32)) * (y >= 0)
        logits = model(*tensors(t))
        ce = torch.nn.functional.cross_entropy(logits, y.clamp(min=0), weight=cwt, reduction="none")
        loss = (ce * w).sum() / (w * cwt[y.clamp(min=0)]).sum().clamp(min=1e-6)
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        sched.step()
        run = 0.98 * run + 0.02 * float(loss.detach()) if step else float(loss.detach())
        if step % 10 == 0 or step == a.steps - 1:
            print(json.dumps({"step": step, "loss": round(run, 4), "lr": round(sched.get_last_lr()[0], 6),
                              "minutes": round((time.perf_counter() - t0) / 60, 2)}), flush=True)
    minutes = (time.perf_counter() - t0) / 60
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    torch.save(model.state_dict(), out / "last.pt")
    if (Path(a.graphs) / "recipe.json").exists():
        (out / "recipe.json").write_text((Path(a.graphs) / "recipe.json").read_text())
    model.eval()
    hold = {}
    for f in hold_files:
        d = load(f)
        hold[f.stem] = point_iou(d, predict(model, graph_of(d), a.layers).argmax(1))
        print(json.dumps({"holdout": f.stem, "iou": hold[f.stem]}), flush=True)
    export(model, out / "model.onnx", a.layers, a.name)
    summary = {"train_minutes": round(minutes, 2), "steps": a.steps, "crop_nodes": a.crop, "seed": a.seed,
               "threads": a.threads, "d": a.d, "layers": a.layers, "train_twins": len(train_files),
               "train_nodes": int(feats.shape[0]), "holdout_iou": hold,
               "parameters": int(sum(p.numel() for p in model.parameters()))}
    (out / "train_summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary), flush=True)


def export(model: SCTransformer, path: Path, layers: int, name: str) -> None:
    """ONNX (opset 17) with a dynamic node count and the recipe in metadata_props."""
    import onnx

    s, k = 64, GraphParams().neighbors
    dummy = (torch.zeros(s, len(NODE_FEATURES)), torch.zeros(s, k, dtype=torch.int64), torch.zeros(s, k, 3),
             torch.ones(s, k), torch.zeros(s, 3))
    names = ["features", "neighbors", "offsets", "mask", "positions"]
    torch.onnx.export(model, dummy, str(path), input_names=names, output_names=["logits"], opset_version=17,
                      dynamic_axes={n: {0: "nodes"} for n in [*names, "logits"]}, dynamo=False)
    m = onnx.load(str(path))
    recipe = {**GraphParams().describe(), "layers": layers, "name": name}
    m.metadata_props.add(key=META_KEY, value=json.dumps(recipe))
    onnx.save(m, str(path))


if __name__ == "__main__":
    main()
