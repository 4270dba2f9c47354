"""Detection results to messages and documents: ImageDetections, counts, the detections JSON (a
`mapper.v1.DetectionSet` in protobuf JSON, the mapper's input) and COCO results JSON."""

from __future__ import annotations

from collections import Counter

from google.protobuf import duration_pb2, json_format

from bridgeinspect.common.v1 import common_pb2, domain_pb2
from bridgeinspect.mapper.v1 import mapper_pb2

from .pipeline import ImageResult


def class_name(object_class: int) -> str:
    """"OBJECT_CLASS_EXPOSED_REBAR" -> "exposed_rebar"."""
    return common_pb2.ObjectClass.Name(object_class).removeprefix("OBJECT_CLASS_").lower()


def image_detections(res: ImageResult, ref: common_pb2.ArtifactRef) -> domain_pb2.ImageDetections:
    msg = domain_pb2.ImageDetections(image_id=res.image_id, width_px=res.width, height_px=res.height)
    msg.image.CopyFrom(ref)
    for n, (b, s, c, m) in enumerate(zip(res.boxes, res.scores, res.class_ids, res.models, strict=True), start=1):
        d = msg.detections.add(detection_id=f"{res.image_id}/{n}", object_class=int(c), score=round(float(s), 5),
                               source=domain_pb2.DETECTION_SOURCE_PREDICTED, model=m)
        d.box.x_min_px, d.box.y_min_px, d.box.x_max_px, d.box.y_max_px = (round(float(v), 2) for v in b)
    return msg


def counts(images: list[domain_pb2.ImageDetections]) -> list[domain_pb2.ObjectClassCount]:
    inst: Counter[common_pb2.ObjectClass] = Counter()
    imgs: Counter[common_pb2.ObjectClass] = Counter()
    for im in images:
        cls = [d.object_class for d in im.detections]
        inst.update(cls)
        imgs.update(set(cls))
    return [domain_pb2.ObjectClassCount(object_class=c, instances=inst[c], images=imgs[c]) for c in sorted(inst)]


def detections_document(images: list[domain_pb2.ImageDetections]) -> dict:
    """The detections JSON: `mapper.v1.DetectionSet` as protobuf JSON (json_format.ParseDict reads it back)."""
    return json_format.MessageToDict(mapper_pb2.DetectionSet(images=images), preserving_proto_field_name=True)


def coco_document(images: list[domain_pb2.ImageDetections]) -> list[dict]:
    """COCO detection results (the list `COCO.loadRes` reads): image_id is the image's 1-based position in the
    request (file_name names it), category_id the ObjectClass value, bbox x, y, width, height in pixels."""
    return [{"image_id": i + 1, "file_name": im.image_id, "category_id": int(d.object_class), "score": d.score,
             "bbox": [d.box.x_min_px, d.box.y_min_px, round(d.box.x_max_px - d.box.x_min_px, 2),
                      round(d.box.y_max_px - d.box.y_min_px, 2)]}
            for i, im in enumerate(images) for d in im.detections]


def duration(seconds: float) -> duration_pb2.Duration:
    d = duration_pb2.Duration()
    d.FromNanoseconds(int(seconds * 1e9))
    return d
