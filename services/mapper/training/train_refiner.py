"""Train the per-voxel refiner (`bridgeinspect.mapper.voxelrefine`) on `make_voxels.py`'s data and pack it with
the graph network into one model file (the refiner's ONNX graph in the file's metadata, base64).

    python services/mapper/training/train_refiner.py --voxels .data/refiner-voxels --model v1.onnx \
        --out .data/refiner-run --name sc-transformer-v2

An MLP (features standardised inside it, two hidden layers, GELU) over single voxels. Each step is a batch of
voxels drawn uniformly from every twin's valid voxels; cross-entropy weighted per class by 1 / sqrt(its share of
points), as the graph network was (bearings are a fraction of a per cent of the points). AdamW, one-cycle
learning rate, everything seeded, one thread.
"""

from __future__ import annotations

import argparse
import base64
import json
import sys
import time
from pathlib import Path

import numpy as np
import torch
from torch import nn

sys.path.insert(0, str(Path(__file__).resolve().parent))

from score_refiner import voxel_iou  # noqa: E402
from train import load  # noqa: E402

from bridgeinspect.mapper.scmodel import CLASSES, META_KEY, REFINER_KEY  # noqa: E402
from bridgeinspect.mapper.voxelrefine import REFINE_FEATURES  # noqa: E402


class VoxelMLP(nn.Module):
    """Standardised voxel features -> class logits."""

    def __init__(self, n_features: int, n_classes: int, hidden: int) -> None:
        super().__init__()
        self.register_buffer("mean", torch.zeros(n_features))
        self.register_buffer("std", torch.ones(n_features))
        self.net = nn.Sequential(nn.Linear(n_features, hidden), nn.GELU(), nn.Linear(hidden, hidden), nn.GELU(),
                                 nn.Linear(hidden, n_classes))

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.net((features - self.mean) / self.std)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--voxels", nargs="+", default=[".data/refiner-voxels"], help="folders of make_voxels npz")
    ap.add_argument("--model", required=True, help="the graph network (ONNX) the refiner follows")
    ap.add_argument("--out", default=".data/refiner-run")
    ap.add_argument("--name", default="sc-transformer-v2")
    ap.add_argument("--holdout", type=int, default=0, help="last twins (by name) scored, not trained on")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--batch", type=int, default=4096)
    ap.add_argument("--hidden", type=int, default=64)
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--seed", type=int, default=19)
    ap.add_argument("--no-score", action="store_true", help="skip scoring every twin after training (score_refiner.py "
                    "scores twins it was not trained on)")
    a = ap.parse_args()
    torch.manual_seed(a.seed)
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    rng = np.random.default_rng(a.seed)
    files = sorted((f for v in a.voxels for f in Path(v).glob("twin-*.npz") if ".tmp" not in f.name),
                   key=lambda f: f.name)
    train_files, hold_files = files[:len(files) - a.holdout], files[len(files) - a.holdout:]
    data = [load(f) for f in train_files]
    x = np.concatenate([d["features"][d["target"] >= 0] for d in data])
    y = np.concatenate([d["target"][d["target"] >= 0] for d in data]).astype(np.int64)
    w = np.concatenate([d["counts"][d["target"] >= 0] for d in data]).astype(np.float64)
    pts = np.bincount(y, weights=w, minlength=len(CLASSES))
    share = pts / pts.sum()
    cw = np.where(share > 0, 1.0 / np.sqrt(np.maximum(share, 1e-6)), 0.0)
    cw = cw / np.sum(cw * share)
    print(json.dumps({"train_twins": [f.stem for f in train_files], "holdout": [f.stem for f in hold_files],
                      "voxels": int(y.size), "class_point_share": share.round(5).tolist(),
                      "class_weight": cw.round(3).tolist()}), flush=True)
    model = VoxelMLP(len(REFINE_FEATURES), len(CLASSES), a.hidden)
    model.mean.copy_(torch.from_numpy(x.mean(0).astype(np.float32)))
    model.std.copy_(torch.from_numpy((x.std(0) + 1e-3).astype(np.float32)))
    opt = torch.optim.AdamW(model.parameters(), lr=a.lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=a.lr, total_steps=a.steps, pct_start=0.1)
    xt, yt, wt = torch.from_numpy(x), torch.from_numpy(y), torch.from_numpy(w.astype(np.float32))
    cwt = torch.from_numpy(cw.astype(np.float32))
    t0 = time.perf_counter()
    run = 0.0
    for step in range(a.steps):
        i = torch.from_numpy(rng.integers(0, y.size, a.batch))
        ce = nn.functional.cross_entropy(model(xt[i]), yt[i], weight=cwt, reduction="none")
        loss = (ce * wt[i]).sum() / (wt[i] * cwt[yt[i]]).sum()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        run = 0.98 * run + 0.02 * float(loss.detach()) if step else float(loss.detach())
        if step % 200 == 0 or step == a.steps - 1:
            print(json.dumps({"step": step, "loss": round(run, 4), "minutes": round((time.perf_counter() - t0) / 60, 2)}),
                  flush=True)
    minutes = (time.perf_counter() - t0) / 60
    model.eval()
    scores = {}
    with torch.no_grad():
        for f in [] if a.no_score else files:
            d = load(f)
            pred = model(torch.from_numpy(d["features"])).argmax(1).numpy()
            scores[f.stem] = {"refined": voxel_iou(d["target"], pred, d["counts"]),
                              "supervoxel": voxel_iou(d["target"], d["node_class"], d["counts"]),
                              "trained_on": f in train_files}
            print(json.dumps({"twin": f.stem, **scores[f.stem]}), flush=True)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    torch.save(model.state_dict(), out / "refiner.pt")
    pack(model, Path(a.model), out / "model.onnx", a.name)
    summary = {"refiner_minutes": round(minutes, 2), "steps": a.steps, "batch": a.batch, "hidden": a.hidden,
               "seed": a.seed, "threads": 1, "train_twins": [f.stem for f in train_files], "voxels": int(y.size),
               "parameters": int(sum(p.numel() for p in model.parameters())), "voxel_iou": scores}
    (out / "refiner_summary.json").write_text(json.dumps(summary, indent=1))
    print(json.dumps(summary), flush=True)


def pack(model: VoxelMLP, graph_model: Path, path: Path, name: str) -> None:
    """The graph network's ONNX file with the refiner's ONNX graph and its feature names added to its metadata."""
    import onnx

    tmp = path.with_suffix(".refiner.onnx")
    torch.onnx.export(model, (torch.zeros(64, len(REFINE_FEATURES)),), str(tmp), input_names=["features"],
                      output_names=["logits"], opset_version=17,
                      dynamic_axes={"features": {0: "voxels"}, "logits": {0: "voxels"}}, dynamo=False)
    m = onnx.load(str(graph_model))
    props = {p.key: p.value for p in m.metadata_props}
    recipe = {**json.loads(props[META_KEY]), "name": name, "refiner_features": list(REFINE_FEATURES)}
    del m.metadata_props[:]
    m.metadata_props.add(key=META_KEY, value=json.dumps(recipe))
    m.metadata_props.add(key=REFINER_KEY, value=base64.b64encode(tmp.read_bytes()).decode("ascii"))
    onnx.save(m, str(path))
    tmp.unlink()


if __name__ == "__main__":
    main()
