import datetime

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as _bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from bridgeinspect.common.v1 import domain_pb2 as _domain_pb2
from bridgeinspect.detector.v1 import detector_pb2 as _detector_pb2
from bridgeinspect.events.v1 import events_pb2 as _events_pb2
from bridgeinspect.mapper.v1 import mapper_pb2 as _mapper_pb2
from bridgeinspect.planner.v1 import planner_pb2 as _planner_pb2
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as _quality_sim_pb2
from bridgeinspect.reporter.v1 import reporter_pb2 as _reporter_pb2
from bridgeinspect.sfm.v1 import sfm_pb2 as _sfm_pb2
from google.api import field_behavior_pb2 as _field_behavior_pb2
from google.api import resource_pb2 as _resource_pb2
from google.longrunning import operations_pb2 as _operations_pb2
from google.protobuf import duration_pb2 as _duration_pb2
from google.protobuf import field_mask_pb2 as _field_mask_pb2
from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.rpc import status_pb2 as _status_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class InspectionState(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    INSPECTION_STATE_UNSPECIFIED: _ClassVar[InspectionState]
    INSPECTION_STATE_OPEN: _ClassVar[InspectionState]
    INSPECTION_STATE_PROCESSING: _ClassVar[InspectionState]
    INSPECTION_STATE_COMPLETED: _ClassVar[InspectionState]
    INSPECTION_STATE_FAILED: _ClassVar[InspectionState]
    INSPECTION_STATE_ARCHIVED: _ClassVar[InspectionState]

class UploadPurpose(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    UPLOAD_PURPOSE_UNSPECIFIED: _ClassVar[UploadPurpose]
    UPLOAD_PURPOSE_IMAGE: _ClassVar[UploadPurpose]
    UPLOAD_PURPOSE_MESH: _ClassVar[UploadPurpose]
    UPLOAD_PURPOSE_POINT_CLOUD: _ClassVar[UploadPurpose]
    UPLOAD_PURPOSE_FLIGHT_LOG: _ClassVar[UploadPurpose]

class UploadState(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    UPLOAD_STATE_UNSPECIFIED: _ClassVar[UploadState]
    UPLOAD_STATE_RECEIVING: _ClassVar[UploadState]
    UPLOAD_STATE_COMMITTING: _ClassVar[UploadState]
    UPLOAD_STATE_COMMITTED: _ClassVar[UploadState]
    UPLOAD_STATE_FAILED: _ClassVar[UploadState]
    UPLOAD_STATE_EXPIRED: _ClassVar[UploadState]

class PipelineStage(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    PIPELINE_STAGE_UNSPECIFIED: _ClassVar[PipelineStage]
    PIPELINE_STAGE_GENERATE_TWIN: _ClassVar[PipelineStage]
    PIPELINE_STAGE_PLAN_FLIGHT: _ClassVar[PipelineStage]
    PIPELINE_STAGE_EVALUATE_PLAN: _ClassVar[PipelineStage]
    PIPELINE_STAGE_SIMULATE_CAPTURE: _ClassVar[PipelineStage]
    PIPELINE_STAGE_SAMPLE_POINT_CLOUD: _ClassVar[PipelineStage]
    PIPELINE_STAGE_RECONSTRUCT: _ClassVar[PipelineStage]
    PIPELINE_STAGE_DETECT: _ClassVar[PipelineStage]
    PIPELINE_STAGE_LOCATE_OBJECTS: _ClassVar[PipelineStage]
    PIPELINE_STAGE_MAP_DETECTIONS: _ClassVar[PipelineStage]
    PIPELINE_STAGE_SEGMENT_COMPONENTS: _ClassVar[PipelineStage]
    PIPELINE_STAGE_FIND_MISSING_BOLTS: _ClassVar[PipelineStage]
    PIPELINE_STAGE_RENDER_ORTHOVIEW: _ClassVar[PipelineStage]
    PIPELINE_STAGE_BUILD_REPORT: _ClassVar[PipelineStage]

class CapturePath(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    CAPTURE_PATH_UNSPECIFIED: _ClassVar[CapturePath]
    CAPTURE_PATH_BUILT_IN: _ClassVar[CapturePath]
    CAPTURE_PATH_FLIGHT_PLAN: _ClassVar[CapturePath]

class EventKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    EVENT_KIND_UNSPECIFIED: _ClassVar[EventKind]
    EVENT_KIND_OPERATION: _ClassVar[EventKind]
    EVENT_KIND_ARTIFACT: _ClassVar[EventKind]
    EVENT_KIND_UPLOAD: _ClassVar[EventKind]
    EVENT_KIND_RUN: _ClassVar[EventKind]

class MeasurementKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MEASUREMENT_KIND_UNSPECIFIED: _ClassVar[MeasurementKind]
    MEASUREMENT_KIND_DISTANCE: _ClassVar[MeasurementKind]
    MEASUREMENT_KIND_POLYLINE: _ClassVar[MeasurementKind]
    MEASUREMENT_KIND_AREA: _ClassVar[MeasurementKind]
INSPECTION_STATE_UNSPECIFIED: InspectionState
INSPECTION_STATE_OPEN: InspectionState
INSPECTION_STATE_PROCESSING: InspectionState
INSPECTION_STATE_COMPLETED: InspectionState
INSPECTION_STATE_FAILED: InspectionState
INSPECTION_STATE_ARCHIVED: InspectionState
UPLOAD_PURPOSE_UNSPECIFIED: UploadPurpose
UPLOAD_PURPOSE_IMAGE: UploadPurpose
UPLOAD_PURPOSE_MESH: UploadPurpose
UPLOAD_PURPOSE_POINT_CLOUD: UploadPurpose
UPLOAD_PURPOSE_FLIGHT_LOG: UploadPurpose
UPLOAD_STATE_UNSPECIFIED: UploadState
UPLOAD_STATE_RECEIVING: UploadState
UPLOAD_STATE_COMMITTING: UploadState
UPLOAD_STATE_COMMITTED: UploadState
UPLOAD_STATE_FAILED: UploadState
UPLOAD_STATE_EXPIRED: UploadState
PIPELINE_STAGE_UNSPECIFIED: PipelineStage
PIPELINE_STAGE_GENERATE_TWIN: PipelineStage
PIPELINE_STAGE_PLAN_FLIGHT: PipelineStage
PIPELINE_STAGE_EVALUATE_PLAN: PipelineStage
PIPELINE_STAGE_SIMULATE_CAPTURE: PipelineStage
PIPELINE_STAGE_SAMPLE_POINT_CLOUD: PipelineStage
PIPELINE_STAGE_RECONSTRUCT: PipelineStage
PIPELINE_STAGE_DETECT: PipelineStage
PIPELINE_STAGE_LOCATE_OBJECTS: PipelineStage
PIPELINE_STAGE_MAP_DETECTIONS: PipelineStage
PIPELINE_STAGE_SEGMENT_COMPONENTS: PipelineStage
PIPELINE_STAGE_FIND_MISSING_BOLTS: PipelineStage
PIPELINE_STAGE_RENDER_ORTHOVIEW: PipelineStage
PIPELINE_STAGE_BUILD_REPORT: PipelineStage
CAPTURE_PATH_UNSPECIFIED: CapturePath
CAPTURE_PATH_BUILT_IN: CapturePath
CAPTURE_PATH_FLIGHT_PLAN: CapturePath
EVENT_KIND_UNSPECIFIED: EventKind
EVENT_KIND_OPERATION: EventKind
EVENT_KIND_ARTIFACT: EventKind
EVENT_KIND_UPLOAD: EventKind
EVENT_KIND_RUN: EventKind
MEASUREMENT_KIND_UNSPECIFIED: MeasurementKind
MEASUREMENT_KIND_DISTANCE: MeasurementKind
MEASUREMENT_KIND_POLYLINE: MeasurementKind
MEASUREMENT_KIND_AREA: MeasurementKind

class Bridge(_message.Message):
    __slots__ = ("name", "display_name", "description", "structure_number", "road_name", "jurisdiction", "bridge_code", "structure_type", "span_count", "year_built", "geometry", "synthetic_twin", "labels", "inspection_count", "create_time", "update_time", "etag", "state_code", "units")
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
    STRUCTURE_NUMBER_FIELD_NUMBER: _ClassVar[int]
    ROAD_NAME_FIELD_NUMBER: _ClassVar[int]
    JURISDICTION_FIELD_NUMBER: _ClassVar[int]
    BRIDGE_CODE_FIELD_NUMBER: _ClassVar[int]
    STRUCTURE_TYPE_FIELD_NUMBER: _ClassVar[int]
    SPAN_COUNT_FIELD_NUMBER: _ClassVar[int]
    YEAR_BUILT_FIELD_NUMBER: _ClassVar[int]
    GEOMETRY_FIELD_NUMBER: _ClassVar[int]
    SYNTHETIC_TWIN_FIELD_NUMBER: _ClassVar[int]
    LABELS_FIELD_NUMBER: _ClassVar[int]
    INSPECTION_COUNT_FIELD_NUMBER: _ClassVar[int]
    CREATE_TIME_FIELD_NUMBER: _ClassVar[int]
    UPDATE_TIME_FIELD_NUMBER: _ClassVar[int]
    ETAG_FIELD_NUMBER: _ClassVar[int]
    STATE_CODE_FIELD_NUMBER: _ClassVar[int]
    UNITS_FIELD_NUMBER: _ClassVar[int]
    name: str
    display_name: str
    description: str
    structure_number: str
    road_name: str
    jurisdiction: str
    bridge_code: str
    structure_type: str
    span_count: int
    year_built: int
    geometry: _domain_pb2.BridgeGeometry
    synthetic_twin: _quality_sim_pb2.TwinSpec
    labels: _containers.ScalarMap[str, str]
    inspection_count: int
    create_time: _timestamp_pb2.Timestamp
    update_time: _timestamp_pb2.Timestamp
    etag: str
    state_code: str
    units: _reporter_pb2.UnitSystem
    def __init__(self, name: _Optional[str] = ..., display_name: _Optional[str] = ..., description: _Optional[str] = ..., structure_number: _Optional[str] = ..., road_name: _Optional[str] = ..., jurisdiction: _Optional[str] = ..., bridge_code: _Optional[str] = ..., structure_type: _Optional[str] = ..., span_count: _Optional[int] = ..., year_built: _Optional[int] = ..., geometry: _Optional[_Union[_domain_pb2.BridgeGeometry, _Mapping]] = ..., synthetic_twin: _Optional[_Union[_quality_sim_pb2.TwinSpec, _Mapping]] = ..., labels: _Optional[_Mapping[str, str]] = ..., inspection_count: _Optional[int] = ..., create_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., update_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., etag: _Optional[str] = ..., state_code: _Optional[str] = ..., units: _Optional[_Union[_reporter_pb2.UnitSystem, str]] = ...) -> None: ...

class CreateBridgeRequest(_message.Message):
    __slots__ = ("parent", "bridge", "bridge_id", "request_id", "validate_only")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    BRIDGE_FIELD_NUMBER: _ClassVar[int]
    BRIDGE_ID_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    VALIDATE_ONLY_FIELD_NUMBER: _ClassVar[int]
    parent: str
    bridge: Bridge
    bridge_id: str
    request_id: str
    validate_only: bool
    def __init__(self, parent: _Optional[str] = ..., bridge: _Optional[_Union[Bridge, _Mapping]] = ..., bridge_id: _Optional[str] = ..., request_id: _Optional[str] = ..., validate_only: _Optional[bool] = ...) -> None: ...

class CreateBridgeResponse(_message.Message):
    __slots__ = ("bridge",)
    BRIDGE_FIELD_NUMBER: _ClassVar[int]
    bridge: Bridge
    def __init__(self, bridge: _Optional[_Union[Bridge, _Mapping]] = ...) -> None: ...

class GetBridgeRequest(_message.Message):
    __slots__ = ("name",)
    NAME_FIELD_NUMBER: _ClassVar[int]
    name: str
    def __init__(self, name: _Optional[str] = ...) -> None: ...

class GetBridgeResponse(_message.Message):
    __slots__ = ("bridge",)
    BRIDGE_FIELD_NUMBER: _ClassVar[int]
    bridge: Bridge
    def __init__(self, bridge: _Optional[_Union[Bridge, _Mapping]] = ...) -> None: ...

class ListBridgesRequest(_message.Message):
    __slots__ = ("parent", "page_size", "page_token", "filter", "order_by")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    PAGE_SIZE_FIELD_NUMBER: _ClassVar[int]
    PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    FILTER_FIELD_NUMBER: _ClassVar[int]
    ORDER_BY_FIELD_NUMBER: _ClassVar[int]
    parent: str
    page_size: int
    page_token: str
    filter: str
    order_by: str
    def __init__(self, parent: _Optional[str] = ..., page_size: _Optional[int] = ..., page_token: _Optional[str] = ..., filter: _Optional[str] = ..., order_by: _Optional[str] = ...) -> None: ...

class ListBridgesResponse(_message.Message):
    __slots__ = ("bridges", "next_page_token", "total_size")
    BRIDGES_FIELD_NUMBER: _ClassVar[int]
    NEXT_PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    TOTAL_SIZE_FIELD_NUMBER: _ClassVar[int]
    bridges: _containers.RepeatedCompositeFieldContainer[Bridge]
    next_page_token: str
    total_size: int
    def __init__(self, bridges: _Optional[_Iterable[_Union[Bridge, _Mapping]]] = ..., next_page_token: _Optional[str] = ..., total_size: _Optional[int] = ...) -> None: ...

class UpdateBridgeRequest(_message.Message):
    __slots__ = ("bridge", "update_mask", "validate_only")
    BRIDGE_FIELD_NUMBER: _ClassVar[int]
    UPDATE_MASK_FIELD_NUMBER: _ClassVar[int]
    VALIDATE_ONLY_FIELD_NUMBER: _ClassVar[int]
    bridge: Bridge
    update_mask: _field_mask_pb2.FieldMask
    validate_only: bool
    def __init__(self, bridge: _Optional[_Union[Bridge, _Mapping]] = ..., update_mask: _Optional[_Union[_field_mask_pb2.FieldMask, _Mapping]] = ..., validate_only: _Optional[bool] = ...) -> None: ...

class UpdateBridgeResponse(_message.Message):
    __slots__ = ("bridge",)
    BRIDGE_FIELD_NUMBER: _ClassVar[int]
    bridge: Bridge
    def __init__(self, bridge: _Optional[_Union[Bridge, _Mapping]] = ...) -> None: ...

class DeleteBridgeRequest(_message.Message):
    __slots__ = ("name", "etag", "force", "allow_missing")
    NAME_FIELD_NUMBER: _ClassVar[int]
    ETAG_FIELD_NUMBER: _ClassVar[int]
    FORCE_FIELD_NUMBER: _ClassVar[int]
    ALLOW_MISSING_FIELD_NUMBER: _ClassVar[int]
    name: str
    etag: str
    force: bool
    allow_missing: bool
    def __init__(self, name: _Optional[str] = ..., etag: _Optional[str] = ..., force: _Optional[bool] = ..., allow_missing: _Optional[bool] = ...) -> None: ...

class DeleteBridgeResponse(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class Inspection(_message.Message):
    __slots__ = ("name", "display_name", "description", "type", "state", "inspection_time", "inspectors", "conditions", "camera", "previous_inspection", "labels", "image_count", "latest_run", "manifest", "create_time", "update_time", "etag", "simulated_image_count")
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
    TYPE_FIELD_NUMBER: _ClassVar[int]
    STATE_FIELD_NUMBER: _ClassVar[int]
    INSPECTION_TIME_FIELD_NUMBER: _ClassVar[int]
    INSPECTORS_FIELD_NUMBER: _ClassVar[int]
    CONDITIONS_FIELD_NUMBER: _ClassVar[int]
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    PREVIOUS_INSPECTION_FIELD_NUMBER: _ClassVar[int]
    LABELS_FIELD_NUMBER: _ClassVar[int]
    IMAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    LATEST_RUN_FIELD_NUMBER: _ClassVar[int]
    MANIFEST_FIELD_NUMBER: _ClassVar[int]
    CREATE_TIME_FIELD_NUMBER: _ClassVar[int]
    UPDATE_TIME_FIELD_NUMBER: _ClassVar[int]
    ETAG_FIELD_NUMBER: _ClassVar[int]
    SIMULATED_IMAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    name: str
    display_name: str
    description: str
    type: _reporter_pb2.InspectionType
    state: InspectionState
    inspection_time: _timestamp_pb2.Timestamp
    inspectors: _containers.RepeatedScalarFieldContainer[str]
    conditions: str
    camera: _common_pb2.Camera
    previous_inspection: str
    labels: _containers.ScalarMap[str, str]
    image_count: int
    latest_run: str
    manifest: _common_pb2.ArtifactRef
    create_time: _timestamp_pb2.Timestamp
    update_time: _timestamp_pb2.Timestamp
    etag: str
    simulated_image_count: int
    def __init__(self, name: _Optional[str] = ..., display_name: _Optional[str] = ..., description: _Optional[str] = ..., type: _Optional[_Union[_reporter_pb2.InspectionType, str]] = ..., state: _Optional[_Union[InspectionState, str]] = ..., inspection_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., inspectors: _Optional[_Iterable[str]] = ..., conditions: _Optional[str] = ..., camera: _Optional[_Union[_common_pb2.Camera, _Mapping]] = ..., previous_inspection: _Optional[str] = ..., labels: _Optional[_Mapping[str, str]] = ..., image_count: _Optional[int] = ..., latest_run: _Optional[str] = ..., manifest: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., create_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., update_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., etag: _Optional[str] = ..., simulated_image_count: _Optional[int] = ...) -> None: ...

class CreateInspectionRequest(_message.Message):
    __slots__ = ("parent", "inspection", "inspection_id", "request_id", "validate_only")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    INSPECTION_ID_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    VALIDATE_ONLY_FIELD_NUMBER: _ClassVar[int]
    parent: str
    inspection: Inspection
    inspection_id: str
    request_id: str
    validate_only: bool
    def __init__(self, parent: _Optional[str] = ..., inspection: _Optional[_Union[Inspection, _Mapping]] = ..., inspection_id: _Optional[str] = ..., request_id: _Optional[str] = ..., validate_only: _Optional[bool] = ...) -> None: ...

class CreateInspectionResponse(_message.Message):
    __slots__ = ("inspection",)
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    inspection: Inspection
    def __init__(self, inspection: _Optional[_Union[Inspection, _Mapping]] = ...) -> None: ...

class GetInspectionRequest(_message.Message):
    __slots__ = ("name",)
    NAME_FIELD_NUMBER: _ClassVar[int]
    name: str
    def __init__(self, name: _Optional[str] = ...) -> None: ...

class GetInspectionResponse(_message.Message):
    __slots__ = ("inspection",)
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    inspection: Inspection
    def __init__(self, inspection: _Optional[_Union[Inspection, _Mapping]] = ...) -> None: ...

class ListInspectionsRequest(_message.Message):
    __slots__ = ("parent", "page_size", "page_token", "filter", "order_by")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    PAGE_SIZE_FIELD_NUMBER: _ClassVar[int]
    PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    FILTER_FIELD_NUMBER: _ClassVar[int]
    ORDER_BY_FIELD_NUMBER: _ClassVar[int]
    parent: str
    page_size: int
    page_token: str
    filter: str
    order_by: str
    def __init__(self, parent: _Optional[str] = ..., page_size: _Optional[int] = ..., page_token: _Optional[str] = ..., filter: _Optional[str] = ..., order_by: _Optional[str] = ...) -> None: ...

class ListInspectionsResponse(_message.Message):
    __slots__ = ("inspections", "next_page_token", "total_size")
    INSPECTIONS_FIELD_NUMBER: _ClassVar[int]
    NEXT_PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    TOTAL_SIZE_FIELD_NUMBER: _ClassVar[int]
    inspections: _containers.RepeatedCompositeFieldContainer[Inspection]
    next_page_token: str
    total_size: int
    def __init__(self, inspections: _Optional[_Iterable[_Union[Inspection, _Mapping]]] = ..., next_page_token: _Optional[str] = ..., total_size: _Optional[int] = ...) -> None: ...

class UpdateInspectionRequest(_message.Message):
    __slots__ = ("inspection", "update_mask", "validate_only")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    UPDATE_MASK_FIELD_NUMBER: _ClassVar[int]
    VALIDATE_ONLY_FIELD_NUMBER: _ClassVar[int]
    inspection: Inspection
    update_mask: _field_mask_pb2.FieldMask
    validate_only: bool
    def __init__(self, inspection: _Optional[_Union[Inspection, _Mapping]] = ..., update_mask: _Optional[_Union[_field_mask_pb2.FieldMask, _Mapping]] = ..., validate_only: _Optional[bool] = ...) -> None: ...

class UpdateInspectionResponse(_message.Message):
    __slots__ = ("inspection",)
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    inspection: Inspection
    def __init__(self, inspection: _Optional[_Union[Inspection, _Mapping]] = ...) -> None: ...

class DeleteInspectionRequest(_message.Message):
    __slots__ = ("name", "etag", "force", "allow_missing")
    NAME_FIELD_NUMBER: _ClassVar[int]
    ETAG_FIELD_NUMBER: _ClassVar[int]
    FORCE_FIELD_NUMBER: _ClassVar[int]
    ALLOW_MISSING_FIELD_NUMBER: _ClassVar[int]
    name: str
    etag: str
    force: bool
    allow_missing: bool
    def __init__(self, name: _Optional[str] = ..., etag: _Optional[str] = ..., force: _Optional[bool] = ..., allow_missing: _Optional[bool] = ...) -> None: ...

class DeleteInspectionResponse(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class UploadChunk(_message.Message):
    __slots__ = ("index", "offset_bytes", "size_bytes", "stored", "put_url", "put_url_expire_time", "put_headers")
    class PutHeadersEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: str
        def __init__(self, key: _Optional[str] = ..., value: _Optional[str] = ...) -> None: ...
    INDEX_FIELD_NUMBER: _ClassVar[int]
    OFFSET_BYTES_FIELD_NUMBER: _ClassVar[int]
    SIZE_BYTES_FIELD_NUMBER: _ClassVar[int]
    STORED_FIELD_NUMBER: _ClassVar[int]
    PUT_URL_FIELD_NUMBER: _ClassVar[int]
    PUT_URL_EXPIRE_TIME_FIELD_NUMBER: _ClassVar[int]
    PUT_HEADERS_FIELD_NUMBER: _ClassVar[int]
    index: int
    offset_bytes: int
    size_bytes: int
    stored: bool
    put_url: str
    put_url_expire_time: _timestamp_pb2.Timestamp
    put_headers: _containers.ScalarMap[str, str]
    def __init__(self, index: _Optional[int] = ..., offset_bytes: _Optional[int] = ..., size_bytes: _Optional[int] = ..., stored: _Optional[bool] = ..., put_url: _Optional[str] = ..., put_url_expire_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., put_headers: _Optional[_Mapping[str, str]] = ...) -> None: ...

class ImageInfo(_message.Message):
    __slots__ = ("width_px", "height_px", "make", "model", "focal_length_mm", "capture_time", "gps_position")
    WIDTH_PX_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_PX_FIELD_NUMBER: _ClassVar[int]
    MAKE_FIELD_NUMBER: _ClassVar[int]
    MODEL_FIELD_NUMBER: _ClassVar[int]
    FOCAL_LENGTH_MM_FIELD_NUMBER: _ClassVar[int]
    CAPTURE_TIME_FIELD_NUMBER: _ClassVar[int]
    GPS_POSITION_FIELD_NUMBER: _ClassVar[int]
    width_px: int
    height_px: int
    make: str
    model: str
    focal_length_mm: float
    capture_time: _timestamp_pb2.Timestamp
    gps_position: _common_pb2.GeoPoint
    def __init__(self, width_px: _Optional[int] = ..., height_px: _Optional[int] = ..., make: _Optional[str] = ..., model: _Optional[str] = ..., focal_length_mm: _Optional[float] = ..., capture_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., gps_position: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ...) -> None: ...

class Upload(_message.Message):
    __slots__ = ("name", "file_name", "size_bytes", "sha256", "media_type", "purpose", "chunk_size_bytes", "chunk_count", "chunks", "chunks_stored", "state", "artifact", "image_info", "error", "create_time", "update_time", "expire_time", "chunk_sha256")
    NAME_FIELD_NUMBER: _ClassVar[int]
    FILE_NAME_FIELD_NUMBER: _ClassVar[int]
    SIZE_BYTES_FIELD_NUMBER: _ClassVar[int]
    SHA256_FIELD_NUMBER: _ClassVar[int]
    MEDIA_TYPE_FIELD_NUMBER: _ClassVar[int]
    PURPOSE_FIELD_NUMBER: _ClassVar[int]
    CHUNK_SIZE_BYTES_FIELD_NUMBER: _ClassVar[int]
    CHUNK_COUNT_FIELD_NUMBER: _ClassVar[int]
    CHUNKS_FIELD_NUMBER: _ClassVar[int]
    CHUNKS_STORED_FIELD_NUMBER: _ClassVar[int]
    STATE_FIELD_NUMBER: _ClassVar[int]
    ARTIFACT_FIELD_NUMBER: _ClassVar[int]
    IMAGE_INFO_FIELD_NUMBER: _ClassVar[int]
    ERROR_FIELD_NUMBER: _ClassVar[int]
    CREATE_TIME_FIELD_NUMBER: _ClassVar[int]
    UPDATE_TIME_FIELD_NUMBER: _ClassVar[int]
    EXPIRE_TIME_FIELD_NUMBER: _ClassVar[int]
    CHUNK_SHA256_FIELD_NUMBER: _ClassVar[int]
    name: str
    file_name: str
    size_bytes: int
    sha256: str
    media_type: str
    purpose: UploadPurpose
    chunk_size_bytes: int
    chunk_count: int
    chunks: _containers.RepeatedCompositeFieldContainer[UploadChunk]
    chunks_stored: int
    state: UploadState
    artifact: _common_pb2.ArtifactRef
    image_info: ImageInfo
    error: _status_pb2.Status
    create_time: _timestamp_pb2.Timestamp
    update_time: _timestamp_pb2.Timestamp
    expire_time: _timestamp_pb2.Timestamp
    chunk_sha256: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, name: _Optional[str] = ..., file_name: _Optional[str] = ..., size_bytes: _Optional[int] = ..., sha256: _Optional[str] = ..., media_type: _Optional[str] = ..., purpose: _Optional[_Union[UploadPurpose, str]] = ..., chunk_size_bytes: _Optional[int] = ..., chunk_count: _Optional[int] = ..., chunks: _Optional[_Iterable[_Union[UploadChunk, _Mapping]]] = ..., chunks_stored: _Optional[int] = ..., state: _Optional[_Union[UploadState, str]] = ..., artifact: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., image_info: _Optional[_Union[ImageInfo, _Mapping]] = ..., error: _Optional[_Union[_status_pb2.Status, _Mapping]] = ..., create_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., update_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., expire_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., chunk_sha256: _Optional[_Iterable[str]] = ...) -> None: ...

class CreateUploadRequest(_message.Message):
    __slots__ = ("parent", "upload", "upload_id", "request_id", "url_ttl")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    UPLOAD_FIELD_NUMBER: _ClassVar[int]
    UPLOAD_ID_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    URL_TTL_FIELD_NUMBER: _ClassVar[int]
    parent: str
    upload: Upload
    upload_id: str
    request_id: str
    url_ttl: _duration_pb2.Duration
    def __init__(self, parent: _Optional[str] = ..., upload: _Optional[_Union[Upload, _Mapping]] = ..., upload_id: _Optional[str] = ..., request_id: _Optional[str] = ..., url_ttl: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ...) -> None: ...

class CreateUploadResponse(_message.Message):
    __slots__ = ("upload",)
    UPLOAD_FIELD_NUMBER: _ClassVar[int]
    upload: Upload
    def __init__(self, upload: _Optional[_Union[Upload, _Mapping]] = ...) -> None: ...

class GetUploadRequest(_message.Message):
    __slots__ = ("name", "url_ttl")
    NAME_FIELD_NUMBER: _ClassVar[int]
    URL_TTL_FIELD_NUMBER: _ClassVar[int]
    name: str
    url_ttl: _duration_pb2.Duration
    def __init__(self, name: _Optional[str] = ..., url_ttl: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ...) -> None: ...

class GetUploadResponse(_message.Message):
    __slots__ = ("upload",)
    UPLOAD_FIELD_NUMBER: _ClassVar[int]
    upload: Upload
    def __init__(self, upload: _Optional[_Union[Upload, _Mapping]] = ...) -> None: ...

class CommitUploadRequest(_message.Message):
    __slots__ = ("name",)
    NAME_FIELD_NUMBER: _ClassVar[int]
    name: str
    def __init__(self, name: _Optional[str] = ...) -> None: ...

class CommitUploadResponse(_message.Message):
    __slots__ = ("upload", "artifact")
    UPLOAD_FIELD_NUMBER: _ClassVar[int]
    ARTIFACT_FIELD_NUMBER: _ClassVar[int]
    upload: Upload
    artifact: _common_pb2.ArtifactRef
    def __init__(self, upload: _Optional[_Union[Upload, _Mapping]] = ..., artifact: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class ListUploadsRequest(_message.Message):
    __slots__ = ("parent", "page_size", "page_token", "filter", "order_by", "include_urls")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    PAGE_SIZE_FIELD_NUMBER: _ClassVar[int]
    PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    FILTER_FIELD_NUMBER: _ClassVar[int]
    ORDER_BY_FIELD_NUMBER: _ClassVar[int]
    INCLUDE_URLS_FIELD_NUMBER: _ClassVar[int]
    parent: str
    page_size: int
    page_token: str
    filter: str
    order_by: str
    include_urls: bool
    def __init__(self, parent: _Optional[str] = ..., page_size: _Optional[int] = ..., page_token: _Optional[str] = ..., filter: _Optional[str] = ..., order_by: _Optional[str] = ..., include_urls: _Optional[bool] = ...) -> None: ...

class ListUploadsResponse(_message.Message):
    __slots__ = ("uploads", "next_page_token", "total_size")
    UPLOADS_FIELD_NUMBER: _ClassVar[int]
    NEXT_PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    TOTAL_SIZE_FIELD_NUMBER: _ClassVar[int]
    uploads: _containers.RepeatedCompositeFieldContainer[Upload]
    next_page_token: str
    total_size: int
    def __init__(self, uploads: _Optional[_Iterable[_Union[Upload, _Mapping]]] = ..., next_page_token: _Optional[str] = ..., total_size: _Optional[int] = ...) -> None: ...

class RunSpec(_message.Message):
    __slots__ = ("stages", "uploads", "rerun_finished_stages", "plan_flight", "evaluate_plan", "simulate_capture", "sample_point_cloud", "reconstruct", "detect", "detector_models", "locate_objects", "map_detections", "segment_components", "find_missing_bolts", "orthoviews", "build_report", "capture_along_flight_plan", "find_missing_bolts_on_automatic_split", "stage_deadline", "stage_deadline_retries", "stage_deadlines", "capture_path")
    STAGES_FIELD_NUMBER: _ClassVar[int]
    UPLOADS_FIELD_NUMBER: _ClassVar[int]
    RERUN_FINISHED_STAGES_FIELD_NUMBER: _ClassVar[int]
    PLAN_FLIGHT_FIELD_NUMBER: _ClassVar[int]
    EVALUATE_PLAN_FIELD_NUMBER: _ClassVar[int]
    SIMULATE_CAPTURE_FIELD_NUMBER: _ClassVar[int]
    SAMPLE_POINT_CLOUD_FIELD_NUMBER: _ClassVar[int]
    RECONSTRUCT_FIELD_NUMBER: _ClassVar[int]
    DETECT_FIELD_NUMBER: _ClassVar[int]
    DETECTOR_MODELS_FIELD_NUMBER: _ClassVar[int]
    LOCATE_OBJECTS_FIELD_NUMBER: _ClassVar[int]
    MAP_DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    SEGMENT_COMPONENTS_FIELD_NUMBER: _ClassVar[int]
    FIND_MISSING_BOLTS_FIELD_NUMBER: _ClassVar[int]
    ORTHOVIEWS_FIELD_NUMBER: _ClassVar[int]
    BUILD_REPORT_FIELD_NUMBER: _ClassVar[int]
    CAPTURE_ALONG_FLIGHT_PLAN_FIELD_NUMBER: _ClassVar[int]
    FIND_MISSING_BOLTS_ON_AUTOMATIC_SPLIT_FIELD_NUMBER: _ClassVar[int]
    STAGE_DEADLINE_FIELD_NUMBER: _ClassVar[int]
    STAGE_DEADLINE_RETRIES_FIELD_NUMBER: _ClassVar[int]
    STAGE_DEADLINES_FIELD_NUMBER: _ClassVar[int]
    CAPTURE_PATH_FIELD_NUMBER: _ClassVar[int]
    stages: _containers.RepeatedScalarFieldContainer[PipelineStage]
    uploads: _containers.RepeatedScalarFieldContainer[str]
    rerun_finished_stages: bool
    plan_flight: _planner_pb2.PlanFlightOptions
    evaluate_plan: _quality_sim_pb2.EvaluatePlanOptions
    simulate_capture: _quality_sim_pb2.SimulateCaptureOptions
    sample_point_cloud: _quality_sim_pb2.SamplePointCloudOptions
    reconstruct: _sfm_pb2.ReconstructOptions
    detect: _detector_pb2.DetectOptions
    detector_models: _containers.RepeatedScalarFieldContainer[str]
    locate_objects: _mapper_pb2.LocateObjectsOptions
    map_detections: _mapper_pb2.MapDetectionsOptions
    segment_components: _mapper_pb2.SegmentComponentsOptions
    find_missing_bolts: _bolt_tda_pb2.FindMissingBoltsOptions
    orthoviews: _containers.RepeatedCompositeFieldContainer[_mapper_pb2.OrthoviewSpec]
    build_report: _reporter_pb2.BuildReportOptions
    capture_along_flight_plan: bool
    find_missing_bolts_on_automatic_split: bool
    stage_deadline: _duration_pb2.Duration
    stage_deadline_retries: int
    stage_deadlines: _containers.RepeatedCompositeFieldContainer[StageDeadline]
    capture_path: CapturePath
    def __init__(self, stages: _Optional[_Iterable[_Union[PipelineStage, str]]] = ..., uploads: _Optional[_Iterable[str]] = ..., rerun_finished_stages: _Optional[bool] = ..., plan_flight: _Optional[_Union[_planner_pb2.PlanFlightOptions, _Mapping]] = ..., evaluate_plan: _Optional[_Union[_quality_sim_pb2.EvaluatePlanOptions, _Mapping]] = ..., simulate_capture: _Optional[_Union[_quality_sim_pb2.SimulateCaptureOptions, _Mapping]] = ..., sample_point_cloud: _Optional[_Union[_quality_sim_pb2.SamplePointCloudOptions, _Mapping]] = ..., reconstruct: _Optional[_Union[_sfm_pb2.ReconstructOptions, _Mapping]] = ..., detect: _Optional[_Union[_detector_pb2.DetectOptions, _Mapping]] = ..., detector_models: _Optional[_Iterable[str]] = ..., locate_objects: _Optional[_Union[_mapper_pb2.LocateObjectsOptions, _Mapping]] = ..., map_detections: _Optional[_Union[_mapper_pb2.MapDetectionsOptions, _Mapping]] = ..., segment_components: _Optional[_Union[_mapper_pb2.SegmentComponentsOptions, _Mapping]] = ..., find_missing_bolts: _Optional[_Union[_bolt_tda_pb2.FindMissingBoltsOptions, _Mapping]] = ..., orthoviews: _Optional[_Iterable[_Union[_mapper_pb2.OrthoviewSpec, _Mapping]]] = ..., build_report: _Optional[_Union[_reporter_pb2.BuildReportOptions, _Mapping]] = ..., capture_along_flight_plan: _Optional[bool] = ..., find_missing_bolts_on_automatic_split: _Optional[bool] = ..., stage_deadline: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., stage_deadline_retries: _Optional[int] = ..., stage_deadlines: _Optional[_Iterable[_Union[StageDeadline, _Mapping]]] = ..., capture_path: _Optional[_Union[CapturePath, str]] = ...) -> None: ...

class StageDeadline(_message.Message):
    __slots__ = ("stage", "deadline")
    STAGE_FIELD_NUMBER: _ClassVar[int]
    DEADLINE_FIELD_NUMBER: _ClassVar[int]
    stage: PipelineStage
    deadline: _duration_pb2.Duration
    def __init__(self, stage: _Optional[_Union[PipelineStage, str]] = ..., deadline: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ...) -> None: ...

class StageStatus(_message.Message):
    __slots__ = ("stage", "state", "service", "operation", "progress", "start_time", "end_time", "error", "outputs", "skip_reason", "attempt")
    STAGE_FIELD_NUMBER: _ClassVar[int]
    STATE_FIELD_NUMBER: _ClassVar[int]
    SERVICE_FIELD_NUMBER: _ClassVar[int]
    OPERATION_FIELD_NUMBER: _ClassVar[int]
    PROGRESS_FIELD_NUMBER: _ClassVar[int]
    START_TIME_FIELD_NUMBER: _ClassVar[int]
    END_TIME_FIELD_NUMBER: _ClassVar[int]
    ERROR_FIELD_NUMBER: _ClassVar[int]
    OUTPUTS_FIELD_NUMBER: _ClassVar[int]
    SKIP_REASON_FIELD_NUMBER: _ClassVar[int]
    ATTEMPT_FIELD_NUMBER: _ClassVar[int]
    stage: PipelineStage
    state: _common_pb2.OperationState
    service: str
    operation: str
    progress: _common_pb2.Progress
    start_time: _timestamp_pb2.Timestamp
    end_time: _timestamp_pb2.Timestamp
    error: _status_pb2.Status
    outputs: _containers.RepeatedCompositeFieldContainer[_common_pb2.ArtifactRef]
    skip_reason: str
    attempt: int
    def __init__(self, stage: _Optional[_Union[PipelineStage, str]] = ..., state: _Optional[_Union[_common_pb2.OperationState, str]] = ..., service: _Optional[str] = ..., operation: _Optional[str] = ..., progress: _Optional[_Union[_common_pb2.Progress, _Mapping]] = ..., start_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., end_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., error: _Optional[_Union[_status_pb2.Status, _Mapping]] = ..., outputs: _Optional[_Iterable[_Union[_common_pb2.ArtifactRef, _Mapping]]] = ..., skip_reason: _Optional[str] = ..., attempt: _Optional[int] = ...) -> None: ...

class Run(_message.Message):
    __slots__ = ("name", "display_name", "spec", "state", "stages", "progress", "operation", "error", "report", "create_time", "start_time", "end_time", "resume_count")
    NAME_FIELD_NUMBER: _ClassVar[int]
    DISPLAY_NAME_FIELD_NUMBER: _ClassVar[int]
    SPEC_FIELD_NUMBER: _ClassVar[int]
    STATE_FIELD_NUMBER: _ClassVar[int]
    STAGES_FIELD_NUMBER: _ClassVar[int]
    PROGRESS_FIELD_NUMBER: _ClassVar[int]
    OPERATION_FIELD_NUMBER: _ClassVar[int]
    ERROR_FIELD_NUMBER: _ClassVar[int]
    REPORT_FIELD_NUMBER: _ClassVar[int]
    CREATE_TIME_FIELD_NUMBER: _ClassVar[int]
    START_TIME_FIELD_NUMBER: _ClassVar[int]
    END_TIME_FIELD_NUMBER: _ClassVar[int]
    RESUME_COUNT_FIELD_NUMBER: _ClassVar[int]
    name: str
    display_name: str
    spec: RunSpec
    state: _common_pb2.OperationState
    stages: _containers.RepeatedCompositeFieldContainer[StageStatus]
    progress: _common_pb2.Progress
    operation: str
    error: _status_pb2.Status
    report: _common_pb2.ArtifactRef
    create_time: _timestamp_pb2.Timestamp
    start_time: _timestamp_pb2.Timestamp
    end_time: _timestamp_pb2.Timestamp
    resume_count: int
    def __init__(self, name: _Optional[str] = ..., display_name: _Optional[str] = ..., spec: _Optional[_Union[RunSpec, _Mapping]] = ..., state: _Optional[_Union[_common_pb2.OperationState, str]] = ..., stages: _Optional[_Iterable[_Union[StageStatus, _Mapping]]] = ..., progress: _Optional[_Union[_common_pb2.Progress, _Mapping]] = ..., operation: _Optional[str] = ..., error: _Optional[_Union[_status_pb2.Status, _Mapping]] = ..., report: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., create_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., start_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., end_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., resume_count: _Optional[int] = ...) -> None: ...

class RunMetadata(_message.Message):
    __slots__ = ("info", "run", "stages", "current_stage", "stages_done", "stages_total")
    INFO_FIELD_NUMBER: _ClassVar[int]
    RUN_FIELD_NUMBER: _ClassVar[int]
    STAGES_FIELD_NUMBER: _ClassVar[int]
    CURRENT_STAGE_FIELD_NUMBER: _ClassVar[int]
    STAGES_DONE_FIELD_NUMBER: _ClassVar[int]
    STAGES_TOTAL_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    run: str
    stages: _containers.RepeatedCompositeFieldContainer[StageStatus]
    current_stage: PipelineStage
    stages_done: int
    stages_total: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., run: _Optional[str] = ..., stages: _Optional[_Iterable[_Union[StageStatus, _Mapping]]] = ..., current_stage: _Optional[_Union[PipelineStage, str]] = ..., stages_done: _Optional[int] = ..., stages_total: _Optional[int] = ...) -> None: ...

class CreateRunRequest(_message.Message):
    __slots__ = ("parent", "run", "run_id", "request_id")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    RUN_FIELD_NUMBER: _ClassVar[int]
    RUN_ID_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    parent: str
    run: Run
    run_id: str
    request_id: str
    def __init__(self, parent: _Optional[str] = ..., run: _Optional[_Union[Run, _Mapping]] = ..., run_id: _Optional[str] = ..., request_id: _Optional[str] = ...) -> None: ...

class GetRunRequest(_message.Message):
    __slots__ = ("name",)
    NAME_FIELD_NUMBER: _ClassVar[int]
    name: str
    def __init__(self, name: _Optional[str] = ...) -> None: ...

class GetRunResponse(_message.Message):
    __slots__ = ("run",)
    RUN_FIELD_NUMBER: _ClassVar[int]
    run: Run
    def __init__(self, run: _Optional[_Union[Run, _Mapping]] = ...) -> None: ...

class ListRunsRequest(_message.Message):
    __slots__ = ("parent", "page_size", "page_token", "filter", "order_by")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    PAGE_SIZE_FIELD_NUMBER: _ClassVar[int]
    PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    FILTER_FIELD_NUMBER: _ClassVar[int]
    ORDER_BY_FIELD_NUMBER: _ClassVar[int]
    parent: str
    page_size: int
    page_token: str
    filter: str
    order_by: str
    def __init__(self, parent: _Optional[str] = ..., page_size: _Optional[int] = ..., page_token: _Optional[str] = ..., filter: _Optional[str] = ..., order_by: _Optional[str] = ...) -> None: ...

class ListRunsResponse(_message.Message):
    __slots__ = ("runs", "next_page_token", "total_size")
    RUNS_FIELD_NUMBER: _ClassVar[int]
    NEXT_PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    TOTAL_SIZE_FIELD_NUMBER: _ClassVar[int]
    runs: _containers.RepeatedCompositeFieldContainer[Run]
    next_page_token: str
    total_size: int
    def __init__(self, runs: _Optional[_Iterable[_Union[Run, _Mapping]]] = ..., next_page_token: _Optional[str] = ..., total_size: _Optional[int] = ...) -> None: ...

class CancelRunRequest(_message.Message):
    __slots__ = ("name",)
    NAME_FIELD_NUMBER: _ClassVar[int]
    name: str
    def __init__(self, name: _Optional[str] = ...) -> None: ...

class CancelRunResponse(_message.Message):
    __slots__ = ("run",)
    RUN_FIELD_NUMBER: _ClassVar[int]
    run: Run
    def __init__(self, run: _Optional[_Union[Run, _Mapping]] = ...) -> None: ...

class WatchInspectionEventsRequest(_message.Message):
    __slots__ = ("inspection", "kinds", "services", "send_initial_state", "heartbeat_interval", "resume_after_event_id", "replay_stored_events")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    KINDS_FIELD_NUMBER: _ClassVar[int]
    SERVICES_FIELD_NUMBER: _ClassVar[int]
    SEND_INITIAL_STATE_FIELD_NUMBER: _ClassVar[int]
    HEARTBEAT_INTERVAL_FIELD_NUMBER: _ClassVar[int]
    RESUME_AFTER_EVENT_ID_FIELD_NUMBER: _ClassVar[int]
    REPLAY_STORED_EVENTS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    kinds: _containers.RepeatedScalarFieldContainer[EventKind]
    services: _containers.RepeatedScalarFieldContainer[str]
    send_initial_state: bool
    heartbeat_interval: _duration_pb2.Duration
    resume_after_event_id: str
    replay_stored_events: bool
    def __init__(self, inspection: _Optional[str] = ..., kinds: _Optional[_Iterable[_Union[EventKind, str]]] = ..., services: _Optional[_Iterable[str]] = ..., send_initial_state: _Optional[bool] = ..., heartbeat_interval: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., resume_after_event_id: _Optional[str] = ..., replay_stored_events: _Optional[bool] = ...) -> None: ...

class WatchInspectionEventsResponse(_message.Message):
    __slots__ = ("operation_event", "artifact_event", "upload_event", "run_event", "heartbeat_time", "key_expr", "inspection", "event_id")
    OPERATION_EVENT_FIELD_NUMBER: _ClassVar[int]
    ARTIFACT_EVENT_FIELD_NUMBER: _ClassVar[int]
    UPLOAD_EVENT_FIELD_NUMBER: _ClassVar[int]
    RUN_EVENT_FIELD_NUMBER: _ClassVar[int]
    HEARTBEAT_TIME_FIELD_NUMBER: _ClassVar[int]
    KEY_EXPR_FIELD_NUMBER: _ClassVar[int]
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    EVENT_ID_FIELD_NUMBER: _ClassVar[int]
    operation_event: _events_pb2.OperationEvent
    artifact_event: _events_pb2.ArtifactEvent
    upload_event: _events_pb2.UploadEvent
    run_event: _events_pb2.RunEvent
    heartbeat_time: _timestamp_pb2.Timestamp
    key_expr: str
    inspection: str
    event_id: str
    def __init__(self, operation_event: _Optional[_Union[_events_pb2.OperationEvent, _Mapping]] = ..., artifact_event: _Optional[_Union[_events_pb2.ArtifactEvent, _Mapping]] = ..., upload_event: _Optional[_Union[_events_pb2.UploadEvent, _Mapping]] = ..., run_event: _Optional[_Union[_events_pb2.RunEvent, _Mapping]] = ..., heartbeat_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., key_expr: _Optional[str] = ..., inspection: _Optional[str] = ..., event_id: _Optional[str] = ...) -> None: ...

class Artifact(_message.Message):
    __slots__ = ("name", "ref", "role", "display_name", "service", "operation", "run", "stage", "upload", "create_time")
    NAME_FIELD_NUMBER: _ClassVar[int]
    REF_FIELD_NUMBER: _ClassVar[int]
    ROLE_FIELD_NUMBER: _ClassVar[int]
    DISPLAY_NAME_FIELD_NUMBER: _ClassVar[int]
    SERVICE_FIELD_NUMBER: _ClassVar[int]
    OPERATION_FIELD_NUMBER: _ClassVar[int]
    RUN_FIELD_NUMBER: _ClassVar[int]
    STAGE_FIELD_NUMBER: _ClassVar[int]
    UPLOAD_FIELD_NUMBER: _ClassVar[int]
    CREATE_TIME_FIELD_NUMBER: _ClassVar[int]
    name: str
    ref: _common_pb2.ArtifactRef
    role: str
    display_name: str
    service: str
    operation: str
    run: str
    stage: PipelineStage
    upload: str
    create_time: _timestamp_pb2.Timestamp
    def __init__(self, name: _Optional[str] = ..., ref: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., role: _Optional[str] = ..., display_name: _Optional[str] = ..., service: _Optional[str] = ..., operation: _Optional[str] = ..., run: _Optional[str] = ..., stage: _Optional[_Union[PipelineStage, str]] = ..., upload: _Optional[str] = ..., create_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ...) -> None: ...

class ListArtifactsRequest(_message.Message):
    __slots__ = ("parent", "page_size", "page_token", "filter", "order_by")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    PAGE_SIZE_FIELD_NUMBER: _ClassVar[int]
    PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    FILTER_FIELD_NUMBER: _ClassVar[int]
    ORDER_BY_FIELD_NUMBER: _ClassVar[int]
    parent: str
    page_size: int
    page_token: str
    filter: str
    order_by: str
    def __init__(self, parent: _Optional[str] = ..., page_size: _Optional[int] = ..., page_token: _Optional[str] = ..., filter: _Optional[str] = ..., order_by: _Optional[str] = ...) -> None: ...

class ListArtifactsResponse(_message.Message):
    __slots__ = ("artifacts", "next_page_token", "total_size")
    ARTIFACTS_FIELD_NUMBER: _ClassVar[int]
    NEXT_PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    TOTAL_SIZE_FIELD_NUMBER: _ClassVar[int]
    artifacts: _containers.RepeatedCompositeFieldContainer[Artifact]
    next_page_token: str
    total_size: int
    def __init__(self, artifacts: _Optional[_Iterable[_Union[Artifact, _Mapping]]] = ..., next_page_token: _Optional[str] = ..., total_size: _Optional[int] = ...) -> None: ...

class GetArtifactRequest(_message.Message):
    __slots__ = ("name", "url_ttl", "as_attachment")
    NAME_FIELD_NUMBER: _ClassVar[int]
    URL_TTL_FIELD_NUMBER: _ClassVar[int]
    AS_ATTACHMENT_FIELD_NUMBER: _ClassVar[int]
    name: str
    url_ttl: _duration_pb2.Duration
    as_attachment: bool
    def __init__(self, name: _Optional[str] = ..., url_ttl: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., as_attachment: _Optional[bool] = ...) -> None: ...

class GetArtifactResponse(_message.Message):
    __slots__ = ("artifact", "download_url", "download_url_expire_time")
    ARTIFACT_FIELD_NUMBER: _ClassVar[int]
    DOWNLOAD_URL_FIELD_NUMBER: _ClassVar[int]
    DOWNLOAD_URL_EXPIRE_TIME_FIELD_NUMBER: _ClassVar[int]
    artifact: Artifact
    download_url: str
    download_url_expire_time: _timestamp_pb2.Timestamp
    def __init__(self, artifact: _Optional[_Union[Artifact, _Mapping]] = ..., download_url: _Optional[str] = ..., download_url_expire_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ...) -> None: ...

class PinMeasurement(_message.Message):
    __slots__ = ("kind", "points_enu", "value")
    KIND_FIELD_NUMBER: _ClassVar[int]
    POINTS_ENU_FIELD_NUMBER: _ClassVar[int]
    VALUE_FIELD_NUMBER: _ClassVar[int]
    kind: MeasurementKind
    points_enu: _containers.RepeatedCompositeFieldContainer[_common_pb2.Vector3]
    value: float
    def __init__(self, kind: _Optional[_Union[MeasurementKind, str]] = ..., points_enu: _Optional[_Iterable[_Union[_common_pb2.Vector3, _Mapping]]] = ..., value: _Optional[float] = ...) -> None: ...

class Pin(_message.Message):
    __slots__ = ("name", "display_name", "position_enu", "position_wgs84", "image_id", "image_x_px", "image_y_px", "object_class", "condition_state", "note", "inspector", "properties", "finding_ref", "element_id", "measurement", "create_time", "update_time", "etag", "action")
    class PropertiesEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: str
        def __init__(self, key: _Optional[str] = ..., value: _Optional[str] = ...) -> None: ...
    NAME_FIELD_NUMBER: _ClassVar[int]
    DISPLAY_NAME_FIELD_NUMBER: _ClassVar[int]
    POSITION_ENU_FIELD_NUMBER: _ClassVar[int]
    POSITION_WGS84_FIELD_NUMBER: _ClassVar[int]
    IMAGE_ID_FIELD_NUMBER: _ClassVar[int]
    IMAGE_X_PX_FIELD_NUMBER: _ClassVar[int]
    IMAGE_Y_PX_FIELD_NUMBER: _ClassVar[int]
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    CONDITION_STATE_FIELD_NUMBER: _ClassVar[int]
    NOTE_FIELD_NUMBER: _ClassVar[int]
    INSPECTOR_FIELD_NUMBER: _ClassVar[int]
    PROPERTIES_FIELD_NUMBER: _ClassVar[int]
    FINDING_REF_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    MEASUREMENT_FIELD_NUMBER: _ClassVar[int]
    CREATE_TIME_FIELD_NUMBER: _ClassVar[int]
    UPDATE_TIME_FIELD_NUMBER: _ClassVar[int]
    ETAG_FIELD_NUMBER: _ClassVar[int]
    ACTION_FIELD_NUMBER: _ClassVar[int]
    name: str
    display_name: str
    position_enu: _common_pb2.Vector3
    position_wgs84: _common_pb2.GeoPoint
    image_id: str
    image_x_px: float
    image_y_px: float
    object_class: _common_pb2.ObjectClass
    condition_state: int
    note: str
    inspector: str
    properties: _containers.ScalarMap[str, str]
    finding_ref: str
    element_id: str
    measurement: PinMeasurement
    create_time: _timestamp_pb2.Timestamp
    update_time: _timestamp_pb2.Timestamp
    etag: str
    action: _reporter_pb2.PinAction
    def __init__(self, name: _Optional[str] = ..., display_name: _Optional[str] = ..., position_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., position_wgs84: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., image_id: _Optional[str] = ..., image_x_px: _Optional[float] = ..., image_y_px: _Optional[float] = ..., object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., condition_state: _Optional[int] = ..., note: _Optional[str] = ..., inspector: _Optional[str] = ..., properties: _Optional[_Mapping[str, str]] = ..., finding_ref: _Optional[str] = ..., element_id: _Optional[str] = ..., measurement: _Optional[_Union[PinMeasurement, _Mapping]] = ..., create_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., update_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., etag: _Optional[str] = ..., action: _Optional[_Union[_reporter_pb2.PinAction, str]] = ...) -> None: ...

class CreatePinRequest(_message.Message):
    __slots__ = ("parent", "pin", "pin_id", "request_id", "validate_only")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    PIN_FIELD_NUMBER: _ClassVar[int]
    PIN_ID_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    VALIDATE_ONLY_FIELD_NUMBER: _ClassVar[int]
    parent: str
    pin: Pin
    pin_id: str
    request_id: str
    validate_only: bool
    def __init__(self, parent: _Optional[str] = ..., pin: _Optional[_Union[Pin, _Mapping]] = ..., pin_id: _Optional[str] = ..., request_id: _Optional[str] = ..., validate_only: _Optional[bool] = ...) -> None: ...

class CreatePinResponse(_message.Message):
    __slots__ = ("pin",)
    PIN_FIELD_NUMBER: _ClassVar[int]
    pin: Pin
    def __init__(self, pin: _Optional[_Union[Pin, _Mapping]] = ...) -> None: ...

class GetPinRequest(_message.Message):
    __slots__ = ("name",)
    NAME_FIELD_NUMBER: _ClassVar[int]
    name: str
    def __init__(self, name: _Optional[str] = ...) -> None: ...

class GetPinResponse(_message.Message):
    __slots__ = ("pin",)
    PIN_FIELD_NUMBER: _ClassVar[int]
    pin: Pin
    def __init__(self, pin: _Optional[_Union[Pin, _Mapping]] = ...) -> None: ...

class ListPinsRequest(_message.Message):
    __slots__ = ("parent", "page_size", "page_token")
    PARENT_FIELD_NUMBER: _ClassVar[int]
    PAGE_SIZE_FIELD_NUMBER: _ClassVar[int]
    PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    parent: str
    page_size: int
    page_token: str
    def __init__(self, parent: _Optional[str] = ..., page_size: _Optional[int] = ..., page_token: _Optional[str] = ...) -> None: ...

class ListPinsResponse(_message.Message):
    __slots__ = ("pins", "next_page_token", "total_size")
    PINS_FIELD_NUMBER: _ClassVar[int]
    NEXT_PAGE_TOKEN_FIELD_NUMBER: _ClassVar[int]
    TOTAL_SIZE_FIELD_NUMBER: _ClassVar[int]
    pins: _containers.RepeatedCompositeFieldContainer[Pin]
    next_page_token: str
    total_size: int
    def __init__(self, pins: _Optional[_Iterable[_Union[Pin, _Mapping]]] = ..., next_page_token: _Optional[str] = ..., total_size: _Optional[int] = ...) -> None: ...

class UpdatePinRequest(_message.Message):
    __slots__ = ("pin", "update_mask", "validate_only")
    PIN_FIELD_NUMBER: _ClassVar[int]
    UPDATE_MASK_FIELD_NUMBER: _ClassVar[int]
    VALIDATE_ONLY_FIELD_NUMBER: _ClassVar[int]
    pin: Pin
    update_mask: _field_mask_pb2.FieldMask
    validate_only: bool
    def __init__(self, pin: _Optional[_Union[Pin, _Mapping]] = ..., update_mask: _Optional[_Union[_field_mask_pb2.FieldMask, _Mapping]] = ..., validate_only: _Optional[bool] = ...) -> None: ...

class UpdatePinResponse(_message.Message):
    __slots__ = ("pin",)
    PIN_FIELD_NUMBER: _ClassVar[int]
    pin: Pin
    def __init__(self, pin: _Optional[_Union[Pin, _Mapping]] = ...) -> None: ...

class DeletePinRequest(_message.Message):
    __slots__ = ("name", "etag", "allow_missing")
    NAME_FIELD_NUMBER: _ClassVar[int]
    ETAG_FIELD_NUMBER: _ClassVar[int]
    ALLOW_MISSING_FIELD_NUMBER: _ClassVar[int]
    name: str
    etag: str
    allow_missing: bool
    def __init__(self, name: _Optional[str] = ..., etag: _Optional[str] = ..., allow_missing: _Optional[bool] = ...) -> None: ...

class DeletePinResponse(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class BuildCloudTilesRequest(_message.Message):
    __slots__ = ("inspection", "cloud")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    CLOUD_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    cloud: _common_pb2.ArtifactRef
    def __init__(self, inspection: _Optional[str] = ..., cloud: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class CloudTiles(_message.Message):
    __slots__ = ("octree", "point_count", "node_count", "depth", "build_duration")
    OCTREE_FIELD_NUMBER: _ClassVar[int]
    POINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    NODE_COUNT_FIELD_NUMBER: _ClassVar[int]
    DEPTH_FIELD_NUMBER: _ClassVar[int]
    BUILD_DURATION_FIELD_NUMBER: _ClassVar[int]
    octree: _common_pb2.ArtifactRef
    point_count: int
    node_count: int
    depth: int
    build_duration: _duration_pb2.Duration
    def __init__(self, octree: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., point_count: _Optional[int] = ..., node_count: _Optional[int] = ..., depth: _Optional[int] = ..., build_duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ...) -> None: ...

class BuildCloudTilesMetadata(_message.Message):
    __slots__ = ("info", "points_read", "nodes_written")
    INFO_FIELD_NUMBER: _ClassVar[int]
    POINTS_READ_FIELD_NUMBER: _ClassVar[int]
    NODES_WRITTEN_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    points_read: int
    nodes_written: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., points_read: _Optional[int] = ..., nodes_written: _Optional[int] = ...) -> None: ...
