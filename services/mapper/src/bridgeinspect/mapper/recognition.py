"""Component recognition end to end on plain arrays: voxels, multimodal supervoxels, then the classes of
either the region-growing baseline (rules on smooth regions) or seed 001's SC-Transformer (a graph Transformer
over the supervoxel graph, `scmodel`), instances with boxes, NMS, per-point labels.

Instances are grouped the same way for both methods (connected sets of one class's voxels); with the
SC-Transformer an instance's confidence is its voxels' mean class probability, so the contract's confidence
threshold (seed 001: p > 0.5) and NMS act on what the model says.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from .components import Instance, connected_instances, nms, point_labels, reassign_fragments
from .regiongrowing import GROUND, BridgeFrame, GrowParams, estimate_frame, region_growing_classes
from .scmodel import SCModel, best_class, refine_voxels, supervoxel_probabilities
from .supervoxelgraph import build_graph
from .supervoxels import (
    FloatArray,
    IntArray,
    SupervoxelParams,
    Supervoxels,
    VoxelCloud,
    describe,
    grow_supervoxels,
    voxelize,
)


@dataclass(frozen=True)
class RecognitionParams:
    """Everything the recogniser needs besides the cloud (defaults: the contract's)."""

    supervoxels: SupervoxelParams = SupervoxelParams()
    grow: GrowParams = GrowParams()
    nms_iou_threshold: float = 0.6
    confidence_threshold: float = 0.5
    min_instance_points: int = 50
    link_m: float = 0.0  # instance linkage; 0 means 2.5 voxel sizes or median voxel spacings, the larger
    types: tuple[int, ...] = ()  # ComponentType values to report; empty: all
    report_ground: bool = False  # the ground is context, not a component: no instance unless asked for
    model: SCModel | None = None  # the SC-Transformer; None: the region-growing baseline
    fragment_share: float = 0.0  # > 0: small sets join their neighbours (off: at 0.05 it cost SC 0.014 mIoU on benchmark-35)


@dataclass
class Recognition:
    """What recognition found, per point and per instance."""

    point_class: IntArray  # (N,) ComponentType value per input point
    point_instance: IntArray  # (N,) index into instances, -1 when none
    point_supervoxel: IntArray  # (N,)
    instances: list[Instance]
    supervoxels: Supervoxels
    frame: BridgeFrame
    seconds: dict[str, float] = field(default_factory=dict)
    supervoxel_point_class: IntArray | None = None  # (N,) the SC-Transformer's supervoxel classes before the voxel refiner


@dataclass
class Classified:
    """Recognition up to the classes: voxels, supervoxels, frame and either the SC-Transformer's supervoxel
    probabilities or the RG baseline's voxel classes (what the refiner, instances and NMS start from; a study
    keeps it to finish several ways on the same supervoxels)."""

    vc: VoxelCloud
    label: IntArray  # (V,) supervoxel of each voxel
    sv: Supervoxels
    frame: BridgeFrame
    probs: FloatArray | None  # (S, C) SC-Transformer class probabilities, or None for RG
    rg_class: IntArray | None  # (V,) RG voxel classes, or None for the SC-Transformer
    seconds: dict[str, float]  # per stage so far


def classify(points: FloatArray, normals: FloatArray, colors: np.ndarray | None = None, *,
             response: FloatArray | None = None, params: RecognitionParams = RecognitionParams(),
             progress: Callable[[str, float, str], None] | None = None) -> Classified:
    """Voxels, supervoxels and the classes (`recognise` for the whole)."""
    report = progress or (lambda stage, frac, msg: None)
    t = {"start": time.perf_counter()}
    sp = params.supervoxels
    report("voxels", 0.0, f"{len(points)} points on a {sp.voxel_size_m} m grid")
    vc = voxelize(points, normals=normals, colors=colors, response=response, params=sp)
    t["voxels"] = time.perf_counter()
    report("supervoxels", 0.2, f"{len(vc)} voxels; growing supervoxels")
    label = grow_supervoxels(vc, sp)
    sv = describe(vc, label)
    t["supervoxels"] = time.perf_counter()
    if params.model is None:
        report("regions", 0.5, f"{len(sv)} supervoxels; growing smooth regions")
        vcls, _, frame = region_growing_classes(vc, sp.voxel_size_m, params.grow)
        t["regions"] = time.perf_counter()
        return Classified(vc, label, sv, frame, None, vcls, _durations(t))
    report("classes", 0.5, f"{len(sv)} supervoxels; the graph Transformer classifies them")
    frame = estimate_frame(vc)
    gp = params.model.graph
    g = build_graph(vc, sv, frame, radius_m=gp.radius_m, k=gp.neighbors)
    t["graph"] = time.perf_counter()
    probs = supervoxel_probabilities(params.model, g)
    t["classes"] = time.perf_counter()
    return Classified(vc, label, sv, frame, probs, None, _durations(t))


def _durations(t: dict[str, float]) -> dict[str, float]:
    """Seconds per stage from perf_counter stamps ("start" first)."""
    return {k: t[k] - t[p] for p, k in zip(list(t)[:-1], list(t)[1:], strict=True)}


def recognise(points: FloatArray, normals: FloatArray, colors: np.ndarray | None = None, *,
              response: FloatArray | None = None, params: RecognitionParams = RecognitionParams(),
              progress: Callable[[str, float, str], None] | None = None) -> Recognition:
    """Components of a cloud: the SC-Transformer's supervoxel classes when params.model is set (on the
    supervoxels its recipe names, refined per voxel when the model carries a refiner), else the RG baseline's
    region classes by rules."""
    c = classify(points, normals, colors, response=response, params=params, progress=progress)
    return finish(c, points, params=params, progress=progress)


def finish(c: Classified, points: FloatArray, *, params: RecognitionParams = RecognitionParams(),
           progress: Callable[[str, float, str], None] | None = None) -> Recognition:
    """The voxel classes (refined when params.model carries a refiner), instances, NMS and per-point labels."""
    report = progress or (lambda stage, frac, msg: None)
    t = {"start": time.perf_counter()}
    vc, label, sv, frame, sp = c.vc, c.label, c.sv, c.frame, params.supervoxels
    conf = None
    sv_class = None
    if c.probs is None:
        assert c.rg_class is not None
        vcls = c.rg_class
    else:
        assert params.model is not None
        sv_class = best_class(c.probs)[0][label][vc.point_voxel]
        vcls, conf = best_class(refine_voxels(params.model, vc, label, c.probs, sv.centroids, frame))
        if params.model.refiner is not None:
            t["refine"] = time.perf_counter()
    report("instances", 0.75, "grouping classes into instances")
    skip = (0,) if params.report_ground else (0, GROUND)
    # A sparse cloud leaves gaps wider than the voxel: link over 2.5 median voxel spacings then.
    spacing = float(np.median(cKDTree(vc.centres).query(vc.centres, k=2)[0][:, 1])) if len(vc) > 1 else 0.0
    link = params.link_m or 2.5 * max(sp.voxel_size_m, spacing)
    if params.fragment_share > 0:
        vcls = reassign_fragments(vc.centres, vcls, vc.counts, link_m=link, share=params.fragment_share)
        t["fragments"] = time.perf_counter()
    inst = connected_instances(vc.centres, vcls, vc.point_voxel, np.asarray(points, np.float64), link_m=link,
                               min_points=params.min_instance_points, confidence=conf, supervoxel_of=label,
                               skip=skip)
    inst = [i for i in inst if i.confidence >= params.confidence_threshold and (not params.types or i.cls in params.types)]
    inst = nms(inst, params.nms_iou_threshold)
    inst.sort(key=lambda i: (i.cls, tuple(np.round(i.box.centre, 3))))
    pcls, pinst = point_labels(len(points), inst, vcls[vc.point_voxel])
    t["instances"] = time.perf_counter()
    secs = {**c.seconds, **_durations(t)}
    secs["total"] = sum(secs.values())
    return Recognition(pcls, pinst, label[vc.point_voxel], inst, sv, frame, secs, sv_class)
