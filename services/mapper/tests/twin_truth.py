"""Scoring against the twin's ground truth: located bolts against the centres of the bolts' visible ends,
connections against the twin's bolt patterns, defects against the twin's defect geometry."""

from __future__ import annotations

import time
from collections import Counter
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial import cKDTree
from simulated_detector import DetectorErrors, simulate
from twin_capture import bolt_reference_points

from bridgeinspect.mapper import requests as rq
from bridgeinspect.mapper.boxes import Detections
from bridgeinspect.mapper.cameras import Views
from bridgeinspect.mapper.defects3d import build_defects
from bridgeinspect.mapper.mapping import MappingOptions, map_set
from bridgeinspect.mapper.surface import Surface, load_surface

if TYPE_CHECKING:
    from defect_capture import DefectCapture

    from bridgeinspect.quality_sim.twin.bridges import Bridge
    from bridgeinspect.quality_sim.twin.connections import Connection
    from bridgeinspect.quality_sim.twin.defects import Defect

LINE_TOL_M = 0.02


def gt_detections(images: list, views: Views, classes: set[int]) -> Detections:
    """The capture's labels as Detections (truth attribute: object id string per row)."""
    rows, ids, truth = [], [], []
    for si in images:
        v = views.index(si.view.image_id)
        for k, lab in enumerate(si.labels):
            if lab.object_class in classes and v >= 0:
                b = lab.box
                rows.append((v, lab.object_class, b.x_min_px, b.y_min_px, b.x_max_px, b.y_max_px))
                ids.append(f"{si.view.image_id}/gt-{k}")
                truth.append(lab.object_id)
    r = np.array(rows, float).reshape(-1, 6)
    det = Detections(r[:, 0], r[:, 1], r[:, 2:6], np.ones(len(r)), ids)
    w, h = views.sizes[det.view].T
    det.box[:] = np.column_stack([np.clip(det.box[:, 0], 0, w), np.clip(det.box[:, 1], 0, h),
                                  np.clip(det.box[:, 2], 0, w), np.clip(det.box[:, 3], 0, h)])
    det.truth = np.array(truth)  # type: ignore[attr-defined]
    return det


def _side_keys(bridge: Bridge, gt: Detections, views: Views) -> np.ndarray:
    """Per bolt label, "bolt-<id>/head" or "bolt-<id>/nut": the end its camera faces (as the twin labels it)."""
    keys = []
    centres = views.centres
    for t, v in zip(gt.truth, gt.view, strict=True):
        t = str(t)
        if not t.startswith("bolt-"):
            keys.append(t)
            continue
        b = bridge.bolts[int(t.split("-")[1])]
        keys.append(f"{t}/{'head' if float(np.dot(centres[v] - b.centre, b.axis)) > 0 else 'nut'}")
    return np.array(keys)


def bolt_scores(bridge: Bridge, located: list, gt: Detections, views: Views, *, min_views: int = 3) -> dict:
    """Located bolts against the twin. A bolt's two ends are two objects (a head, and the nut behind the plates);
    each located object is scored against the end its own boxes show most (the object's owner), by the distance
    from its centre to the centre of that end's body. 'Seen' ends are those labelled in >= min_views images."""
    ends, nominal, ids = bolt_reference_points(bridge)
    index = {int(b): k for k, b in enumerate(ids)}
    keys = _side_keys(bridge, gt, views)
    views_of: dict[str, set[int]] = {}
    for key, v in zip(keys, gt.view, strict=True):
        views_of.setdefault(str(key), set()).add(int(v))
    seen = {k for k, vs in views_of.items() if len(vs) >= min_views and k.startswith("bolt-")}
    errors, lateral, nominal_err, owners, wrong = [], [], [], [], 0
    err_kind: dict[str, list[float]] = {}
    for o in located:
        key, n = Counter(str(keys[d]) for d in o.detections).most_common(1)[0]
        if n < 0.5 * len(o.detections) or not key.startswith("bolt-"):
            wrong += 1
            continue
        bolt = int(key.split("/")[0].split("-")[1])
        k = index[bolt]
        end = ends[k][0 if key.endswith("head") else 1]
        errors.append(float(np.linalg.norm(end - o.centre)))
        err_kind.setdefault(f"{bridge.connections[bridge.bolts[bolt].connection_id].kind}/{key.split('/')[1]}",
                            []).append(errors[-1])
        axis = bridge.bolts[bolt].axis / np.linalg.norm(bridge.bolts[bolt].axis)
        d = o.centre - end
        lateral.append(float(np.linalg.norm(d - (d @ axis) * axis)))
        nominal_err.append(float(np.linalg.norm(nominal[k] - o.centre)))
        owners.append(key)
    err = np.array(errors)
    found = set(owners)
    mixed = sum(1 for o in located if len({str(keys[d]) for d in o.detections}) > 1)

    def pct(a: np.ndarray, q: float) -> float | None:
        return float(np.percentile(a, q) * 1e3) if len(a) else None

    by_kind: dict[str, list[int]] = {}
    for k in seen:
        b = bridge.bolts[int(k.split("/")[0].split("-")[1])]
        kind = f"{bridge.connections[b.connection_id].kind}/{k.split('/')[1]}"
        by_kind.setdefault(kind, [0, 0])
        by_kind[kind][0] += 1
        by_kind[kind][1] += k in found
    return {
        "share_by_kind": {k: f"{v[1]}/{v[0]}" for k, v in sorted(by_kind.items())},
        "located": len(located), "ends_seen_3_views": len(seen), "located_of_seen": len(found & seen),
        "share_located": len(found & seen) / max(len(seen), 1), "objects_of_no_single_end": wrong,
        "objects_with_boxes_of_two_ends": mixed, "duplicates": len(owners) - len(found),
        "median_error_mm": pct(err, 50), "p95_error_mm": pct(err, 95), "max_error_mm": pct(err, 100),
        "median_lateral_error_mm": pct(np.array(lateral), 50), "p95_lateral_error_mm": pct(np.array(lateral), 95),
        "median_error_to_plate_face_centre_mm": pct(np.array(nominal_err), 50),
        "median_p95_error_mm_by_kind": {k: [round(pct(np.array(v), 50) or 0, 1), round(pct(np.array(v), 95) or 0, 1)]
                                        for k, v in sorted(err_kind.items())},
    }


def _line_count(values: np.ndarray) -> int:
    v = np.sort(values)
    return int(1 + (np.diff(v) > LINE_TOL_M).sum()) if len(v) else 0


def true_shape(bridge: Bridge, conn: Connection) -> tuple[int, int]:
    """(rows, columns) of a twin connection's design pattern: distinct bolt lines in the plate frame (present
    or missing bolts alike), sorted so that it compares regardless of orientation."""
    pts = np.array([bridge.bolts[i].centre for i in conn.bolt_ids])
    n = np.asarray(conn.normal, float)
    c = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - c - np.outer((pts - c) @ n, n), full_matrices=False)
    a, b = vt[0], vt[1]
    return tuple(sorted((_line_count((pts - c) @ a), _line_count((pts - c) @ b))))  # type: ignore[return-value]


def connection_scores(bridge: Bridge, located: list, connections: list, gt: Detections, *,
                      kinds: tuple[str, ...] = ("web_splice", "flange_splice"), min_seen: float = 0.9) -> dict:
    """Per spliced twin connection whose present bolts are >= min_seen labelled in >= 3 views: does one located
    connection hold its bolts, with the design's grid shape (rows x columns, either orientation)?"""
    views_of: dict[str, set[int]] = {}
    for t, v in zip(gt.truth, gt.view, strict=True):
        views_of.setdefault(str(t), set()).add(int(v))
    owner_of = []
    for o in located:
        owner_of.append(Counter(str(gt.truth[d]) for d in o.detections).most_common(1)[0][0])
    rows = []
    for conn in bridge.connections:
        if conn.kind not in kinds:
            continue
        present = [i for i in conn.bolt_ids if bridge.bolts[i].present]
        seen = [i for i in present if len(views_of.get(f"bolt-{i}", ())) >= 3]
        share = len(seen) / max(len(present), 1)
        if share < min_seen:
            continue
        best, best_n = None, 0
        for c in connections:
            mine = sum(1 for m in c.members if owner_of[m] in {f"bolt-{i}" for i in present})
            if mine > best_n:
                best, best_n = c, mine
        want = true_shape(bridge, conn)
        got = tuple(sorted((best.grid.rows, best.grid.columns))) if best is not None and best.grid else None
        rows.append({"connection": conn.id, "kind": conn.kind, "bolts": len(present), "seen": len(seen),
                     "in_best": best_n, "of_best": len(best.members) if best is not None else 0,
                     "true_shape": list(want), "shape": list(got) if got else None, "ok": got == want})
    ok = sum(r["ok"] for r in rows)
    return {"evaluated": len(rows), "shape_right": ok, "share_right": ok / max(len(rows), 1), "rows": rows}


def nearest(points: np.ndarray, refs: np.ndarray) -> np.ndarray:
    return cKDTree(refs).query(points)[0]


def defect_scores(cap: DefectCapture, *, seed: int = 5, errors: DetectorErrors | None = None) -> dict:
    """3D measures of the defects MapDetections maps from a simulated detector's boxes, against the twin's: the
    largest 3D defect each true defect owns (by the labels its boxes came from), errors over the defects whose
    outline some view sees whole."""
    views, b = cap.views, cap.bridge
    classes = tuple(rq.DEFECT_CLASSES)
    gt = cap.labels(set(classes))
    surface = load_surface(cap.mesh_ply())
    det, _, truth = simulate(gt, views.sizes, errors or DetectorErrors(), seed=seed)
    rd = map_set(views, det, surface, MappingOptions(classes=classes), ground_truth=False)
    fin = rd.final
    owner, foot = [], []
    for f in range(len(fin)):
        rows = [int(rd.origin[f])] if rd.origin[f] >= 0 else rd.added_sources[f].tolist()
        names = [gt.truth[truth[rd.work_rows[s]]] if truth[rd.work_rows[s]] >= 0 else "false" for s in rows]
        owner.append(Counter(names).most_common(1)[0][0])
        foot.append(np.concatenate([rd.patches.points[r][rd.patches.valid[r]] for r in rows]))
    owner = np.array(owner)
    cache: dict[int, np.ndarray] = {}

    def image_of(v: int) -> np.ndarray:
        if v not in cache:
            cache.clear()
            cache[v] = cap.image(v)
        return cache[v]

    t0 = time.perf_counter()
    defects = build_defects(views, fin, rd.groups, foot, surface, image_of)
    seconds = time.perf_counter() - t0
    best: dict[str, tuple] = {}
    false = 0
    for d in defects:
        own = Counter(owner[d.members]).most_common(1)[0][0]
        if own == "false":
            false += 1
            continue
        if own not in best or len(d.members) > len(best[own][0].members):
            best[own] = (d, b.defects[int(own.split("-")[1])])
    per: dict[str, list] = {}
    for d, td in best.values():
        seen = _seen_share(views, surface, b, td)
        err = (d.length_m - td.length) / td.length if td.cls == "crack" else (d.area_m2 - td.area) / td.area
        per.setdefault(td.cls, []).append({"error": err, "seen": seen, "element_ok": d.element == td.element_id,
                                           "from": d.measured_from, "width_mm": [d.mean_width_mm, d.max_width_mm],
                                           "true_width_mm": td.width * 1e3})
    out: dict = {"defects_3d": len(defects), "false_3d_defects": false, "true_defects_mapped": len(best),
                 "seconds": round(seconds, 1), "classes": {}}
    for cls, rows in per.items():
        full = [r for r in rows if r["seen"] >= 0.95]
        measure = "length" if cls == "crack" else "area"
        out["classes"][cls] = {
            "defects": len(rows), "fully_seen": len(full), "measure": measure,
            "median_abs_error_fully_seen": round(float(np.median([abs(r["error"]) for r in full])), 3) if full else None,
            "median_signed_error_fully_seen": round(float(np.median([r["error"] for r in full])), 3) if full else None,
            "median_abs_error_all": round(float(np.median([abs(r["error"]) for r in rows])), 3),
            "element_right": f"{sum(r['element_ok'] for r in rows)}/{len(rows)}",
        }
        if cls == "crack":
            w = np.array([r["width_mm"] + [r["true_width_mm"]] for r in full]).reshape(-1, 3)
            out["classes"][cls]["width_mm_median_mean_max_true"] = np.median(w, axis=0).round(2).tolist() if len(w) else None
    el = [r["element_ok"] for rows in per.values() for r in rows]
    out["element_right_share"] = round(sum(el) / max(len(el), 1), 3)
    return out


def _seen_share(views: Views, surface: Surface, bridge: Bridge, td: Defect) -> float:
    """Share of a true defect's outline (and centre) that at least one view sees unoccluded."""
    s = bridge.surfaces[td.surface]
    pts = s.to_3d(td.outline_uv)
    if td.cls != "crack":
        pts = np.vstack([pts, s.to_3d(td.centre_uv[None])])
    ok = np.zeros(len(pts), bool)
    for v in range(len(views)):
        uv, z = views.project(np.full(len(pts), v), pts)
        ins = (z > 0) & views.inside(np.full(len(pts), v), uv)
        if ins.any():
            vis = np.zeros(len(pts), bool)
            vis[ins] = surface.visible(np.repeat(views.centres[v][None], int(ins.sum()), 0), pts[ins], 0.02)
            ok |= vis
    return float(ok.mean())
