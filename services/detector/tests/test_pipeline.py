"""Graph checks and the detection pipeline on the committed red-squares graphs (exact positions)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bridgeinspect.detector.engine import DetectorGraph, GraphError, Layout, check_graph, open_session
from bridgeinspect.detector.pipeline import DetectSettings, ModelRun, detect

GRAPHS = Path(__file__).parent / "graphs"


def _graph(name: str, *, layout: Layout = Layout.YOLOV8, nc: int = 2, size: int = 256) -> DetectorGraph:
    return check_graph(open_session((GRAPHS / name).read_bytes(), device="cpu"), layout=layout, nc=nc,
                       input_width=size, input_height=size, device="cpu")


def _run(graph, *, threshold: float = 0.5, wanted=(1, 2)) -> ModelRun:
    return ModelRun("models/red", graph, (1, 2), np.full(2, threshold, np.float32), 0.5, 100, frozenset(wanted))


def _image(squares: list[tuple[int, int, int]], w: int = 512, h: int = 384) -> np.ndarray:
    img = np.full((h, w, 3), 128, np.uint8)
    for x, y, s in squares:
        img[y:y + s, x:x + s] = (255, 0, 0)
    return img


@pytest.mark.parametrize("name, layout, nc, size, message", [
    ("red_squares_yolov8_3cls.onnx", Layout.YOLOV8, 2, 256, "metadata names 3 classes but the model declares 2"),
    ("red_squares_anchors_first.onnx", Layout.YOLOV8, 2, 256, "anchors before channels"),
    ("red_squares_yolov8.onnx", Layout.YOLOV8, 2, 320, "is 256 x 256 pixels but the model declares input_width_px 320"),
    ("red_squares_faster_rcnn.onnx", Layout.YOLOV8, 1, 256, "the yolov8 layout takes [batch, 3, height, width]"),
    ("red_squares_yolov8.onnx", Layout.FASTER_RCNN, 2, 256, "outputs; the Faster R-CNN layout has boxes"),
])
def test_mismatched_graphs_are_refused_naming_the_mismatch(name, layout, nc, size, message) -> None:
    with pytest.raises(GraphError, match=message.replace("[", r"\[").replace("]", r"\]")):
        _graph(name, layout=layout, nc=nc, size=size)


def test_garbage_weights_do_not_load() -> None:
    with pytest.raises(GraphError, match="not a loadable ONNX graph"):
        open_session((GRAPHS / "not_a_graph.onnx").read_bytes(), device="cpu")


def test_ultralytics_layout_untiled_maps_boxes_through_the_letterbox() -> None:
    g = _graph("red_squares_yolov8.onnx")
    assert g.max_batch is None  # dynamic batch
    # 512 x 384 letterboxed to 256: scale 0.5, 32 px of padding top and bottom; 64 px squares at multiples of 64
    # land exactly on the network's 32 px cells.
    img = _image([(128, 64, 64), (320, 256, 64)])
    (res,) = detect([("a", img)], [_run(g)], DetectSettings(tile_px=0))
    assert sorted(map(tuple, res.boxes.round().astype(int).tolist())) == [(128, 64, 192, 128), (320, 256, 384, 320)]
    assert res.class_ids.tolist() == [1, 1] and (res.scores > 0.99).all()
    assert res.models == ["models/red", "models/red"]


def test_tiles_find_small_squares_once_each_across_overlaps() -> None:
    g = _graph("red_squares_yolov8.onnx")
    # 32 px squares: too small for the untiled pass (16 px after the letterbox, half a cell), found at 1:1 in
    # 256 px tiles; the square at (288, 160) lies in four overlapping tiles and must come out once.
    img = _image([(32, 32, 32), (288, 160, 32), (448, 320, 32)])
    (untiled,) = detect([("a", img)], [_run(g)], DetectSettings(tile_px=0))
    assert len(untiled.boxes) == 0
    (tiled,) = detect([("a", img)], [_run(g)], DetectSettings(tile_px=256, overlap=0.2, batch_size=3))
    assert sorted(map(tuple, tiled.boxes.round().astype(int).tolist())) == [
        (32, 32, 64, 64), (288, 160, 320, 192), (448, 320, 480, 352)]


def test_thresholds_classes_and_failed_images_in_a_batch() -> None:
    g = _graph("red_squares_yolov8_batch1.onnx")
    assert g.max_batch == 1
    images = [("a", _image([(128, 64, 64)])), ("broken", "not a decodable image"), ("b", _image([]))]
    out = list(detect(images, [_run(g)], DetectSettings(batch_size=4)))
    assert [r.image_id for r in out] == ["a", "broken", "b"]
    assert len(out[0].boxes) == 1 and out[1].error == "not a decodable image" and len(out[2].boxes) == 0
    # Class 1 (our id 1) not wanted: nothing reported.
    (r,) = detect([("a", _image([(128, 64, 64)]))], [_run(g, wanted=(2,))], DetectSettings())
    assert len(r.boxes) == 0
    # A square covering half a cell scores 0.5: kept at threshold 0.4, dropped at 0.6.
    half = _image([])
    half[64:96, 128:192] = (255, 0, 0)
    (r,) = detect([("a", half)], [_run(g, threshold=0.4)], DetectSettings())
    assert len(r.boxes) == 1 and abs(r.scores[0] - 0.5) < 0.01
    (r,) = detect([("a", half)], [_run(g, threshold=0.6)], DetectSettings())
    assert len(r.boxes) == 0


def test_batching_gives_the_same_result_as_one_image_at_a_time() -> None:
    g = _graph("red_squares_yolov8.onnx")
    rng = np.random.default_rng(3)
    images = [(str(i), _image([(int(x) * 32, int(y) * 32, 32) for x, y in rng.integers(0, 10, (4, 2))]))
              for i in range(5)]
    one = list(detect(images, [_run(g)], DetectSettings(tile_px=256, batch_size=1)))
    many = list(detect(images, [_run(g)], DetectSettings(tile_px=256, batch_size=8)))
    for a, b in zip(one, many, strict=True):
        np.testing.assert_allclose(a.boxes, b.boxes)
        assert len(a.boxes) > 0


def test_faster_rcnn_layout_runs_and_models_can_be_combined() -> None:
    frcnn = _graph("red_squares_faster_rcnn.onnx", layout=Layout.FASTER_RCNN, nc=1)
    assert frcnn.layout is Layout.FASTER_RCNN
    run_f = ModelRun("models/frcnn", frcnn, (2,), np.full(1, 0.5, np.float32), 0.2, 80, frozenset({2}))
    run_y = _run(_graph("red_squares_yolov8.onnx"))
    img = _image([(128, 64, 64)])
    (r,) = detect([("a", img)], [run_y, run_f], DetectSettings())
    assert sorted(r.models) == ["models/frcnn", "models/red"]
    assert sorted(r.class_ids.tolist()) == [1, 2]
    np.testing.assert_allclose(r.boxes[r.class_ids == 2][0], [128, 64, 192, 128])
    # Across classes and models, the two boxes of one square collapse into one.
    (r,) = detect([("a", img)], [run_y, run_f], DetectSettings(class_agnostic=True))
    assert len(r.boxes) == 1
