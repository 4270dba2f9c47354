"""Component segmentation against the twin's ground truth (seed 001 §3.2's metrics): per-class point IoU, mean
IoU, instance precision and recall, centre RMSE and yaw error of matched instances.

Ground truth comes from per-point twin element ids and the element types. The twin's types fold into the
classes the recogniser reports: splice plates into girders (they are parts of girders), gusset plates and
concrete diaphragms into cross-frames (bracing between girders), pier caps, columns and walls into piers.
Outliers (element id -1) are left out of every count. Ground-truth instances are the twin's elements of
the primary types (deck, girder or beam, cross-frame or diaphragm, pier cap / column / wall, bearing, abutment,
barrier) with at least `min_points` points; a predicted instance matches the unmatched ground-truth instance of
its class it overlaps most when their point IoU is >= 0.5 (greedy, best IoU first).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .components import Instance, upright_box
from .regiongrowing import ABUTMENT, BEARING, CROSS_FRAME, DECK, GIRDER, GROUND, PIER, RAILING, UNSPECIFIED
from .supervoxels import FloatArray, IntArray

# The five classes of the acceptance table (girders, deck, cross-frames, piers, bearings), seed 001's focus.
EVAL_CLASSES = (GIRDER, DECK, CROSS_FRAME, PIER, BEARING)
TWIN_CLASSES = {
    "deck": DECK, "steel_girder": GIRDER, "concrete_beam": GIRDER, "splice_plate": GIRDER,
    "cross_frame": CROSS_FRAME, "diaphragm": CROSS_FRAME, "gusset_plate": CROSS_FRAME,
    "pier_column": PIER, "pier_wall": PIER, "pier_cap": PIER, "bearing": BEARING, "abutment": ABUTMENT,
    "barrier": RAILING, "ground": GROUND,
}  # fmt: skip
INSTANCE_TYPES = frozenset({"deck", "steel_girder", "concrete_beam", "cross_frame", "diaphragm", "pier_column",
                            "pier_wall", "pier_cap", "bearing", "abutment", "barrier"})
CLASS_NAMES = {DECK: "deck", GIRDER: "girder", CROSS_FRAME: "cross_frame", PIER: "pier", BEARING: "bearing",
               ABUTMENT: "abutment", RAILING: "railing", GROUND: "ground", UNSPECIFIED: "unspecified"}


@dataclass
class Truth:
    """Per-point ground truth: class (ComponentType value), instance element id (-1 when none), validity."""

    point_class: IntArray
    instance: IntArray
    valid: np.ndarray  # bool, False on outliers


def truth_from_twin(element_id: np.ndarray, types: dict[int, str]) -> Truth:
    """Ground truth from per-point twin element ids and the id -> type legend."""
    eid = np.asarray(element_id, np.int64)
    top = int(max(types, default=-1))
    cls_of = np.zeros(top + 2, np.int64)
    inst_of = np.zeros(top + 2, bool)
    for e, t in types.items():
        cls_of[e] = TWIN_CLASSES.get(t, UNSPECIFIED)
        inst_of[e] = t in INSTANCE_TYPES
    ok = (eid >= 0) & (eid <= top)
    safe = np.where(ok, eid, top + 1)
    return Truth(cls_of[safe], np.where(ok & inst_of[safe], eid, -1), ok)


@dataclass
class Evaluation:
    """Scores of one segmentation."""

    iou: dict[int, float]  # per class present in ground truth or prediction
    miou: float  # over EVAL_CLASSES present in the ground truth
    precision: float
    recall: float
    instance_accuracy: float  # matched / (predicted + ground truth - matched)
    position_rmse_m: float
    rotation_error_deg: float
    predicted: int
    ground_truth: int
    matched: dict[int, int] = field(default_factory=dict)  # predicted instance index -> element id
    points: dict[int, int] = field(default_factory=dict)  # ground-truth points per class


def _yaw_error(a: float, b: float) -> float:
    """Smallest angle between two upright boxes' yaws (a box is symmetric under 180-degree turns)."""
    d = abs((np.degrees(a - b) + 90.0) % 180.0 - 90.0)
    return float(d)


def evaluate(pred_class: IntArray, instances: list[Instance], truth: Truth, points: FloatArray, *,
             classes: tuple[int, ...] = EVAL_CLASSES, min_points: int = 50, iou_threshold: float = 0.5) -> Evaluation:
    """Score per-point classes and instances against ground truth (module docstring)."""
    v = truth.valid
    pc, gc = np.asarray(pred_class)[v], truth.point_class[v]
    iou, counts = {}, {}
    for c in sorted(set(np.unique(gc).tolist()) | set(np.unique(pc).tolist())):
        inter = int(np.sum((pc == c) & (gc == c)))
        union = int(np.sum((pc == c) | (gc == c)))
        iou[int(c)] = inter / union if union else 0.0
        counts[int(c)] = int(np.sum(gc == c))
    present = [c for c in classes if counts.get(c, 0) > 0]
    miou = float(np.mean([iou[c] for c in present])) if present else 0.0
    gi = np.where(v, truth.instance, -1)
    ids, sizes = np.unique(gi[gi >= 0], return_counts=True)
    gt = {int(e): int(s) for e, s in zip(ids, sizes, strict=True) if s >= min_points}
    gt_cls = {e: int(truth.point_class[np.flatnonzero(gi == e)[0]]) for e in gt}
    gt = {e: s for e, s in gt.items() if gt_cls[e] in classes}
    preds = [k for k, ins in enumerate(instances) if ins.cls in classes]
    cand = []
    for k in preds:
        ins = instances[k]
        seen, n = np.unique(gi[ins.points], return_counts=True)
        for ee, nn in zip(seen.tolist(), n.tolist(), strict=True):
            if ee in gt and gt_cls[ee] == ins.cls:
                cand.append((nn / (ins.points.size + gt[ee] - nn), k, ee))
    matched: dict[int, int] = {}
    used: set[int] = set()
    for q, k, e in sorted(cand, reverse=True):
        if q >= iou_threshold and k not in matched and e not in used:
            matched[k] = e
            used.add(e)
    tp = len(matched)
    d2, rot = [], []
    for k, e in matched.items():
        tb = upright_box(points[np.flatnonzero(gi == e)])
        pb_ = instances[k].box
        d2.append(float(np.sum((tb.centre - pb_.centre) ** 2)))
        rot.append(_yaw_error(tb.yaw, pb_.yaw))
    np_, ng = len(preds), len(gt)
    return Evaluation(
        iou=iou, miou=miou, precision=tp / np_ if np_ else 0.0, recall=tp / ng if ng else 0.0,
        instance_accuracy=tp / (np_ + ng - tp) if np_ + ng - tp else 0.0,
        position_rmse_m=float(np.sqrt(np.mean(d2))) if d2 else 0.0, rotation_error_deg=float(np.mean(rot)) if rot else 0.0,
        predicted=np_, ground_truth=ng, matched=matched, points=counts,
    )  # fmt: skip
