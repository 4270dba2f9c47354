"""What an evaluation shows a person: error breakdown, PR and learning curves, the model card."""

from __future__ import annotations

import csv
import hashlib
import json
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..boxes import pairwise_iou  # noqa: E402
from .coco_metrics import CocoResult, ImageBoxes  # noqa: E402
from .data import CLASSES  # noqa: E402

SIZE_BINS = ((0, 8), (8, 16), (16, 32), (32, 1e9))  # longer side of the ground-truth box, px


def error_breakdown(gt: list[ImageBoxes], det: list[ImageBoxes], nc: int, *, score: float) -> dict[str, dict]:
    """Per class at one score threshold: true positives (IoU >= 0.5), false positives split into
    localisation (0.1 <= IoU < 0.5 with an object of the class), duplicate (a matched object again), confusion
    (IoU >= 0.1 with another class's object) and background; misses split by object size."""
    out: dict[str, dict] = {}
    for k in range(nc):
        tp = loc = dup = conf = bg = 0
        missed = {f"{lo}-{hi if hi < 1e9 else 'inf'}px": [0, 0] for lo, hi in SIZE_BINS}  # missed, total
        for g, d in zip(gt, det, strict=True):
            gk = g.boxes[g.classes == k]
            sel = (d.classes == k) & (d.scored() >= score)
            dk, sk = d.boxes[sel], d.scored()[sel]
            order = np.argsort(-sk)
            dk = dk[order]
            matched = np.zeros(len(gk), bool)
            iou = pairwise_iou(dk, gk) if len(dk) and len(gk) else np.zeros((len(dk), len(gk)))
            other = g.boxes[g.classes != k]
            iou_other = pairwise_iou(dk, other) if len(dk) and len(other) else np.zeros((len(dk), 0))
            for i in range(len(dk)):
                cand = np.where(~matched, iou[i], -1) if len(gk) else np.zeros(0)
                if len(cand) and cand.max() >= 0.5:
                    matched[int(cand.argmax())] = True
                    tp += 1
                elif len(gk) and iou[i].max() >= 0.5:
                    dup += 1
                elif len(gk) and iou[i].max() >= 0.1:
                    loc += 1
                elif iou_other.shape[1] and iou_other[i].max() >= 0.1:
                    conf += 1
                else:
                    bg += 1
            side = np.maximum(gk[:, 2] - gk[:, 0], gk[:, 3] - gk[:, 1]) if len(gk) else np.zeros(0)
            for (lo, hi), key in zip(SIZE_BINS, missed, strict=True):
                inb = (side >= lo) & (side < hi)
                missed[key][0] += int((inb & ~matched).sum())
                missed[key][1] += int(inb.sum())
        out[CLASSES[k]] = {"score_threshold": score, "true_positives": tp,
                           "false_positives": {"localisation": loc, "duplicate": dup, "confusion": conf,
                                               "background": bg},
                           "missed_by_size": {key: {"missed": m, "of": t} for key, (m, t) in missed.items()}}
    return out


def write_curves(res: CocoResult, pr_png: Path, history: Path | None, learning_png: Path) -> None:
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=110)
    for k, name in enumerate(CLASSES):
        p = res.precision[0, :, k]
        if (p > -1).any():
            ax.plot(res.recall_points, np.where(p > -1, p, np.nan), label=f"{name} (AP50 {res.ap50[k]:.2f})")
    ax.set(xlabel="recall", ylabel="precision", xlim=(0, 1), ylim=(0, 1.02), title="PR at IoU 0.5, detector-val")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)  # low-precision tails sit bottom left
    fig.tight_layout()
    fig.savefig(pr_png)
    plt.close(fig)
    if history is None or not history.exists():
        return
    rows = list(csv.DictReader(history.open()))
    ep = [int(r["epoch"]) for r in rows]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), dpi=110)
    for key in ("box", "cls", "dfl"):
        a1.plot(ep, [float(r[key]) for r in rows], label=f"train {key}")
        if rows and f"val_{key}" in rows[-1]:
            a1.plot(ep, [float(r[f"val_{key}"]) if r.get(f"val_{key}") else np.nan for r in rows], "--",
                    label=f"val {key}")
    a1.set(xlabel="epoch", ylabel="loss (weighted, log scale)", title="loss", yscale="log")
    a1.legend(fontsize=7)
    a1.grid(alpha=0.3)
    for key in [c for c in (rows[-1].keys() if rows else []) if c.startswith("ap50_") or c == "map50_defects"]:
        a2.plot(ep, [float(r[key]) if r.get(key) else np.nan for r in rows], label=key)
    a2.set(xlabel="epoch", ylabel="AP50 on fixed val crops", ylim=(0, 1), title="validation AP50 (quick)")
    a2.legend(fontsize=7)
    a2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(learning_png)
    plt.close(fig)


OBJECT_CLASSES = {"bolt": "OBJECT_CLASS_BOLT", "crack": "OBJECT_CLASS_CRACK", "spall": "OBJECT_CLASS_SPALL",
                  "exposed_rebar": "OBJECT_CLASS_EXPOSED_REBAR", "efflorescence": "OBJECT_CLASS_EFFLORESCENCE",
                  "corrosion": "OBJECT_CLASS_CORROSION"}
BUILTIN_ID = "builtin-yolov8n-bridge6"


def write_model_card(model: Path, summary: dict, run: Path | None, models_dir: Path, docs_dir: Path) -> None:
    """Copies the ONNX graph into the package's models folder, writes its card (data, seed, epochs, wall time,
    metrics) and the built-in manifest entry the service registers; the plots go to docs_dir. What the card of
    the same graph already says (data, seed, training notes, the quick validation) is kept."""
    models_dir.mkdir(parents=True, exist_ok=True)
    docs_dir.mkdir(parents=True, exist_ok=True)
    target = models_dir / f"{BUILTIN_ID}.onnx"
    if model.resolve() != target.resolve():
        shutil.copyfile(model, target)
    sha = hashlib.sha256(target.read_bytes()).hexdigest()
    card_path = models_dir / f"{BUILTIN_ID}.card.json"
    old = json.loads(card_path.read_text()) if card_path.exists() else {}
    card: dict = old if old.get("sha256") == sha else {}
    card.update(file=target.name, sha256=sha, bytes=target.stat().st_size)
    previous = card.get("evaluation", {})
    card["evaluation"] = {**{k: previous[k] for k in ("quick_validation", "quick_validation_is") if k in previous},
                          **summary}
    if run is not None:
        if (run / "config.json").exists():
            card["training_config"] = json.loads((run / "config.json").read_text())
        hist = run / "history.csv"
        if hist.exists():
            rows = list(csv.DictReader(hist.open()))
            card.setdefault("training", {}).update(epochs=len(rows), wall_s=float(rows[-1]["wall_s"]) if rows else 0.0,
                                                   history=rows)
        for png in ("pr_curve.png", "learning_curve.png"):
            if (run / png).exists():
                shutil.copyfile(run / png, docs_dir / f"{BUILTIN_ID}.{png}")
    card_path.write_text(json.dumps(_json_safe(card), indent=1, allow_nan=False))
    pc = summary["per_class"]
    entry = {
        "name": f"models/{BUILTIN_ID}",
        "display_name": "Built-in YOLOv8n, bolts and five defect classes (twin-trained)",
        "description": ("YOLOv8-style detector (C2f, SPPF, PAN, DFL head) trained from scratch here on the twin's "
                        "detector-train crops; run it on 640 px tiles at native resolution (tile_size_px 640). "
                        "Card: bridgeinspect/detector/models/" + f"{BUILTIN_ID}.card.json"),
        "architecture": "MODEL_ARCHITECTURE_YOLOV8", "variant": "n", "format": "MODEL_FORMAT_ONNX",
        "weights": {"key": target.name, "sha256": sha, "size_bytes": str(target.stat().st_size),
                    "media_type": "application/octet-stream", "role": "model_weights"},
        "classes": [{"index": k, "object_class": OBJECT_CLASSES[n], "label": n} for k, n in enumerate(CLASSES)],
        "input_width_px": 640, "input_height_px": 640, "default_score_threshold": 0.25,
        "default_nms_iou_threshold": 0.6, "default_max_detections": 300, "is_default": True,
        "state": "MODEL_STATE_ACTIVE", "version": f"{BUILTIN_ID}@{sha[:12]}",
        "metrics": [{"object_class": OBJECT_CLASSES[n], "ap50": pc[n]["ap50"], "ap75": pc[n]["ap75"],
                     "ap": pc[n]["ap50_95"], "instances": str(pc[n]["instances"])}
                    for n in CLASSES if _finite(pc[n]["ap50"])],  # a class absent from val has no AP
        "labels": {"trained_on": "twin-detector-train", "builtin": "true"},
    }
    (models_dir / "builtin.json").write_text(json.dumps({"models": [entry]}, indent=1))


def _finite(x: float | None) -> bool:
    return x is not None and bool(np.isfinite(x))


def _json_safe(x: object) -> object:
    """NaN (the AP of a class absent from the data) as null: JSON has no NaN."""
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_json_safe(v) for v in x]
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def table5_markdown(summary: dict) -> str:
    """Seed 002's Table 5 layout (AP per class at IoU 0.5, with AP75 and AP50:95 beside it), the Hoiem error
    analysis (AP once each error kind is forgiven) and the errors at the operating threshold, as Markdown."""
    # The large-objects column is left out of a summary that lacks it.
    big = next((k for k in summary if k.startswith("bolt_ap50_ge")), "").removeprefix("bolt_ap50_")
    pc = summary["per_class"]

    def f(x: float | None) -> str:
        return "n/a" if not _finite(x) else f"{x:.3f}"

    lines = ["| class | instances | AP50 | AP75 | AP50:95 |" + (f" AP50, objects {big} (instances) |" if big else ""),
             "| --- | ---: | ---: | ---: | ---: |" + (" ---: |" if big else "")]
    lines += [f"| {n} | {v['instances']} | {f(v['ap50'])} | {f(v['ap75'])} | {f(v['ap50_95'])} |"
              + (f" {f(v['ap50_' + big])} ({v['instances_' + big]}) |" if big else "") for n, v in pc.items()]
    lines += [f"| **bolt** / **defects (mean over classes present)** | | {f(summary['bolt_ap50'])} / "
              f"{f(summary['defect_map50'])} | | {f(summary['bolt_ap50_95'])} / {f(summary['defect_map50_95'])} |"
              + (f" {f(summary['bolt_ap50_' + big])} / {f(summary['defect_map50_' + big])} |" if big else ""), ""]
    kinds = list(next(iter(pc.values()))["hoiem"])
    lines += ["| class | " + " | ".join(kinds) + " |", "| --- |" + " ---: |" * len(kinds)]
    lines += [f"| {n} | " + " | ".join(f(v["hoiem"][c]) for c in kinds) + " |" for n, v in pc.items()]
    score = next(iter(pc.values()))["errors"]["score_threshold"]
    sizes = list(next(iter(pc.values()))["errors"]["missed_by_size"])
    lines += ["", f"| class (score >= {score}) | TP | FP loc | FP dup | FP conf | FP bg | "
              + " | ".join(f"missed {s}" for s in sizes) + " |", "| --- |" + " ---: |" * (5 + len(sizes))]
    for n, v in pc.items():
        e = v["errors"]
        fp = e["false_positives"]
        miss = " | ".join(f"{m['missed']}/{m['of']}" for m in e["missed_by_size"].values())
        lines.append(f"| {n} | {e['true_positives']} | {fp['localisation']} | {fp['duplicate']} | {fp['confusion']} | "
                     f"{fp['background']} | {miss} |")
    return "\n".join(lines)
