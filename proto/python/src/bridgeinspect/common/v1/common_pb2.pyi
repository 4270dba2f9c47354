import datetime

from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class CameraModel(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    CAMERA_MODEL_UNSPECIFIED: _ClassVar[CameraModel]
    CAMERA_MODEL_PINHOLE: _ClassVar[CameraModel]
    CAMERA_MODEL_SIMPLE_RADIAL: _ClassVar[CameraModel]
    CAMERA_MODEL_RADIAL: _ClassVar[CameraModel]
    CAMERA_MODEL_OPENCV: _ClassVar[CameraModel]
    CAMERA_MODEL_FULL_OPENCV: _ClassVar[CameraModel]

class ObjectClass(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    OBJECT_CLASS_UNSPECIFIED: _ClassVar[ObjectClass]
    OBJECT_CLASS_CRACK: _ClassVar[ObjectClass]
    OBJECT_CLASS_SPALL: _ClassVar[ObjectClass]
    OBJECT_CLASS_EXPOSED_REBAR: _ClassVar[ObjectClass]
    OBJECT_CLASS_EFFLORESCENCE: _ClassVar[ObjectClass]
    OBJECT_CLASS_CORROSION: _ClassVar[ObjectClass]
    OBJECT_CLASS_BOLT: _ClassVar[ObjectClass]
    OBJECT_CLASS_MISSING_BOLT: _ClassVar[ObjectClass]

class OperationState(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    OPERATION_STATE_UNSPECIFIED: _ClassVar[OperationState]
    OPERATION_STATE_PENDING: _ClassVar[OperationState]
    OPERATION_STATE_RUNNING: _ClassVar[OperationState]
    OPERATION_STATE_SUCCEEDED: _ClassVar[OperationState]
    OPERATION_STATE_FAILED: _ClassVar[OperationState]
    OPERATION_STATE_CANCELLED: _ClassVar[OperationState]
    OPERATION_STATE_SKIPPED: _ClassVar[OperationState]
CAMERA_MODEL_UNSPECIFIED: CameraModel
CAMERA_MODEL_PINHOLE: CameraModel
CAMERA_MODEL_SIMPLE_RADIAL: CameraModel
CAMERA_MODEL_RADIAL: CameraModel
CAMERA_MODEL_OPENCV: CameraModel
CAMERA_MODEL_FULL_OPENCV: CameraModel
OBJECT_CLASS_UNSPECIFIED: ObjectClass
OBJECT_CLASS_CRACK: ObjectClass
OBJECT_CLASS_SPALL: ObjectClass
OBJECT_CLASS_EXPOSED_REBAR: ObjectClass
OBJECT_CLASS_EFFLORESCENCE: ObjectClass
OBJECT_CLASS_CORROSION: ObjectClass
OBJECT_CLASS_BOLT: ObjectClass
OBJECT_CLASS_MISSING_BOLT: ObjectClass
OPERATION_STATE_UNSPECIFIED: OperationState
OPERATION_STATE_PENDING: OperationState
OPERATION_STATE_RUNNING: OperationState
OPERATION_STATE_SUCCEEDED: OperationState
OPERATION_STATE_FAILED: OperationState
OPERATION_STATE_CANCELLED: OperationState
OPERATION_STATE_SKIPPED: OperationState

class ArtifactRef(_message.Message):
    __slots__ = ("bucket", "key", "sha256", "size_bytes", "media_type", "role")
    BUCKET_FIELD_NUMBER: _ClassVar[int]
    KEY_FIELD_NUMBER: _ClassVar[int]
    SHA256_FIELD_NUMBER: _ClassVar[int]
    SIZE_BYTES_FIELD_NUMBER: _ClassVar[int]
    MEDIA_TYPE_FIELD_NUMBER: _ClassVar[int]
    ROLE_FIELD_NUMBER: _ClassVar[int]
    bucket: str
    key: str
    sha256: str
    size_bytes: int
    media_type: str
    role: str
    def __init__(self, bucket: _Optional[str] = ..., key: _Optional[str] = ..., sha256: _Optional[str] = ..., size_bytes: _Optional[int] = ..., media_type: _Optional[str] = ..., role: _Optional[str] = ...) -> None: ...

class GeoPoint(_message.Message):
    __slots__ = ("latitude_deg", "longitude_deg", "altitude_m")
    LATITUDE_DEG_FIELD_NUMBER: _ClassVar[int]
    LONGITUDE_DEG_FIELD_NUMBER: _ClassVar[int]
    ALTITUDE_M_FIELD_NUMBER: _ClassVar[int]
    latitude_deg: float
    longitude_deg: float
    altitude_m: float
    def __init__(self, latitude_deg: _Optional[float] = ..., longitude_deg: _Optional[float] = ..., altitude_m: _Optional[float] = ...) -> None: ...

class Vector3(_message.Message):
    __slots__ = ("x", "y", "z")
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    x: float
    y: float
    z: float
    def __init__(self, x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...

class Quaternion(_message.Message):
    __slots__ = ("w", "x", "y", "z")
    W_FIELD_NUMBER: _ClassVar[int]
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    w: float
    x: float
    y: float
    z: float
    def __init__(self, w: _Optional[float] = ..., x: _Optional[float] = ..., y: _Optional[float] = ..., z: _Optional[float] = ...) -> None: ...

class GeoReference(_message.Message):
    __slots__ = ("origin", "heading_deg")
    ORIGIN_FIELD_NUMBER: _ClassVar[int]
    HEADING_DEG_FIELD_NUMBER: _ClassVar[int]
    origin: GeoPoint
    heading_deg: float
    def __init__(self, origin: _Optional[_Union[GeoPoint, _Mapping]] = ..., heading_deg: _Optional[float] = ...) -> None: ...

class CameraIntrinsics(_message.Message):
    __slots__ = ("model", "width_px", "height_px", "fx_px", "fy_px", "cx_px", "cy_px", "k1", "k2", "k3", "p1", "p2", "sensor_width_mm", "sensor_height_mm", "focal_length_mm")
    MODEL_FIELD_NUMBER: _ClassVar[int]
    WIDTH_PX_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_PX_FIELD_NUMBER: _ClassVar[int]
    FX_PX_FIELD_NUMBER: _ClassVar[int]
    FY_PX_FIELD_NUMBER: _ClassVar[int]
    CX_PX_FIELD_NUMBER: _ClassVar[int]
    CY_PX_FIELD_NUMBER: _ClassVar[int]
    K1_FIELD_NUMBER: _ClassVar[int]
    K2_FIELD_NUMBER: _ClassVar[int]
    K3_FIELD_NUMBER: _ClassVar[int]
    P1_FIELD_NUMBER: _ClassVar[int]
    P2_FIELD_NUMBER: _ClassVar[int]
    SENSOR_WIDTH_MM_FIELD_NUMBER: _ClassVar[int]
    SENSOR_HEIGHT_MM_FIELD_NUMBER: _ClassVar[int]
    FOCAL_LENGTH_MM_FIELD_NUMBER: _ClassVar[int]
    model: CameraModel
    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    k1: float
    k2: float
    k3: float
    p1: float
    p2: float
    sensor_width_mm: float
    sensor_height_mm: float
    focal_length_mm: float
    def __init__(self, model: _Optional[_Union[CameraModel, str]] = ..., width_px: _Optional[int] = ..., height_px: _Optional[int] = ..., fx_px: _Optional[float] = ..., fy_px: _Optional[float] = ..., cx_px: _Optional[float] = ..., cy_px: _Optional[float] = ..., k1: _Optional[float] = ..., k2: _Optional[float] = ..., k3: _Optional[float] = ..., p1: _Optional[float] = ..., p2: _Optional[float] = ..., sensor_width_mm: _Optional[float] = ..., sensor_height_mm: _Optional[float] = ..., focal_length_mm: _Optional[float] = ...) -> None: ...

class Camera(_message.Message):
    __slots__ = ("camera_id", "preset", "intrinsics", "make", "model_name")
    CAMERA_ID_FIELD_NUMBER: _ClassVar[int]
    PRESET_FIELD_NUMBER: _ClassVar[int]
    INTRINSICS_FIELD_NUMBER: _ClassVar[int]
    MAKE_FIELD_NUMBER: _ClassVar[int]
    MODEL_NAME_FIELD_NUMBER: _ClassVar[int]
    camera_id: str
    preset: str
    intrinsics: CameraIntrinsics
    make: str
    model_name: str
    def __init__(self, camera_id: _Optional[str] = ..., preset: _Optional[str] = ..., intrinsics: _Optional[_Union[CameraIntrinsics, _Mapping]] = ..., make: _Optional[str] = ..., model_name: _Optional[str] = ...) -> None: ...

class CameraPose(_message.Message):
    __slots__ = ("rotation", "translation", "centre_enu", "centre_wgs84")
    ROTATION_FIELD_NUMBER: _ClassVar[int]
    TRANSLATION_FIELD_NUMBER: _ClassVar[int]
    CENTRE_ENU_FIELD_NUMBER: _ClassVar[int]
    CENTRE_WGS84_FIELD_NUMBER: _ClassVar[int]
    rotation: Quaternion
    translation: Vector3
    centre_enu: Vector3
    centre_wgs84: GeoPoint
    def __init__(self, rotation: _Optional[_Union[Quaternion, _Mapping]] = ..., translation: _Optional[_Union[Vector3, _Mapping]] = ..., centre_enu: _Optional[_Union[Vector3, _Mapping]] = ..., centre_wgs84: _Optional[_Union[GeoPoint, _Mapping]] = ...) -> None: ...

class ImageView(_message.Message):
    __slots__ = ("image_id", "image", "camera_id", "pose", "capture_time", "recorded_position")
    IMAGE_ID_FIELD_NUMBER: _ClassVar[int]
    IMAGE_FIELD_NUMBER: _ClassVar[int]
    CAMERA_ID_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    CAPTURE_TIME_FIELD_NUMBER: _ClassVar[int]
    RECORDED_POSITION_FIELD_NUMBER: _ClassVar[int]
    image_id: str
    image: ArtifactRef
    camera_id: str
    pose: CameraPose
    capture_time: _timestamp_pb2.Timestamp
    recorded_position: GeoPoint
    def __init__(self, image_id: _Optional[str] = ..., image: _Optional[_Union[ArtifactRef, _Mapping]] = ..., camera_id: _Optional[str] = ..., pose: _Optional[_Union[CameraPose, _Mapping]] = ..., capture_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., recorded_position: _Optional[_Union[GeoPoint, _Mapping]] = ...) -> None: ...

class BoundingBox2D(_message.Message):
    __slots__ = ("x_min_px", "y_min_px", "x_max_px", "y_max_px")
    X_MIN_PX_FIELD_NUMBER: _ClassVar[int]
    Y_MIN_PX_FIELD_NUMBER: _ClassVar[int]
    X_MAX_PX_FIELD_NUMBER: _ClassVar[int]
    Y_MAX_PX_FIELD_NUMBER: _ClassVar[int]
    x_min_px: float
    y_min_px: float
    x_max_px: float
    y_max_px: float
    def __init__(self, x_min_px: _Optional[float] = ..., y_min_px: _Optional[float] = ..., x_max_px: _Optional[float] = ..., y_max_px: _Optional[float] = ...) -> None: ...

class BoundingBox3D(_message.Message):
    __slots__ = ("centre", "half_extents_m", "rotation")
    CENTRE_FIELD_NUMBER: _ClassVar[int]
    HALF_EXTENTS_M_FIELD_NUMBER: _ClassVar[int]
    ROTATION_FIELD_NUMBER: _ClassVar[int]
    centre: Vector3
    half_extents_m: Vector3
    rotation: Quaternion
    def __init__(self, centre: _Optional[_Union[Vector3, _Mapping]] = ..., half_extents_m: _Optional[_Union[Vector3, _Mapping]] = ..., rotation: _Optional[_Union[Quaternion, _Mapping]] = ...) -> None: ...

class GeoPolygon(_message.Message):
    __slots__ = ("vertices",)
    VERTICES_FIELD_NUMBER: _ClassVar[int]
    vertices: _containers.RepeatedCompositeFieldContainer[GeoPoint]
    def __init__(self, vertices: _Optional[_Iterable[_Union[GeoPoint, _Mapping]]] = ...) -> None: ...

class Polyline3D(_message.Message):
    __slots__ = ("vertices", "closed")
    VERTICES_FIELD_NUMBER: _ClassVar[int]
    CLOSED_FIELD_NUMBER: _ClassVar[int]
    vertices: _containers.RepeatedCompositeFieldContainer[Vector3]
    closed: bool
    def __init__(self, vertices: _Optional[_Iterable[_Union[Vector3, _Mapping]]] = ..., closed: _Optional[bool] = ...) -> None: ...

class Progress(_message.Message):
    __slots__ = ("stage", "percent", "message", "stage_done", "stage_total")
    STAGE_FIELD_NUMBER: _ClassVar[int]
    PERCENT_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    STAGE_DONE_FIELD_NUMBER: _ClassVar[int]
    STAGE_TOTAL_FIELD_NUMBER: _ClassVar[int]
    stage: str
    percent: float
    message: str
    stage_done: int
    stage_total: int
    def __init__(self, stage: _Optional[str] = ..., percent: _Optional[float] = ..., message: _Optional[str] = ..., stage_done: _Optional[int] = ..., stage_total: _Optional[int] = ...) -> None: ...

class OperationInfo(_message.Message):
    __slots__ = ("state", "progress", "service", "inspection", "create_time", "update_time", "end_time", "cancel_requested", "instance_id", "attempt", "request_id")
    STATE_FIELD_NUMBER: _ClassVar[int]
    PROGRESS_FIELD_NUMBER: _ClassVar[int]
    SERVICE_FIELD_NUMBER: _ClassVar[int]
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    CREATE_TIME_FIELD_NUMBER: _ClassVar[int]
    UPDATE_TIME_FIELD_NUMBER: _ClassVar[int]
    END_TIME_FIELD_NUMBER: _ClassVar[int]
    CANCEL_REQUESTED_FIELD_NUMBER: _ClassVar[int]
    INSTANCE_ID_FIELD_NUMBER: _ClassVar[int]
    ATTEMPT_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    state: OperationState
    progress: Progress
    service: str
    inspection: str
    create_time: _timestamp_pb2.Timestamp
    update_time: _timestamp_pb2.Timestamp
    end_time: _timestamp_pb2.Timestamp
    cancel_requested: bool
    instance_id: str
    attempt: int
    request_id: str
    def __init__(self, state: _Optional[_Union[OperationState, str]] = ..., progress: _Optional[_Union[Progress, _Mapping]] = ..., service: _Optional[str] = ..., inspection: _Optional[str] = ..., create_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., update_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., end_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., cancel_requested: _Optional[bool] = ..., instance_id: _Optional[str] = ..., attempt: _Optional[int] = ..., request_id: _Optional[str] = ...) -> None: ...
