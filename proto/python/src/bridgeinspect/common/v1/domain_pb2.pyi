import datetime

from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from google.protobuf import duration_pb2 as _duration_pb2
from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class CaptureSurface(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    CAPTURE_SURFACE_UNSPECIFIED: _ClassVar[CaptureSurface]
    CAPTURE_SURFACE_TOP: _ClassVar[CaptureSurface]
    CAPTURE_SURFACE_BOTTOM: _ClassVar[CaptureSurface]
    CAPTURE_SURFACE_LEFT_SIDE: _ClassVar[CaptureSurface]
    CAPTURE_SURFACE_RIGHT_SIDE: _ClassVar[CaptureSurface]

class ComponentType(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    COMPONENT_TYPE_UNSPECIFIED: _ClassVar[ComponentType]
    COMPONENT_TYPE_DECK: _ClassVar[ComponentType]
    COMPONENT_TYPE_GIRDER: _ClassVar[ComponentType]
    COMPONENT_TYPE_CROSS_FRAME: _ClassVar[ComponentType]
    COMPONENT_TYPE_DIAPHRAGM: _ClassVar[ComponentType]
    COMPONENT_TYPE_PIER: _ClassVar[ComponentType]
    COMPONENT_TYPE_PIER_CAP: _ClassVar[ComponentType]
    COMPONENT_TYPE_BEARING: _ClassVar[ComponentType]
    COMPONENT_TYPE_ABUTMENT: _ClassVar[ComponentType]
    COMPONENT_TYPE_SPLICE_PLATE: _ClassVar[ComponentType]
    COMPONENT_TYPE_GUSSET_PLATE: _ClassVar[ComponentType]
    COMPONENT_TYPE_BOLT: _ClassVar[ComponentType]
    COMPONENT_TYPE_RAILING: _ClassVar[ComponentType]
    COMPONENT_TYPE_GROUND: _ClassVar[ComponentType]
    COMPONENT_TYPE_SHEAR_KEY: _ClassVar[ComponentType]
    COMPONENT_TYPE_OTHER: _ClassVar[ComponentType]

class DetectionSource(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    DETECTION_SOURCE_UNSPECIFIED: _ClassVar[DetectionSource]
    DETECTION_SOURCE_PREDICTED: _ClassVar[DetectionSource]
    DETECTION_SOURCE_GROUND_TRUTH: _ClassVar[DetectionSource]
    DETECTION_SOURCE_ADDED_BY_MAPPING: _ClassVar[DetectionSource]
CAPTURE_SURFACE_UNSPECIFIED: CaptureSurface
CAPTURE_SURFACE_TOP: CaptureSurface
CAPTURE_SURFACE_BOTTOM: CaptureSurface
CAPTURE_SURFACE_LEFT_SIDE: CaptureSurface
CAPTURE_SURFACE_RIGHT_SIDE: CaptureSurface
COMPONENT_TYPE_UNSPECIFIED: ComponentType
COMPONENT_TYPE_DECK: ComponentType
COMPONENT_TYPE_GIRDER: ComponentType
COMPONENT_TYPE_CROSS_FRAME: ComponentType
COMPONENT_TYPE_DIAPHRAGM: ComponentType
COMPONENT_TYPE_PIER: ComponentType
COMPONENT_TYPE_PIER_CAP: ComponentType
COMPONENT_TYPE_BEARING: ComponentType
COMPONENT_TYPE_ABUTMENT: ComponentType
COMPONENT_TYPE_SPLICE_PLATE: ComponentType
COMPONENT_TYPE_GUSSET_PLATE: ComponentType
COMPONENT_TYPE_BOLT: ComponentType
COMPONENT_TYPE_RAILING: ComponentType
COMPONENT_TYPE_GROUND: ComponentType
COMPONENT_TYPE_SHEAR_KEY: ComponentType
COMPONENT_TYPE_OTHER: ComponentType
DETECTION_SOURCE_UNSPECIFIED: DetectionSource
DETECTION_SOURCE_PREDICTED: DetectionSource
DETECTION_SOURCE_GROUND_TRUTH: DetectionSource
DETECTION_SOURCE_ADDED_BY_MAPPING: DetectionSource

class BridgeGeometry(_message.Message):
    __slots__ = ("region", "piers", "deck_top_height_m", "deck_bottom_height_m", "ground_altitude_m", "georeference", "exclusion_zones")
    REGION_FIELD_NUMBER: _ClassVar[int]
    PIERS_FIELD_NUMBER: _ClassVar[int]
    DECK_TOP_HEIGHT_M_FIELD_NUMBER: _ClassVar[int]
    DECK_BOTTOM_HEIGHT_M_FIELD_NUMBER: _ClassVar[int]
    GROUND_ALTITUDE_M_FIELD_NUMBER: _ClassVar[int]
    GEOREFERENCE_FIELD_NUMBER: _ClassVar[int]
    EXCLUSION_ZONES_FIELD_NUMBER: _ClassVar[int]
    region: _common_pb2.GeoPolygon
    piers: _containers.RepeatedCompositeFieldContainer[_common_pb2.GeoPolygon]
    deck_top_height_m: float
    deck_bottom_height_m: float
    ground_altitude_m: float
    georeference: _common_pb2.GeoReference
    exclusion_zones: _containers.RepeatedCompositeFieldContainer[_common_pb2.GeoPolygon]
    def __init__(self, region: _Optional[_Union[_common_pb2.GeoPolygon, _Mapping]] = ..., piers: _Optional[_Iterable[_Union[_common_pb2.GeoPolygon, _Mapping]]] = ..., deck_top_height_m: _Optional[float] = ..., deck_bottom_height_m: _Optional[float] = ..., ground_altitude_m: _Optional[float] = ..., georeference: _Optional[_Union[_common_pb2.GeoReference, _Mapping]] = ..., exclusion_zones: _Optional[_Iterable[_Union[_common_pb2.GeoPolygon, _Mapping]]] = ...) -> None: ...

class Waypoint(_message.Message):
    __slots__ = ("index", "mission_id", "surface", "position", "position_enu", "height_agl_m", "heading_deg", "gimbal_pitch_deg", "distance_to_surface_m", "expected_gsd_mm_per_px", "speed_mps", "dwell", "take_photo", "row", "transition", "added_by_optimizer", "target_element_id")
    INDEX_FIELD_NUMBER: _ClassVar[int]
    MISSION_ID_FIELD_NUMBER: _ClassVar[int]
    SURFACE_FIELD_NUMBER: _ClassVar[int]
    POSITION_FIELD_NUMBER: _ClassVar[int]
    POSITION_ENU_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_AGL_M_FIELD_NUMBER: _ClassVar[int]
    HEADING_DEG_FIELD_NUMBER: _ClassVar[int]
    GIMBAL_PITCH_DEG_FIELD_NUMBER: _ClassVar[int]
    DISTANCE_TO_SURFACE_M_FIELD_NUMBER: _ClassVar[int]
    EXPECTED_GSD_MM_PER_PX_FIELD_NUMBER: _ClassVar[int]
    SPEED_MPS_FIELD_NUMBER: _ClassVar[int]
    DWELL_FIELD_NUMBER: _ClassVar[int]
    TAKE_PHOTO_FIELD_NUMBER: _ClassVar[int]
    ROW_FIELD_NUMBER: _ClassVar[int]
    TRANSITION_FIELD_NUMBER: _ClassVar[int]
    ADDED_BY_OPTIMIZER_FIELD_NUMBER: _ClassVar[int]
    TARGET_ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    index: int
    mission_id: str
    surface: CaptureSurface
    position: _common_pb2.GeoPoint
    position_enu: _common_pb2.Vector3
    height_agl_m: float
    heading_deg: float
    gimbal_pitch_deg: float
    distance_to_surface_m: float
    expected_gsd_mm_per_px: float
    speed_mps: float
    dwell: _duration_pb2.Duration
    take_photo: bool
    row: int
    transition: bool
    added_by_optimizer: bool
    target_element_id: str
    def __init__(self, index: _Optional[int] = ..., mission_id: _Optional[str] = ..., surface: _Optional[_Union[CaptureSurface, str]] = ..., position: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., position_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., height_agl_m: _Optional[float] = ..., heading_deg: _Optional[float] = ..., gimbal_pitch_deg: _Optional[float] = ..., distance_to_surface_m: _Optional[float] = ..., expected_gsd_mm_per_px: _Optional[float] = ..., speed_mps: _Optional[float] = ..., dwell: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., take_photo: _Optional[bool] = ..., row: _Optional[int] = ..., transition: _Optional[bool] = ..., added_by_optimizer: _Optional[bool] = ..., target_element_id: _Optional[str] = ...) -> None: ...

class Mission(_message.Message):
    __slots__ = ("mission_id", "surface", "first_waypoint_index", "waypoint_count", "photo_count", "capture_distance_m", "transit_distance_m", "flight_duration", "battery_fraction", "home_position", "operator_position", "operator_position_recommended", "line_of_sight_angle_deg", "max_operator_distance_m")
    MISSION_ID_FIELD_NUMBER: _ClassVar[int]
    SURFACE_FIELD_NUMBER: _ClassVar[int]
    FIRST_WAYPOINT_INDEX_FIELD_NUMBER: _ClassVar[int]
    WAYPOINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    PHOTO_COUNT_FIELD_NUMBER: _ClassVar[int]
    CAPTURE_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    TRANSIT_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    FLIGHT_DURATION_FIELD_NUMBER: _ClassVar[int]
    BATTERY_FRACTION_FIELD_NUMBER: _ClassVar[int]
    HOME_POSITION_FIELD_NUMBER: _ClassVar[int]
    OPERATOR_POSITION_FIELD_NUMBER: _ClassVar[int]
    OPERATOR_POSITION_RECOMMENDED_FIELD_NUMBER: _ClassVar[int]
    LINE_OF_SIGHT_ANGLE_DEG_FIELD_NUMBER: _ClassVar[int]
    MAX_OPERATOR_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    mission_id: str
    surface: CaptureSurface
    first_waypoint_index: int
    waypoint_count: int
    photo_count: int
    capture_distance_m: float
    transit_distance_m: float
    flight_duration: _duration_pb2.Duration
    battery_fraction: float
    home_position: _common_pb2.GeoPoint
    operator_position: _common_pb2.GeoPoint
    operator_position_recommended: bool
    line_of_sight_angle_deg: float
    max_operator_distance_m: float
    def __init__(self, mission_id: _Optional[str] = ..., surface: _Optional[_Union[CaptureSurface, str]] = ..., first_waypoint_index: _Optional[int] = ..., waypoint_count: _Optional[int] = ..., photo_count: _Optional[int] = ..., capture_distance_m: _Optional[float] = ..., transit_distance_m: _Optional[float] = ..., flight_duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., battery_fraction: _Optional[float] = ..., home_position: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., operator_position: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., operator_position_recommended: _Optional[bool] = ..., line_of_sight_angle_deg: _Optional[float] = ..., max_operator_distance_m: _Optional[float] = ...) -> None: ...

class FlightPlanTotals(_message.Message):
    __slots__ = ("waypoint_count", "photo_count", "mission_count", "distance_m", "flight_duration", "battery_count")
    WAYPOINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    PHOTO_COUNT_FIELD_NUMBER: _ClassVar[int]
    MISSION_COUNT_FIELD_NUMBER: _ClassVar[int]
    DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    FLIGHT_DURATION_FIELD_NUMBER: _ClassVar[int]
    BATTERY_COUNT_FIELD_NUMBER: _ClassVar[int]
    waypoint_count: int
    photo_count: int
    mission_count: int
    distance_m: float
    flight_duration: _duration_pb2.Duration
    battery_count: int
    def __init__(self, waypoint_count: _Optional[int] = ..., photo_count: _Optional[int] = ..., mission_count: _Optional[int] = ..., distance_m: _Optional[float] = ..., flight_duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., battery_count: _Optional[int] = ...) -> None: ...

class FlightPlan(_message.Message):
    __slots__ = ("georeference", "camera", "waypoints", "missions", "totals", "geometry", "create_time")
    GEOREFERENCE_FIELD_NUMBER: _ClassVar[int]
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    WAYPOINTS_FIELD_NUMBER: _ClassVar[int]
    MISSIONS_FIELD_NUMBER: _ClassVar[int]
    TOTALS_FIELD_NUMBER: _ClassVar[int]
    GEOMETRY_FIELD_NUMBER: _ClassVar[int]
    CREATE_TIME_FIELD_NUMBER: _ClassVar[int]
    georeference: _common_pb2.GeoReference
    camera: _common_pb2.Camera
    waypoints: _containers.RepeatedCompositeFieldContainer[Waypoint]
    missions: _containers.RepeatedCompositeFieldContainer[Mission]
    totals: FlightPlanTotals
    geometry: BridgeGeometry
    create_time: _timestamp_pb2.Timestamp
    def __init__(self, georeference: _Optional[_Union[_common_pb2.GeoReference, _Mapping]] = ..., camera: _Optional[_Union[_common_pb2.Camera, _Mapping]] = ..., waypoints: _Optional[_Iterable[_Union[Waypoint, _Mapping]]] = ..., missions: _Optional[_Iterable[_Union[Mission, _Mapping]]] = ..., totals: _Optional[_Union[FlightPlanTotals, _Mapping]] = ..., geometry: _Optional[_Union[BridgeGeometry, _Mapping]] = ..., create_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ...) -> None: ...

class Viewpoint(_message.Message):
    __slots__ = ("viewpoint_id", "pose", "capture_time")
    VIEWPOINT_ID_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    CAPTURE_TIME_FIELD_NUMBER: _ClassVar[int]
    viewpoint_id: str
    pose: _common_pb2.CameraPose
    capture_time: _timestamp_pb2.Timestamp
    def __init__(self, viewpoint_id: _Optional[str] = ..., pose: _Optional[_Union[_common_pb2.CameraPose, _Mapping]] = ..., capture_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ...) -> None: ...

class ViewpointList(_message.Message):
    __slots__ = ("georeference", "camera", "viewpoints")
    GEOREFERENCE_FIELD_NUMBER: _ClassVar[int]
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    VIEWPOINTS_FIELD_NUMBER: _ClassVar[int]
    georeference: _common_pb2.GeoReference
    camera: _common_pb2.Camera
    viewpoints: _containers.RepeatedCompositeFieldContainer[Viewpoint]
    def __init__(self, georeference: _Optional[_Union[_common_pb2.GeoReference, _Mapping]] = ..., camera: _Optional[_Union[_common_pb2.Camera, _Mapping]] = ..., viewpoints: _Optional[_Iterable[_Union[Viewpoint, _Mapping]]] = ...) -> None: ...

class BridgeElement(_message.Message):
    __slots__ = ("element_id", "type", "aashto_element_number", "display_name", "span_number", "bounds", "area_m2")
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    TYPE_FIELD_NUMBER: _ClassVar[int]
    AASHTO_ELEMENT_NUMBER_FIELD_NUMBER: _ClassVar[int]
    DISPLAY_NAME_FIELD_NUMBER: _ClassVar[int]
    SPAN_NUMBER_FIELD_NUMBER: _ClassVar[int]
    BOUNDS_FIELD_NUMBER: _ClassVar[int]
    AREA_M2_FIELD_NUMBER: _ClassVar[int]
    element_id: str
    type: ComponentType
    aashto_element_number: int
    display_name: str
    span_number: int
    bounds: _common_pb2.BoundingBox3D
    area_m2: float
    def __init__(self, element_id: _Optional[str] = ..., type: _Optional[_Union[ComponentType, str]] = ..., aashto_element_number: _Optional[int] = ..., display_name: _Optional[str] = ..., span_number: _Optional[int] = ..., bounds: _Optional[_Union[_common_pb2.BoundingBox3D, _Mapping]] = ..., area_m2: _Optional[float] = ...) -> None: ...

class Detection(_message.Message):
    __slots__ = ("detection_id", "object_class", "box", "score", "source", "model", "polyline_px")
    DETECTION_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    BOX_FIELD_NUMBER: _ClassVar[int]
    SCORE_FIELD_NUMBER: _ClassVar[int]
    SOURCE_FIELD_NUMBER: _ClassVar[int]
    MODEL_FIELD_NUMBER: _ClassVar[int]
    POLYLINE_PX_FIELD_NUMBER: _ClassVar[int]
    detection_id: str
    object_class: _common_pb2.ObjectClass
    box: _common_pb2.BoundingBox2D
    score: float
    source: DetectionSource
    model: str
    polyline_px: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, detection_id: _Optional[str] = ..., object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., box: _Optional[_Union[_common_pb2.BoundingBox2D, _Mapping]] = ..., score: _Optional[float] = ..., source: _Optional[_Union[DetectionSource, str]] = ..., model: _Optional[str] = ..., polyline_px: _Optional[_Iterable[float]] = ...) -> None: ...

class ImageDetections(_message.Message):
    __slots__ = ("image_id", "image", "width_px", "height_px", "detections")
    IMAGE_ID_FIELD_NUMBER: _ClassVar[int]
    IMAGE_FIELD_NUMBER: _ClassVar[int]
    WIDTH_PX_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_PX_FIELD_NUMBER: _ClassVar[int]
    DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    image_id: str
    image: _common_pb2.ArtifactRef
    width_px: int
    height_px: int
    detections: _containers.RepeatedCompositeFieldContainer[Detection]
    def __init__(self, image_id: _Optional[str] = ..., image: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., width_px: _Optional[int] = ..., height_px: _Optional[int] = ..., detections: _Optional[_Iterable[_Union[Detection, _Mapping]]] = ...) -> None: ...

class LocatedObject(_message.Message):
    __slots__ = ("object_id", "object_class", "centre_enu", "centre_wgs84", "box", "centre_sigma_m", "rms_reprojection_error_px", "view_count", "detection_ids", "confidence", "element_id", "connection_id", "max_triangulation_angle_deg")
    OBJECT_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    CENTRE_ENU_FIELD_NUMBER: _ClassVar[int]
    CENTRE_WGS84_FIELD_NUMBER: _ClassVar[int]
    BOX_FIELD_NUMBER: _ClassVar[int]
    CENTRE_SIGMA_M_FIELD_NUMBER: _ClassVar[int]
    RMS_REPROJECTION_ERROR_PX_FIELD_NUMBER: _ClassVar[int]
    VIEW_COUNT_FIELD_NUMBER: _ClassVar[int]
    DETECTION_IDS_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    CONNECTION_ID_FIELD_NUMBER: _ClassVar[int]
    MAX_TRIANGULATION_ANGLE_DEG_FIELD_NUMBER: _ClassVar[int]
    object_id: str
    object_class: _common_pb2.ObjectClass
    centre_enu: _common_pb2.Vector3
    centre_wgs84: _common_pb2.GeoPoint
    box: _common_pb2.BoundingBox3D
    centre_sigma_m: _common_pb2.Vector3
    rms_reprojection_error_px: float
    view_count: int
    detection_ids: _containers.RepeatedScalarFieldContainer[str]
    confidence: float
    element_id: str
    connection_id: str
    max_triangulation_angle_deg: float
    def __init__(self, object_id: _Optional[str] = ..., object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., centre_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., centre_wgs84: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., box: _Optional[_Union[_common_pb2.BoundingBox3D, _Mapping]] = ..., centre_sigma_m: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., rms_reprojection_error_px: _Optional[float] = ..., view_count: _Optional[int] = ..., detection_ids: _Optional[_Iterable[str]] = ..., confidence: _Optional[float] = ..., element_id: _Optional[str] = ..., connection_id: _Optional[str] = ..., max_triangulation_angle_deg: _Optional[float] = ...) -> None: ...

class BoltGrid(_message.Message):
    __slots__ = ("rows", "columns", "pitch_mm", "gauge_mm", "origin_enu", "column_axis", "row_axis", "rms_residual_mm")
    ROWS_FIELD_NUMBER: _ClassVar[int]
    COLUMNS_FIELD_NUMBER: _ClassVar[int]
    PITCH_MM_FIELD_NUMBER: _ClassVar[int]
    GAUGE_MM_FIELD_NUMBER: _ClassVar[int]
    ORIGIN_ENU_FIELD_NUMBER: _ClassVar[int]
    COLUMN_AXIS_FIELD_NUMBER: _ClassVar[int]
    ROW_AXIS_FIELD_NUMBER: _ClassVar[int]
    RMS_RESIDUAL_MM_FIELD_NUMBER: _ClassVar[int]
    rows: int
    columns: int
    pitch_mm: float
    gauge_mm: float
    origin_enu: _common_pb2.Vector3
    column_axis: _common_pb2.Vector3
    row_axis: _common_pb2.Vector3
    rms_residual_mm: float
    def __init__(self, rows: _Optional[int] = ..., columns: _Optional[int] = ..., pitch_mm: _Optional[float] = ..., gauge_mm: _Optional[float] = ..., origin_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., column_axis: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., row_axis: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., rms_residual_mm: _Optional[float] = ...) -> None: ...

class ConnectionRegion(_message.Message):
    __slots__ = ("connection_id", "region", "plate_normal", "bolt_object_ids", "grid", "bolt_diameter_mm", "element_id", "plate_type")
    CONNECTION_ID_FIELD_NUMBER: _ClassVar[int]
    REGION_FIELD_NUMBER: _ClassVar[int]
    PLATE_NORMAL_FIELD_NUMBER: _ClassVar[int]
    BOLT_OBJECT_IDS_FIELD_NUMBER: _ClassVar[int]
    GRID_FIELD_NUMBER: _ClassVar[int]
    BOLT_DIAMETER_MM_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    PLATE_TYPE_FIELD_NUMBER: _ClassVar[int]
    connection_id: str
    region: _common_pb2.BoundingBox3D
    plate_normal: _common_pb2.Vector3
    bolt_object_ids: _containers.RepeatedScalarFieldContainer[str]
    grid: BoltGrid
    bolt_diameter_mm: float
    element_id: str
    plate_type: ComponentType
    def __init__(self, connection_id: _Optional[str] = ..., region: _Optional[_Union[_common_pb2.BoundingBox3D, _Mapping]] = ..., plate_normal: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., bolt_object_ids: _Optional[_Iterable[str]] = ..., grid: _Optional[_Union[BoltGrid, _Mapping]] = ..., bolt_diameter_mm: _Optional[float] = ..., element_id: _Optional[str] = ..., plate_type: _Optional[_Union[ComponentType, str]] = ...) -> None: ...

class Defect3D(_message.Message):
    __slots__ = ("defect_id", "object_class", "outline", "centroid_enu", "centroid_wgs84", "area_m2", "length_m", "max_width_mm", "depth_mm", "element_id", "confidence", "image_ids", "detection_ids", "surface_normal", "mean_width_mm", "component_id", "component_type")
    DEFECT_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    OUTLINE_FIELD_NUMBER: _ClassVar[int]
    CENTROID_ENU_FIELD_NUMBER: _ClassVar[int]
    CENTROID_WGS84_FIELD_NUMBER: _ClassVar[int]
    AREA_M2_FIELD_NUMBER: _ClassVar[int]
    LENGTH_M_FIELD_NUMBER: _ClassVar[int]
    MAX_WIDTH_MM_FIELD_NUMBER: _ClassVar[int]
    DEPTH_MM_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    IMAGE_IDS_FIELD_NUMBER: _ClassVar[int]
    DETECTION_IDS_FIELD_NUMBER: _ClassVar[int]
    SURFACE_NORMAL_FIELD_NUMBER: _ClassVar[int]
    MEAN_WIDTH_MM_FIELD_NUMBER: _ClassVar[int]
    COMPONENT_ID_FIELD_NUMBER: _ClassVar[int]
    COMPONENT_TYPE_FIELD_NUMBER: _ClassVar[int]
    defect_id: str
    object_class: _common_pb2.ObjectClass
    outline: _common_pb2.Polyline3D
    centroid_enu: _common_pb2.Vector3
    centroid_wgs84: _common_pb2.GeoPoint
    area_m2: float
    length_m: float
    max_width_mm: float
    depth_mm: float
    element_id: str
    confidence: float
    image_ids: _containers.RepeatedScalarFieldContainer[str]
    detection_ids: _containers.RepeatedScalarFieldContainer[str]
    surface_normal: _common_pb2.Vector3
    mean_width_mm: float
    component_id: str
    component_type: ComponentType
    def __init__(self, defect_id: _Optional[str] = ..., object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., outline: _Optional[_Union[_common_pb2.Polyline3D, _Mapping]] = ..., centroid_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., centroid_wgs84: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., area_m2: _Optional[float] = ..., length_m: _Optional[float] = ..., max_width_mm: _Optional[float] = ..., depth_mm: _Optional[float] = ..., element_id: _Optional[str] = ..., confidence: _Optional[float] = ..., image_ids: _Optional[_Iterable[str]] = ..., detection_ids: _Optional[_Iterable[str]] = ..., surface_normal: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., mean_width_mm: _Optional[float] = ..., component_id: _Optional[str] = ..., component_type: _Optional[_Union[ComponentType, str]] = ...) -> None: ...

class ObjectClassCount(_message.Message):
    __slots__ = ("object_class", "instances", "images")
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    INSTANCES_FIELD_NUMBER: _ClassVar[int]
    IMAGES_FIELD_NUMBER: _ClassVar[int]
    object_class: _common_pb2.ObjectClass
    instances: int
    images: int
    def __init__(self, object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., instances: _Optional[int] = ..., images: _Optional[int] = ...) -> None: ...
