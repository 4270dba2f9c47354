import datetime

from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from bridgeinspect.common.v1 import domain_pb2 as _domain_pb2
from google.api import field_behavior_pb2 as _field_behavior_pb2
from google.api import resource_pb2 as _resource_pb2
from google.longrunning import operations_pb2 as _operations_pb2
from google.protobuf import duration_pb2 as _duration_pb2
from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class TwinPreset(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    TWIN_PRESET_UNSPECIFIED: _ClassVar[TwinPreset]
    TWIN_PRESET_STEEL_PLATE_GIRDER: _ClassVar[TwinPreset]
    TWIN_PRESET_CONCRETE_BEAM: _ClassVar[TwinPreset]
    TWIN_PRESET_SEED002_PROJECT_1: _ClassVar[TwinPreset]
    TWIN_PRESET_SEED002_PROJECT_2: _ClassVar[TwinPreset]
    TWIN_PRESET_SEED000_SPLICE_PLATE: _ClassVar[TwinPreset]

class StructureType(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    STRUCTURE_TYPE_UNSPECIFIED: _ClassVar[StructureType]
    STRUCTURE_TYPE_STEEL_PLATE_GIRDER: _ClassVar[StructureType]
    STRUCTURE_TYPE_CONCRETE_BEAM: _ClassVar[StructureType]

class PierShape(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    PIER_SHAPE_UNSPECIFIED: _ClassVar[PierShape]
    PIER_SHAPE_WALL: _ClassVar[PierShape]
    PIER_SHAPE_ROUND_COLUMNS: _ClassVar[PierShape]
    PIER_SHAPE_RECTANGULAR_COLUMNS: _ClassVar[PierShape]
    PIER_SHAPE_HAMMERHEAD: _ClassVar[PierShape]

class BoltStyle(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    BOLT_STYLE_UNSPECIFIED: _ClassVar[BoltStyle]
    BOLT_STYLE_HEX_HEAD_WASHER: _ClassVar[BoltStyle]
    BOLT_STYLE_NUT_WITH_THREAD: _ClassVar[BoltStyle]
    BOLT_STYLE_MIXED: _ClassVar[BoltStyle]

class ElementSplit(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    ELEMENT_SPLIT_UNSPECIFIED: _ClassVar[ElementSplit]
    ELEMENT_SPLIT_TARGET_COUNT: _ClassVar[ElementSplit]
    ELEMENT_SPLIT_MODEL_ELEMENTS: _ClassVar[ElementSplit]

class QualityMetric(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    QUALITY_METRIC_UNSPECIFIED: _ClassVar[QualityMetric]
    QUALITY_METRIC_VISIBILITY: _ClassVar[QualityMetric]
    QUALITY_METRIC_RESOLUTION: _ClassVar[QualityMetric]
    QUALITY_METRIC_ORIENTATION: _ClassVar[QualityMetric]

class QualityClass(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    QUALITY_CLASS_UNSPECIFIED: _ClassVar[QualityClass]
    QUALITY_CLASS_NOT_MET: _ClassVar[QualityClass]
    QUALITY_CLASS_ACCEPTABLE: _ClassVar[QualityClass]
    QUALITY_CLASS_SATISFACTORY: _ClassVar[QualityClass]
    QUALITY_CLASS_NOT_EVALUATED: _ClassVar[QualityClass]

class LinkKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    LINK_KIND_UNSPECIFIED: _ClassVar[LinkKind]
    LINK_KIND_CONSECUTIVE_MISSIONS: _ClassVar[LinkKind]
    LINK_KIND_NEIGHBOURING_LINES: _ClassVar[LinkKind]
    LINK_KIND_OTHER_MISSIONS: _ClassVar[LinkKind]

class DatasetName(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    DATASET_NAME_UNSPECIFIED: _ClassVar[DatasetName]
    DATASET_NAME_SPLICE_PLATE: _ClassVar[DatasetName]
    DATASET_NAME_GIRDER_SPAN: _ClassVar[DatasetName]
    DATASET_NAME_DETECTOR_TRAIN: _ClassVar[DatasetName]
    DATASET_NAME_DETECTOR_VAL: _ClassVar[DatasetName]

class LabelFormat(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    LABEL_FORMAT_UNSPECIFIED: _ClassVar[LabelFormat]
    LABEL_FORMAT_YOLO: _ClassVar[LabelFormat]
    LABEL_FORMAT_COCO: _ClassVar[LabelFormat]
TWIN_PRESET_UNSPECIFIED: TwinPreset
TWIN_PRESET_STEEL_PLATE_GIRDER: TwinPreset
TWIN_PRESET_CONCRETE_BEAM: TwinPreset
TWIN_PRESET_SEED002_PROJECT_1: TwinPreset
TWIN_PRESET_SEED002_PROJECT_2: TwinPreset
TWIN_PRESET_SEED000_SPLICE_PLATE: TwinPreset
STRUCTURE_TYPE_UNSPECIFIED: StructureType
STRUCTURE_TYPE_STEEL_PLATE_GIRDER: StructureType
STRUCTURE_TYPE_CONCRETE_BEAM: StructureType
PIER_SHAPE_UNSPECIFIED: PierShape
PIER_SHAPE_WALL: PierShape
PIER_SHAPE_ROUND_COLUMNS: PierShape
PIER_SHAPE_RECTANGULAR_COLUMNS: PierShape
PIER_SHAPE_HAMMERHEAD: PierShape
BOLT_STYLE_UNSPECIFIED: BoltStyle
BOLT_STYLE_HEX_HEAD_WASHER: BoltStyle
BOLT_STYLE_NUT_WITH_THREAD: BoltStyle
BOLT_STYLE_MIXED: BoltStyle
ELEMENT_SPLIT_UNSPECIFIED: ElementSplit
ELEMENT_SPLIT_TARGET_COUNT: ElementSplit
ELEMENT_SPLIT_MODEL_ELEMENTS: ElementSplit
QUALITY_METRIC_UNSPECIFIED: QualityMetric
QUALITY_METRIC_VISIBILITY: QualityMetric
QUALITY_METRIC_RESOLUTION: QualityMetric
QUALITY_METRIC_ORIENTATION: QualityMetric
QUALITY_CLASS_UNSPECIFIED: QualityClass
QUALITY_CLASS_NOT_MET: QualityClass
QUALITY_CLASS_ACCEPTABLE: QualityClass
QUALITY_CLASS_SATISFACTORY: QualityClass
QUALITY_CLASS_NOT_EVALUATED: QualityClass
LINK_KIND_UNSPECIFIED: LinkKind
LINK_KIND_CONSECUTIVE_MISSIONS: LinkKind
LINK_KIND_NEIGHBOURING_LINES: LinkKind
LINK_KIND_OTHER_MISSIONS: LinkKind
DATASET_NAME_UNSPECIFIED: DatasetName
DATASET_NAME_SPLICE_PLATE: DatasetName
DATASET_NAME_GIRDER_SPAN: DatasetName
DATASET_NAME_DETECTOR_TRAIN: DatasetName
DATASET_NAME_DETECTOR_VAL: DatasetName
LABEL_FORMAT_UNSPECIFIED: LabelFormat
LABEL_FORMAT_YOLO: LabelFormat
LABEL_FORMAT_COCO: LabelFormat

class PierSpec(_message.Message):
    __slots__ = ("station_m", "shape", "column_count", "thickness_m", "width_m")
    STATION_M_FIELD_NUMBER: _ClassVar[int]
    SHAPE_FIELD_NUMBER: _ClassVar[int]
    COLUMN_COUNT_FIELD_NUMBER: _ClassVar[int]
    THICKNESS_M_FIELD_NUMBER: _ClassVar[int]
    WIDTH_M_FIELD_NUMBER: _ClassVar[int]
    station_m: float
    shape: PierShape
    column_count: int
    thickness_m: float
    width_m: float
    def __init__(self, station_m: _Optional[float] = ..., shape: _Optional[_Union[PierShape, str]] = ..., column_count: _Optional[int] = ..., thickness_m: _Optional[float] = ..., width_m: _Optional[float] = ...) -> None: ...

class BridgeParameters(_message.Message):
    __slots__ = ("structure_type", "span_lengths_m", "deck_width_m", "deck_thickness_m", "deck_top_height_m", "girder_count", "girder_depth_m", "girder_spacing_m", "piers", "omit_bearings", "cross_frame_spacing_m", "abutment_height_m", "ground_relief_m", "ground_margin_m")
    STRUCTURE_TYPE_FIELD_NUMBER: _ClassVar[int]
    SPAN_LENGTHS_M_FIELD_NUMBER: _ClassVar[int]
    DECK_WIDTH_M_FIELD_NUMBER: _ClassVar[int]
    DECK_THICKNESS_M_FIELD_NUMBER: _ClassVar[int]
    DECK_TOP_HEIGHT_M_FIELD_NUMBER: _ClassVar[int]
    GIRDER_COUNT_FIELD_NUMBER: _ClassVar[int]
    GIRDER_DEPTH_M_FIELD_NUMBER: _ClassVar[int]
    GIRDER_SPACING_M_FIELD_NUMBER: _ClassVar[int]
    PIERS_FIELD_NUMBER: _ClassVar[int]
    OMIT_BEARINGS_FIELD_NUMBER: _ClassVar[int]
    CROSS_FRAME_SPACING_M_FIELD_NUMBER: _ClassVar[int]
    ABUTMENT_HEIGHT_M_FIELD_NUMBER: _ClassVar[int]
    GROUND_RELIEF_M_FIELD_NUMBER: _ClassVar[int]
    GROUND_MARGIN_M_FIELD_NUMBER: _ClassVar[int]
    structure_type: StructureType
    span_lengths_m: _containers.RepeatedScalarFieldContainer[float]
    deck_width_m: float
    deck_thickness_m: float
    deck_top_height_m: float
    girder_count: int
    girder_depth_m: float
    girder_spacing_m: float
    piers: _containers.RepeatedCompositeFieldContainer[PierSpec]
    omit_bearings: bool
    cross_frame_spacing_m: float
    abutment_height_m: float
    ground_relief_m: float
    ground_margin_m: float
    def __init__(self, structure_type: _Optional[_Union[StructureType, str]] = ..., span_lengths_m: _Optional[_Iterable[float]] = ..., deck_width_m: _Optional[float] = ..., deck_thickness_m: _Optional[float] = ..., deck_top_height_m: _Optional[float] = ..., girder_count: _Optional[int] = ..., girder_depth_m: _Optional[float] = ..., girder_spacing_m: _Optional[float] = ..., piers: _Optional[_Iterable[_Union[PierSpec, _Mapping]]] = ..., omit_bearings: _Optional[bool] = ..., cross_frame_spacing_m: _Optional[float] = ..., abutment_height_m: _Optional[float] = ..., ground_relief_m: _Optional[float] = ..., ground_margin_m: _Optional[float] = ...) -> None: ...

class ConnectionParameters(_message.Message):
    __slots__ = ("omit_splices", "omit_gussets", "bolt_diameter_mm", "hole_diameter_mm", "plate_thickness_mm", "rows", "columns", "pitch_mm", "gauge_mm", "edge_distance_mm", "bolt_style", "missing_bolt_count", "missing_bolt_ids", "missing_none")
    OMIT_SPLICES_FIELD_NUMBER: _ClassVar[int]
    OMIT_GUSSETS_FIELD_NUMBER: _ClassVar[int]
    BOLT_DIAMETER_MM_FIELD_NUMBER: _ClassVar[int]
    HOLE_DIAMETER_MM_FIELD_NUMBER: _ClassVar[int]
    PLATE_THICKNESS_MM_FIELD_NUMBER: _ClassVar[int]
    ROWS_FIELD_NUMBER: _ClassVar[int]
    COLUMNS_FIELD_NUMBER: _ClassVar[int]
    PITCH_MM_FIELD_NUMBER: _ClassVar[int]
    GAUGE_MM_FIELD_NUMBER: _ClassVar[int]
    EDGE_DISTANCE_MM_FIELD_NUMBER: _ClassVar[int]
    BOLT_STYLE_FIELD_NUMBER: _ClassVar[int]
    MISSING_BOLT_COUNT_FIELD_NUMBER: _ClassVar[int]
    MISSING_BOLT_IDS_FIELD_NUMBER: _ClassVar[int]
    MISSING_NONE_FIELD_NUMBER: _ClassVar[int]
    omit_splices: bool
    omit_gussets: bool
    bolt_diameter_mm: float
    hole_diameter_mm: float
    plate_thickness_mm: float
    rows: int
    columns: int
    pitch_mm: float
    gauge_mm: float
    edge_distance_mm: float
    bolt_style: BoltStyle
    missing_bolt_count: int
    missing_bolt_ids: _containers.RepeatedScalarFieldContainer[str]
    missing_none: bool
    def __init__(self, omit_splices: _Optional[bool] = ..., omit_gussets: _Optional[bool] = ..., bolt_diameter_mm: _Optional[float] = ..., hole_diameter_mm: _Optional[float] = ..., plate_thickness_mm: _Optional[float] = ..., rows: _Optional[int] = ..., columns: _Optional[int] = ..., pitch_mm: _Optional[float] = ..., gauge_mm: _Optional[float] = ..., edge_distance_mm: _Optional[float] = ..., bolt_style: _Optional[_Union[BoltStyle, str]] = ..., missing_bolt_count: _Optional[int] = ..., missing_bolt_ids: _Optional[_Iterable[str]] = ..., missing_none: _Optional[bool] = ...) -> None: ...

class DefectParameters(_message.Message):
    __slots__ = ("classes", "density_per_100m2", "crack_width_min_mm", "crack_width_max_mm", "spall_depth_min_mm", "spall_depth_max_mm", "none")
    CLASSES_FIELD_NUMBER: _ClassVar[int]
    DENSITY_PER_100M2_FIELD_NUMBER: _ClassVar[int]
    CRACK_WIDTH_MIN_MM_FIELD_NUMBER: _ClassVar[int]
    CRACK_WIDTH_MAX_MM_FIELD_NUMBER: _ClassVar[int]
    SPALL_DEPTH_MIN_MM_FIELD_NUMBER: _ClassVar[int]
    SPALL_DEPTH_MAX_MM_FIELD_NUMBER: _ClassVar[int]
    NONE_FIELD_NUMBER: _ClassVar[int]
    classes: _containers.RepeatedScalarFieldContainer[_common_pb2.ObjectClass]
    density_per_100m2: float
    crack_width_min_mm: float
    crack_width_max_mm: float
    spall_depth_min_mm: float
    spall_depth_max_mm: float
    none: bool
    def __init__(self, classes: _Optional[_Iterable[_Union[_common_pb2.ObjectClass, str]]] = ..., density_per_100m2: _Optional[float] = ..., crack_width_min_mm: _Optional[float] = ..., crack_width_max_mm: _Optional[float] = ..., spall_depth_min_mm: _Optional[float] = ..., spall_depth_max_mm: _Optional[float] = ..., none: _Optional[bool] = ...) -> None: ...

class TwinSpec(_message.Message):
    __slots__ = ("preset", "seed", "parameters", "connections", "defects", "georeference")
    PRESET_FIELD_NUMBER: _ClassVar[int]
    SEED_FIELD_NUMBER: _ClassVar[int]
    PARAMETERS_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_FIELD_NUMBER: _ClassVar[int]
    DEFECTS_FIELD_NUMBER: _ClassVar[int]
    GEOREFERENCE_FIELD_NUMBER: _ClassVar[int]
    preset: TwinPreset
    seed: int
    parameters: BridgeParameters
    connections: ConnectionParameters
    defects: DefectParameters
    georeference: _common_pb2.GeoReference
    def __init__(self, preset: _Optional[_Union[TwinPreset, str]] = ..., seed: _Optional[int] = ..., parameters: _Optional[_Union[BridgeParameters, _Mapping]] = ..., connections: _Optional[_Union[ConnectionParameters, _Mapping]] = ..., defects: _Optional[_Union[DefectParameters, _Mapping]] = ..., georeference: _Optional[_Union[_common_pb2.GeoReference, _Mapping]] = ...) -> None: ...

class TwinSource(_message.Message):
    __slots__ = ("spec", "ground_truth")
    SPEC_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_FIELD_NUMBER: _ClassVar[int]
    spec: TwinSpec
    ground_truth: _common_pb2.ArtifactRef
    def __init__(self, spec: _Optional[_Union[TwinSpec, _Mapping]] = ..., ground_truth: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class TwinBolt(_message.Message):
    __slots__ = ("bolt_id", "connection_id", "centre_enu", "axis", "diameter_mm", "hole_diameter_mm", "present", "grid_site")
    BOLT_ID_FIELD_NUMBER: _ClassVar[int]
    CONNECTION_ID_FIELD_NUMBER: _ClassVar[int]
    CENTRE_ENU_FIELD_NUMBER: _ClassVar[int]
    AXIS_FIELD_NUMBER: _ClassVar[int]
    DIAMETER_MM_FIELD_NUMBER: _ClassVar[int]
    HOLE_DIAMETER_MM_FIELD_NUMBER: _ClassVar[int]
    PRESENT_FIELD_NUMBER: _ClassVar[int]
    GRID_SITE_FIELD_NUMBER: _ClassVar[int]
    bolt_id: str
    connection_id: str
    centre_enu: _common_pb2.Vector3
    axis: _common_pb2.Vector3
    diameter_mm: float
    hole_diameter_mm: float
    present: bool
    grid_site: str
    def __init__(self, bolt_id: _Optional[str] = ..., connection_id: _Optional[str] = ..., centre_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., axis: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., diameter_mm: _Optional[float] = ..., hole_diameter_mm: _Optional[float] = ..., present: _Optional[bool] = ..., grid_site: _Optional[str] = ...) -> None: ...

class TwinSummary(_message.Message):
    __slots__ = ("resolved_spec", "elements", "bolt_count", "missing_bolts", "connections", "defect_counts", "bounds", "geometry", "triangle_count")
    RESOLVED_SPEC_FIELD_NUMBER: _ClassVar[int]
    ELEMENTS_FIELD_NUMBER: _ClassVar[int]
    BOLT_COUNT_FIELD_NUMBER: _ClassVar[int]
    MISSING_BOLTS_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_FIELD_NUMBER: _ClassVar[int]
    DEFECT_COUNTS_FIELD_NUMBER: _ClassVar[int]
    BOUNDS_FIELD_NUMBER: _ClassVar[int]
    GEOMETRY_FIELD_NUMBER: _ClassVar[int]
    TRIANGLE_COUNT_FIELD_NUMBER: _ClassVar[int]
    resolved_spec: TwinSpec
    elements: _containers.RepeatedCompositeFieldContainer[_domain_pb2.BridgeElement]
    bolt_count: int
    missing_bolts: _containers.RepeatedCompositeFieldContainer[TwinBolt]
    connections: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ConnectionRegion]
    defect_counts: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ObjectClassCount]
    bounds: _common_pb2.BoundingBox3D
    geometry: _domain_pb2.BridgeGeometry
    triangle_count: int
    def __init__(self, resolved_spec: _Optional[_Union[TwinSpec, _Mapping]] = ..., elements: _Optional[_Iterable[_Union[_domain_pb2.BridgeElement, _Mapping]]] = ..., bolt_count: _Optional[int] = ..., missing_bolts: _Optional[_Iterable[_Union[TwinBolt, _Mapping]]] = ..., connections: _Optional[_Iterable[_Union[_domain_pb2.ConnectionRegion, _Mapping]]] = ..., defect_counts: _Optional[_Iterable[_Union[_domain_pb2.ObjectClassCount, _Mapping]]] = ..., bounds: _Optional[_Union[_common_pb2.BoundingBox3D, _Mapping]] = ..., geometry: _Optional[_Union[_domain_pb2.BridgeGeometry, _Mapping]] = ..., triangle_count: _Optional[int] = ...) -> None: ...

class GenerateTwinRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "spec", "bake_textures")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    SPEC_FIELD_NUMBER: _ClassVar[int]
    BAKE_TEXTURES_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    spec: TwinSpec
    bake_textures: bool
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., spec: _Optional[_Union[TwinSpec, _Mapping]] = ..., bake_textures: _Optional[bool] = ...) -> None: ...

class GenerateTwinResponse(_message.Message):
    __slots__ = ("summary", "ground_truth", "mesh_ply", "mesh_gltf", "mesh_textured", "preview_png")
    SUMMARY_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_FIELD_NUMBER: _ClassVar[int]
    MESH_PLY_FIELD_NUMBER: _ClassVar[int]
    MESH_GLTF_FIELD_NUMBER: _ClassVar[int]
    MESH_TEXTURED_FIELD_NUMBER: _ClassVar[int]
    PREVIEW_PNG_FIELD_NUMBER: _ClassVar[int]
    summary: TwinSummary
    ground_truth: _common_pb2.ArtifactRef
    mesh_ply: _common_pb2.ArtifactRef
    mesh_gltf: _common_pb2.ArtifactRef
    mesh_textured: _common_pb2.ArtifactRef
    preview_png: _common_pb2.ArtifactRef
    def __init__(self, summary: _Optional[_Union[TwinSummary, _Mapping]] = ..., ground_truth: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., mesh_ply: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., mesh_gltf: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., mesh_textured: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., preview_png: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class GenerateTwinMetadata(_message.Message):
    __slots__ = ("info", "elements_built", "defects_placed")
    INFO_FIELD_NUMBER: _ClassVar[int]
    ELEMENTS_BUILT_FIELD_NUMBER: _ClassVar[int]
    DEFECTS_PLACED_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    elements_built: int
    defects_placed: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., elements_built: _Optional[int] = ..., defects_placed: _Optional[int] = ...) -> None: ...

class SimulateCaptureOptions(_message.Message):
    __slots__ = ("camera", "width_px", "height_px", "disable_distortion", "exposure_compensation_ev", "noise_sigma", "disable_noise", "motion_blur_px", "gps_horizontal_sigma_m", "gps_vertical_sigma_m", "capture_start_time", "capture_interval", "disable_shadows", "samples_per_pixel", "jpeg_quality", "write_depth_maps", "write_masks", "min_visible_fraction", "min_visible_pixels", "workers", "plan_share")
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    WIDTH_PX_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_PX_FIELD_NUMBER: _ClassVar[int]
    DISABLE_DISTORTION_FIELD_NUMBER: _ClassVar[int]
    EXPOSURE_COMPENSATION_EV_FIELD_NUMBER: _ClassVar[int]
    NOISE_SIGMA_FIELD_NUMBER: _ClassVar[int]
    DISABLE_NOISE_FIELD_NUMBER: _ClassVar[int]
    MOTION_BLUR_PX_FIELD_NUMBER: _ClassVar[int]
    GPS_HORIZONTAL_SIGMA_M_FIELD_NUMBER: _ClassVar[int]
    GPS_VERTICAL_SIGMA_M_FIELD_NUMBER: _ClassVar[int]
    CAPTURE_START_TIME_FIELD_NUMBER: _ClassVar[int]
    CAPTURE_INTERVAL_FIELD_NUMBER: _ClassVar[int]
    DISABLE_SHADOWS_FIELD_NUMBER: _ClassVar[int]
    SAMPLES_PER_PIXEL_FIELD_NUMBER: _ClassVar[int]
    JPEG_QUALITY_FIELD_NUMBER: _ClassVar[int]
    WRITE_DEPTH_MAPS_FIELD_NUMBER: _ClassVar[int]
    WRITE_MASKS_FIELD_NUMBER: _ClassVar[int]
    MIN_VISIBLE_FRACTION_FIELD_NUMBER: _ClassVar[int]
    MIN_VISIBLE_PIXELS_FIELD_NUMBER: _ClassVar[int]
    WORKERS_FIELD_NUMBER: _ClassVar[int]
    PLAN_SHARE_FIELD_NUMBER: _ClassVar[int]
    camera: _common_pb2.Camera
    width_px: int
    height_px: int
    disable_distortion: bool
    exposure_compensation_ev: float
    noise_sigma: float
    disable_noise: bool
    motion_blur_px: float
    gps_horizontal_sigma_m: float
    gps_vertical_sigma_m: float
    capture_start_time: _timestamp_pb2.Timestamp
    capture_interval: _duration_pb2.Duration
    disable_shadows: bool
    samples_per_pixel: int
    jpeg_quality: int
    write_depth_maps: bool
    write_masks: bool
    min_visible_fraction: float
    min_visible_pixels: int
    workers: int
    plan_share: PlanShare
    def __init__(self, camera: _Optional[_Union[_common_pb2.Camera, _Mapping]] = ..., width_px: _Optional[int] = ..., height_px: _Optional[int] = ..., disable_distortion: _Optional[bool] = ..., exposure_compensation_ev: _Optional[float] = ..., noise_sigma: _Optional[float] = ..., disable_noise: _Optional[bool] = ..., motion_blur_px: _Optional[float] = ..., gps_horizontal_sigma_m: _Optional[float] = ..., gps_vertical_sigma_m: _Optional[float] = ..., capture_start_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., capture_interval: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., disable_shadows: _Optional[bool] = ..., samples_per_pixel: _Optional[int] = ..., jpeg_quality: _Optional[int] = ..., write_depth_maps: _Optional[bool] = ..., write_masks: _Optional[bool] = ..., min_visible_fraction: _Optional[float] = ..., min_visible_pixels: _Optional[int] = ..., workers: _Optional[int] = ..., plan_share: _Optional[_Union[PlanShare, _Mapping]] = ...) -> None: ...

class PlanShare(_message.Message):
    __slots__ = ("span_numbers", "mission_ids", "span_margin_m", "surfaces")
    SPAN_NUMBERS_FIELD_NUMBER: _ClassVar[int]
    MISSION_IDS_FIELD_NUMBER: _ClassVar[int]
    SPAN_MARGIN_M_FIELD_NUMBER: _ClassVar[int]
    SURFACES_FIELD_NUMBER: _ClassVar[int]
    span_numbers: _containers.RepeatedScalarFieldContainer[int]
    mission_ids: _containers.RepeatedScalarFieldContainer[str]
    span_margin_m: float
    surfaces: _containers.RepeatedScalarFieldContainer[_domain_pb2.CaptureSurface]
    def __init__(self, span_numbers: _Optional[_Iterable[int]] = ..., mission_ids: _Optional[_Iterable[str]] = ..., span_margin_m: _Optional[float] = ..., surfaces: _Optional[_Iterable[_Union[_domain_pb2.CaptureSurface, str]]] = ...) -> None: ...

class SimulateCaptureRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "twin", "flight_plan", "flight_plan_artifact", "viewpoint_list", "options")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    TWIN_FIELD_NUMBER: _ClassVar[int]
    FLIGHT_PLAN_FIELD_NUMBER: _ClassVar[int]
    FLIGHT_PLAN_ARTIFACT_FIELD_NUMBER: _ClassVar[int]
    VIEWPOINT_LIST_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    twin: TwinSource
    flight_plan: _domain_pb2.FlightPlan
    flight_plan_artifact: _common_pb2.ArtifactRef
    viewpoint_list: _domain_pb2.ViewpointList
    options: SimulateCaptureOptions
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., twin: _Optional[_Union[TwinSource, _Mapping]] = ..., flight_plan: _Optional[_Union[_domain_pb2.FlightPlan, _Mapping]] = ..., flight_plan_artifact: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., viewpoint_list: _Optional[_Union[_domain_pb2.ViewpointList, _Mapping]] = ..., options: _Optional[_Union[SimulateCaptureOptions, _Mapping]] = ...) -> None: ...

class GroundTruthLabel(_message.Message):
    __slots__ = ("object_id", "object_class", "box", "visible_fraction", "visible_pixels", "mask_index", "element_id")
    OBJECT_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    BOX_FIELD_NUMBER: _ClassVar[int]
    VISIBLE_FRACTION_FIELD_NUMBER: _ClassVar[int]
    VISIBLE_PIXELS_FIELD_NUMBER: _ClassVar[int]
    MASK_INDEX_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    object_id: str
    object_class: _common_pb2.ObjectClass
    box: _common_pb2.BoundingBox2D
    visible_fraction: float
    visible_pixels: int
    mask_index: int
    element_id: str
    def __init__(self, object_id: _Optional[str] = ..., object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., box: _Optional[_Union[_common_pb2.BoundingBox2D, _Mapping]] = ..., visible_fraction: _Optional[float] = ..., visible_pixels: _Optional[int] = ..., mask_index: _Optional[int] = ..., element_id: _Optional[str] = ...) -> None: ...

class SimulatedImage(_message.Message):
    __slots__ = ("view", "depth_map", "instance_mask", "labels", "viewpoint_id")
    VIEW_FIELD_NUMBER: _ClassVar[int]
    DEPTH_MAP_FIELD_NUMBER: _ClassVar[int]
    INSTANCE_MASK_FIELD_NUMBER: _ClassVar[int]
    LABELS_FIELD_NUMBER: _ClassVar[int]
    VIEWPOINT_ID_FIELD_NUMBER: _ClassVar[int]
    view: _common_pb2.ImageView
    depth_map: _common_pb2.ArtifactRef
    instance_mask: _common_pb2.ArtifactRef
    labels: _containers.RepeatedCompositeFieldContainer[GroundTruthLabel]
    viewpoint_id: str
    def __init__(self, view: _Optional[_Union[_common_pb2.ImageView, _Mapping]] = ..., depth_map: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., instance_mask: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., labels: _Optional[_Iterable[_Union[GroundTruthLabel, _Mapping]]] = ..., viewpoint_id: _Optional[str] = ...) -> None: ...

class SimulateCaptureResponse(_message.Message):
    __slots__ = ("images", "camera", "cameras_ground_truth", "labels_coco", "manifest", "label_counts", "frames_per_second", "rays_per_second", "render_duration")
    IMAGES_FIELD_NUMBER: _ClassVar[int]
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_GROUND_TRUTH_FIELD_NUMBER: _ClassVar[int]
    LABELS_COCO_FIELD_NUMBER: _ClassVar[int]
    MANIFEST_FIELD_NUMBER: _ClassVar[int]
    LABEL_COUNTS_FIELD_NUMBER: _ClassVar[int]
    FRAMES_PER_SECOND_FIELD_NUMBER: _ClassVar[int]
    RAYS_PER_SECOND_FIELD_NUMBER: _ClassVar[int]
    RENDER_DURATION_FIELD_NUMBER: _ClassVar[int]
    images: _containers.RepeatedCompositeFieldContainer[SimulatedImage]
    camera: _common_pb2.Camera
    cameras_ground_truth: _common_pb2.ArtifactRef
    labels_coco: _common_pb2.ArtifactRef
    manifest: _common_pb2.ArtifactRef
    label_counts: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ObjectClassCount]
    frames_per_second: float
    rays_per_second: float
    render_duration: _duration_pb2.Duration
    def __init__(self, images: _Optional[_Iterable[_Union[SimulatedImage, _Mapping]]] = ..., camera: _Optional[_Union[_common_pb2.Camera, _Mapping]] = ..., cameras_ground_truth: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., labels_coco: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., manifest: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., label_counts: _Optional[_Iterable[_Union[_domain_pb2.ObjectClassCount, _Mapping]]] = ..., frames_per_second: _Optional[float] = ..., rays_per_second: _Optional[float] = ..., render_duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ...) -> None: ...

class SimulateCaptureMetadata(_message.Message):
    __slots__ = ("info", "images_rendered", "images_total", "frames_per_second")
    INFO_FIELD_NUMBER: _ClassVar[int]
    IMAGES_RENDERED_FIELD_NUMBER: _ClassVar[int]
    IMAGES_TOTAL_FIELD_NUMBER: _ClassVar[int]
    FRAMES_PER_SECOND_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    images_rendered: int
    images_total: int
    frames_per_second: float
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., images_rendered: _Optional[int] = ..., images_total: _Optional[int] = ..., frames_per_second: _Optional[float] = ...) -> None: ...

class PriorModel(_message.Message):
    __slots__ = ("twin", "mesh", "block_model_geometry")
    TWIN_FIELD_NUMBER: _ClassVar[int]
    MESH_FIELD_NUMBER: _ClassVar[int]
    BLOCK_MODEL_GEOMETRY_FIELD_NUMBER: _ClassVar[int]
    twin: TwinSource
    mesh: _common_pb2.ArtifactRef
    block_model_geometry: _domain_pb2.BridgeGeometry
    def __init__(self, twin: _Optional[_Union[TwinSource, _Mapping]] = ..., mesh: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., block_model_geometry: _Optional[_Union[_domain_pb2.BridgeGeometry, _Mapping]] = ...) -> None: ...

class QualityThresholds(_message.Message):
    __slots__ = ("visibility_acceptable_min_observations", "visibility_satisfactory_min_observations", "resolution_satisfactory_max_mm_per_px", "resolution_acceptable_max_mm_per_px", "orientation_satisfactory_max_deg", "orientation_acceptable_max_deg")
    VISIBILITY_ACCEPTABLE_MIN_OBSERVATIONS_FIELD_NUMBER: _ClassVar[int]
    VISIBILITY_SATISFACTORY_MIN_OBSERVATIONS_FIELD_NUMBER: _ClassVar[int]
    RESOLUTION_SATISFACTORY_MAX_MM_PER_PX_FIELD_NUMBER: _ClassVar[int]
    RESOLUTION_ACCEPTABLE_MAX_MM_PER_PX_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_SATISFACTORY_MAX_DEG_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_ACCEPTABLE_MAX_DEG_FIELD_NUMBER: _ClassVar[int]
    visibility_acceptable_min_observations: int
    visibility_satisfactory_min_observations: int
    resolution_satisfactory_max_mm_per_px: float
    resolution_acceptable_max_mm_per_px: float
    orientation_satisfactory_max_deg: float
    orientation_acceptable_max_deg: float
    def __init__(self, visibility_acceptable_min_observations: _Optional[int] = ..., visibility_satisfactory_min_observations: _Optional[int] = ..., resolution_satisfactory_max_mm_per_px: _Optional[float] = ..., resolution_acceptable_max_mm_per_px: _Optional[float] = ..., orientation_satisfactory_max_deg: _Optional[float] = ..., orientation_acceptable_max_deg: _Optional[float] = ...) -> None: ...

class EvaluatePlanOptions(_message.Message):
    __slots__ = ("element_split", "target_element_count", "thresholds", "min_visible_pixels", "region_of_interest", "excluded_element_ids", "ray_grid_columns", "full_resolution", "max_depth_m", "skip_renders", "workers")
    ELEMENT_SPLIT_FIELD_NUMBER: _ClassVar[int]
    TARGET_ELEMENT_COUNT_FIELD_NUMBER: _ClassVar[int]
    THRESHOLDS_FIELD_NUMBER: _ClassVar[int]
    MIN_VISIBLE_PIXELS_FIELD_NUMBER: _ClassVar[int]
    REGION_OF_INTEREST_FIELD_NUMBER: _ClassVar[int]
    EXCLUDED_ELEMENT_IDS_FIELD_NUMBER: _ClassVar[int]
    RAY_GRID_COLUMNS_FIELD_NUMBER: _ClassVar[int]
    FULL_RESOLUTION_FIELD_NUMBER: _ClassVar[int]
    MAX_DEPTH_M_FIELD_NUMBER: _ClassVar[int]
    SKIP_RENDERS_FIELD_NUMBER: _ClassVar[int]
    WORKERS_FIELD_NUMBER: _ClassVar[int]
    element_split: ElementSplit
    target_element_count: int
    thresholds: QualityThresholds
    min_visible_pixels: int
    region_of_interest: _common_pb2.GeoPolygon
    excluded_element_ids: _containers.RepeatedScalarFieldContainer[str]
    ray_grid_columns: int
    full_resolution: bool
    max_depth_m: float
    skip_renders: bool
    workers: int
    def __init__(self, element_split: _Optional[_Union[ElementSplit, str]] = ..., target_element_count: _Optional[int] = ..., thresholds: _Optional[_Union[QualityThresholds, _Mapping]] = ..., min_visible_pixels: _Optional[int] = ..., region_of_interest: _Optional[_Union[_common_pb2.GeoPolygon, _Mapping]] = ..., excluded_element_ids: _Optional[_Iterable[str]] = ..., ray_grid_columns: _Optional[int] = ..., full_resolution: _Optional[bool] = ..., max_depth_m: _Optional[float] = ..., skip_renders: _Optional[bool] = ..., workers: _Optional[int] = ...) -> None: ...

class EvaluatePlanRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "flight_plan", "flight_plan_artifact", "viewpoint_list", "prior_model", "options")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    FLIGHT_PLAN_FIELD_NUMBER: _ClassVar[int]
    FLIGHT_PLAN_ARTIFACT_FIELD_NUMBER: _ClassVar[int]
    VIEWPOINT_LIST_FIELD_NUMBER: _ClassVar[int]
    PRIOR_MODEL_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    flight_plan: _domain_pb2.FlightPlan
    flight_plan_artifact: _common_pb2.ArtifactRef
    viewpoint_list: _domain_pb2.ViewpointList
    prior_model: PriorModel
    options: EvaluatePlanOptions
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., flight_plan: _Optional[_Union[_domain_pb2.FlightPlan, _Mapping]] = ..., flight_plan_artifact: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., viewpoint_list: _Optional[_Union[_domain_pb2.ViewpointList, _Mapping]] = ..., prior_model: _Optional[_Union[PriorModel, _Mapping]] = ..., options: _Optional[_Union[EvaluatePlanOptions, _Mapping]] = ...) -> None: ...

class ElementEvaluation(_message.Message):
    __slots__ = ("element_id", "component_type", "in_region_of_interest", "area_m2", "centroid_enu", "normal_enu", "observations", "visible_pixels", "best_resolution_mm_per_px", "best_resolution_frame", "best_resolution_depth_m", "best_orientation_deg", "best_orientation_frame", "visibility_class", "resolution_class", "orientation_class")
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    COMPONENT_TYPE_FIELD_NUMBER: _ClassVar[int]
    IN_REGION_OF_INTEREST_FIELD_NUMBER: _ClassVar[int]
    AREA_M2_FIELD_NUMBER: _ClassVar[int]
    CENTROID_ENU_FIELD_NUMBER: _ClassVar[int]
    NORMAL_ENU_FIELD_NUMBER: _ClassVar[int]
    OBSERVATIONS_FIELD_NUMBER: _ClassVar[int]
    VISIBLE_PIXELS_FIELD_NUMBER: _ClassVar[int]
    BEST_RESOLUTION_MM_PER_PX_FIELD_NUMBER: _ClassVar[int]
    BEST_RESOLUTION_FRAME_FIELD_NUMBER: _ClassVar[int]
    BEST_RESOLUTION_DEPTH_M_FIELD_NUMBER: _ClassVar[int]
    BEST_ORIENTATION_DEG_FIELD_NUMBER: _ClassVar[int]
    BEST_ORIENTATION_FRAME_FIELD_NUMBER: _ClassVar[int]
    VISIBILITY_CLASS_FIELD_NUMBER: _ClassVar[int]
    RESOLUTION_CLASS_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_CLASS_FIELD_NUMBER: _ClassVar[int]
    element_id: str
    component_type: _domain_pb2.ComponentType
    in_region_of_interest: bool
    area_m2: float
    centroid_enu: _common_pb2.Vector3
    normal_enu: _common_pb2.Vector3
    observations: int
    visible_pixels: int
    best_resolution_mm_per_px: float
    best_resolution_frame: str
    best_resolution_depth_m: float
    best_orientation_deg: float
    best_orientation_frame: str
    visibility_class: QualityClass
    resolution_class: QualityClass
    orientation_class: QualityClass
    def __init__(self, element_id: _Optional[str] = ..., component_type: _Optional[_Union[_domain_pb2.ComponentType, str]] = ..., in_region_of_interest: _Optional[bool] = ..., area_m2: _Optional[float] = ..., centroid_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., normal_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., observations: _Optional[int] = ..., visible_pixels: _Optional[int] = ..., best_resolution_mm_per_px: _Optional[float] = ..., best_resolution_frame: _Optional[str] = ..., best_resolution_depth_m: _Optional[float] = ..., best_orientation_deg: _Optional[float] = ..., best_orientation_frame: _Optional[str] = ..., visibility_class: _Optional[_Union[QualityClass, str]] = ..., resolution_class: _Optional[_Union[QualityClass, str]] = ..., orientation_class: _Optional[_Union[QualityClass, str]] = ...) -> None: ...

class QualityClassCount(_message.Message):
    __slots__ = ("quality_class", "count", "percent")
    QUALITY_CLASS_FIELD_NUMBER: _ClassVar[int]
    COUNT_FIELD_NUMBER: _ClassVar[int]
    PERCENT_FIELD_NUMBER: _ClassVar[int]
    quality_class: QualityClass
    count: int
    percent: float
    def __init__(self, quality_class: _Optional[_Union[QualityClass, str]] = ..., count: _Optional[int] = ..., percent: _Optional[float] = ...) -> None: ...

class MetricSummary(_message.Message):
    __slots__ = ("metric", "element_count", "classes")
    METRIC_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_COUNT_FIELD_NUMBER: _ClassVar[int]
    CLASSES_FIELD_NUMBER: _ClassVar[int]
    metric: QualityMetric
    element_count: int
    classes: _containers.RepeatedCompositeFieldContainer[QualityClassCount]
    def __init__(self, metric: _Optional[_Union[QualityMetric, str]] = ..., element_count: _Optional[int] = ..., classes: _Optional[_Iterable[_Union[QualityClassCount, _Mapping]]] = ...) -> None: ...

class EvaluationSummary(_message.Message):
    __slots__ = ("element_count", "region_of_interest_element_count", "metrics", "frame_count", "all_satisfactory")
    ELEMENT_COUNT_FIELD_NUMBER: _ClassVar[int]
    REGION_OF_INTEREST_ELEMENT_COUNT_FIELD_NUMBER: _ClassVar[int]
    METRICS_FIELD_NUMBER: _ClassVar[int]
    FRAME_COUNT_FIELD_NUMBER: _ClassVar[int]
    ALL_SATISFACTORY_FIELD_NUMBER: _ClassVar[int]
    element_count: int
    region_of_interest_element_count: int
    metrics: _containers.RepeatedCompositeFieldContainer[MetricSummary]
    frame_count: int
    all_satisfactory: bool
    def __init__(self, element_count: _Optional[int] = ..., region_of_interest_element_count: _Optional[int] = ..., metrics: _Optional[_Iterable[_Union[MetricSummary, _Mapping]]] = ..., frame_count: _Optional[int] = ..., all_satisfactory: _Optional[bool] = ...) -> None: ...

class MetricRenders(_message.Message):
    __slots__ = ("metric", "mesh_ply", "mesh_gltf", "render_png")
    METRIC_FIELD_NUMBER: _ClassVar[int]
    MESH_PLY_FIELD_NUMBER: _ClassVar[int]
    MESH_GLTF_FIELD_NUMBER: _ClassVar[int]
    RENDER_PNG_FIELD_NUMBER: _ClassVar[int]
    metric: QualityMetric
    mesh_ply: _common_pb2.ArtifactRef
    mesh_gltf: _common_pb2.ArtifactRef
    render_png: _common_pb2.ArtifactRef
    def __init__(self, metric: _Optional[_Union[QualityMetric, str]] = ..., mesh_ply: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., mesh_gltf: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., render_png: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class EvaluatePlanResponse(_message.Message):
    __slots__ = ("elements", "summary", "renders", "evaluation_json", "elements_csv", "elements_mesh", "rays_cast", "evaluation_duration", "connectivity")
    ELEMENTS_FIELD_NUMBER: _ClassVar[int]
    SUMMARY_FIELD_NUMBER: _ClassVar[int]
    RENDERS_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_JSON_FIELD_NUMBER: _ClassVar[int]
    ELEMENTS_CSV_FIELD_NUMBER: _ClassVar[int]
    ELEMENTS_MESH_FIELD_NUMBER: _ClassVar[int]
    RAYS_CAST_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_DURATION_FIELD_NUMBER: _ClassVar[int]
    CONNECTIVITY_FIELD_NUMBER: _ClassVar[int]
    elements: _containers.RepeatedCompositeFieldContainer[ElementEvaluation]
    summary: EvaluationSummary
    renders: _containers.RepeatedCompositeFieldContainer[MetricRenders]
    evaluation_json: _common_pb2.ArtifactRef
    elements_csv: _common_pb2.ArtifactRef
    elements_mesh: _common_pb2.ArtifactRef
    rays_cast: int
    evaluation_duration: _duration_pb2.Duration
    connectivity: _containers.RepeatedCompositeFieldContainer[ConnectivityLink]
    def __init__(self, elements: _Optional[_Iterable[_Union[ElementEvaluation, _Mapping]]] = ..., summary: _Optional[_Union[EvaluationSummary, _Mapping]] = ..., renders: _Optional[_Iterable[_Union[MetricRenders, _Mapping]]] = ..., evaluation_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., elements_csv: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., elements_mesh: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., rays_cast: _Optional[int] = ..., evaluation_duration: _Optional[_Union[datetime.timedelta, _duration_pb2.Duration, _Mapping]] = ..., connectivity: _Optional[_Iterable[_Union[ConnectivityLink, _Mapping]]] = ...) -> None: ...

class ConnectivityLink(_message.Message):
    __slots__ = ("kind", "group_a", "group_b", "shared_area_m2", "smaller_area_m2", "shared_percent", "frame_pairs")
    KIND_FIELD_NUMBER: _ClassVar[int]
    GROUP_A_FIELD_NUMBER: _ClassVar[int]
    GROUP_B_FIELD_NUMBER: _ClassVar[int]
    SHARED_AREA_M2_FIELD_NUMBER: _ClassVar[int]
    SMALLER_AREA_M2_FIELD_NUMBER: _ClassVar[int]
    SHARED_PERCENT_FIELD_NUMBER: _ClassVar[int]
    FRAME_PAIRS_FIELD_NUMBER: _ClassVar[int]
    kind: LinkKind
    group_a: str
    group_b: str
    shared_area_m2: float
    smaller_area_m2: float
    shared_percent: float
    frame_pairs: int
    def __init__(self, kind: _Optional[_Union[LinkKind, str]] = ..., group_a: _Optional[str] = ..., group_b: _Optional[str] = ..., shared_area_m2: _Optional[float] = ..., smaller_area_m2: _Optional[float] = ..., shared_percent: _Optional[float] = ..., frame_pairs: _Optional[int] = ...) -> None: ...

class EvaluatePlanMetadata(_message.Message):
    __slots__ = ("info", "frames_done", "frames_total", "element_count")
    INFO_FIELD_NUMBER: _ClassVar[int]
    FRAMES_DONE_FIELD_NUMBER: _ClassVar[int]
    FRAMES_TOTAL_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_COUNT_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    frames_done: int
    frames_total: int
    element_count: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., frames_done: _Optional[int] = ..., frames_total: _Optional[int] = ..., element_count: _Optional[int] = ...) -> None: ...

class GenerateDatasetOptions(_message.Message):
    __slots__ = ("width_px", "height_px", "image_count", "bridge_count", "label_formats", "camera", "capture", "prefix", "write_archive")
    WIDTH_PX_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_PX_FIELD_NUMBER: _ClassVar[int]
    IMAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    BRIDGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    LABEL_FORMATS_FIELD_NUMBER: _ClassVar[int]
    CAMERA_FIELD_NUMBER: _ClassVar[int]
    CAPTURE_FIELD_NUMBER: _ClassVar[int]
    PREFIX_FIELD_NUMBER: _ClassVar[int]
    WRITE_ARCHIVE_FIELD_NUMBER: _ClassVar[int]
    width_px: int
    height_px: int
    image_count: int
    bridge_count: int
    label_formats: _containers.RepeatedScalarFieldContainer[LabelFormat]
    camera: _common_pb2.Camera
    capture: SimulateCaptureOptions
    prefix: str
    write_archive: bool
    def __init__(self, width_px: _Optional[int] = ..., height_px: _Optional[int] = ..., image_count: _Optional[int] = ..., bridge_count: _Optional[int] = ..., label_formats: _Optional[_Iterable[_Union[LabelFormat, str]]] = ..., camera: _Optional[_Union[_common_pb2.Camera, _Mapping]] = ..., capture: _Optional[_Union[SimulateCaptureOptions, _Mapping]] = ..., prefix: _Optional[str] = ..., write_archive: _Optional[bool] = ...) -> None: ...

class GenerateDatasetRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "dataset", "seed", "options")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    DATASET_FIELD_NUMBER: _ClassVar[int]
    SEED_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    dataset: DatasetName
    seed: int
    options: GenerateDatasetOptions
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., dataset: _Optional[_Union[DatasetName, str]] = ..., seed: _Optional[int] = ..., options: _Optional[_Union[GenerateDatasetOptions, _Mapping]] = ...) -> None: ...

class GenerateDatasetResponse(_message.Message):
    __slots__ = ("dataset", "seed", "bucket", "prefix", "image_count", "instance_counts", "manifest", "coco_annotations", "yolo_data_yaml", "twin_ground_truths", "cameras_ground_truth", "archive")
    DATASET_FIELD_NUMBER: _ClassVar[int]
    SEED_FIELD_NUMBER: _ClassVar[int]
    BUCKET_FIELD_NUMBER: _ClassVar[int]
    PREFIX_FIELD_NUMBER: _ClassVar[int]
    IMAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    INSTANCE_COUNTS_FIELD_NUMBER: _ClassVar[int]
    MANIFEST_FIELD_NUMBER: _ClassVar[int]
    COCO_ANNOTATIONS_FIELD_NUMBER: _ClassVar[int]
    YOLO_DATA_YAML_FIELD_NUMBER: _ClassVar[int]
    TWIN_GROUND_TRUTHS_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_GROUND_TRUTH_FIELD_NUMBER: _ClassVar[int]
    ARCHIVE_FIELD_NUMBER: _ClassVar[int]
    dataset: DatasetName
    seed: int
    bucket: str
    prefix: str
    image_count: int
    instance_counts: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ObjectClassCount]
    manifest: _common_pb2.ArtifactRef
    coco_annotations: _common_pb2.ArtifactRef
    yolo_data_yaml: _common_pb2.ArtifactRef
    twin_ground_truths: _containers.RepeatedCompositeFieldContainer[_common_pb2.ArtifactRef]
    cameras_ground_truth: _common_pb2.ArtifactRef
    archive: _common_pb2.ArtifactRef
    def __init__(self, dataset: _Optional[_Union[DatasetName, str]] = ..., seed: _Optional[int] = ..., bucket: _Optional[str] = ..., prefix: _Optional[str] = ..., image_count: _Optional[int] = ..., instance_counts: _Optional[_Iterable[_Union[_domain_pb2.ObjectClassCount, _Mapping]]] = ..., manifest: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., coco_annotations: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., yolo_data_yaml: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., twin_ground_truths: _Optional[_Iterable[_Union[_common_pb2.ArtifactRef, _Mapping]]] = ..., cameras_ground_truth: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., archive: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class GenerateDatasetMetadata(_message.Message):
    __slots__ = ("info", "images_done", "images_total", "bridges_done")
    INFO_FIELD_NUMBER: _ClassVar[int]
    IMAGES_DONE_FIELD_NUMBER: _ClassVar[int]
    IMAGES_TOTAL_FIELD_NUMBER: _ClassVar[int]
    BRIDGES_DONE_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    images_done: int
    images_total: int
    bridges_done: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., images_done: _Optional[int] = ..., images_total: _Optional[int] = ..., bridges_done: _Optional[int] = ...) -> None: ...

class SamplePointCloudOptions(_message.Message):
    __slots__ = ("point_spacing_mm", "target_point_count", "noise_sigma_mm", "disable_noise", "outlier_fraction", "disable_outliers", "min_views", "max_view_angle_deg", "max_view_distance_m", "crop", "element_ids", "disable_color")
    POINT_SPACING_MM_FIELD_NUMBER: _ClassVar[int]
    TARGET_POINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    NOISE_SIGMA_MM_FIELD_NUMBER: _ClassVar[int]
    DISABLE_NOISE_FIELD_NUMBER: _ClassVar[int]
    OUTLIER_FRACTION_FIELD_NUMBER: _ClassVar[int]
    DISABLE_OUTLIERS_FIELD_NUMBER: _ClassVar[int]
    MIN_VIEWS_FIELD_NUMBER: _ClassVar[int]
    MAX_VIEW_ANGLE_DEG_FIELD_NUMBER: _ClassVar[int]
    MAX_VIEW_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    CROP_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_IDS_FIELD_NUMBER: _ClassVar[int]
    DISABLE_COLOR_FIELD_NUMBER: _ClassVar[int]
    point_spacing_mm: float
    target_point_count: int
    noise_sigma_mm: float
    disable_noise: bool
    outlier_fraction: float
    disable_outliers: bool
    min_views: int
    max_view_angle_deg: float
    max_view_distance_m: float
    crop: _common_pb2.BoundingBox3D
    element_ids: _containers.RepeatedScalarFieldContainer[str]
    disable_color: bool
    def __init__(self, point_spacing_mm: _Optional[float] = ..., target_point_count: _Optional[int] = ..., noise_sigma_mm: _Optional[float] = ..., disable_noise: _Optional[bool] = ..., outlier_fraction: _Optional[float] = ..., disable_outliers: _Optional[bool] = ..., min_views: _Optional[int] = ..., max_view_angle_deg: _Optional[float] = ..., max_view_distance_m: _Optional[float] = ..., crop: _Optional[_Union[_common_pb2.BoundingBox3D, _Mapping]] = ..., element_ids: _Optional[_Iterable[str]] = ..., disable_color: _Optional[bool] = ...) -> None: ...

class SamplePointCloudRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "twin", "flight_plan", "viewpoint_list", "cameras", "options")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    TWIN_FIELD_NUMBER: _ClassVar[int]
    FLIGHT_PLAN_FIELD_NUMBER: _ClassVar[int]
    VIEWPOINT_LIST_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    twin: TwinSource
    flight_plan: _domain_pb2.FlightPlan
    viewpoint_list: _domain_pb2.ViewpointList
    cameras: _common_pb2.ArtifactRef
    options: SamplePointCloudOptions
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., twin: _Optional[_Union[TwinSource, _Mapping]] = ..., flight_plan: _Optional[_Union[_domain_pb2.FlightPlan, _Mapping]] = ..., viewpoint_list: _Optional[_Union[_domain_pb2.ViewpointList, _Mapping]] = ..., cameras: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., options: _Optional[_Union[SamplePointCloudOptions, _Mapping]] = ...) -> None: ...

class SamplePointCloudResponse(_message.Message):
    __slots__ = ("point_cloud", "labels", "point_count", "outlier_count", "bounds", "connections", "mean_spacing_mm")
    POINT_CLOUD_FIELD_NUMBER: _ClassVar[int]
    LABELS_FIELD_NUMBER: _ClassVar[int]
    POINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    OUTLIER_COUNT_FIELD_NUMBER: _ClassVar[int]
    BOUNDS_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_FIELD_NUMBER: _ClassVar[int]
    MEAN_SPACING_MM_FIELD_NUMBER: _ClassVar[int]
    point_cloud: _common_pb2.ArtifactRef
    labels: _common_pb2.ArtifactRef
    point_count: int
    outlier_count: int
    bounds: _common_pb2.BoundingBox3D
    connections: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ConnectionRegion]
    mean_spacing_mm: float
    def __init__(self, point_cloud: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., labels: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., point_count: _Optional[int] = ..., outlier_count: _Optional[int] = ..., bounds: _Optional[_Union[_common_pb2.BoundingBox3D, _Mapping]] = ..., connections: _Optional[_Iterable[_Union[_domain_pb2.ConnectionRegion, _Mapping]]] = ..., mean_spacing_mm: _Optional[float] = ...) -> None: ...

class SamplePointCloudMetadata(_message.Message):
    __slots__ = ("info", "points_sampled", "cameras_done")
    INFO_FIELD_NUMBER: _ClassVar[int]
    POINTS_SAMPLED_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_DONE_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    points_sampled: int
    cameras_done: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., points_sampled: _Optional[int] = ..., cameras_done: _Optional[int] = ...) -> None: ...
