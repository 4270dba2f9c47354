import datetime

from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from bridgeinspect.common.v1 import domain_pb2 as _domain_pb2
from google.api import field_behavior_pb2 as _field_behavior_pb2
from google.api import resource_pb2 as _resource_pb2
from google.longrunning import operations_pb2 as _operations_pb2
from google.protobuf import duration_pb2 as _duration_pb2
from google.rpc import status_pb2 as _status_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class ComplexMode(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    COMPLEX_MODE_UNSPECIFIED: _ClassVar[ComplexMode]
    COMPLEX_MODE_ALPHA_2D: _ClassVar[ComplexMode]
    COMPLEX_MODE_ALPHA_3D: _ClassVar[ComplexMode]
    COMPLEX_MODE_BOTH: _ClassVar[ComplexMode]
    COMPLEX_MODE_RIPS: _ClassVar[ComplexMode]

class ConnectionStatus(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    CONNECTION_STATUS_UNSPECIFIED: _ClassVar[ConnectionStatus]
    CONNECTION_STATUS_OK: _ClassVar[ConnectionStatus]
    CONNECTION_STATUS_TOO_FEW_POINTS: _ClassVar[ConnectionStatus]
    CONNECTION_STATUS_FAILED: _ClassVar[ConnectionStatus]
COMPLEX_MODE_UNSPECIFIED: ComplexMode
COMPLEX_MODE_ALPHA_2D: ComplexMode
COMPLEX_MODE_ALPHA_3D: ComplexMode
COMPLEX_MODE_BOTH: ComplexMode
COMPLEX_MODE_RIPS: ComplexMode
CONNECTION_STATUS_UNSPECIFIED: ConnectionStatus
CONNECTION_STATUS_OK: ConnectionStatus
CONNECTION_STATUS_TOO_FEW_POINTS: ConnectionStatus
CONNECTION_STATUS_FAILED: ConnectionStatus

class PreprocessOptions(_message.Message):
    __slots__ = ("outlier_neighbors", "outlier_std_ratio", "plane_distance_mm", "plane_iterations", "crop_margin_mm", "plate_layer_half_thickness_mm", "proud_height_mm", "voxel_size_mm", "min_points")
    OUTLIER_NEIGHBORS_FIELD_NUMBER: _ClassVar[int]
    OUTLIER_STD_RATIO_FIELD_NUMBER: _ClassVar[int]
    PLANE_DISTANCE_MM_FIELD_NUMBER: _ClassVar[int]
    PLANE_ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    CROP_MARGIN_MM_FIELD_NUMBER: _ClassVar[int]
    PLATE_LAYER_HALF_THICKNESS_MM_FIELD_NUMBER: _ClassVar[int]
    PROUD_HEIGHT_MM_FIELD_NUMBER: _ClassVar[int]
    VOXEL_SIZE_MM_FIELD_NUMBER: _ClassVar[int]
    MIN_POINTS_FIELD_NUMBER: _ClassVar[int]
    outlier_neighbors: int
    outlier_std_ratio: float
    plane_distance_mm: float
    plane_iterations: int
    crop_margin_mm: float
    plate_layer_half_thickness_mm: float
    proud_height_mm: float
    voxel_size_mm: float
    min_points: int
    def __init__(self, outlier_neighbors: _Optional[int] = ..., outlier_std_ratio: _Optional[float] = ..., plane_distance_mm: _Optional[float] = ..., plane_iterations: _Optional[int] = ..., crop_margin_mm: _Optional[float] = ..., plate_layer_half_thickness_mm: _Optional[float] = ..., proud_height_mm: _Optional[float] = ..., voxel_size_mm: _Optional[float] = ..., min_points: _Optional[int] = ...) -> None: ...

class IdentificationOptions(_message.Message):
    __slots__ = ("complex", "min_alpha_mm", "max_alpha_mm", "entropy_threshold", "min_persistence_mm", "expected_hole_diameter_min_mm", "expected_hole_diameter_max_mm", "grid_tolerance_mm", "min_present_bolts", "min_site_occupancy")
    COMPLEX_FIELD_NUMBER: _ClassVar[int]
    MIN_ALPHA_MM_FIELD_NUMBER: _ClassVar[int]
    MAX_ALPHA_MM_FIELD_NUMBER: _ClassVar[int]
    ENTROPY_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    MIN_PERSISTENCE_MM_FIELD_NUMBER: _ClassVar[int]
    EXPECTED_HOLE_DIAMETER_MIN_MM_FIELD_NUMBER: _ClassVar[int]
    EXPECTED_HOLE_DIAMETER_MAX_MM_FIELD_NUMBER: _ClassVar[int]
    GRID_TOLERANCE_MM_FIELD_NUMBER: _ClassVar[int]
    MIN_PRESENT_BOLTS_FIELD_NUMBER: _ClassVar[int]
    MIN_SITE_OCCUPANCY_FIELD_NUMBER: _ClassVar[int]
    complex: ComplexMode
    min_alpha_mm: float
    max_alpha_mm: float
    entropy_threshold: float
    min_persistence_mm: float
    expected_hole_diameter_min_mm: float
    expected_hole_diameter_max_mm: float
    grid_tolerance_mm: float
    min_present_bolts: int
    min_site_occupancy: float
    def __init__(self, complex: _Optional[_Union[ComplexMode, str]] = ..., min_alpha_mm: _Optional[float] = ..., max_alpha_mm: _Optional[float] = ..., entropy_threshold: _Optional[float] = ..., min_persistence_mm: _Optional[float] = ..., expected_hole_diameter_min_mm: _Optional[float] = ..., expected_hole_diameter_max_mm: _Optional[float] = ..., grid_tolerance_mm: _Optional[float] = ..., min_present_bolts: _Optional[int] = ..., min_site_occupancy: _Optional[float] = ...) -> None: ...

class RobustnessStudy(_message.Message):
    __slots__ = ("subsample_fractions", "noise_sigmas_mm", "repeats", "seed")
    SUBSAMPLE_FRACTIONS_FIELD_NUMBER: _ClassVar[int]
    NOISE_SIGMAS_MM_FIELD_NUMBER: _ClassVar[int]
    REPEATS_FIELD_NUMBER: _ClassVar[int]
    SEED_FIELD_NUMBER: _ClassVar[int]
    subsample_fractions: _containers.RepeatedScalarFieldContainer[float]
    noise_sigmas_mm: _containers.RepeatedScalarFieldContainer[float]
    repeats: int
    seed: int
    def __init__(self, subsample_fractions: _Optional[_Iterable[float]] = ..., noise_sigmas_mm: _Optional[_Iterable[float]] = ..., repeats: _Optional[int] = ..., seed: _Optional[int] = ...) -> None: ...

class FindMissingBoltsOptions(_message.Message):
    __slots__ = ("preprocess", "identification", "robustness", "workers", "max_memory_per_connection_bytes", "skip_plots")
    PREPROCESS_FIELD_NUMBER: _ClassVar[int]
    IDENTIFICATION_FIELD_NUMBER: _ClassVar[int]
    ROBUSTNESS_FIELD_NUMBER: _ClassVar[int]
    WORKERS_FIELD_NUMBER: _ClassVar[int]
    MAX_MEMORY_PER_CONNECTION_BYTES_FIELD_NUMBER: _ClassVar[int]
    SKIP_PLOTS_FIELD_NUMBER: _ClassVar[int]
    preprocess: PreprocessOptions
    identification: IdentificationOptions
    robustness: RobustnessStudy
    workers: int
    max_memory_per_connection_bytes: int
    skip_plots: bool
    def __init__(self, preprocess: _Optional[_Union[PreprocessOptions, _Mapping]] = ..., identification: _Optional[_Union[IdentificationOptions, _Mapping]] = ..., robustness: _Optional[_Union[RobustnessStudy, _Mapping]] = ..., workers: _Optional[int] = ..., max_memory_per_connection_bytes: _Optional[int] = ..., skip_plots: _Optional[bool] = ...) -> None: ...

class FindMissingBoltsRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "point_cloud", "georeference", "connections", "bolts", "located_objects", "options")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    POINT_CLOUD_FIELD_NUMBER: _ClassVar[int]
    GEOREFERENCE_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_FIELD_NUMBER: _ClassVar[int]
    BOLTS_FIELD_NUMBER: _ClassVar[int]
    LOCATED_OBJECTS_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    point_cloud: _common_pb2.ArtifactRef
    georeference: _common_pb2.GeoReference
    connections: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ConnectionRegion]
    bolts: _containers.RepeatedCompositeFieldContainer[_domain_pb2.LocatedObject]
    located_objects: _common_pb2.ArtifactRef
    options: FindMissingBoltsOptions
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., point_cloud: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., georeference: _Optional[_Union[_common_pb2.GeoReference, _Mapping]] = ..., connections: _Optional[_Iterable[_Union[_domain_pb2.ConnectionRegion, _Mapping]]] = ..., bolts: _Optional[_Iterable[_Union[_domain_pb2.LocatedObject, _Mapping]]] = ..., located_objects: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., options: _Optional[_Union[FindMissingBoltsOptions, _Mapping]] = ...) -> None: ...

class MissingBolt(_message.Message):
    __slots__ = ("missing_bolt_id", "connection_id", "position_enu", "position_wgs84", "normal_enu", "hole_diameter_mm", "birth_mm", "death_mm", "lifetime_mm", "entropy_contribution", "confidence", "grid_site", "grid_offset_mm", "cycle", "element_id")
    MISSING_BOLT_ID_FIELD_NUMBER: _ClassVar[int]
    CONNECTION_ID_FIELD_NUMBER: _ClassVar[int]
    POSITION_ENU_FIELD_NUMBER: _ClassVar[int]
    POSITION_WGS84_FIELD_NUMBER: _ClassVar[int]
    NORMAL_ENU_FIELD_NUMBER: _ClassVar[int]
    HOLE_DIAMETER_MM_FIELD_NUMBER: _ClassVar[int]
    BIRTH_MM_FIELD_NUMBER: _ClassVar[int]
    DEATH_MM_FIELD_NUMBER: _ClassVar[int]
    LIFETIME_MM_FIELD_NUMBER: _ClassVar[int]
    ENTROPY_CONTRIBUTION_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    GRID_SITE_FIELD_NUMBER: _ClassVar[int]
    GRID_OFFSET_MM_FIELD_NUMBER: _ClassVar[int]
    CYCLE_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    missing_bolt_id: str
    connection_id: str
    position_enu: _common_pb2.Vector3
    position_wgs84: _common_pb2.GeoPoint
    normal_enu: _common_pb2.Vector3
    hole_diameter_mm: float
    birth_mm: float
    death_mm: float
    lifetime_mm: float
    entropy_contribution: float
    confidence: float
    grid_site: str
    grid_offset_mm: float
    cycle: _common_pb2.Polyline3D
    element_id: str
    def __init__(self, missing_bolt_id: _Optional[str] = ..., connection_id: _Optional[str] = ..., position_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., position_wgs84: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., normal_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., hole_diameter_mm: _Optional[float] = ..., birth_mm: _Optional[float] = ..., death_mm: _Optional[float] = ..., lifetime_mm: _Optional[float] = ..., entropy_contribution: _Optional[float] = ..., confidence: _Optional[float] = ..., grid_site: _Optional[str] = ..., grid_offset_mm: _Optional[float] = ..., cycle: _Optional[_Union[_common_pb2.Polyline3D, _Mapping]] = ..., element_id: _Optional[str] = ...) -> None: ...

class Calibration(_message.Message):
    __slots__ = ("noise_floor_mm", "min_lifetime_mm", "entropy_threshold", "calibrated")
    NOISE_FLOOR_MM_FIELD_NUMBER: _ClassVar[int]
    MIN_LIFETIME_MM_FIELD_NUMBER: _ClassVar[int]
    ENTROPY_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    CALIBRATED_FIELD_NUMBER: _ClassVar[int]
    noise_floor_mm: float
    min_lifetime_mm: float
    entropy_threshold: float
    calibrated: bool
    def __init__(self, noise_floor_mm: _Optional[float] = ..., min_lifetime_mm: _Optional[float] = ..., entropy_threshold: _Optional[float] = ..., calibrated: _Optional[bool] = ...) -> None: ...

class ComplexResult(_message.Message):
    __slots__ = ("complex", "h1_feature_count", "sum_lifetimes_mm", "persistent_entropy", "significant_count", "duration", "peak_memory_bytes", "simplex_count")
    COMPLEX_FIELD_NUMBER: _ClassVar[int]
    H1_FEATURE_COUNT_FIELD_NUMBER: _ClassVar[int]
    SUM_LIFETIMES_MM_FIELD_NUMBER: _ClassVar[int]
    PERSISTENT_ENTROPY_FIELD_NUMBER: _ClassVar[int]
    SIGNIFICANT_COUNT_FIELD_NUMBER: _ClassVar[int]
    DURATION_FIELD_NUMBER: _ClassVar[int]
    PEAK_MEMORY_BYTES_FIELD_NUMBER: _ClassVar[int]
    SIMPLEX_COUNT_FIELD_NUMBER: _ClassVar[int]
    complex: ComplexMode
    h1_feature_count: int
    sum_lifetimes_mm: float
    persistent_entropy: float
    significant_count: int
    duration: _duration_pb2.Duration
    peak_memory_bytes: int
    simplex_count: int
    def __init__(self, complex: _Optional[_Union[ComplexMode, str]] = ..., h1_feature_count: _Optional[int] = ..., sum_lifetimes_mm: _Optional[float] = ..., persistent_entropy: _Optional[float] = ..., significant_count: _Optional[int] = ..., duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., peak_memory_bytes: _Optional[int] = ..., simplex_count: _Optional[int] = ...) -> None: ...

class ConnectionResult(_message.Message):
    __slots__ = ("connection_id", "status", "error", "input_points", "filtered_points", "plate_points", "proud_points", "plane_normal", "plane_rmse_mm", "grid", "present_bolt_count", "complexes", "calibration", "missing_bolt_count", "diagram_png", "barcode_png", "diagram_json", "duration", "bolted_connection", "evidence", "grid_occupancy")
    CONNECTION_ID_FIELD_NUMBER: _ClassVar[int]
    STATUS_FIELD_NUMBER: _ClassVar[int]
    ERROR_FIELD_NUMBER: _ClassVar[int]
    INPUT_POINTS_FIELD_NUMBER: _ClassVar[int]
    FILTERED_POINTS_FIELD_NUMBER: _ClassVar[int]
    PLATE_POINTS_FIELD_NUMBER: _ClassVar[int]
    PROUD_POINTS_FIELD_NUMBER: _ClassVar[int]
    PLANE_NORMAL_FIELD_NUMBER: _ClassVar[int]
    PLANE_RMSE_MM_FIELD_NUMBER: _ClassVar[int]
    GRID_FIELD_NUMBER: _ClassVar[int]
    PRESENT_BOLT_COUNT_FIELD_NUMBER: _ClassVar[int]
    COMPLEXES_FIELD_NUMBER: _ClassVar[int]
    CALIBRATION_FIELD_NUMBER: _ClassVar[int]
    MISSING_BOLT_COUNT_FIELD_NUMBER: _ClassVar[int]
    DIAGRAM_PNG_FIELD_NUMBER: _ClassVar[int]
    BARCODE_PNG_FIELD_NUMBER: _ClassVar[int]
    DIAGRAM_JSON_FIELD_NUMBER: _ClassVar[int]
    DURATION_FIELD_NUMBER: _ClassVar[int]
    BOLTED_CONNECTION_FIELD_NUMBER: _ClassVar[int]
    EVIDENCE_FIELD_NUMBER: _ClassVar[int]
    GRID_OCCUPANCY_FIELD_NUMBER: _ClassVar[int]
    connection_id: str
    status: ConnectionStatus
    error: _status_pb2.Status
    input_points: int
    filtered_points: int
    plate_points: int
    proud_points: int
    plane_normal: _common_pb2.Vector3
    plane_rmse_mm: float
    grid: _domain_pb2.BoltGrid
    present_bolt_count: int
    complexes: _containers.RepeatedCompositeFieldContainer[ComplexResult]
    calibration: Calibration
    missing_bolt_count: int
    diagram_png: _common_pb2.ArtifactRef
    barcode_png: _common_pb2.ArtifactRef
    diagram_json: _common_pb2.ArtifactRef
    duration: _duration_pb2.Duration
    bolted_connection: bool
    evidence: str
    grid_occupancy: float
    def __init__(self, connection_id: _Optional[str] = ..., status: _Optional[_Union[ConnectionStatus, str]] = ..., error: _Optional[_Union[_status_pb2.Status, _Mapping]] = ..., input_points: _Optional[int] = ..., filtered_points: _Optional[int] = ..., plate_points: _Optional[int] = ..., proud_points: _Optional[int] = ..., plane_normal: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., plane_rmse_mm: _Optional[float] = ..., grid: _Optional[_Union[_domain_pb2.BoltGrid, _Mapping]] = ..., present_bolt_count: _Optional[int] = ..., complexes: _Optional[_Iterable[_Union[ComplexResult, _Mapping]]] = ..., calibration: _Optional[_Union[Calibration, _Mapping]] = ..., missing_bolt_count: _Optional[int] = ..., diagram_png: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., barcode_png: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., diagram_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., bolted_connection: _Optional[bool] = ..., evidence: _Optional[str] = ..., grid_occupancy: _Optional[float] = ...) -> None: ...

class RobustnessLevel(_message.Message):
    __slots__ = ("subsample_fraction", "noise_sigma_mm", "runs", "true_positives", "false_positives", "false_negatives", "recall", "precision")
    SUBSAMPLE_FRACTION_FIELD_NUMBER: _ClassVar[int]
    NOISE_SIGMA_MM_FIELD_NUMBER: _ClassVar[int]
    RUNS_FIELD_NUMBER: _ClassVar[int]
    TRUE_POSITIVES_FIELD_NUMBER: _ClassVar[int]
    FALSE_POSITIVES_FIELD_NUMBER: _ClassVar[int]
    FALSE_NEGATIVES_FIELD_NUMBER: _ClassVar[int]
    RECALL_FIELD_NUMBER: _ClassVar[int]
    PRECISION_FIELD_NUMBER: _ClassVar[int]
    subsample_fraction: float
    noise_sigma_mm: float
    runs: int
    true_positives: int
    false_positives: int
    false_negatives: int
    recall: float
    precision: float
    def __init__(self, subsample_fraction: _Optional[float] = ..., noise_sigma_mm: _Optional[float] = ..., runs: _Optional[int] = ..., true_positives: _Optional[int] = ..., false_positives: _Optional[int] = ..., false_negatives: _Optional[int] = ..., recall: _Optional[float] = ..., precision: _Optional[float] = ...) -> None: ...

class FindMissingBoltsResponse(_message.Message):
    __slots__ = ("missing_bolts", "anomalies", "connections", "robustness", "result_json", "cycles_ply", "cycles_geojson", "connections_ok", "connections_failed", "auto_split", "duration")
    MISSING_BOLTS_FIELD_NUMBER: _ClassVar[int]
    ANOMALIES_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_FIELD_NUMBER: _ClassVar[int]
    ROBUSTNESS_FIELD_NUMBER: _ClassVar[int]
    RESULT_JSON_FIELD_NUMBER: _ClassVar[int]
    CYCLES_PLY_FIELD_NUMBER: _ClassVar[int]
    CYCLES_GEOJSON_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_OK_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_FAILED_FIELD_NUMBER: _ClassVar[int]
    AUTO_SPLIT_FIELD_NUMBER: _ClassVar[int]
    DURATION_FIELD_NUMBER: _ClassVar[int]
    missing_bolts: _containers.RepeatedCompositeFieldContainer[MissingBolt]
    anomalies: _containers.RepeatedCompositeFieldContainer[MissingBolt]
    connections: _containers.RepeatedCompositeFieldContainer[ConnectionResult]
    robustness: _containers.RepeatedCompositeFieldContainer[RobustnessLevel]
    result_json: _common_pb2.ArtifactRef
    cycles_ply: _common_pb2.ArtifactRef
    cycles_geojson: _common_pb2.ArtifactRef
    connections_ok: int
    connections_failed: int
    auto_split: bool
    duration: _duration_pb2.Duration
    def __init__(self, missing_bolts: _Optional[_Iterable[_Union[MissingBolt, _Mapping]]] = ..., anomalies: _Optional[_Iterable[_Union[MissingBolt, _Mapping]]] = ..., connections: _Optional[_Iterable[_Union[ConnectionResult, _Mapping]]] = ..., robustness: _Optional[_Iterable[_Union[RobustnessLevel, _Mapping]]] = ..., result_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., cycles_ply: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., cycles_geojson: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., connections_ok: _Optional[int] = ..., connections_failed: _Optional[int] = ..., auto_split: _Optional[bool] = ..., duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ...) -> None: ...

class FindMissingBoltsMetadata(_message.Message):
    __slots__ = ("info", "connections_done", "connections_total", "connections_failed", "missing_bolts_found")
    INFO_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_DONE_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_FAILED_FIELD_NUMBER: _ClassVar[int]
    MISSING_BOLTS_FOUND_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    connections_done: int
    connections_total: int
    connections_failed: int
    missing_bolts_found: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., connections_done: _Optional[int] = ..., connections_total: _Optional[int] = ..., connections_failed: _Optional[int] = ..., missing_bolts_found: _Optional[int] = ...) -> None: ...
