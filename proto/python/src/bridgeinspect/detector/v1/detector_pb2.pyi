import datetime

from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from bridgeinspect.common.v1 import domain_pb2 as _domain_pb2
from google.api import field_behavior_pb2 as _field_behavior_pb2
from google.api import resource_pb2 as _resource_pb2
from google.longrunning import operations_pb2 as _operations_pb2
from google.protobuf import duration_pb2 as _duration_pb2
from google.protobuf import field_mask_pb2 as _field_mask_pb2
from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class ModelArchitecture(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MODEL_ARCHITECTURE_UNSPECIFIED: _ClassVar[ModelArchitecture]
    MODEL_ARCHITECTURE_FASTER_RCNN_R50_FPN: _ClassVar[ModelArchitecture]
    MODEL_ARCHITECTURE_FASTER_RCNN_R101_FPN: _ClassVar[ModelArchitecture]
    MODEL_ARCHITECTURE_YOLOV8: _ClassVar[ModelArchitecture]
    MODEL_ARCHITECTURE_OTHER: _ClassVar[ModelArchitecture]

class ModelFormat(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MODEL_FORMAT_UNSPECIFIED: _ClassVar[ModelFormat]
    MODEL_FORMAT_ONNX: _ClassVar[ModelFormat]
    MODEL_FORMAT_TORCHSCRIPT: _ClassVar[ModelFormat]

class ModelState(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MODEL_STATE_UNSPECIFIED: _ClassVar[ModelState]
    MODEL_STATE_ACTIVE: _ClassVar[ModelState]
    MODEL_STATE_DEPRECATED: _ClassVar[ModelState]

class Device(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    DEVICE_UNSPECIFIED: _ClassVar[Device]
    DEVICE_AUTO: _ClassVar[Device]
    DEVICE_CPU: _ClassVar[Device]
    DEVICE_CUDA: _ClassVar[Device]
MODEL_ARCHITECTURE_UNSPECIFIED: ModelArchitecture
MODEL_ARCHITECTURE_FASTER_RCNN_R50_FPN: ModelArchitecture
MODEL_ARCHITECTURE_FASTER_RCNN_R101_FPN: ModelArchitecture
MODEL_ARCHITECTURE_YOLOV8: ModelArchitecture
MODEL_ARCHITECTURE_OTHER: ModelArchitecture
MODEL_FORMAT_UNSPECIFIED: ModelFormat
MODEL_FORMAT_ONNX: ModelFormat
MODEL_FORMAT_TORCHSCRIPT: ModelFormat
MODEL_STATE_UNSPECIFIED: ModelState
MODEL_STATE_ACTIVE: ModelState
MODEL_STATE_DEPRECATED: ModelState
DEVICE_UNSPECIFIED: Device
DEVICE_AUTO: Device
DEVICE_CPU: Device
DEVICE_CUDA: Device

class ClassMapping(_message.Message):
    __slots__ = ("index", "object_class", "label")
    INDEX_FIELD_NUMBER: _ClassVar[int]
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    LABEL_FIELD_NUMBER: _ClassVar[int]
    index: int
    object_class: _common_pb2.ObjectClass
    label: str
    def __init__(self, index: _Optional[int] = ..., object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., label: _Optional[str] = ...) -> None: ...

class ClassMetrics(_message.Message):
    __slots__ = ("object_class", "ap50", "ap75", "ap", "instances")
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    AP50_FIELD_NUMBER: _ClassVar[int]
    AP75_FIELD_NUMBER: _ClassVar[int]
    AP_FIELD_NUMBER: _ClassVar[int]
    INSTANCES_FIELD_NUMBER: _ClassVar[int]
    object_class: _common_pb2.ObjectClass
    ap50: float
    ap75: float
    ap: float
    instances: int
    def __init__(self, object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., ap50: _Optional[float] = ..., ap75: _Optional[float] = ..., ap: _Optional[float] = ..., instances: _Optional[int] = ...) -> None: ...

class Model(_message.Message):
    __slots__ = ("name", "display_name", "description", "architecture", "variant", "format", "weights", "classes", "input_width_px", "input_height_px", "default_score_threshold", "default_nms_iou_threshold", "default_max_detections", "is_default", "state", "metrics", "version", "labels", "create_time", "update_time", "etag")
    class LabelsEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: str
        def __init__(self, key: _Optional[str] = ..., value: _Optional[str] = ...) -> None: ...
    NAME_FIELD_NUMBER: _ClassVar[int]
    DISPLAY_NAME_FIELD_NUMBER: _ClassVar[int]
    DESCRIPTION_FIELD_NUMBER: _ClassVar[int]
    ARCHITECTURE_FIELD_NUMBER: _ClassVar[int]
    VARIANT_FIELD_NUMBER: _ClassVar[int]
    FORMAT_FIELD_NUMBER: _ClassVar[int]
    WEIGHTS_FIELD_NUMBER: _ClassVar[int]
    CLASSES_FIELD_NUMBER: _ClassVar[int]
    INPUT_WIDTH_PX_FIELD_NUMBER: _ClassVar[int]
    INPUT_HEIGHT_PX_FIELD_NUMBER: _ClassVar[int]
    DEFAULT_SCORE_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    DEFAULT_NMS_IOU_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    DEFAULT_MAX_DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    IS_DEFAULT_FIELD_NUMBER: _ClassVar[int]
    STATE_FIELD_NUMBER: _ClassVar[int]
    METRICS_FIELD_NUMBER: _ClassVar[int]
    VERSION_FIELD_NUMBER: _ClassVar[int]
    LABELS_FIELD_NUMBER: _ClassVar[int]
    CREATE_TIME_FIELD_NUMBER: _ClassVar[int]
    UPDATE_TIME_FIELD_NUMBER: _ClassVar[int]
    ETAG_FIELD_NUMBER: _ClassVar[int]
    name: str
    display_name: str
    description: str
    architecture: ModelArchitecture
    variant: str
    format: ModelFormat
    weights: _common_pb2.ArtifactRef
    classes: _containers.RepeatedCompositeFieldContainer[ClassMapping]
    input_width_px: int
    input_height_px: int
    default_score_threshold: float
    default_nms_iou_threshold: float
    default_max_detections: int
    is_default: bool
    state: ModelState
    metrics: _containers.RepeatedCompositeFieldContainer[ClassMetrics]
    version: str
    labels: _containers.ScalarMap[str, str]
    create_time: _timestamp_pb2.Timestamp
    update_time: _timestamp_pb2.Timestamp
    etag: str
    def __init__(self, name: _Optional[str] = ..., display_name: _Optional[str] = ..., description: _Optional[str] = ..., architecture: _Optional[_Union[ModelArchitecture, str]] = ..., variant: _Optional[str] = ..., format: _Optional[_Union[ModelFormat, str]] = ..., weights: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., classes: _Optional[_Iterable[_Union[ClassMapping, _Mapping]]] = ..., input_width_px: _Optional[int] = ..., input_height_px: _Optional[int] = ..., default_score_threshold: _Optional[float] = ..., default_nms_iou_threshold: _Optional[float] = ..., default_max_detections: _Optional[int] = ..., is_default: _Optional[bool] = ..., state: _Optional[_Union[ModelState, str]] = ..., metrics: _Optional[_Iterable[_Union[ClassMetrics, _Mapping]]] = ..., version: _Optional[str] = ..., labels: _Optional[_Mapping[str, str]] = ..., create_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., update_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., etag: _Optional[str] = ...) -> None: ...

class RegisterModelRequest(_message.Message):
    __slots__ = ("request_id", "model", "model_id", "validate_only")
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    MODEL_FIELD_NUMBER: _ClassVar[int]
    MODEL_ID_FIELD_NUMBER: _ClassVar[int]
    VALIDATE_ONLY_FIELD_NUMBER: _ClassVar[int]
    request_id: str
    model: Model
    model_id: str
    validate_only: bool
    def __init__(self, request_id: _Optional[str] = ..., model: _Optional[_Union[Model, _Mapping]] = ..., model_id: _Optional[str] = ..., validate_only: _Optional[bool] = ...) -> None: ...

class RegisterModelResponse(_message.Message):
    __slots__ = ("model",)
    MODEL_FIELD_NUMBER: _ClassVar[int]
    model: Model
    def __init__(self, model: _Optional[_Union[Model, _Mapping]] = ...) -> None: ...

class GetModelRequest(_message.Message):
    __slots__ = ("name",)
    NAME_FIELD_NUMBER: _ClassVar[int]
    name: str
    def __init__(self, name: _Optional[str] = ...) -> None: ...

class GetModelResponse(_message.Message):
    __slots__ = ("model",)
    MODEL_FIELD_NUMBER: _ClassVar[int]
    model: Model
    def __init__(self, model: _Optional[_Union[Model, _Mapping]] = ...) -> None: ...

class ListModelsRequest(_message.Message):
    __slots__ = ("page_size", "page_token", "filter", "order_by")
    PAGE_SIZE_FIELD_NUMBER: _ClassVar[int]
    PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    FILTER_FIELD_NUMBER: _ClassVar[int]
    ORDER_BY_FIELD_NUMBER: _ClassVar[int]
    page_size: int
    page_token: str
    filter: str
    order_by: str
    def __init__(self, page_size: _Optional[int] = ..., page_token: _Optional[str] = ..., filter: _Optional[str] = ..., order_by: _Optional[str] = ...) -> None: ...

class ListModelsResponse(_message.Message):
    __slots__ = ("models", "next_page_token", "total_size")
    MODELS_FIELD_NUMBER: _ClassVar[int]
    NEXT_PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    TOTAL_SIZE_FIELD_NUMBER: _ClassVar[int]
    models: _containers.RepeatedCompositeFieldContainer[Model]
    next_page_token: str
    total_size: int
    def __init__(self, models: _Optional[_Iterable[_Union[Model, _Mapping]]] = ..., next_page_token: _Optional[str] = ..., total_size: _Optional[int] = ...) -> None: ...

class UpdateModelRequest(_message.Message):
    __slots__ = ("model", "update_mask")
    MODEL_FIELD_NUMBER: _ClassVar[int]
    UPDATE_MASK_FIELD_NUMBER: _ClassVar[int]
    model: Model
    update_mask: _field_mask_pb2.FieldMask
    def __init__(self, model: _Optional[_Union[Model, _Mapping]] = ..., update_mask: _Optional[_Union[_field_mask_pb2.FieldMask, _Mapping]] = ...) -> None: ...

class UpdateModelResponse(_message.Message):
    __slots__ = ("model",)
    MODEL_FIELD_NUMBER: _ClassVar[int]
    model: Model
    def __init__(self, model: _Optional[_Union[Model, _Mapping]] = ...) -> None: ...

class DeleteModelRequest(_message.Message):
    __slots__ = ("name", "etag", "allow_missing")
    NAME_FIELD_NUMBER: _ClassVar[int]
    ETAG_FIELD_NUMBER: _ClassVar[int]
    ALLOW_MISSING_FIELD_NUMBER: _ClassVar[int]
    name: str
    etag: str
    allow_missing: bool
    def __init__(self, name: _Optional[str] = ..., etag: _Optional[str] = ..., allow_missing: _Optional[bool] = ...) -> None: ...

class DeleteModelResponse(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class ClassThreshold(_message.Message):
    __slots__ = ("object_class", "score_threshold")
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    SCORE_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    object_class: _common_pb2.ObjectClass
    score_threshold: float
    def __init__(self, object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., score_threshold: _Optional[float] = ...) -> None: ...

class DetectOptions(_message.Message):
    __slots__ = ("score_threshold", "class_thresholds", "nms_iou_threshold", "max_detections_per_image", "classes", "tile_size_px", "tile_overlap", "device", "batch_size", "write_annotated_images", "class_agnostic_nms")
    SCORE_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    CLASS_THRESHOLDS_FIELD_NUMBER: _ClassVar[int]
    NMS_IOU_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    MAX_DETECTIONS_PER_IMAGE_FIELD_NUMBER: _ClassVar[int]
    CLASSES_FIELD_NUMBER: _ClassVar[int]
    TILE_SIZE_PX_FIELD_NUMBER: _ClassVar[int]
    TILE_OVERLAP_FIELD_NUMBER: _ClassVar[int]
    DEVICE_FIELD_NUMBER: _ClassVar[int]
    BATCH_SIZE_FIELD_NUMBER: _ClassVar[int]
    WRITE_ANNOTATED_IMAGES_FIELD_NUMBER: _ClassVar[int]
    CLASS_AGNOSTIC_NMS_FIELD_NUMBER: _ClassVar[int]
    score_threshold: float
    class_thresholds: _containers.RepeatedCompositeFieldContainer[ClassThreshold]
    nms_iou_threshold: float
    max_detections_per_image: int
    classes: _containers.RepeatedScalarFieldContainer[_common_pb2.ObjectClass]
    tile_size_px: int
    tile_overlap: float
    device: Device
    batch_size: int
    write_annotated_images: bool
    class_agnostic_nms: bool
    def __init__(self, score_threshold: _Optional[float] = ..., class_thresholds: _Optional[_Iterable[_Union[ClassThreshold, _Mapping]]] = ..., nms_iou_threshold: _Optional[float] = ..., max_detections_per_image: _Optional[int] = ..., classes: _Optional[_Iterable[_Union[_common_pb2.ObjectClass, str]]] = ..., tile_size_px: _Optional[int] = ..., tile_overlap: _Optional[float] = ..., device: _Optional[_Union[Device, str]] = ..., batch_size: _Optional[int] = ..., write_annotated_images: _Optional[bool] = ..., class_agnostic_nms: _Optional[bool] = ...) -> None: ...

class DetectRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "images", "models", "options")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    IMAGES_FIELD_NUMBER: _ClassVar[int]
    MODELS_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    images: _containers.RepeatedCompositeFieldContainer[_common_pb2.ImageView]
    models: _containers.RepeatedScalarFieldContainer[str]
    options: DetectOptions
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., images: _Optional[_Iterable[_Union[_common_pb2.ImageView, _Mapping]]] = ..., models: _Optional[_Iterable[str]] = ..., options: _Optional[_Union[DetectOptions, _Mapping]] = ...) -> None: ...

class FailedImage(_message.Message):
    __slots__ = ("image_id", "message")
    IMAGE_ID_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    image_id: str
    message: str
    def __init__(self, image_id: _Optional[str] = ..., message: _Optional[str] = ...) -> None: ...

class DetectResponse(_message.Message):
    __slots__ = ("images", "counts", "models", "detections_json", "detections_coco", "annotated_images", "failed_images", "images_per_second", "inference_duration", "device")
    IMAGES_FIELD_NUMBER: _ClassVar[int]
    COUNTS_FIELD_NUMBER: _ClassVar[int]
    MODELS_FIELD_NUMBER: _ClassVar[int]
    DETECTIONS_JSON_FIELD_NUMBER: _ClassVar[int]
    DETECTIONS_COCO_FIELD_NUMBER: _ClassVar[int]
    ANNOTATED_IMAGES_FIELD_NUMBER: _ClassVar[int]
    FAILED_IMAGES_FIELD_NUMBER: _ClassVar[int]
    IMAGES_PER_SECOND_FIELD_NUMBER: _ClassVar[int]
    INFERENCE_DURATION_FIELD_NUMBER: _ClassVar[int]
    DEVICE_FIELD_NUMBER: _ClassVar[int]
    images: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ImageDetections]
    counts: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ObjectClassCount]
    models: _containers.RepeatedScalarFieldContainer[str]
    detections_json: _common_pb2.ArtifactRef
    detections_coco: _common_pb2.ArtifactRef
    annotated_images: _containers.RepeatedCompositeFieldContainer[_common_pb2.ArtifactRef]
    failed_images: _containers.RepeatedCompositeFieldContainer[FailedImage]
    images_per_second: float
    inference_duration: _duration_pb2.Duration
    device: Device
    def __init__(self, images: _Optional[_Iterable[_Union[_domain_pb2.ImageDetections, _Mapping]]] = ..., counts: _Optional[_Iterable[_Union[_domain_pb2.ObjectClassCount, _Mapping]]] = ..., models: _Optional[_Iterable[str]] = ..., detections_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., detections_coco: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., annotated_images: _Optional[_Iterable[_Union[_common_pb2.ArtifactRef, _Mapping]]] = ..., failed_images: _Optional[_Iterable[_Union[FailedImage, _Mapping]]] = ..., images_per_second: _Optional[float] = ..., inference_duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., device: _Optional[_Union[Device, str]] = ...) -> None: ...

class DetectMetadata(_message.Message):
    __slots__ = ("info", "images_done", "images_total", "detections")
    INFO_FIELD_NUMBER: _ClassVar[int]
    IMAGES_DONE_FIELD_NUMBER: _ClassVar[int]
    IMAGES_TOTAL_FIELD_NUMBER: _ClassVar[int]
    DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    images_done: int
    images_total: int
    detections: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., images_done: _Optional[int] = ..., images_total: _Optional[int] = ..., detections: _Optional[int] = ...) -> None: ...
