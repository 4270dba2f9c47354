import datetime

from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from bridgeinspect.common.v1 import domain_pb2 as _domain_pb2
from google.api import field_behavior_pb2 as _field_behavior_pb2
from google.api import resource_pb2 as _resource_pb2
from google.longrunning import operations_pb2 as _operations_pb2
from google.protobuf import duration_pb2 as _duration_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class MatchingStrategy(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MATCHING_STRATEGY_UNSPECIFIED: _ClassVar[MatchingStrategy]
    MATCHING_STRATEGY_AUTO: _ClassVar[MatchingStrategy]
    MATCHING_STRATEGY_SEQUENTIAL: _ClassVar[MatchingStrategy]
    MATCHING_STRATEGY_SPATIAL: _ClassVar[MatchingStrategy]
    MATCHING_STRATEGY_GPS_CLUSTERED: _ClassVar[MatchingStrategy]
    MATCHING_STRATEGY_EXHAUSTIVE: _ClassVar[MatchingStrategy]
    MATCHING_STRATEGY_VOCAB_TREE: _ClassVar[MatchingStrategy]

class MapperKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MAPPER_KIND_UNSPECIFIED: _ClassVar[MapperKind]
    MAPPER_KIND_INCREMENTAL: _ClassVar[MapperKind]
    MAPPER_KIND_GLOBAL: _ClassVar[MapperKind]

class MultiModelPolicy(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MULTI_MODEL_POLICY_UNSPECIFIED: _ClassVar[MultiModelPolicy]
    MULTI_MODEL_POLICY_MERGE: _ClassVar[MultiModelPolicy]
    MULTI_MODEL_POLICY_RETURN_ALL: _ClassVar[MultiModelPolicy]
    MULTI_MODEL_POLICY_FAIL: _ClassVar[MultiModelPolicy]

class DenseMode(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    DENSE_MODE_UNSPECIFIED: _ClassVar[DenseMode]
    DENSE_MODE_AUTO: _ClassVar[DenseMode]
    DENSE_MODE_OFF: _ClassVar[DenseMode]
    DENSE_MODE_CPU_SGM: _ClassVar[DenseMode]
    DENSE_MODE_CPU_PLANE_SWEEP: _ClassVar[DenseMode]
    DENSE_MODE_CUDA_PATCH_MATCH: _ClassVar[DenseMode]

class MeshMethod(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MESH_METHOD_UNSPECIFIED: _ClassVar[MeshMethod]
    MESH_METHOD_POISSON: _ClassVar[MeshMethod]
    MESH_METHOD_BALL_PIVOTING: _ClassVar[MeshMethod]

class JoinMethod(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    JOIN_METHOD_UNSPECIFIED: _ClassVar[JoinMethod]
    JOIN_METHOD_BASE: _ClassVar[JoinMethod]
    JOIN_METHOD_SHARED_POINTS: _ClassVar[JoinMethod]
    JOIN_METHOD_SHARED_IMAGE_POSE: _ClassVar[JoinMethod]
    JOIN_METHOD_SHARED_CAMERA_CENTRES: _ClassVar[JoinMethod]
    JOIN_METHOD_CROSS_PIECE_MATCHES: _ClassVar[JoinMethod]
    JOIN_METHOD_GPS_ONLY: _ClassVar[JoinMethod]
MATCHING_STRATEGY_UNSPECIFIED: MatchingStrategy
MATCHING_STRATEGY_AUTO: MatchingStrategy
MATCHING_STRATEGY_SEQUENTIAL: MatchingStrategy
MATCHING_STRATEGY_SPATIAL: MatchingStrategy
MATCHING_STRATEGY_GPS_CLUSTERED: MatchingStrategy
MATCHING_STRATEGY_EXHAUSTIVE: MatchingStrategy
MATCHING_STRATEGY_VOCAB_TREE: MatchingStrategy
MAPPER_KIND_UNSPECIFIED: MapperKind
MAPPER_KIND_INCREMENTAL: MapperKind
MAPPER_KIND_GLOBAL: MapperKind
MULTI_MODEL_POLICY_UNSPECIFIED: MultiModelPolicy
MULTI_MODEL_POLICY_MERGE: MultiModelPolicy
MULTI_MODEL_POLICY_RETURN_ALL: MultiModelPolicy
MULTI_MODEL_POLICY_FAIL: MultiModelPolicy
DENSE_MODE_UNSPECIFIED: DenseMode
DENSE_MODE_AUTO: DenseMode
DENSE_MODE_OFF: DenseMode
DENSE_MODE_CPU_SGM: DenseMode
DENSE_MODE_CPU_PLANE_SWEEP: DenseMode
DENSE_MODE_CUDA_PATCH_MATCH: DenseMode
MESH_METHOD_UNSPECIFIED: MeshMethod
MESH_METHOD_POISSON: MeshMethod
MESH_METHOD_BALL_PIVOTING: MeshMethod
JOIN_METHOD_UNSPECIFIED: JoinMethod
JOIN_METHOD_BASE: JoinMethod
JOIN_METHOD_SHARED_POINTS: JoinMethod
JOIN_METHOD_SHARED_IMAGE_POSE: JoinMethod
JOIN_METHOD_SHARED_CAMERA_CENTRES: JoinMethod
JOIN_METHOD_CROSS_PIECE_MATCHES: JoinMethod
JOIN_METHOD_GPS_ONLY: JoinMethod

class ReconstructOptions(_message.Message):
    __slots__ = ("matching", "sequential_window", "gps_cluster_count", "spatial_neighbors", "spatial_max_distance_m", "vocab_tree", "max_feature_image_size_px", "max_features", "camera_model", "camera_per_image", "mapper", "disable_gps_prior", "gps_prior_horizontal_sigma_m", "gps_prior_vertical_sigma_m", "multi_model_policy", "disable_georegistration", "georegistration_max_error_m", "dense", "dense_image_size_px", "dense_neighbor_views", "dense_min_triangulation_angle_deg", "fusion_min_views", "fusion_max_reprojection_error_px", "outlier_neighbors", "outlier_std_ratio", "outlier_radius_m", "outlier_min_neighbors", "voxel_size_m", "mesh", "mesh_method", "poisson_depth", "poisson_trim_quantile", "max_images_per_submodel", "submodel_overlap_images", "threads", "keep_depth_maps", "dense_full_resolution", "dense_target_gsd_m", "dense_fast_stereo")
    MATCHING_FIELD_NUMBER: _ClassVar[int]
    SEQUENTIAL_WINDOW_FIELD_NUMBER: _ClassVar[int]
    GPS_CLUSTER_COUNT_FIELD_NUMBER: _ClassVar[int]
    SPATIAL_NEIGHBORS_FIELD_NUMBER: _ClassVar[int]
    SPATIAL_MAX_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    VOCAB_TREE_FIELD_NUMBER: _ClassVar[int]
    MAX_FEATURE_IMAGE_SIZE_PX_FIELD_NUMBER: _ClassVar[int]
    MAX_FEATURES_FIELD_NUMBER: _ClassVar[int]
    CAMERA_MODEL_FIELD_NUMBER: _ClassVar[int]
    CAMERA_PER_IMAGE_FIELD_NUMBER: _ClassVar[int]
    MAPPER_FIELD_NUMBER: _ClassVar[int]
    DISABLE_GPS_PRIOR_FIELD_NUMBER: _ClassVar[int]
    GPS_PRIOR_HORIZONTAL_SIGMA_M_FIELD_NUMBER: _ClassVar[int]
    GPS_PRIOR_VERTICAL_SIGMA_M_FIELD_NUMBER: _ClassVar[int]
    MULTI_MODEL_POLICY_FIELD_NUMBER: _ClassVar[int]
    DISABLE_GEOREGISTRATION_FIELD_NUMBER: _ClassVar[int]
    GEOREGISTRATION_MAX_ERROR_M_FIELD_NUMBER: _ClassVar[int]
    DENSE_FIELD_NUMBER: _ClassVar[int]
    DENSE_IMAGE_SIZE_PX_FIELD_NUMBER: _ClassVar[int]
    DENSE_NEIGHBOR_VIEWS_FIELD_NUMBER: _ClassVar[int]
    DENSE_MIN_TRIANGULATION_ANGLE_DEG_FIELD_NUMBER: _ClassVar[int]
    FUSION_MIN_VIEWS_FIELD_NUMBER: _ClassVar[int]
    FUSION_MAX_REPROJECTION_ERROR_PX_FIELD_NUMBER: _ClassVar[int]
    OUTLIER_NEIGHBORS_FIELD_NUMBER: _ClassVar[int]
    OUTLIER_STD_RATIO_FIELD_NUMBER: _ClassVar[int]
    OUTLIER_RADIUS_M_FIELD_NUMBER: _ClassVar[int]
    OUTLIER_MIN_NEIGHBORS_FIELD_NUMBER: _ClassVar[int]
    VOXEL_SIZE_M_FIELD_NUMBER: _ClassVar[int]
    MESH_FIELD_NUMBER: _ClassVar[int]
    MESH_METHOD_FIELD_NUMBER: _ClassVar[int]
    POISSON_DEPTH_FIELD_NUMBER: _ClassVar[int]
    POISSON_TRIM_QUANTILE_FIELD_NUMBER: _ClassVar[int]
    MAX_IMAGES_PER_SUBMODEL_FIELD_NUMBER: _ClassVar[int]
    SUBMODEL_OVERLAP_IMAGES_FIELD_NUMBER: _ClassVar[int]
    THREADS_FIELD_NUMBER: _ClassVar[int]
    KEEP_DEPTH_MAPS_FIELD_NUMBER: _ClassVar[int]
    DENSE_FULL_RESOLUTION_FIELD_NUMBER: _ClassVar[int]
    DENSE_TARGET_GSD_M_FIELD_NUMBER: _ClassVar[int]
    DENSE_FAST_STEREO_FIELD_NUMBER: _ClassVar[int]
    matching: MatchingStrategy
    sequential_window: int
    gps_cluster_count: int
    spatial_neighbors: int
    spatial_max_distance_m: float
    vocab_tree: _common_pb2.ArtifactRef
    max_feature_image_size_px: int
    max_features: int
    camera_model: _common_pb2.CameraModel
    camera_per_image: bool
    mapper: MapperKind
    disable_gps_prior: bool
    gps_prior_horizontal_sigma_m: float
    gps_prior_vertical_sigma_m: float
    multi_model_policy: MultiModelPolicy
    disable_georegistration: bool
    georegistration_max_error_m: float
    dense: DenseMode
    dense_image_size_px: int
    dense_neighbor_views: int
    dense_min_triangulation_angle_deg: float
    fusion_min_views: int
    fusion_max_reprojection_error_px: float
    outlier_neighbors: int
    outlier_std_ratio: float
    outlier_radius_m: float
    outlier_min_neighbors: int
    voxel_size_m: float
    mesh: bool
    mesh_method: MeshMethod
    poisson_depth: int
    poisson_trim_quantile: float
    max_images_per_submodel: int
    submodel_overlap_images: int
    threads: int
    keep_depth_maps: bool
    dense_full_resolution: bool
    dense_target_gsd_m: float
    dense_fast_stereo: bool
    def __init__(self, matching: _Optional[_Union[MatchingStrategy, str]] = ..., sequential_window: _Optional[int] = ..., gps_cluster_count: _Optional[int] = ..., spatial_neighbors: _Optional[int] = ..., spatial_max_distance_m: _Optional[float] = ..., vocab_tree: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., max_feature_image_size_px: _Optional[int] = ..., max_features: _Optional[int] = ..., camera_model: _Optional[_Union[_common_pb2.CameraModel, str]] = ..., camera_per_image: _Optional[bool] = ..., mapper: _Optional[_Union[MapperKind, str]] = ..., disable_gps_prior: _Optional[bool] = ..., gps_prior_horizontal_sigma_m: _Optional[float] = ..., gps_prior_vertical_sigma_m: _Optional[float] = ..., multi_model_policy: _Optional[_Union[MultiModelPolicy, str]] = ..., disable_georegistration: _Optional[bool] = ..., georegistration_max_error_m: _Optional[float] = ..., dense: _Optional[_Union[DenseMode, str]] = ..., dense_image_size_px: _Optional[int] = ..., dense_neighbor_views: _Optional[int] = ..., dense_min_triangulation_angle_deg: _Optional[float] = ..., fusion_min_views: _Optional[int] = ..., fusion_max_reprojection_error_px: _Optional[float] = ..., outlier_neighbors: _Optional[int] = ..., outlier_std_ratio: _Optional[float] = ..., outlier_radius_m: _Optional[float] = ..., outlier_min_neighbors: _Optional[int] = ..., voxel_size_m: _Optional[float] = ..., mesh: _Optional[bool] = ..., mesh_method: _Optional[_Union[MeshMethod, str]] = ..., poisson_depth: _Optional[int] = ..., poisson_trim_quantile: _Optional[float] = ..., max_images_per_submodel: _Optional[int] = ..., submodel_overlap_images: _Optional[int] = ..., threads: _Optional[int] = ..., keep_depth_maps: _Optional[bool] = ..., dense_full_resolution: _Optional[bool] = ..., dense_target_gsd_m: _Optional[float] = ..., dense_fast_stereo: _Optional[bool] = ...) -> None: ...

class ReconstructRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "images", "cameras", "georeference", "flight_plan", "options", "ground_control_points")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    IMAGES_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_FIELD_NUMBER: _ClassVar[int]
    GEOREFERENCE_FIELD_NUMBER: _ClassVar[int]
    FLIGHT_PLAN_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    GROUND_CONTROL_POINTS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    images: _containers.RepeatedCompositeFieldContainer[_common_pb2.ImageView]
    cameras: _containers.RepeatedCompositeFieldContainer[_common_pb2.Camera]
    georeference: _common_pb2.GeoReference
    flight_plan: _domain_pb2.FlightPlan
    options: ReconstructOptions
    ground_control_points: _containers.RepeatedCompositeFieldContainer[GroundControlPoint]
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., images: _Optional[_Iterable[_Union[_common_pb2.ImageView, _Mapping]]] = ..., cameras: _Optional[_Iterable[_Union[_common_pb2.Camera, _Mapping]]] = ..., georeference: _Optional[_Union[_common_pb2.GeoReference, _Mapping]] = ..., flight_plan: _Optional[_Union[_domain_pb2.FlightPlan, _Mapping]] = ..., options: _Optional[_Union[ReconstructOptions, _Mapping]] = ..., ground_control_points: _Optional[_Iterable[_Union[GroundControlPoint, _Mapping]]] = ...) -> None: ...

class GroundControlPoint(_message.Message):
    __slots__ = ("gcp_id", "wgs84", "local_enu_m", "observations", "check_point", "horizontal_sigma_m", "vertical_sigma_m")
    GCP_ID_FIELD_NUMBER: _ClassVar[int]
    WGS84_FIELD_NUMBER: _ClassVar[int]
    LOCAL_ENU_M_FIELD_NUMBER: _ClassVar[int]
    OBSERVATIONS_FIELD_NUMBER: _ClassVar[int]
    CHECK_POINT_FIELD_NUMBER: _ClassVar[int]
    HORIZONTAL_SIGMA_M_FIELD_NUMBER: _ClassVar[int]
    VERTICAL_SIGMA_M_FIELD_NUMBER: _ClassVar[int]
    gcp_id: str
    wgs84: _common_pb2.GeoPoint
    local_enu_m: _common_pb2.Vector3
    observations: _containers.RepeatedCompositeFieldContainer[GcpObservation]
    check_point: bool
    horizontal_sigma_m: float
    vertical_sigma_m: float
    def __init__(self, gcp_id: _Optional[str] = ..., wgs84: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., local_enu_m: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., observations: _Optional[_Iterable[_Union[GcpObservation, _Mapping]]] = ..., check_point: _Optional[bool] = ..., horizontal_sigma_m: _Optional[float] = ..., vertical_sigma_m: _Optional[float] = ...) -> None: ...

class GcpObservation(_message.Message):
    __slots__ = ("image_id", "x_px", "y_px")
    IMAGE_ID_FIELD_NUMBER: _ClassVar[int]
    X_PX_FIELD_NUMBER: _ClassVar[int]
    Y_PX_FIELD_NUMBER: _ClassVar[int]
    image_id: str
    x_px: float
    y_px: float
    def __init__(self, image_id: _Optional[str] = ..., x_px: _Optional[float] = ..., y_px: _Optional[float] = ...) -> None: ...

class GcpResidual(_message.Message):
    __slots__ = ("gcp_id", "check_point", "residual_enu_m", "error_m", "observation_count", "reprojection_error_px")
    GCP_ID_FIELD_NUMBER: _ClassVar[int]
    CHECK_POINT_FIELD_NUMBER: _ClassVar[int]
    RESIDUAL_ENU_M_FIELD_NUMBER: _ClassVar[int]
    ERROR_M_FIELD_NUMBER: _ClassVar[int]
    OBSERVATION_COUNT_FIELD_NUMBER: _ClassVar[int]
    REPROJECTION_ERROR_PX_FIELD_NUMBER: _ClassVar[int]
    gcp_id: str
    check_point: bool
    residual_enu_m: _common_pb2.Vector3
    error_m: float
    observation_count: int
    reprojection_error_px: float
    def __init__(self, gcp_id: _Optional[str] = ..., check_point: _Optional[bool] = ..., residual_enu_m: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., error_m: _Optional[float] = ..., observation_count: _Optional[int] = ..., reprojection_error_px: _Optional[float] = ...) -> None: ...

class SkippedImage(_message.Message):
    __slots__ = ("image_id", "reason", "message")
    IMAGE_ID_FIELD_NUMBER: _ClassVar[int]
    REASON_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    image_id: str
    reason: str
    message: str
    def __init__(self, image_id: _Optional[str] = ..., reason: _Optional[str] = ..., message: _Optional[str] = ...) -> None: ...

class Georegistration(_message.Message):
    __slots__ = ("georeference", "scale", "rotation", "translation", "inlier_count", "horizontal_rmse_m", "vertical_rmse_m", "rmse_m", "source", "control_point_count", "control_point_rmse_m")
    GEOREFERENCE_FIELD_NUMBER: _ClassVar[int]
    SCALE_FIELD_NUMBER: _ClassVar[int]
    ROTATION_FIELD_NUMBER: _ClassVar[int]
    TRANSLATION_FIELD_NUMBER: _ClassVar[int]
    INLIER_COUNT_FIELD_NUMBER: _ClassVar[int]
    HORIZONTAL_RMSE_M_FIELD_NUMBER: _ClassVar[int]
    VERTICAL_RMSE_M_FIELD_NUMBER: _ClassVar[int]
    RMSE_M_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    CONTROL_POINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    CONTROL_POINT_RMSE_M_FIELD_NUMBER: _ClassVar[int]
    georeference: _common_pb2.GeoReference
    scale: float
    rotation: _common_pb2.Quaternion
    translation: _common_pb2.Vector3
    inlier_count: int
    horizontal_rmse_m: float
    vertical_rmse_m: float
    rmse_m: float
    source: str
    control_point_count: int
    control_point_rmse_m: float
    def __init__(self, georeference: _Optional[_Union[_common_pb2.GeoReference, _Mapping]] = ..., scale: _Optional[float] = ..., rotation: _Optional[_Union[_common_pb2.Quaternion, _Mapping]] = ..., translation: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., inlier_count: _Optional[int] = ..., horizontal_rmse_m: _Optional[float] = ..., vertical_rmse_m: _Optional[float] = ..., rmse_m: _Optional[float] = ..., source: _Optional[str] = ..., control_point_count: _Optional[int] = ..., control_point_rmse_m: _Optional[float] = ...) -> None: ...

class ModelSummary(_message.Message):
    __slots__ = ("model_index", "registered_image_count", "sparse_point_count", "merged_from", "georegistration", "sparse_model", "cameras_json", "sparse_ply", "dense_ply", "mesh_ply", "dense_point_count", "mesh_triangle_count", "pieces")
    MODEL_INDEX_FIELD_NUMBER: _ClassVar[int]
    REGISTERED_IMAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    SPARSE_POINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    MERGED_FROM_FIELD_NUMBER: _ClassVar[int]
    GEOREGISTRATION_FIELD_NUMBER: _ClassVar[int]
    SPARSE_MODEL_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_JSON_FIELD_NUMBER: _ClassVar[int]
    SPARSE_PLY_FIELD_NUMBER: _ClassVar[int]
    DENSE_PLY_FIELD_NUMBER: _ClassVar[int]
    MESH_PLY_FIELD_NUMBER: _ClassVar[int]
    DENSE_POINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    MESH_TRIANGLE_COUNT_FIELD_NUMBER: _ClassVar[int]
    PIECES_FIELD_NUMBER: _ClassVar[int]
    model_index: int
    registered_image_count: int
    sparse_point_count: int
    merged_from: _containers.RepeatedScalarFieldContainer[int]
    georegistration: Georegistration
    sparse_model: _common_pb2.ArtifactRef
    cameras_json: _common_pb2.ArtifactRef
    sparse_ply: _common_pb2.ArtifactRef
    dense_ply: _common_pb2.ArtifactRef
    mesh_ply: _common_pb2.ArtifactRef
    dense_point_count: int
    mesh_triangle_count: int
    pieces: _containers.RepeatedCompositeFieldContainer[PieceJoin]
    def __init__(self, model_index: _Optional[int] = ..., registered_image_count: _Optional[int] = ..., sparse_point_count: _Optional[int] = ..., merged_from: _Optional[_Iterable[int]] = ..., georegistration: _Optional[_Union[Georegistration, _Mapping]] = ..., sparse_model: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., cameras_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., sparse_ply: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., dense_ply: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., mesh_ply: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., dense_point_count: _Optional[int] = ..., mesh_triangle_count: _Optional[int] = ..., pieces: _Optional[_Iterable[_Union[PieceJoin, _Mapping]]] = ...) -> None: ...

class PieceJoin(_message.Message):
    __slots__ = ("piece_index", "image_count", "method", "support", "expected_join_error_m")
    PIECE_INDEX_FIELD_NUMBER: _ClassVar[int]
    IMAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    METHOD_FIELD_NUMBER: _ClassVar[int]
    SUPPORT_FIELD_NUMBER: _ClassVar[int]
    EXPECTED_JOIN_ERROR_M_FIELD_NUMBER: _ClassVar[int]
    piece_index: int
    image_count: int
    method: JoinMethod
    support: int
    expected_join_error_m: float
    def __init__(self, piece_index: _Optional[int] = ..., image_count: _Optional[int] = ..., method: _Optional[_Union[JoinMethod, str]] = ..., support: _Optional[int] = ..., expected_join_error_m: _Optional[float] = ...) -> None: ...

class StepTiming(_message.Message):
    __slots__ = ("step", "duration", "peak_memory_bytes")
    STEP_FIELD_NUMBER: _ClassVar[int]
    DURATION_FIELD_NUMBER: _ClassVar[int]
    PEAK_MEMORY_BYTES_FIELD_NUMBER: _ClassVar[int]
    step: str
    duration: _duration_pb2.Duration
    peak_memory_bytes: int
    def __init__(self, step: _Optional[str] = ..., duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., peak_memory_bytes: _Optional[int] = ...) -> None: ...

class CameraCalibration(_message.Message):
    __slots__ = ("camera_id", "prior_source", "treatment", "prior_focal_px", "refined_focal_px", "focal_change_percent", "data_focal_px", "prior_sigma_px", "data_sigma_px", "prior_params", "refined_params")
    CAMERA_ID_FIELD_NUMBER: _ClassVar[int]
    PRIOR_SOURCE_FIELD_NUMBER: _ClassVar[int]
    TREATMENT_FIELD_NUMBER: _ClassVar[int]
    PRIOR_FOCAL_PX_FIELD_NUMBER: _ClassVar[int]
    REFINED_FOCAL_PX_FIELD_NUMBER: _ClassVar[int]
    FOCAL_CHANGE_PERCENT_FIELD_NUMBER: _ClassVar[int]
    DATA_FOCAL_PX_FIELD_NUMBER: _ClassVar[int]
    PRIOR_SIGMA_PX_FIELD_NUMBER: _ClassVar[int]
    DATA_SIGMA_PX_FIELD_NUMBER: _ClassVar[int]
    PRIOR_PARAMS_FIELD_NUMBER: _ClassVar[int]
    REFINED_PARAMS_FIELD_NUMBER: _ClassVar[int]
    camera_id: str
    prior_source: str
    treatment: str
    prior_focal_px: float
    refined_focal_px: float
    focal_change_percent: float
    data_focal_px: float
    prior_sigma_px: float
    data_sigma_px: float
    prior_params: _containers.RepeatedScalarFieldContainer[float]
    refined_params: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, camera_id: _Optional[str] = ..., prior_source: _Optional[str] = ..., treatment: _Optional[str] = ..., prior_focal_px: _Optional[float] = ..., refined_focal_px: _Optional[float] = ..., focal_change_percent: _Optional[float] = ..., data_focal_px: _Optional[float] = ..., prior_sigma_px: _Optional[float] = ..., data_sigma_px: _Optional[float] = ..., prior_params: _Optional[_Iterable[float]] = ..., refined_params: _Optional[_Iterable[float]] = ...) -> None: ...

class DenseViewTiming(_message.Message):
    __slots__ = ("model_index", "image_id", "duration", "source_view_count", "point_count", "image_size_px")
    MODEL_INDEX_FIELD_NUMBER: _ClassVar[int]
    IMAGE_ID_FIELD_NUMBER: _ClassVar[int]
    DURATION_FIELD_NUMBER: _ClassVar[int]
    SOURCE_VIEW_COUNT_FIELD_NUMBER: _ClassVar[int]
    POINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    IMAGE_SIZE_PX_FIELD_NUMBER: _ClassVar[int]
    model_index: int
    image_id: str
    duration: _duration_pb2.Duration
    source_view_count: int
    point_count: int
    image_size_px: int
    def __init__(self, model_index: _Optional[int] = ..., image_id: _Optional[str] = ..., duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., source_view_count: _Optional[int] = ..., point_count: _Optional[int] = ..., image_size_px: _Optional[int] = ...) -> None: ...

class QualityReport(_message.Message):
    __slots__ = ("total_image_count", "registered_image_count", "model_count", "mean_reprojection_error_px", "mean_track_length", "mean_points_per_image", "gps_rmse_m", "warnings", "timings", "dense_backend", "camera_calibrations", "dense_views", "georeferenced", "ground_control_points", "check_point_rmse_m")
    TOTAL_IMAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    REGISTERED_IMAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    MODEL_COUNT_FIELD_NUMBER: _ClassVar[int]
    MEAN_REPROJECTION_ERROR_PX_FIELD_NUMBER: _ClassVar[int]
    MEAN_TRACK_LENGTH_FIELD_NUMBER: _ClassVar[int]
    MEAN_POINTS_PER_IMAGE_FIELD_NUMBER: _ClassVar[int]
    GPS_RMSE_M_FIELD_NUMBER: _ClassVar[int]
    WARNINGS_FIELD_NUMBER: _ClassVar[int]
    TIMINGS_FIELD_NUMBER: _ClassVar[int]
    DENSE_BACKEND_FIELD_NUMBER: _ClassVar[int]
    CAMERA_CALIBRATIONS_FIELD_NUMBER: _ClassVar[int]
    DENSE_VIEWS_FIELD_NUMBER: _ClassVar[int]
    GEOREFERENCED_FIELD_NUMBER: _ClassVar[int]
    GROUND_CONTROL_POINTS_FIELD_NUMBER: _ClassVar[int]
    CHECK_POINT_RMSE_M_FIELD_NUMBER: _ClassVar[int]
    total_image_count: int
    registered_image_count: int
    model_count: int
    mean_reprojection_error_px: float
    mean_track_length: float
    mean_points_per_image: float
    gps_rmse_m: float
    warnings: _containers.RepeatedScalarFieldContainer[str]
    timings: _containers.RepeatedCompositeFieldContainer[StepTiming]
    dense_backend: DenseMode
    camera_calibrations: _containers.RepeatedCompositeFieldContainer[CameraCalibration]
    dense_views: _containers.RepeatedCompositeFieldContainer[DenseViewTiming]
    georeferenced: bool
    ground_control_points: _containers.RepeatedCompositeFieldContainer[GcpResidual]
    check_point_rmse_m: float
    def __init__(self, total_image_count: _Optional[int] = ..., registered_image_count: _Optional[int] = ..., model_count: _Optional[int] = ..., mean_reprojection_error_px: _Optional[float] = ..., mean_track_length: _Optional[float] = ..., mean_points_per_image: _Optional[float] = ..., gps_rmse_m: _Optional[float] = ..., warnings: _Optional[_Iterable[str]] = ..., timings: _Optional[_Iterable[_Union[StepTiming, _Mapping]]] = ..., dense_backend: _Optional[_Union[DenseMode, str]] = ..., camera_calibrations: _Optional[_Iterable[_Union[CameraCalibration, _Mapping]]] = ..., dense_views: _Optional[_Iterable[_Union[DenseViewTiming, _Mapping]]] = ..., georeferenced: _Optional[bool] = ..., ground_control_points: _Optional[_Iterable[_Union[GcpResidual, _Mapping]]] = ..., check_point_rmse_m: _Optional[float] = ...) -> None: ...

class ReconstructResponse(_message.Message):
    __slots__ = ("models", "registered_images", "cameras", "skipped_images", "quality", "quality_report_json", "quality_report_png")
    MODELS_FIELD_NUMBER: _ClassVar[int]
    REGISTERED_IMAGES_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_FIELD_NUMBER: _ClassVar[int]
    SKIPPED_IMAGES_FIELD_NUMBER: _ClassVar[int]
    QUALITY_FIELD_NUMBER: _ClassVar[int]
    QUALITY_REPORT_JSON_FIELD_NUMBER: _ClassVar[int]
    QUALITY_REPORT_PNG_FIELD_NUMBER: _ClassVar[int]
    models: _containers.RepeatedCompositeFieldContainer[ModelSummary]
    registered_images: _containers.RepeatedCompositeFieldContainer[_common_pb2.ImageView]
    cameras: _containers.RepeatedCompositeFieldContainer[_common_pb2.Camera]
    skipped_images: _containers.RepeatedCompositeFieldContainer[SkippedImage]
    quality: QualityReport
    quality_report_json: _common_pb2.ArtifactRef
    quality_report_png: _common_pb2.ArtifactRef
    def __init__(self, models: _Optional[_Iterable[_Union[ModelSummary, _Mapping]]] = ..., registered_images: _Optional[_Iterable[_Union[_common_pb2.ImageView, _Mapping]]] = ..., cameras: _Optional[_Iterable[_Union[_common_pb2.Camera, _Mapping]]] = ..., skipped_images: _Optional[_Iterable[_Union[SkippedImage, _Mapping]]] = ..., quality: _Optional[_Union[QualityReport, _Mapping]] = ..., quality_report_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., quality_report_png: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class ReconstructMetadata(_message.Message):
    __slots__ = ("info", "images_total", "images_extracted", "pairs_matched", "pairs_total", "images_registered", "dense_views_done", "dense_views_total", "model_count")
    INFO_FIELD_NUMBER: _ClassVar[int]
    IMAGES_TOTAL_FIELD_NUMBER: _ClassVar[int]
    IMAGES_EXTRACTED_FIELD_NUMBER: _ClassVar[int]
    PAIRS_MATCHED_FIELD_NUMBER: _ClassVar[int]
    PAIRS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    IMAGES_REGISTERED_FIELD_NUMBER: _ClassVar[int]
    DENSE_VIEWS_DONE_FIELD_NUMBER: _ClassVar[int]
    DENSE_VIEWS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    MODEL_COUNT_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    images_total: int
    images_extracted: int
    pairs_matched: int
    pairs_total: int
    images_registered: int
    dense_views_done: int
    dense_views_total: int
    model_count: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., images_total: _Optional[int] = ..., images_extracted: _Optional[int] = ..., pairs_matched: _Optional[int] = ..., pairs_total: _Optional[int] = ..., images_registered: _Optional[int] = ..., dense_views_done: _Optional[int] = ..., dense_views_total: _Optional[int] = ..., model_count: _Optional[int] = ...) -> None: ...

class SubmodelMappingOptions(_message.Message):
    __slots__ = ("mapper", "seed", "min_model_size", "min_num_matches", "init_min_inliers", "abs_pose_min_inliers", "abs_pose_min_inlier_ratio", "ignore_two_view_tracks", "use_prior_position", "refine_focal_length", "refine_extra_params", "constant_camera_ids")
    MAPPER_FIELD_NUMBER: _ClassVar[int]
    SEED_FIELD_NUMBER: _ClassVar[int]
    MIN_MODEL_SIZE_FIELD_NUMBER: _ClassVar[int]
    MIN_NUM_MATCHES_FIELD_NUMBER: _ClassVar[int]
    INIT_MIN_INLIERS_FIELD_NUMBER: _ClassVar[int]
    ABS_POSE_MIN_INLIERS_FIELD_NUMBER: _ClassVar[int]
    ABS_POSE_MIN_INLIER_RATIO_FIELD_NUMBER: _ClassVar[int]
    IGNORE_TWO_VIEW_TRACKS_FIELD_NUMBER: _ClassVar[int]
    USE_PRIOR_POSITION_FIELD_NUMBER: _ClassVar[int]
    REFINE_FOCAL_LENGTH_FIELD_NUMBER: _ClassVar[int]
    REFINE_EXTRA_PARAMS_FIELD_NUMBER: _ClassVar[int]
    CONSTANT_CAMERA_IDS_FIELD_NUMBER: _ClassVar[int]
    mapper: MapperKind
    seed: int
    min_model_size: int
    min_num_matches: int
    init_min_inliers: int
    abs_pose_min_inliers: int
    abs_pose_min_inlier_ratio: float
    ignore_two_view_tracks: bool
    use_prior_position: bool
    refine_focal_length: bool
    refine_extra_params: bool
    constant_camera_ids: _containers.RepeatedScalarFieldContainer[int]
    def __init__(self, mapper: _Optional[_Union[MapperKind, str]] = ..., seed: _Optional[int] = ..., min_model_size: _Optional[int] = ..., min_num_matches: _Optional[int] = ..., init_min_inliers: _Optional[int] = ..., abs_pose_min_inliers: _Optional[int] = ..., abs_pose_min_inlier_ratio: _Optional[float] = ..., ignore_two_view_tracks: _Optional[bool] = ..., use_prior_position: _Optional[bool] = ..., refine_focal_length: _Optional[bool] = ..., refine_extra_params: _Optional[bool] = ..., constant_camera_ids: _Optional[_Iterable[int]] = ...) -> None: ...

class MapSubmodelRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "database", "image_names", "submodel_index", "options", "coordinator_operation")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    DATABASE_FIELD_NUMBER: _ClassVar[int]
    IMAGE_NAMES_FIELD_NUMBER: _ClassVar[int]
    SUBMODEL_INDEX_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    COORDINATOR_OPERATION_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    database: _common_pb2.ArtifactRef
    image_names: _containers.RepeatedScalarFieldContainer[str]
    submodel_index: int
    options: SubmodelMappingOptions
    coordinator_operation: str
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., database: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., image_names: _Optional[_Iterable[str]] = ..., submodel_index: _Optional[int] = ..., options: _Optional[_Union[SubmodelMappingOptions, _Mapping]] = ..., coordinator_operation: _Optional[str] = ...) -> None: ...

class SubmodelReconstruction(_message.Message):
    __slots__ = ("sparse_model", "registered_image_count", "sparse_point_count")
    SPARSE_MODEL_FIELD_NUMBER: _ClassVar[int]
    REGISTERED_IMAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    SPARSE_POINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    sparse_model: _common_pb2.ArtifactRef
    registered_image_count: int
    sparse_point_count: int
    def __init__(self, sparse_model: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., registered_image_count: _Optional[int] = ..., sparse_point_count: _Optional[int] = ...) -> None: ...

class MapSubmodelResponse(_message.Message):
    __slots__ = ("reconstructions", "submodel_index")
    RECONSTRUCTIONS_FIELD_NUMBER: _ClassVar[int]
    SUBMODEL_INDEX_FIELD_NUMBER: _ClassVar[int]
    reconstructions: _containers.RepeatedCompositeFieldContainer[SubmodelReconstruction]
    submodel_index: int
    def __init__(self, reconstructions: _Optional[_Iterable[_Union[SubmodelReconstruction, _Mapping]]] = ..., submodel_index: _Optional[int] = ...) -> None: ...

class MapSubmodelMetadata(_message.Message):
    __slots__ = ("info", "images_total", "images_registered", "submodel_index")
    INFO_FIELD_NUMBER: _ClassVar[int]
    IMAGES_TOTAL_FIELD_NUMBER: _ClassVar[int]
    IMAGES_REGISTERED_FIELD_NUMBER: _ClassVar[int]
    SUBMODEL_INDEX_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    images_total: int
    images_registered: int
    submodel_index: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., images_total: _Optional[int] = ..., images_registered: _Optional[int] = ..., submodel_index: _Optional[int] = ...) -> None: ...
