"""Boxes, NMS, tiles, letterbox and the merge across tiles, on plain arrays."""

from __future__ import annotations

import numpy as np

from bridgeinspect.detector.boxes import nms, pairwise_iou, xywh_to_xyxy
from bridgeinspect.detector.layouts import decode_faster_rcnn, decode_yolov8
from bridgeinspect.detector.tiling import Window, cut_by_inner_edge, letterbox, merge_windows, tile_windows


def test_iou_of_known_boxes() -> None:
    a = np.array([[0, 0, 10, 10]], float)
    b = np.array([[5, 0, 15, 10], [20, 20, 30, 30], [0, 0, 10, 10]], float)
    np.testing.assert_allclose(pairwise_iou(a, b)[0], [50 / 150, 0.0, 1.0])


def test_nms_suppresses_within_group_only() -> None:
    boxes = np.array([[0, 0, 10, 10], [1, 1, 11, 11], [0, 0, 10, 10], [50, 50, 60, 60]], float)
    scores = np.array([0.9, 0.8, 0.7, 0.6])
    assert nms(boxes, scores, 0.5).tolist() == [0, 3]
    # Box 2 is another class: it survives per-class NMS.
    assert nms(boxes, scores, 0.5, groups=np.array([0, 0, 1, 0])).tolist() == [0, 2, 3]
    assert nms(boxes, scores, 0.5, max_keep=1).tolist() == [0]


def test_tiles_cover_the_image_with_the_requested_overlap() -> None:
    wins = tile_windows(1024, 768, 640, 0.2)
    assert [(w.x0, w.y0) for w in wins] == [(0, 0), (384, 0), (0, 128), (384, 128)]
    cover = np.zeros((768, 1024), bool)
    for w in wins:
        cover[w.y0:w.y1, w.x0:w.x1] = True
    assert cover.all()
    wins = tile_windows(1024, 768, 320, 0.2)
    xs = sorted({w.x0 for w in wins})
    assert min(b - a for a, b in zip(xs, xs[1:], strict=False)) <= 320 * 0.8
    assert tile_windows(300, 200, 640, 0.2) == [Window(0, 0, 300, 200)]


def test_letterbox_round_trip_maps_boxes_back() -> None:
    rgb = np.zeros((768, 1024, 3), np.uint8)
    canvas, lb = letterbox(rgb, Window(0, 0, 1024, 768), 640, 640)
    assert canvas.shape == (640, 640, 3) and lb.scale == 0.625 and lb.pad_y == 80
    box_in_image = np.array([[100, 200, 300, 400]], np.float32)
    in_input = box_in_image * lb.scale + np.array([lb.pad_x, lb.pad_y] * 2)
    np.testing.assert_allclose(lb.to_image(in_input, Window(0, 0, 1024, 768)), box_in_image, atol=1e-3)
    # A tile offsets boxes by its origin.
    _, lb2 = letterbox(rgb, Window(384, 128, 1024, 768), 640, 640)
    np.testing.assert_allclose(lb2.to_image(np.array([[10, 20, 30, 40]], np.float32), Window(384, 128, 1024, 768)),
                               [[394, 148, 414, 168]])


def test_an_object_cut_by_a_tile_edge_is_merged_into_one_box() -> None:
    # A 100 px defect straddles x = 640, the right edge of tile A and inside tile B (which starts at 384).
    a, b = Window(0, 0, 640, 640), Window(384, 0, 1024, 640)
    part_a = np.array([[600, 100, 640, 160]], np.float32)  # cut by A's inner edge
    whole_b = np.array([[600, 100, 700, 160]], np.float32)
    boxes = np.concatenate([part_a, whole_b])
    cut = np.concatenate([cut_by_inner_edge(part_a, a, 1024, 768), cut_by_inner_edge(whole_b, b, 1024, 768)])
    assert cut.tolist() == [True, False]
    out, scores, kept = merge_windows(boxes, np.array([0.9, 0.6]), np.array([1, 1]), cut, iou_threshold=0.7)
    assert len(out) == 1
    np.testing.assert_allclose(out[0], [600, 100, 700, 160])
    assert scores[0] == 0.9
    # Two separate objects side by side are not joined.
    two = np.array([[0, 0, 10, 10], [20, 0, 30, 10]], np.float32)
    out, _, _ = merge_windows(two, np.array([0.9, 0.8]), np.array([0, 0]), np.array([True, True]), iou_threshold=0.7)
    assert len(out) == 2


def test_yolov8_layout_decodes_best_class_and_thresholds() -> None:
    # Three anchors, two classes: centre-size boxes then scores.
    out = np.array([[50, 10, 5], [50, 10, 5], [20, 4, 2], [10, 4, 2],  # cx cy w h
                    [0.9, 0.1, 0.2], [0.05, 0.5, 0.1]], np.float32)
    raw = decode_yolov8(out, np.array([0.25, 0.6], np.float32))
    assert raw.classes.tolist() == [0]
    np.testing.assert_allclose(raw.boxes[0], [40, 45, 60, 55])
    raw = decode_yolov8(out, np.array([0.25, 0.4], np.float32))
    assert raw.classes.tolist() == [0, 1] and raw.scores.tolist() == [np.float32(0.9), np.float32(0.5)]
    np.testing.assert_allclose(xywh_to_xyxy(np.array([[5, 5, 2, 4]], float)), [[4, 3, 6, 7]])


def test_faster_rcnn_layout_drops_background_and_shifts_labels() -> None:
    boxes = np.array([[0, 0, 5, 5], [1, 1, 6, 6], [2, 2, 7, 7]], np.float32)
    raw = decode_faster_rcnn(boxes, np.array([0, 1, 3]), np.array([0.9, 0.8, 0.2], np.float32),
                             np.array([0.3, 0.3, 0.1], np.float32))
    assert raw.classes.tolist() == [0, 2]
    assert raw.scores.tolist() == [np.float32(0.8), np.float32(0.2)]
