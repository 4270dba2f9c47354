"""LocateObjects and MapDetections on the digital twin against its ground truth (slow: the captures are rendered
once and cached, about 2 and 8 minutes on this machine; then each test runs in about a minute)."""

from __future__ import annotations

import numpy as np
import pytest
import twin_capture as tc
import twin_truth as tt
from simulated_detector import DetectorErrors, simulate

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.mapper import requests as rq
from bridgeinspect.mapper.connections import build_connections
from bridgeinspect.mapper.evaluation import average_precision
from bridgeinspect.mapper.locate import locate_objects
from bridgeinspect.mapper.mapping import MappingOptions, map_set
from bridgeinspect.mapper.surface import load_surface
from bridgeinspect.mapper.v1 import mapper_pb2 as pb

pytestmark = pytest.mark.slow
BOLT = common_pb2.OBJECT_CLASS_BOLT


def test_bolts_of_the_pipeline_capture_located_and_grouped() -> None:
    cap = tc.capture(640, 480)
    views = rq.views_from_inline(pb.CameraSet(images=[si.view for si in cap.images],
                                              cameras=[cap.response.camera])).views
    gt = tt.gt_detections(cap.images, views, {BOLT})
    res = locate_objects(views, gt, rq.locate_options(pb.LocateObjectsRequest()),
                         surface=load_surface(cap.mesh_ply()))
    score = tt.bolt_scores(cap.bridge, res.objects, gt, views)
    # >= 95 % of the ends labelled in three views located (issue #17's acceptance), every web-splice end among them.
    assert score["share_located"] >= 0.95 and score["ends_seen_3_views"] > 200, score["share_by_kind"]
    for kind in ("web_splice/head", "web_splice/nut"):
        got, seen = (int(x) for x in score["share_by_kind"][kind].split("/"))
        assert got == seen and seen > 50, score["share_by_kind"]
    # Flange nuts seen edge-on are boxed from the nut over the plates to the head: the centre of what the box
    # bounds lies ~34 mm under the nut, inside the plates (the overall p95 carries them).
    assert score["median_error_mm"] < 6, score
    web = score["median_p95_error_mm_by_kind"]
    assert web["web_splice/head"][1] < 12 and web["web_splice/nut"][1] < 12, web
    assert web["flange_splice/nut"][0] < 45, web
    assert score["duplicates"] <= 2 and score["objects_of_no_single_end"] <= 2, score
    conns = build_connections(np.array([o.centre for o in res.objects]), np.array([o.facing for o in res.objects]),
                              link_m=0.2, margin_m=0.08)
    shapes = tt.connection_scores(cap.bridge, res.objects, conns, gt)
    assert shapes["evaluated"] >= 4 and shapes["shape_right"] == shapes["evaluated"], shapes["rows"]


def test_mapping_raises_ap_of_every_defect_class_on_the_defect_rich_twin() -> None:
    import defect_capture as dcap

    cap = dcap.defect_capture(640, 480)
    classes = tuple(rq.DEFECT_CLASSES)
    gt = cap.labels(set(classes))
    surface = load_surface(cap.mesh_ply())
    det, dropped, _ = simulate(gt, cap.views.sizes, DetectorErrors(), seed=5)
    assert dropped.mean() >= 0.2 and (len(det) - (~dropped).sum()) >= 0.1 * (~dropped).sum()
    rd = map_set(cap.views, det, surface, MappingOptions(classes=classes), ground_truth=False)
    for c in classes:
        before, after = average_precision(det, gt, c), average_precision(rd.final, gt, c)
        assert after.ap > before.ap, (c, before, after)


def test_defect_measures_against_the_twin() -> None:
    import defect_capture as dcap

    out = tt.defect_scores(dcap.defect_capture(640, 480), seed=5)
    cls = out["classes"]
    assert out["false_3d_defects"] == 0 and out["element_right_share"] >= 0.95, out
    assert cls["spall"]["median_abs_error_fully_seen"] < 0.15 and cls["spall"]["fully_seen"] >= 20, cls["spall"]
    assert cls["corrosion"]["median_abs_error_fully_seen"] < 0.15 and cls["corrosion"]["fully_seen"] >= 8
    # Crack length: 10.7 % today on render revision 2 (README); a regression beyond 20 % fails.
    assert cls["crack"]["median_abs_error_fully_seen"] < 0.20 and cls["crack"]["fully_seen"] >= 15, cls["crack"]
