import datetime

from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from bridgeinspect.common.v1 import domain_pb2 as _domain_pb2
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as _quality_sim_pb2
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

class OptimizeStopReason(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    OPTIMIZE_STOP_REASON_UNSPECIFIED: _ClassVar[OptimizeStopReason]
    OPTIMIZE_STOP_REASON_ALL_SATISFIED: _ClassVar[OptimizeStopReason]
    OPTIMIZE_STOP_REASON_WAYPOINT_BUDGET: _ClassVar[OptimizeStopReason]
    OPTIMIZE_STOP_REASON_FLIGHT_TIME_BUDGET: _ClassVar[OptimizeStopReason]
    OPTIMIZE_STOP_REASON_ITERATION_LIMIT: _ClassVar[OptimizeStopReason]
    OPTIMIZE_STOP_REASON_NO_IMPROVEMENT: _ClassVar[OptimizeStopReason]
OPTIMIZE_STOP_REASON_UNSPECIFIED: OptimizeStopReason
OPTIMIZE_STOP_REASON_ALL_SATISFIED: OptimizeStopReason
OPTIMIZE_STOP_REASON_WAYPOINT_BUDGET: OptimizeStopReason
OPTIMIZE_STOP_REASON_FLIGHT_TIME_BUDGET: OptimizeStopReason
OPTIMIZE_STOP_REASON_ITERATION_LIMIT: OptimizeStopReason
OPTIMIZE_STOP_REASON_NO_IMPROVEMENT: OptimizeStopReason

class GimbalLimits(_message.Message):
    __slots__ = ("min_pitch_deg", "max_pitch_deg")
    MIN_PITCH_DEG_FIELD_NUMBER: _ClassVar[int]
    MAX_PITCH_DEG_FIELD_NUMBER: _ClassVar[int]
    min_pitch_deg: float
    max_pitch_deg: float
    def __init__(self, min_pitch_deg: _Optional[float] = ..., max_pitch_deg: _Optional[float] = ...) -> None: ...

class OptimizeOptions(_message.Message):
    __slots__ = ("prior_model", "evaluation", "max_iterations", "max_added_waypoints", "max_added_flight_time", "require_all_metrics_satisfactory", "min_connectivity_percent", "skip_connectivity_repair", "max_added_tie_photos")
    PRIOR_MODEL_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_FIELD_NUMBER: _ClassVar[int]
    MAX_ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    MAX_ADDED_WAYPOINTS_FIELD_NUMBER: _ClassVar[int]
    MAX_ADDED_FLIGHT_TIME_FIELD_NUMBER: _ClassVar[int]
    REQUIRE_ALL_METRICS_SATISFACTORY_FIELD_NUMBER: _ClassVar[int]
    MIN_CONNECTIVITY_PERCENT_FIELD_NUMBER: _ClassVar[int]
    SKIP_CONNECTIVITY_REPAIR_FIELD_NUMBER: _ClassVar[int]
    MAX_ADDED_TIE_PHOTOS_FIELD_NUMBER: _ClassVar[int]
    prior_model: _quality_sim_pb2.PriorModel
    evaluation: _quality_sim_pb2.EvaluatePlanOptions
    max_iterations: int
    max_added_waypoints: int
    max_added_flight_time: _duration_pb2.Duration
    require_all_metrics_satisfactory: bool
    min_connectivity_percent: float
    skip_connectivity_repair: bool
    max_added_tie_photos: int
    def __init__(self, prior_model: _Optional[_Union[_quality_sim_pb2.PriorModel, _Mapping]] = ..., evaluation: _Optional[_Union[_quality_sim_pb2.EvaluatePlanOptions, _Mapping]] = ..., max_iterations: _Optional[int] = ..., max_added_waypoints: _Optional[int] = ..., max_added_flight_time: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., require_all_metrics_satisfactory: _Optional[bool] = ..., min_connectivity_percent: _Optional[float] = ..., skip_connectivity_repair: _Optional[bool] = ..., max_added_tie_photos: _Optional[int] = ...) -> None: ...

class PlanFlightOptions(_message.Message):
    __slots__ = ("top_offset_m", "bottom_offset_m", "side_offset_m", "target_gsd_mm_per_px", "min_offset_m", "obstacle_margin_m", "camera", "front_overlap", "side_overlap", "gimbal_limits", "speed_mps", "transit_speed_mps", "battery_flight_time", "battery_reserve", "dwell_per_photo", "line_of_sight_fov_deg", "max_operator_distance_m", "home_position", "operator_positions", "surfaces", "transition_row_pitch_deg", "max_heading_step_deg", "min_height_agl_m", "max_height_agl_m", "optimize", "optimize_options", "skip_exports")
    TOP_OFFSET_M_FIELD_NUMBER: _ClassVar[int]
    BOTTOM_OFFSET_M_FIELD_NUMBER: _ClassVar[int]
    SIDE_OFFSET_M_FIELD_NUMBER: _ClassVar[int]
    TARGET_GSD_MM_PER_PX_FIELD_NUMBER: _ClassVar[int]
    MIN_OFFSET_M_FIELD_NUMBER: _ClassVar[int]
    OBSTACLE_MARGIN_M_FIELD_NUMBER: _ClassVar[int]
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    FRONT_OVERLAP_FIELD_NUMBER: _ClassVar[int]
    SIDE_OVERLAP_FIELD_NUMBER: _ClassVar[int]
    GIMBAL_LIMITS_FIELD_NUMBER: _ClassVar[int]
    SPEED_MPS_FIELD_NUMBER: _ClassVar[int]
    TRANSIT_SPEED_MPS_FIELD_NUMBER: _ClassVar[int]
    BATTERY_FLIGHT_TIME_FIELD_NUMBER: _ClassVar[int]
    BATTERY_RESERVE_FIELD_NUMBER: _ClassVar[int]
    DWELL_PER_PHOTO_FIELD_NUMBER: _ClassVar[int]
    LINE_OF_SIGHT_FOV_DEG_FIELD_NUMBER: _ClassVar[int]
    MAX_OPERATOR_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    HOME_POSITION_FIELD_NUMBER: _ClassVar[int]
    OPERATOR_POSITIONS_FIELD_NUMBER: _ClassVar[int]
    SURFACES_FIELD_NUMBER: _ClassVar[int]
    TRANSITION_ROW_PITCH_DEG_FIELD_NUMBER: _ClassVar[int]
    MAX_HEADING_STEP_DEG_FIELD_NUMBER: _ClassVar[int]
    MIN_HEIGHT_AGL_M_FIELD_NUMBER: _ClassVar[int]
    MAX_HEIGHT_AGL_M_FIELD_NUMBER: _ClassVar[int]
    OPTIMIZE_FIELD_NUMBER: _ClassVar[int]
    OPTIMIZE_OPTIONS_FIELD_NUMBER: _ClassVar[int]
    SKIP_EXPORTS_FIELD_NUMBER: _ClassVar[int]
    top_offset_m: float
    bottom_offset_m: float
    side_offset_m: float
    target_gsd_mm_per_px: float
    min_offset_m: float
    obstacle_margin_m: float
    camera: _common_pb2.Camera
    front_overlap: float
    side_overlap: float
    gimbal_limits: GimbalLimits
    speed_mps: float
    transit_speed_mps: float
    battery_flight_time: _duration_pb2.Duration
    battery_reserve: _duration_pb2.Duration
    dwell_per_photo: _duration_pb2.Duration
    line_of_sight_fov_deg: float
    max_operator_distance_m: float
    home_position: _common_pb2.GeoPoint
    operator_positions: _containers.RepeatedCompositeFieldContainer[_common_pb2.GeoPoint]
    surfaces: _containers.RepeatedScalarFieldContainer[_domain_pb2.CaptureSurface]
    transition_row_pitch_deg: float
    max_heading_step_deg: float
    min_height_agl_m: float
    max_height_agl_m: float
    optimize: bool
    optimize_options: OptimizeOptions
    skip_exports: bool
    def __init__(self, top_offset_m: _Optional[float] = ..., bottom_offset_m: _Optional[float] = ..., side_offset_m: _Optional[float] = ..., target_gsd_mm_per_px: _Optional[float] = ..., min_offset_m: _Optional[float] = ..., obstacle_margin_m: _Optional[float] = ..., camera: _Optional[_Union[_common_pb2.Camera, _Mapping]] = ..., front_overlap: _Optional[float] = ..., side_overlap: _Optional[float] = ..., gimbal_limits: _Optional[_Union[GimbalLimits, _Mapping]] = ..., speed_mps: _Optional[float] = ..., transit_speed_mps: _Optional[float] = ..., battery_flight_time: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., battery_reserve: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., dwell_per_photo: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., line_of_sight_fov_deg: _Optional[float] = ..., max_operator_distance_m: _Optional[float] = ..., home_position: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., operator_positions: _Optional[_Iterable[_Union[_common_pb2.GeoPoint, _Mapping]]] = ..., surfaces: _Optional[_Iterable[_Union[_domain_pb2.CaptureSurface, str]]] = ..., transition_row_pitch_deg: _Optional[float] = ..., max_heading_step_deg: _Optional[float] = ..., min_height_agl_m: _Optional[float] = ..., max_height_agl_m: _Optional[float] = ..., optimize: _Optional[bool] = ..., optimize_options: _Optional[_Union[OptimizeOptions, _Mapping]] = ..., skip_exports: _Optional[bool] = ...) -> None: ...

class PlanFlightRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "geometry", "options")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    GEOMETRY_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    geometry: _domain_pb2.BridgeGeometry
    options: PlanFlightOptions
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., geometry: _Optional[_Union[_domain_pb2.BridgeGeometry, _Mapping]] = ..., options: _Optional[_Union[PlanFlightOptions, _Mapping]] = ...) -> None: ...

class SurfaceCoverage(_message.Message):
    __slots__ = ("surface", "offset_m", "gsd_mm_per_px", "footprint_width_m", "footprint_height_m", "waypoint_spacing_m", "row_spacing_m", "row_count", "photo_count", "removed_by_obstacles")
    SURFACE_FIELD_NUMBER: _ClassVar[int]
    OFFSET_M_FIELD_NUMBER: _ClassVar[int]
    GSD_MM_PER_PX_FIELD_NUMBER: _ClassVar[int]
    FOOTPRINT_WIDTH_M_FIELD_NUMBER: _ClassVar[int]
    FOOTPRINT_HEIGHT_M_FIELD_NUMBER: _ClassVar[int]
    WAYPOINT_SPACING_M_FIELD_NUMBER: _ClassVar[int]
    ROW_SPACING_M_FIELD_NUMBER: _ClassVar[int]
    ROW_COUNT_FIELD_NUMBER: _ClassVar[int]
    PHOTO_COUNT_FIELD_NUMBER: _ClassVar[int]
    REMOVED_BY_OBSTACLES_FIELD_NUMBER: _ClassVar[int]
    surface: _domain_pb2.CaptureSurface
    offset_m: float
    gsd_mm_per_px: float
    footprint_width_m: float
    footprint_height_m: float
    waypoint_spacing_m: float
    row_spacing_m: float
    row_count: int
    photo_count: int
    removed_by_obstacles: int
    def __init__(self, surface: _Optional[_Union[_domain_pb2.CaptureSurface, str]] = ..., offset_m: _Optional[float] = ..., gsd_mm_per_px: _Optional[float] = ..., footprint_width_m: _Optional[float] = ..., footprint_height_m: _Optional[float] = ..., waypoint_spacing_m: _Optional[float] = ..., row_spacing_m: _Optional[float] = ..., row_count: _Optional[int] = ..., photo_count: _Optional[int] = ..., removed_by_obstacles: _Optional[int] = ...) -> None: ...

class OptimizationResult(_message.Message):
    __slots__ = ("iterations", "stop_reason", "summary_before", "summary_after", "added_waypoint_count", "moved_waypoint_count", "changed_waypoint_indices", "added_flight_time", "unsatisfied_element_ids", "final_evaluation", "connectivity_before", "connectivity_after", "tie_photo_count", "tie_flight_time", "unbridged_links")
    ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    STOP_REASON_FIELD_NUMBER: _ClassVar[int]
    SUMMARY_BEFORE_FIELD_NUMBER: _ClassVar[int]
    SUMMARY_AFTER_FIELD_NUMBER: _ClassVar[int]
    ADDED_WAYPOINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    MOVED_WAYPOINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    CHANGED_WAYPOINT_INDICES_FIELD_NUMBER: _ClassVar[int]
    ADDED_FLIGHT_TIME_FIELD_NUMBER: _ClassVar[int]
    UNSATISFIED_ELEMENT_IDS_FIELD_NUMBER: _ClassVar[int]
    FINAL_EVALUATION_FIELD_NUMBER: _ClassVar[int]
    CONNECTIVITY_BEFORE_FIELD_NUMBER: _ClassVar[int]
    CONNECTIVITY_AFTER_FIELD_NUMBER: _ClassVar[int]
    TIE_PHOTO_COUNT_FIELD_NUMBER: _ClassVar[int]
    TIE_FLIGHT_TIME_FIELD_NUMBER: _ClassVar[int]
    UNBRIDGED_LINKS_FIELD_NUMBER: _ClassVar[int]
    iterations: int
    stop_reason: OptimizeStopReason
    summary_before: _quality_sim_pb2.EvaluationSummary
    summary_after: _quality_sim_pb2.EvaluationSummary
    added_waypoint_count: int
    moved_waypoint_count: int
    changed_waypoint_indices: _containers.RepeatedScalarFieldContainer[int]
    added_flight_time: _duration_pb2.Duration
    unsatisfied_element_ids: _containers.RepeatedScalarFieldContainer[str]
    final_evaluation: _common_pb2.ArtifactRef
    connectivity_before: _containers.RepeatedCompositeFieldContainer[_quality_sim_pb2.ConnectivityLink]
    connectivity_after: _containers.RepeatedCompositeFieldContainer[_quality_sim_pb2.ConnectivityLink]
    tie_photo_count: int
    tie_flight_time: _duration_pb2.Duration
    unbridged_links: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, iterations: _Optional[int] = ..., stop_reason: _Optional[_Union[OptimizeStopReason, str]] = ..., summary_before: _Optional[_Union[_quality_sim_pb2.EvaluationSummary, _Mapping]] = ..., summary_after: _Optional[_Union[_quality_sim_pb2.EvaluationSummary, _Mapping]] = ..., added_waypoint_count: _Optional[int] = ..., moved_waypoint_count: _Optional[int] = ..., changed_waypoint_indices: _Optional[_Iterable[int]] = ..., added_flight_time: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., unsatisfied_element_ids: _Optional[_Iterable[str]] = ..., final_evaluation: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., connectivity_before: _Optional[_Iterable[_Union[_quality_sim_pb2.ConnectivityLink, _Mapping]]] = ..., connectivity_after: _Optional[_Iterable[_Union[_quality_sim_pb2.ConnectivityLink, _Mapping]]] = ..., tie_photo_count: _Optional[int] = ..., tie_flight_time: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., unbridged_links: _Optional[_Iterable[str]] = ...) -> None: ...

class PlanFlightResponse(_message.Message):
    __slots__ = ("plan", "coverage", "recommended_operator_positions", "warnings", "plan_json", "geojson", "kml", "qgc_plan", "litchi_csv", "dji_wpml", "plan_view_png", "plan_3d_png", "optimization", "resolved_options")
    PLAN_FIELD_NUMBER: _ClassVar[int]
    COVERAGE_FIELD_NUMBER: _ClassVar[int]
    RECOMMENDED_OPERATOR_POSITIONS_FIELD_NUMBER: _ClassVar[int]
    WARNINGS_FIELD_NUMBER: _ClassVar[int]
    PLAN_JSON_FIELD_NUMBER: _ClassVar[int]
    GEOJSON_FIELD_NUMBER: _ClassVar[int]
    KML_FIELD_NUMBER: _ClassVar[int]
    QGC_PLAN_FIELD_NUMBER: _ClassVar[int]
    LITCHI_CSV_FIELD_NUMBER: _ClassVar[int]
    DJI_WPML_FIELD_NUMBER: _ClassVar[int]
    PLAN_VIEW_PNG_FIELD_NUMBER: _ClassVar[int]
    PLAN_3D_PNG_FIELD_NUMBER: _ClassVar[int]
    OPTIMIZATION_FIELD_NUMBER: _ClassVar[int]
    RESOLVED_OPTIONS_FIELD_NUMBER: _ClassVar[int]
    plan: _domain_pb2.FlightPlan
    coverage: _containers.RepeatedCompositeFieldContainer[SurfaceCoverage]
    recommended_operator_positions: _containers.RepeatedCompositeFieldContainer[_common_pb2.GeoPoint]
    warnings: _containers.RepeatedScalarFieldContainer[str]
    plan_json: _common_pb2.ArtifactRef
    geojson: _common_pb2.ArtifactRef
    kml: _common_pb2.ArtifactRef
    qgc_plan: _common_pb2.ArtifactRef
    litchi_csv: _common_pb2.ArtifactRef
    dji_wpml: _common_pb2.ArtifactRef
    plan_view_png: _common_pb2.ArtifactRef
    plan_3d_png: _common_pb2.ArtifactRef
    optimization: OptimizationResult
    resolved_options: PlanFlightOptions
    def __init__(self, plan: _Optional[_Union[_domain_pb2.FlightPlan, _Mapping]] = ..., coverage: _Optional[_Iterable[_Union[SurfaceCoverage, _Mapping]]] = ..., recommended_operator_positions: _Optional[_Iterable[_Union[_common_pb2.GeoPoint, _Mapping]]] = ..., warnings: _Optional[_Iterable[str]] = ..., plan_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., geojson: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., kml: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., qgc_plan: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., litchi_csv: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., dji_wpml: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., plan_view_png: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., plan_3d_png: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., optimization: _Optional[_Union[OptimizationResult, _Mapping]] = ..., resolved_options: _Optional[_Union[PlanFlightOptions, _Mapping]] = ...) -> None: ...

class PlanFlightMetadata(_message.Message):
    __slots__ = ("info", "waypoints_generated", "missions_cut", "optimize_iteration", "evaluation_operation")
    INFO_FIELD_NUMBER: _ClassVar[int]
    WAYPOINTS_GENERATED_FIELD_NUMBER: _ClassVar[int]
    MISSIONS_CUT_FIELD_NUMBER: _ClassVar[int]
    OPTIMIZE_ITERATION_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_OPERATION_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    waypoints_generated: int
    missions_cut: int
    optimize_iteration: int
    evaluation_operation: str
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., waypoints_generated: _Optional[int] = ..., missions_cut: _Optional[int] = ..., optimize_iteration: _Optional[int] = ..., evaluation_operation: _Optional[str] = ...) -> None: ...
