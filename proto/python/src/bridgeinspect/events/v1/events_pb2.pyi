import datetime

from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.rpc import status_pb2 as _status_pb2
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class OperationEvent(_message.Message):
    __slots__ = ("operation", "service", "info", "error", "event_time", "request_type")
    OPERATION_FIELD_NUMBER: _ClassVar[int]
    SERVICE_FIELD_NUMBER: _ClassVar[int]
    INFO_FIELD_NUMBER: _ClassVar[int]
    ERROR_FIELD_NUMBER: _ClassVar[int]
    EVENT_TIME_FIELD_NUMBER: _ClassVar[int]
    REQUEST_TYPE_FIELD_NUMBER: _ClassVar[int]
    operation: str
    service: str
    info: _common_pb2.OperationInfo
    error: _status_pb2.Status
    event_time: _timestamp_pb2.Timestamp
    request_type: str
    def __init__(self, operation: _Optional[str] = ..., service: _Optional[str] = ..., info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., error: _Optional[_Union[_status_pb2.Status, _Mapping]] = ..., event_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., request_type: _Optional[str] = ...) -> None: ...

class ArtifactEvent(_message.Message):
    __slots__ = ("artifact", "service", "operation", "inspection", "event_time")
    ARTIFACT_FIELD_NUMBER: _ClassVar[int]
    SERVICE_FIELD_NUMBER: _ClassVar[int]
    OPERATION_FIELD_NUMBER: _ClassVar[int]
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    EVENT_TIME_FIELD_NUMBER: _ClassVar[int]
    artifact: _common_pb2.ArtifactRef
    service: str
    operation: str
    inspection: str
    event_time: _timestamp_pb2.Timestamp
    def __init__(self, artifact: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., service: _Optional[str] = ..., operation: _Optional[str] = ..., inspection: _Optional[str] = ..., event_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ...) -> None: ...

class UploadEvent(_message.Message):
    __slots__ = ("upload", "chunks_received", "chunk_count", "committed", "artifact", "event_time")
    UPLOAD_FIELD_NUMBER: _ClassVar[int]
    CHUNKS_RECEIVED_FIELD_NUMBER: _ClassVar[int]
    CHUNK_COUNT_FIELD_NUMBER: _ClassVar[int]
    COMMITTED_FIELD_NUMBER: _ClassVar[int]
    ARTIFACT_FIELD_NUMBER: _ClassVar[int]
    EVENT_TIME_FIELD_NUMBER: _ClassVar[int]
    upload: str
    chunks_received: int
    chunk_count: int
    committed: bool
    artifact: _common_pb2.ArtifactRef
    event_time: _timestamp_pb2.Timestamp
    def __init__(self, upload: _Optional[str] = ..., chunks_received: _Optional[int] = ..., chunk_count: _Optional[int] = ..., committed: _Optional[bool] = ..., artifact: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., event_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ...) -> None: ...

class RunEvent(_message.Message):
    __slots__ = ("run", "stage", "stage_state", "progress", "message", "event_time")
    RUN_FIELD_NUMBER: _ClassVar[int]
    STAGE_FIELD_NUMBER: _ClassVar[int]
    STAGE_STATE_FIELD_NUMBER: _ClassVar[int]
    PROGRESS_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    EVENT_TIME_FIELD_NUMBER: _ClassVar[int]
    run: str
    stage: str
    stage_state: _common_pb2.OperationState
    progress: _common_pb2.Progress
    message: str
    event_time: _timestamp_pb2.Timestamp
    def __init__(self, run: _Optional[str] = ..., stage: _Optional[str] = ..., stage_state: _Optional[_Union[_common_pb2.OperationState, str]] = ..., progress: _Optional[_Union[_common_pb2.Progress, _Mapping]] = ..., message: _Optional[str] = ..., event_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ...) -> None: ...
