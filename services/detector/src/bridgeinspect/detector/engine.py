"""onnxruntime sessions for registered graphs: what a graph declares, whether it matches its registration,
and batched runs that return raw detections per network input.

Two layouts are understood (see `layouts`): YOLOv8 (one output [B, 4 + nc, N]) and Faster R-CNN (outputs
boxes, labels, scores for a single image).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import onnxruntime as ort

from .layouts import RawDetections, decode_faster_rcnn, decode_yolov8

YOLO_STRIDES = (8, 16, 32)


class Layout(Enum):
    YOLOV8 = "yolov8"
    FASTER_RCNN = "faster_rcnn"


class GraphError(ValueError):
    """The weights do not load or do not match what the registration declares; the message names the mismatch."""


@dataclass(frozen=True)
class TensorInfo:
    name: str
    shape: tuple[int | str | None, ...]
    dtype: str


@dataclass(frozen=True)
class GraphInfo:
    """What a graph declares: its inputs, outputs and metadata properties (Ultralytics writes names, imgsz)."""

    inputs: tuple[TensorInfo, ...]
    outputs: tuple[TensorInfo, ...]
    metadata: dict[str, str] = field(default_factory=dict)

    def metadata_names(self) -> dict[int, str] | None:
        """Ultralytics' `names` property ({0: 'bolt', ...}) when present and readable."""
        raw = self.metadata.get("names")
        if not raw:
            return None
        try:
            names = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            return None
        return {int(k): str(v) for k, v in names.items()} if isinstance(names, dict) else None


def providers_for(device: str) -> list[str]:
    """Execution providers for "auto", "cpu" or "cuda"; GraphError when CUDA is asked for and absent."""
    available = ort.get_available_providers()
    if device == "cpu":
        return ["CPUExecutionProvider"]
    if device == "cuda":
        if "CUDAExecutionProvider" not in available:
            raise GraphError("CUDA was requested but onnxruntime has no CUDA execution provider here")
        return ["CUDAExecutionProvider", "CPUExecutionProvider"]
    return (["CUDAExecutionProvider"] if "CUDAExecutionProvider" in available else []) + ["CPUExecutionProvider"]


def open_session(model_bytes: bytes, *, device: str = "auto", threads: int = 0) -> ort.InferenceSession:
    """A session over serialised ONNX bytes; GraphError when they do not load."""
    opts = ort.SessionOptions()
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    if threads:
        opts.intra_op_num_threads = threads
    # Spinning worker threads burn the CPU share of a shared machine (and of other replicas) while waiting.
    opts.add_session_config_entry("session.intra_op.allow_spinning", "0")
    opts.log_severity_level = 3
    try:
        return ort.InferenceSession(model_bytes, sess_options=opts, providers=providers_for(device))
    except GraphError:
        raise
    except Exception as exc:  # onnxruntime raises its own untyped errors for a graph it cannot load
        raise GraphError(f"the weights are not a loadable ONNX graph: {str(exc).splitlines()[0][:300]}") from None


def graph_info(session: ort.InferenceSession) -> GraphInfo:
    def info(t: ort.NodeArg) -> TensorInfo:
        return TensorInfo(t.name, tuple(d if isinstance(d, int) else None for d in t.shape), t.type)

    meta = session.get_modelmeta().custom_metadata_map or {}
    return GraphInfo(tuple(info(t) for t in session.get_inputs()), tuple(info(t) for t in session.get_outputs()),
                     dict(meta))


def yolo_anchor_count(width: int, height: int) -> int:
    return sum((height // s) * (width // s) for s in YOLO_STRIDES)


def _shape(s: tuple[int | str | None, ...]) -> str:
    return "[" + ", ".join("?" if d is None else str(d) for d in s) + "]"


@dataclass
class DetectorGraph:
    """A checked session: its layout, input size and class count, and a batched `run`."""

    session: ort.InferenceSession
    layout: Layout
    nc: int
    input_width: int
    input_height: int
    max_batch: int | None  # None: any batch; 1: the graph takes one image per run
    device: str

    def run(self, batch: np.ndarray, thresholds: np.ndarray) -> list[RawDetections]:
        """batch (B, 3, H, W) float32 RGB in [0, 1]; thresholds (nc,). One RawDetections per input."""
        name = self.session.get_inputs()[0].name
        if self.layout is Layout.FASTER_RCNN:
            out = []
            for x in batch:
                feed = x if len(self.session.get_inputs()[0].shape) == 3 else x[None]
                boxes, labels, scores = self._frcnn_outputs(self.session.run(None, {name: feed}))
                out.append(decode_faster_rcnn(boxes, labels, scores, thresholds))
            return out
        step = self.max_batch or len(batch)
        outs = [self.session.run(None, {name: batch[i:i + step]})[0] for i in range(0, len(batch), step)]
        y = np.concatenate(outs)
        return [decode_yolov8(o, thresholds) for o in y]

    def _frcnn_outputs(self, outs: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        by_name = {o.name: v for o, v in zip(self.session.get_outputs(), outs, strict=True)}
        if {"boxes", "labels", "scores"} <= by_name.keys():
            b, lab, s = by_name["boxes"], by_name["labels"], by_name["scores"]
        else:
            b, lab, s = outs[:3]
        return b.reshape(-1, 4), lab.reshape(-1), s.reshape(-1)


def check_graph(session: ort.InferenceSession, *, layout: Layout, nc: int, input_width: int, input_height: int,
                device: str) -> DetectorGraph:
    """Checks a session against a registration (layout, class count, input size) by its declared shapes and by
    one run on a blank input; GraphError names the first mismatch."""
    info = graph_info(session)
    if len(info.inputs) != 1:
        raise GraphError(f"the graph has {len(info.inputs)} inputs; a detector takes one image tensor")
    inp = info.inputs[0]
    if inp.dtype != "tensor(float)":
        raise GraphError(f"input {inp.name!r} is {inp.dtype}; float32 RGB in [0, 1] is expected")
    rank = len(inp.shape)
    if layout is Layout.YOLOV8 and rank != 4 or layout is Layout.FASTER_RCNN and rank not in (3, 4):
        raise GraphError(f"input {inp.name!r} has shape {_shape(inp.shape)}; the {layout.value} layout takes "
                         + ("[batch, 3, height, width]" if layout is Layout.YOLOV8 else "[3, height, width]"))
    c, h, w = inp.shape[-3:]
    if c not in (None, 3):
        raise GraphError(f"input {inp.name!r} has {c} channels; 3 (RGB) are expected")
    if h is not None and h != input_height or w is not None and w != input_width:
        raise GraphError(f"input {inp.name!r} is {w} x {h} pixels but the model declares input_width_px "
                         f"{input_width} x input_height_px {input_height}")
    names = info.metadata_names()
    if names is not None and len(names) != nc:
        raise GraphError(f"the graph's metadata names {len(names)} classes but the model declares {nc} classes")
    max_batch = 1 if rank == 4 and inp.shape[0] == 1 or rank == 3 else None
    graph = DetectorGraph(session, layout, nc, input_width, input_height, max_batch, device)
    blank = np.zeros((1, 3, input_height, input_width), np.float32)
    if layout is Layout.YOLOV8:
        if len(info.outputs) != 1:
            raise GraphError(f"the graph has {len(info.outputs)} outputs; the YOLOv8 layout has one "
                             "[batch, 4 + classes, anchors]")
        try:
            y = session.run(None, {inp.name: blank})[0]
        except Exception as exc:  # noqa: BLE001  onnxruntime's errors are untyped
            raise GraphError(f"the graph does not run on a {input_width} x {input_height} input: "
                             f"{str(exc).splitlines()[0][:300]}") from None
        expected = (1, 4 + nc, yolo_anchor_count(input_width, input_height))
        if y.ndim != 3 or y.shape[0] != 1:
            raise GraphError(f"output {info.outputs[0].name!r} has shape {list(y.shape)}; the YOLOv8 layout is "
                             f"[batch, 4 + classes, anchors] = {list(expected)}")
        if y.shape[1] != 4 + nc:
            if y.shape[2] == 4 + nc:
                raise GraphError(f"output {info.outputs[0].name!r} has shape {list(y.shape)}: anchors before "
                                 f"channels; the YOLOv8 layout is [batch, 4 + classes, anchors] = {list(expected)}")
            raise GraphError(f"output {info.outputs[0].name!r} has {y.shape[1]} channels = 4 + {y.shape[1] - 4} "
                             f"classes but the model declares {nc} classes (expected shape {list(expected)})")
        if y.shape[2] != expected[2]:
            raise GraphError(f"output {info.outputs[0].name!r} has {y.shape[2]} anchors; a YOLOv8 graph with a "
                             f"{input_width} x {input_height} input has {expected[2]} (strides 8, 16, 32)")
    else:
        if len(info.outputs) < 3:
            raise GraphError(f"the graph has {len(info.outputs)} outputs; the Faster R-CNN layout has boxes "
                             "[K, 4], labels [K] and scores [K]")
        feed = blank[0] if rank == 3 else blank
        try:
            boxes, labels, scores = graph._frcnn_outputs(session.run(None, {inp.name: feed}))
        except Exception as exc:  # noqa: BLE001
            raise GraphError(f"the graph does not run on a {input_width} x {input_height} input: "
                             f"{str(exc).splitlines()[0][:300]}") from None
        if not len(boxes) == len(labels) == len(scores):
            raise GraphError(f"outputs disagree in length (boxes {len(boxes)}, labels {len(labels)}, scores "
                             f"{len(scores)}); the Faster R-CNN layout has boxes [K, 4], labels [K], scores [K]")
        if len(labels) and int(labels.max()) > nc:
            raise GraphError(f"the graph predicted label {int(labels.max())} but the model declares {nc} "
                             "classes (labels 1..nc, 0 the background)")
    return graph
