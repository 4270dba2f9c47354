"""Contract of the detector service through its real process on real MinIO and Zenoh: health, reflection,
validation, operations, metrics, SIGTERM; the registry (tenants, built-ins, refusals naming the mismatch);
Detect end to end with per-image failures (a non-image, a truncated JPEG, a decompression-bomb header)."""

from __future__ import annotations

import json
import uuid
from pathlib import Path

import grpc
import numpy as np
from google.protobuf import field_mask_pb2, json_format
from google.protobuf import message as pb_message
from google.rpc import error_details_pb2

from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.detector.samples import jpeg, png_header_bomb, truncated_jpeg
from bridgeinspect.detector.v1 import detector_pb2 as pb
from bridgeinspect.mapper.requests import image_detections_from_json
from bridgeinspect.mapper.v1 import mapper_pb2
from tests.contract import harness

SERVICE_NAME = "bridgeinspect.detector.v1.DetectorService"
GRAPHS = Path(__file__).resolve().parents[3] / "services" / "detector" / "tests" / "graphs"
INSPECTION = harness.GOOD_INSPECTION  # tenant "acme"
ACME = (("x-bridgeinspect-tenant", "acme"),)
OTHER = (("x-bridgeinspect-tenant", "other"),)


def _call(channel, method, request, response_type, metadata=ACME) -> pb_message.Message:
    stub = channel.unary_unary(f"/{SERVICE_NAME}/{method}", request_serializer=type(request).SerializeToString,
                               response_deserializer=response_type.FromString)
    return stub(request, timeout=60, metadata=metadata)


def _expect(code, channel, method, request, response_type, metadata=ACME,
            ) -> tuple[error_details_pb2.ErrorInfo, list[str], str]:
    return harness.expect_error(code, _call, channel, method, request, response_type, metadata)


def _model(ref: common_pb2.ArtifactRef, *, nc: int = 2, size: int = 256,
           arch: int = pb.MODEL_ARCHITECTURE_YOLOV8) -> pb.Model:
    m = pb.Model(display_name="red squares", architecture=arch, format=pb.MODEL_FORMAT_ONNX, weights=ref,
                 input_width_px=size, input_height_px=size, default_score_threshold=0.5)
    for i, (c, label) in enumerate([(common_pb2.OBJECT_CLASS_BOLT, "bolt"), (common_pb2.OBJECT_CLASS_CRACK, "crack"),
                                    (common_pb2.OBJECT_CLASS_SPALL, "spall")][:nc]):
        m.classes.add(index=i, object_class=c, label=label)
    return m


def _upload(store, name: str) -> common_pb2.ArtifactRef:
    return store.put_bytes((GRAPHS / name).read_bytes(), f"tenants/acme/models/{name}",
                           media_type="application/octet-stream", role="model_weights")


def _squares(squares, w=512, h=384) -> np.ndarray:
    img = np.full((h, w, 3), 128, np.uint8)
    for x, y, s in squares:
        img[y:y + s, x:x + s] = (255, 0, 0)
    return img


def test_detector_contract(start_service, channel_to) -> None:
    proc = start_service("detector", "detector")
    harness.run_contract(proc, channel_to(proc), pb, SERVICE_NAME, {})


def test_registry_and_detect_end_to_end(start_service, channel_to, store) -> None:
    proc = start_service("detector", "detector")
    ch = channel_to(proc)
    good = _upload(store, "red_squares_yolov8.onnx")

    # Refusals name the mismatch; nothing is registered.
    for name, model, text in [
        ("red_squares_yolov8_3cls.onnx", None, "metadata names 3 classes but the model declares 2"),
        ("red_squares_anchors_first.onnx", None, "anchors before channels"),
        ("red_squares_yolov8.onnx", _model(good, size=320), "is 256 x 256 pixels but the model declares"),
        ("not_a_graph.onnx", None, "not a loadable ONNX graph"),
    ]:
        m = model or _model(_upload(store, name))
        _, fields, message = _expect(grpc.StatusCode.INVALID_ARGUMENT, ch, "RegisterModel",
                                     pb.RegisterModelRequest(model=m, model_id="refused-model"), pb.RegisterModelResponse)
        assert "model.weights" in fields and text in message, message
    _expect(grpc.StatusCode.NOT_FOUND, ch, "GetModel", pb.GetModelRequest(name="models/refused-model"),
            pb.GetModelResponse)

    # validate_only checks without registering; then a real registration, idempotent by request_id.
    checked = _call(ch, "RegisterModel", pb.RegisterModelRequest(model=_model(good), model_id="red-squares",
                                                                 validate_only=True), pb.RegisterModelResponse)
    assert checked.model.name == "models/red-squares"
    _expect(grpc.StatusCode.NOT_FOUND, ch, "GetModel", pb.GetModelRequest(name="models/red-squares"),
            pb.GetModelResponse)
    rid = str(uuid.uuid4())
    reg = _call(ch, "RegisterModel", pb.RegisterModelRequest(model=_model(good), model_id="red-squares", request_id=rid),
                pb.RegisterModelResponse).model
    again = _call(ch, "RegisterModel", pb.RegisterModelRequest(model=_model(good), model_id="red-squares",
                                                               request_id=rid), pb.RegisterModelResponse).model
    assert again.etag == reg.etag and reg.state == pb.MODEL_STATE_ACTIVE
    _expect(grpc.StatusCode.ALREADY_EXISTS, ch, "RegisterModel",
            pb.RegisterModelRequest(model=_model(good), model_id="red-squares"), pb.RegisterModelResponse)
    frcnn = _model(_upload(store, "red_squares_faster_rcnn.onnx"), nc=1, arch=pb.MODEL_ARCHITECTURE_FASTER_RCNN_R50_FPN)
    _call(ch, "RegisterModel", pb.RegisterModelRequest(model=frcnn, model_id="red-frcnn"), pb.RegisterModelResponse)

    # Another tenant sees neither, and cannot use acme's weights.
    _expect(grpc.StatusCode.NOT_FOUND, ch, "GetModel", pb.GetModelRequest(name="models/red-squares"),
            pb.GetModelResponse, OTHER)
    listed = _call(ch, "ListModels", pb.ListModelsRequest(), pb.ListModelsResponse, OTHER)
    assert not {m.name for m in listed.models} & {"models/red-squares", "models/red-frcnn"}
    _, fields, _ = _expect(grpc.StatusCode.INVALID_ARGUMENT, ch, "RegisterModel",
                           pb.RegisterModelRequest(model=_model(good), model_id="stolen"), pb.RegisterModelResponse,
                           OTHER)
    assert fields == ["model.weights.key"]
    mine = _call(ch, "ListModels", pb.ListModelsRequest(filter="architecture = MODEL_ARCHITECTURE_YOLOV8 AND builtin = false"),
                 pb.ListModelsResponse)
    assert [m.name for m in mine.models] == ["models/red-squares"] and mine.total_size == 1

    # Update with mask and etag; immutable fields refused.
    upd = pb.Model(name="models/red-squares", display_name="squares", etag=reg.etag)
    got = _call(ch, "UpdateModel", pb.UpdateModelRequest(model=upd, update_mask=field_mask_pb2.FieldMask(
        paths=["display_name"])), pb.UpdateModelResponse).model
    assert got.display_name == "squares" and got.etag != reg.etag and got.input_width_px == 256
    _expect(grpc.StatusCode.ABORTED, ch, "UpdateModel", pb.UpdateModelRequest(
        model=upd, update_mask=field_mask_pb2.FieldMask(paths=["display_name"])), pb.UpdateModelResponse)
    _, fields, _ = _expect(grpc.StatusCode.INVALID_ARGUMENT, ch, "UpdateModel", pb.UpdateModelRequest(
        model=pb.Model(name="models/red-squares", input_width_px=640),
        update_mask=field_mask_pb2.FieldMask(paths=["input_width_px"])), pb.UpdateModelResponse)
    assert fields == ["update_mask.paths[0]"]

    # Detect: two good photos, a text file, a truncated JPEG and a bomb header; the good ones are processed.
    photos = {
        "DJI_0001.JPG": jpeg(_squares([(128, 64, 64)]), quality=98),
        "notes.txt": b"site notes, not a photo",
        "DJI_0002.JPG": truncated_jpeg(_squares([(0, 0, 64)])),
        "bomb.png": png_header_bomb(),
        "DJI_0003.JPG": jpeg(_squares([(32, 32, 32), (288, 160, 32)]), quality=98),
    }
    images = []
    for image_id, data in photos.items():
        ref = store.put_bytes(data, f"{INSPECTION}/images/{image_id}", media_type="application/octet-stream",
                              role="image")
        images.append(common_pb2.ImageView(image_id=image_id, image=ref))
    req = pb.DetectRequest(inspection=INSPECTION, request_id=str(uuid.uuid4()), images=images,
                           models=["models/red-squares", "models/red-frcnn"],
                           options=pb.DetectOptions(tile_size_px=256, tile_overlap=0.2, batch_size=3,
                                                    write_annotated_images=True, device=pb.DEVICE_CPU))
    op = harness.follow(ch, _call(ch, "Detect", req, harness.lro.Operation), timeout_s=180)
    assert not op.HasField("error"), op.error
    resp = pb.DetectResponse()
    op.response.Unpack(resp)
    assert [f.image_id for f in resp.failed_images] == ["notes.txt", "DJI_0002.JPG", "bomb.png"]
    reasons = {f.image_id: f.message for f in resp.failed_images}
    assert "not a decodable image" in reasons["notes.txt"]
    assert "truncated" in reasons["DJI_0002.JPG"]
    assert "exceeds the limit" in reasons["bomb.png"]
    by_id = {im.image_id: im for im in resp.images}
    assert list(by_id) == ["DJI_0001.JPG", "DJI_0003.JPG"]
    bolt = common_pb2.OBJECT_CLASS_BOLT
    boxes = sorted((round(d.box.x_min_px), round(d.box.y_min_px), round(d.box.x_max_px), round(d.box.y_max_px),
                    d.object_class) for d in by_id["DJI_0003.JPG"].detections if d.model == "models/red-squares")
    # Small squares found at 1:1 in 256 px tiles, once each although the second lies in four tiles.
    assert boxes == [(32, 32, 64, 64, bolt), (288, 160, 320, 192, bolt)]
    d1 = by_id["DJI_0001.JPG"].detections
    assert {(d.model, d.object_class) for d in d1} == {("models/red-squares", bolt),
                                                        ("models/red-frcnn", common_pb2.OBJECT_CLASS_BOLT)}
    assert by_id["DJI_0001.JPG"].width_px == 512 and d1[0].detection_id == "DJI_0001.JPG/1"
    assert sorted(resp.models) == ["models/red-frcnn", "models/red-squares"] and resp.device == pb.DEVICE_CPU
    assert resp.images_per_second > 0 and len(resp.annotated_images) == 2
    assert store.get_bytes(resp.annotated_images[0].key)[:2] == b"\xff\xd8"
    det_set = json_format.Parse(store.get_bytes(resp.detections_json.key), mapper_pb2.DetectionSet())
    assert [im.image_id for im in det_set.images] == ["DJI_0001.JPG", "DJI_0003.JPG"]
    # The mapper's own reader of DetectionSet.detections_json takes the artifact as written (the real hand-off).
    read_back = image_detections_from_json(store.get_bytes(resp.detections_json.key))
    assert [(im.image_id, len(im.detections)) for im in read_back] == [
        (im.image_id, len(im.detections)) for im in resp.images]
    coco = json.loads(store.get_bytes(resp.detections_coco.key))
    assert len(coco) == sum(len(im.detections) for im in resp.images) and coco[0]["file_name"] == "DJI_0001.JPG"
    counts = {c.object_class: c.instances for c in resp.counts}
    assert counts[bolt] == sum(1 for im in resp.images for d in im.detections if d.object_class == bolt)

    # Unknown model: NOT_FOUND before any work; another tenant's model is unknown to it.
    _expect(grpc.StatusCode.NOT_FOUND, ch, "Detect", pb.DetectRequest(
        inspection=INSPECTION, images=images[:1], models=["models/nope-nope"]), harness.lro.Operation)
    _expect(grpc.StatusCode.NOT_FOUND, ch, "Detect", pb.DetectRequest(
        inspection="tenants/other/bridges/b/inspections/i", images=images[:1], models=["models/red-squares"]),
        harness.lro.Operation, OTHER)

    # Delete with etag; the weights stay.
    cur = _call(ch, "GetModel", pb.GetModelRequest(name="models/red-squares"), pb.GetModelResponse).model
    _call(ch, "DeleteModel", pb.DeleteModelRequest(name="models/red-squares", etag=cur.etag), pb.DeleteModelResponse)
    _expect(grpc.StatusCode.NOT_FOUND, ch, "GetModel", pb.GetModelRequest(name="models/red-squares"),
            pb.GetModelResponse)
    _call(ch, "DeleteModel", pb.DeleteModelRequest(name="models/red-squares", allow_missing=True), pb.DeleteModelResponse)
    assert store.exists(good.key)


def test_builtin_model_is_global_read_only_and_the_default(start_service, channel_to, store) -> None:
    proc = start_service("detector", "detector")
    ch = channel_to(proc)
    name = "models/builtin-yolov8n-bridge6"
    for tenant in (ACME, OTHER, ()):
        got = _call(ch, "GetModel", pb.GetModelRequest(name=name), pb.GetModelResponse, tenant).model
        assert got.is_default and len(got.classes) == 6 and got.input_width_px == 640
        assert store.stat(got.weights.key).sha256 == got.weights.sha256  # uploaded to the store at first use
    listed = _call(ch, "ListModels", pb.ListModelsRequest(filter="builtin = true"), pb.ListModelsResponse, OTHER)
    assert [m.name for m in listed.models] == [name]
    info, _, _ = _expect(grpc.StatusCode.PERMISSION_DENIED, ch, "DeleteModel", pb.DeleteModelRequest(name=name),
                         pb.DeleteModelResponse)
    assert info.reason == "MODEL_READ_ONLY"
    _expect(grpc.StatusCode.PERMISSION_DENIED, ch, "UpdateModel", pb.UpdateModelRequest(
        model=pb.Model(name=name, display_name="mine now"), update_mask=field_mask_pb2.FieldMask(
            paths=["display_name"])), pb.UpdateModelResponse)
    # A request naming no model runs the defaults: the built-in one for every class.
    photo = jpeg(_squares([]))
    ref = store.put_bytes(photo, f"{INSPECTION}/images/blank.jpg", media_type="image/jpeg", role="image")
    op = harness.follow(ch, _call(ch, "Detect", pb.DetectRequest(
        inspection=INSPECTION, images=[common_pb2.ImageView(image_id="blank.jpg", image=ref)]),
        harness.lro.Operation), timeout_s=180)
    resp = pb.DetectResponse()
    op.response.Unpack(resp)
    assert list(resp.models) == [name] and len(resp.images) == 1
