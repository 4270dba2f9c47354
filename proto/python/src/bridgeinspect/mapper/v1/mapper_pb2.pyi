from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from bridgeinspect.common.v1 import domain_pb2 as _domain_pb2
from google.api import field_behavior_pb2 as _field_behavior_pb2
from google.api import resource_pb2 as _resource_pb2
from google.longrunning import operations_pb2 as _operations_pb2
from google.rpc import status_pb2 as _status_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class RobustLoss(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    ROBUST_LOSS_UNSPECIFIED: _ClassVar[RobustLoss]
    ROBUST_LOSS_NONE: _ClassVar[RobustLoss]
    ROBUST_LOSS_HUBER: _ClassVar[RobustLoss]
    ROBUST_LOSS_CAUCHY: _ClassVar[RobustLoss]

class OrthoviewKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    ORTHOVIEW_KIND_UNSPECIFIED: _ClassVar[OrthoviewKind]
    ORTHOVIEW_KIND_UNDER_DECK: _ClassVar[OrthoviewKind]
    ORTHOVIEW_KIND_ELEVATION_LEFT: _ClassVar[OrthoviewKind]
    ORTHOVIEW_KIND_ELEVATION_RIGHT: _ClassVar[OrthoviewKind]
    ORTHOVIEW_KIND_PLAN_TOP: _ClassVar[OrthoviewKind]
    ORTHOVIEW_KIND_UNFOLDED: _ClassVar[OrthoviewKind]
    ORTHOVIEW_KIND_CUSTOM: _ClassVar[OrthoviewKind]

class TextureSource(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    TEXTURE_SOURCE_UNSPECIFIED: _ClassVar[TextureSource]
    TEXTURE_SOURCE_IMAGES: _ClassVar[TextureSource]
    TEXTURE_SOURCE_VERTEX_COLORS: _ClassVar[TextureSource]
    TEXTURE_SOURCE_DEPTH_SHADED: _ClassVar[TextureSource]

class SegmentationMethod(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    SEGMENTATION_METHOD_UNSPECIFIED: _ClassVar[SegmentationMethod]
    SEGMENTATION_METHOD_SC_TRANSFORMER: _ClassVar[SegmentationMethod]
    SEGMENTATION_METHOD_REGION_GROWING: _ClassVar[SegmentationMethod]
ROBUST_LOSS_UNSPECIFIED: RobustLoss
ROBUST_LOSS_NONE: RobustLoss
ROBUST_LOSS_HUBER: RobustLoss
ROBUST_LOSS_CAUCHY: RobustLoss
ORTHOVIEW_KIND_UNSPECIFIED: OrthoviewKind
ORTHOVIEW_KIND_UNDER_DECK: OrthoviewKind
ORTHOVIEW_KIND_ELEVATION_LEFT: OrthoviewKind
ORTHOVIEW_KIND_ELEVATION_RIGHT: OrthoviewKind
ORTHOVIEW_KIND_PLAN_TOP: OrthoviewKind
ORTHOVIEW_KIND_UNFOLDED: OrthoviewKind
ORTHOVIEW_KIND_CUSTOM: OrthoviewKind
TEXTURE_SOURCE_UNSPECIFIED: TextureSource
TEXTURE_SOURCE_IMAGES: TextureSource
TEXTURE_SOURCE_VERTEX_COLORS: TextureSource
TEXTURE_SOURCE_DEPTH_SHADED: TextureSource
SEGMENTATION_METHOD_UNSPECIFIED: SegmentationMethod
SEGMENTATION_METHOD_SC_TRANSFORMER: SegmentationMethod
SEGMENTATION_METHOD_REGION_GROWING: SegmentationMethod

class CameraSet(_message.Message):
    __slots__ = ("cameras_json", "images", "cameras", "georeference")
    CAMERAS_JSON_FIELD_NUMBER: _ClassVar[int]
    IMAGES_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_FIELD_NUMBER: _ClassVar[int]
    GEOREFERENCE_FIELD_NUMBER: _ClassVar[int]
    cameras_json: _common_pb2.ArtifactRef
    images: _containers.RepeatedCompositeFieldContainer[_common_pb2.ImageView]
    cameras: _containers.RepeatedCompositeFieldContainer[_common_pb2.Camera]
    georeference: _common_pb2.GeoReference
    def __init__(self, cameras_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., images: _Optional[_Iterable[_Union[_common_pb2.ImageView, _Mapping]]] = ..., cameras: _Optional[_Iterable[_Union[_common_pb2.Camera, _Mapping]]] = ..., georeference: _Optional[_Union[_common_pb2.GeoReference, _Mapping]] = ...) -> None: ...

class ImageIssue(_message.Message):
    __slots__ = ("image_id", "error")
    IMAGE_ID_FIELD_NUMBER: _ClassVar[int]
    ERROR_FIELD_NUMBER: _ClassVar[int]
    image_id: str
    error: _status_pb2.Status
    def __init__(self, image_id: _Optional[str] = ..., error: _Optional[_Union[_status_pb2.Status, _Mapping]] = ...) -> None: ...

class DetectionSet(_message.Message):
    __slots__ = ("detections_json", "images")
    DETECTIONS_JSON_FIELD_NUMBER: _ClassVar[int]
    IMAGES_FIELD_NUMBER: _ClassVar[int]
    detections_json: _common_pb2.ArtifactRef
    images: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ImageDetections]
    def __init__(self, detections_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., images: _Optional[_Iterable[_Union[_domain_pb2.ImageDetections, _Mapping]]] = ...) -> None: ...

class LocateObjectsOptions(_message.Message):
    __slots__ = ("classes", "min_score", "min_views", "association_distance_m", "max_reprojection_error_px", "robust_loss", "robust_loss_scale_px", "min_triangulation_angle_deg", "centres_only", "surface", "skip_connections", "connection_link_distance_m", "connection_margin_m")
    CLASSES_FIELD_NUMBER: _ClassVar[int]
    MIN_SCORE_FIELD_NUMBER: _ClassVar[int]
    MIN_VIEWS_FIELD_NUMBER: _ClassVar[int]
    ASSOCIATION_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    MAX_REPROJECTION_ERROR_PX_FIELD_NUMBER: _ClassVar[int]
    ROBUST_LOSS_FIELD_NUMBER: _ClassVar[int]
    ROBUST_LOSS_SCALE_PX_FIELD_NUMBER: _ClassVar[int]
    MIN_TRIANGULATION_ANGLE_DEG_FIELD_NUMBER: _ClassVar[int]
    CENTRES_ONLY_FIELD_NUMBER: _ClassVar[int]
    SURFACE_FIELD_NUMBER: _ClassVar[int]
    SKIP_CONNECTIONS_FIELD_NUMBER: _ClassVar[int]
    CONNECTION_LINK_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    CONNECTION_MARGIN_M_FIELD_NUMBER: _ClassVar[int]
    classes: _containers.RepeatedScalarFieldContainer[_common_pb2.ObjectClass]
    min_score: float
    min_views: int
    association_distance_m: float
    max_reprojection_error_px: float
    robust_loss: RobustLoss
    robust_loss_scale_px: float
    min_triangulation_angle_deg: float
    centres_only: bool
    surface: _common_pb2.ArtifactRef
    skip_connections: bool
    connection_link_distance_m: float
    connection_margin_m: float
    def __init__(self, classes: _Optional[_Iterable[_Union[_common_pb2.ObjectClass, str]]] = ..., min_score: _Optional[float] = ..., min_views: _Optional[int] = ..., association_distance_m: _Optional[float] = ..., max_reprojection_error_px: _Optional[float] = ..., robust_loss: _Optional[_Union[RobustLoss, str]] = ..., robust_loss_scale_px: _Optional[float] = ..., min_triangulation_angle_deg: _Optional[float] = ..., centres_only: _Optional[bool] = ..., surface: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., skip_connections: _Optional[bool] = ..., connection_link_distance_m: _Optional[float] = ..., connection_margin_m: _Optional[float] = ...) -> None: ...

class LocateObjectsRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "cameras", "detections", "options")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_FIELD_NUMBER: _ClassVar[int]
    DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    cameras: CameraSet
    detections: DetectionSet
    options: LocateObjectsOptions
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., cameras: _Optional[_Union[CameraSet, _Mapping]] = ..., detections: _Optional[_Union[DetectionSet, _Mapping]] = ..., options: _Optional[_Union[LocateObjectsOptions, _Mapping]] = ...) -> None: ...

class LocateObjectsResponse(_message.Message):
    __slots__ = ("objects", "connections", "unassociated_detections", "counts", "objects_json", "objects_geojson", "objects_ply", "rms_reprojection_error_px", "image_errors")
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    CONNECTIONS_FIELD_NUMBER: _ClassVar[int]
    UNASSOCIATED_DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    COUNTS_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_JSON_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_GEOJSON_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_PLY_FIELD_NUMBER: _ClassVar[int]
    RMS_REPROJECTION_ERROR_PX_FIELD_NUMBER: _ClassVar[int]
    IMAGE_ERRORS_FIELD_NUMBER: _ClassVar[int]
    objects: _containers.RepeatedCompositeFieldContainer[_domain_pb2.LocatedObject]
    connections: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ConnectionRegion]
    unassociated_detections: int
    counts: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ObjectClassCount]
    objects_json: _common_pb2.ArtifactRef
    objects_geojson: _common_pb2.ArtifactRef
    objects_ply: _common_pb2.ArtifactRef
    rms_reprojection_error_px: float
    image_errors: _containers.RepeatedCompositeFieldContainer[ImageIssue]
    def __init__(self, objects: _Optional[_Iterable[_Union[_domain_pb2.LocatedObject, _Mapping]]] = ..., connections: _Optional[_Iterable[_Union[_domain_pb2.ConnectionRegion, _Mapping]]] = ..., unassociated_detections: _Optional[int] = ..., counts: _Optional[_Iterable[_Union[_domain_pb2.ObjectClassCount, _Mapping]]] = ..., objects_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., objects_geojson: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., objects_ply: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., rms_reprojection_error_px: _Optional[float] = ..., image_errors: _Optional[_Iterable[_Union[ImageIssue, _Mapping]]] = ...) -> None: ...

class LocateObjectsMetadata(_message.Message):
    __slots__ = ("info", "tracks_built", "objects_located")
    INFO_FIELD_NUMBER: _ClassVar[int]
    TRACKS_BUILT_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_LOCATED_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    tracks_built: int
    objects_located: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., tracks_built: _Optional[int] = ..., objects_located: _Optional[int] = ...) -> None: ...

class MapDetectionsOptions(_message.Message):
    __slots__ = ("iou_threshold", "max_camera_distance_m", "max_camera_angle_deg", "reprojection_count_threshold", "nms_iou_threshold", "min_score", "occlusion_tolerance_m", "classes", "skip_defects_3d", "write_overlays", "evaluation_iou_threshold", "evaluation_score_threshold", "paper_rules")
    IOU_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    MAX_CAMERA_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    MAX_CAMERA_ANGLE_DEG_FIELD_NUMBER: _ClassVar[int]
    REPROJECTION_COUNT_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    NMS_IOU_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    MIN_SCORE_FIELD_NUMBER: _ClassVar[int]
    OCCLUSION_TOLERANCE_M_FIELD_NUMBER: _ClassVar[int]
    CLASSES_FIELD_NUMBER: _ClassVar[int]
    SKIP_DEFECTS_3D_FIELD_NUMBER: _ClassVar[int]
    WRITE_OVERLAYS_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_IOU_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_SCORE_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    PAPER_RULES_FIELD_NUMBER: _ClassVar[int]
    iou_threshold: float
    max_camera_distance_m: float
    max_camera_angle_deg: float
    reprojection_count_threshold: int
    nms_iou_threshold: float
    min_score: float
    occlusion_tolerance_m: float
    classes: _containers.RepeatedScalarFieldContainer[_common_pb2.ObjectClass]
    skip_defects_3d: bool
    write_overlays: bool
    evaluation_iou_threshold: float
    evaluation_score_threshold: float
    paper_rules: bool
    def __init__(self, iou_threshold: _Optional[float] = ..., max_camera_distance_m: _Optional[float] = ..., max_camera_angle_deg: _Optional[float] = ..., reprojection_count_threshold: _Optional[int] = ..., nms_iou_threshold: _Optional[float] = ..., min_score: _Optional[float] = ..., occlusion_tolerance_m: _Optional[float] = ..., classes: _Optional[_Iterable[_Union[_common_pb2.ObjectClass, str]]] = ..., skip_defects_3d: _Optional[bool] = ..., write_overlays: _Optional[bool] = ..., evaluation_iou_threshold: _Optional[float] = ..., evaluation_score_threshold: _Optional[float] = ..., paper_rules: _Optional[bool] = ...) -> None: ...

class MapDetectionsRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "cameras", "surface", "detections", "ground_truth", "element_mesh", "options", "components_cloud", "components")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_FIELD_NUMBER: _ClassVar[int]
    SURFACE_FIELD_NUMBER: _ClassVar[int]
    DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_MESH_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    COMPONENTS_CLOUD_FIELD_NUMBER: _ClassVar[int]
    COMPONENTS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    cameras: CameraSet
    surface: _common_pb2.ArtifactRef
    detections: DetectionSet
    ground_truth: DetectionSet
    element_mesh: _common_pb2.ArtifactRef
    options: MapDetectionsOptions
    components_cloud: _common_pb2.ArtifactRef
    components: _common_pb2.ArtifactRef
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., cameras: _Optional[_Union[CameraSet, _Mapping]] = ..., surface: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., detections: _Optional[_Union[DetectionSet, _Mapping]] = ..., ground_truth: _Optional[_Union[DetectionSet, _Mapping]] = ..., element_mesh: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., options: _Optional[_Union[MapDetectionsOptions, _Mapping]] = ..., components_cloud: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., components: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class MappingCounts(_message.Message):
    __slots__ = ("object_class", "kept", "added", "removed")
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    KEPT_FIELD_NUMBER: _ClassVar[int]
    ADDED_FIELD_NUMBER: _ClassVar[int]
    REMOVED_FIELD_NUMBER: _ClassVar[int]
    object_class: _common_pb2.ObjectClass
    kept: int
    added: int
    removed: int
    def __init__(self, object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., kept: _Optional[int] = ..., added: _Optional[int] = ..., removed: _Optional[int] = ...) -> None: ...

class MappingEvaluation(_message.Message):
    __slots__ = ("object_class", "instances", "ap_before", "ap_after", "ap_after_raw_ground_truth", "raw_instances")
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    INSTANCES_FIELD_NUMBER: _ClassVar[int]
    AP_BEFORE_FIELD_NUMBER: _ClassVar[int]
    AP_AFTER_FIELD_NUMBER: _ClassVar[int]
    AP_AFTER_RAW_GROUND_TRUTH_FIELD_NUMBER: _ClassVar[int]
    RAW_INSTANCES_FIELD_NUMBER: _ClassVar[int]
    object_class: _common_pb2.ObjectClass
    instances: int
    ap_before: float
    ap_after: float
    ap_after_raw_ground_truth: float
    raw_instances: int
    def __init__(self, object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., instances: _Optional[int] = ..., ap_before: _Optional[float] = ..., ap_after: _Optional[float] = ..., ap_after_raw_ground_truth: _Optional[float] = ..., raw_instances: _Optional[int] = ...) -> None: ...

class MapDetectionsResponse(_message.Message):
    __slots__ = ("detections", "ground_truth", "prediction_counts", "ground_truth_counts", "defects", "evaluation", "detections_json", "defects_json", "defects_geojson", "defects_ply", "evaluation_json", "overlays", "image_errors")
    DETECTIONS_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_FIELD_NUMBER: _ClassVar[int]
    PREDICTION_COUNTS_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_COUNTS_FIELD_NUMBER: _ClassVar[int]
    DEFECTS_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_FIELD_NUMBER: _ClassVar[int]
    DETECTIONS_JSON_FIELD_NUMBER: _ClassVar[int]
    DEFECTS_JSON_FIELD_NUMBER: _ClassVar[int]
    DEFECTS_GEOJSON_FIELD_NUMBER: _ClassVar[int]
    DEFECTS_PLY_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_JSON_FIELD_NUMBER: _ClassVar[int]
    OVERLAYS_FIELD_NUMBER: _ClassVar[int]
    IMAGE_ERRORS_FIELD_NUMBER: _ClassVar[int]
    detections: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ImageDetections]
    ground_truth: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ImageDetections]
    prediction_counts: _containers.RepeatedCompositeFieldContainer[MappingCounts]
    ground_truth_counts: _containers.RepeatedCompositeFieldContainer[MappingCounts]
    defects: _containers.RepeatedCompositeFieldContainer[_domain_pb2.Defect3D]
    evaluation: _containers.RepeatedCompositeFieldContainer[MappingEvaluation]
    detections_json: _common_pb2.ArtifactRef
    defects_json: _common_pb2.ArtifactRef
    defects_geojson: _common_pb2.ArtifactRef
    defects_ply: _common_pb2.ArtifactRef
    evaluation_json: _common_pb2.ArtifactRef
    overlays: _containers.RepeatedCompositeFieldContainer[_common_pb2.ArtifactRef]
    image_errors: _containers.RepeatedCompositeFieldContainer[ImageIssue]
    def __init__(self, detections: _Optional[_Iterable[_Union[_domain_pb2.ImageDetections, _Mapping]]] = ..., ground_truth: _Optional[_Iterable[_Union[_domain_pb2.ImageDetections, _Mapping]]] = ..., prediction_counts: _Optional[_Iterable[_Union[MappingCounts, _Mapping]]] = ..., ground_truth_counts: _Optional[_Iterable[_Union[MappingCounts, _Mapping]]] = ..., defects: _Optional[_Iterable[_Union[_domain_pb2.Defect3D, _Mapping]]] = ..., evaluation: _Optional[_Iterable[_Union[MappingEvaluation, _Mapping]]] = ..., detections_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., defects_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., defects_geojson: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., defects_ply: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., evaluation_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., overlays: _Optional[_Iterable[_Union[_common_pb2.ArtifactRef, _Mapping]]] = ..., image_errors: _Optional[_Iterable[_Union[ImageIssue, _Mapping]]] = ...) -> None: ...

class MapDetectionsMetadata(_message.Message):
    __slots__ = ("info", "images_projected", "images_total", "clusters_resolved")
    INFO_FIELD_NUMBER: _ClassVar[int]
    IMAGES_PROJECTED_FIELD_NUMBER: _ClassVar[int]
    IMAGES_TOTAL_FIELD_NUMBER: _ClassVar[int]
    CLUSTERS_RESOLVED_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    images_projected: int
    images_total: int
    clusters_resolved: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., images_projected: _Optional[int] = ..., images_total: _Optional[int] = ..., clusters_resolved: _Optional[int] = ...) -> None: ...

class OrthoviewSpec(_message.Message):
    __slots__ = ("view_id", "kind", "direction", "up", "centre", "width_m", "height_m", "near_m", "far_m", "gsd_mm_per_px", "max_size_px", "span_number")
    VIEW_ID_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    DIRECTION_FIELD_NUMBER: _ClassVar[int]
    UP_FIELD_NUMBER: _ClassVar[int]
    CENTRE_FIELD_NUMBER: _ClassVar[int]
    WIDTH_M_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_M_FIELD_NUMBER: _ClassVar[int]
    NEAR_M_FIELD_NUMBER: _ClassVar[int]
    FAR_M_FIELD_NUMBER: _ClassVar[int]
    GSD_MM_PER_PX_FIELD_NUMBER: _ClassVar[int]
    MAX_SIZE_PX_FIELD_NUMBER: _ClassVar[int]
    SPAN_NUMBER_FIELD_NUMBER: _ClassVar[int]
    view_id: str
    kind: OrthoviewKind
    direction: _common_pb2.Vector3
    up: _common_pb2.Vector3
    centre: _common_pb2.Vector3
    width_m: float
    height_m: float
    near_m: float
    far_m: float
    gsd_mm_per_px: float
    max_size_px: int
    span_number: int
    def __init__(self, view_id: _Optional[str] = ..., kind: _Optional[_Union[OrthoviewKind, str]] = ..., direction: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., up: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., centre: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., width_m: _Optional[float] = ..., height_m: _Optional[float] = ..., near_m: _Optional[float] = ..., far_m: _Optional[float] = ..., gsd_mm_per_px: _Optional[float] = ..., max_size_px: _Optional[int] = ..., span_number: _Optional[int] = ...) -> None: ...

class RenderOrthoviewRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "surface", "cameras", "views", "texture_source", "defects", "objects", "annotation_files", "disable_callouts", "disable_blending")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    SURFACE_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_FIELD_NUMBER: _ClassVar[int]
    VIEWS_FIELD_NUMBER: _ClassVar[int]
    TEXTURE_SOURCE_FIELD_NUMBER: _ClassVar[int]
    DEFECTS_FIELD_NUMBER: _ClassVar[int]
    OBJECTS_FIELD_NUMBER: _ClassVar[int]
    ANNOTATION_FILES_FIELD_NUMBER: _ClassVar[int]
    DISABLE_CALLOUTS_FIELD_NUMBER: _ClassVar[int]
    DISABLE_BLENDING_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    surface: _common_pb2.ArtifactRef
    cameras: CameraSet
    views: _containers.RepeatedCompositeFieldContainer[OrthoviewSpec]
    texture_source: TextureSource
    defects: _containers.RepeatedCompositeFieldContainer[_domain_pb2.Defect3D]
    objects: _containers.RepeatedCompositeFieldContainer[_domain_pb2.LocatedObject]
    annotation_files: _containers.RepeatedCompositeFieldContainer[_common_pb2.ArtifactRef]
    disable_callouts: bool
    disable_blending: bool
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., surface: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., cameras: _Optional[_Union[CameraSet, _Mapping]] = ..., views: _Optional[_Iterable[_Union[OrthoviewSpec, _Mapping]]] = ..., texture_source: _Optional[_Union[TextureSource, str]] = ..., defects: _Optional[_Iterable[_Union[_domain_pb2.Defect3D, _Mapping]]] = ..., objects: _Optional[_Iterable[_Union[_domain_pb2.LocatedObject, _Mapping]]] = ..., annotation_files: _Optional[_Iterable[_Union[_common_pb2.ArtifactRef, _Mapping]]] = ..., disable_callouts: _Optional[bool] = ..., disable_blending: _Optional[bool] = ...) -> None: ...

class OrthoviewAnnotation(_message.Message):
    __slots__ = ("annotation_id", "object_class", "box", "occluded", "outline_px")
    ANNOTATION_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    BOX_FIELD_NUMBER: _ClassVar[int]
    OCCLUDED_FIELD_NUMBER: _ClassVar[int]
    OUTLINE_PX_FIELD_NUMBER: _ClassVar[int]
    annotation_id: str
    object_class: _common_pb2.ObjectClass
    box: _common_pb2.BoundingBox2D
    occluded: bool
    outline_px: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, annotation_id: _Optional[str] = ..., object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., box: _Optional[_Union[_common_pb2.BoundingBox2D, _Mapping]] = ..., occluded: _Optional[bool] = ..., outline_px: _Optional[_Iterable[float]] = ...) -> None: ...

class RenderedOrthoview(_message.Message):
    __slots__ = ("spec", "width_px", "height_px", "gsd_mm_per_px", "origin_enu", "pixel_x_enu", "pixel_y_enu", "orthophoto", "depth", "annotated", "metadata_json", "annotations", "coverage", "world_file", "geotiff", "annotations_geojson", "crs", "source_image_ids")
    SPEC_FIELD_NUMBER: _ClassVar[int]
    WIDTH_PX_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_PX_FIELD_NUMBER: _ClassVar[int]
    GSD_MM_PER_PX_FIELD_NUMBER: _ClassVar[int]
    ORIGIN_ENU_FIELD_NUMBER: _ClassVar[int]
    PIXEL_X_ENU_FIELD_NUMBER: _ClassVar[int]
    PIXEL_Y_ENU_FIELD_NUMBER: _ClassVar[int]
    ORTHOPHOTO_FIELD_NUMBER: _ClassVar[int]
    DEPTH_FIELD_NUMBER: _ClassVar[int]
    ANNOTATED_FIELD_NUMBER: _ClassVar[int]
    METADATA_JSON_FIELD_NUMBER: _ClassVar[int]
    ANNOTATIONS_FIELD_NUMBER: _ClassVar[int]
    COVERAGE_FIELD_NUMBER: _ClassVar[int]
    WORLD_FILE_FIELD_NUMBER: _ClassVar[int]
    GEOTIFF_FIELD_NUMBER: _ClassVar[int]
    ANNOTATIONS_GEOJSON_FIELD_NUMBER: _ClassVar[int]
    CRS_FIELD_NUMBER: _ClassVar[int]
    SOURCE_IMAGE_IDS_FIELD_NUMBER: _ClassVar[int]
    spec: OrthoviewSpec
    width_px: int
    height_px: int
    gsd_mm_per_px: float
    origin_enu: _common_pb2.Vector3
    pixel_x_enu: _common_pb2.Vector3
    pixel_y_enu: _common_pb2.Vector3
    orthophoto: _common_pb2.ArtifactRef
    depth: _common_pb2.ArtifactRef
    annotated: _common_pb2.ArtifactRef
    metadata_json: _common_pb2.ArtifactRef
    annotations: _containers.RepeatedCompositeFieldContainer[OrthoviewAnnotation]
    coverage: float
    world_file: _common_pb2.ArtifactRef
    geotiff: _common_pb2.ArtifactRef
    annotations_geojson: _common_pb2.ArtifactRef
    crs: str
    source_image_ids: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, spec: _Optional[_Union[OrthoviewSpec, _Mapping]] = ..., width_px: _Optional[int] = ..., height_px: _Optional[int] = ..., gsd_mm_per_px: _Optional[float] = ..., origin_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., pixel_x_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., pixel_y_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., orthophoto: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., depth: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., annotated: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., metadata_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., annotations: _Optional[_Iterable[_Union[OrthoviewAnnotation, _Mapping]]] = ..., coverage: _Optional[float] = ..., world_file: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., geotiff: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., annotations_geojson: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., crs: _Optional[str] = ..., source_image_ids: _Optional[_Iterable[str]] = ...) -> None: ...

class RenderOrthoviewResponse(_message.Message):
    __slots__ = ("views", "image_errors")
    VIEWS_FIELD_NUMBER: _ClassVar[int]
    IMAGE_ERRORS_FIELD_NUMBER: _ClassVar[int]
    views: _containers.RepeatedCompositeFieldContainer[RenderedOrthoview]
    image_errors: _containers.RepeatedCompositeFieldContainer[ImageIssue]
    def __init__(self, views: _Optional[_Iterable[_Union[RenderedOrthoview, _Mapping]]] = ..., image_errors: _Optional[_Iterable[_Union[ImageIssue, _Mapping]]] = ...) -> None: ...

class RenderOrthoviewMetadata(_message.Message):
    __slots__ = ("info", "views_done", "views_total", "images_blended")
    INFO_FIELD_NUMBER: _ClassVar[int]
    VIEWS_DONE_FIELD_NUMBER: _ClassVar[int]
    VIEWS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    IMAGES_BLENDED_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    views_done: int
    views_total: int
    images_blended: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., views_done: _Optional[int] = ..., views_total: _Optional[int] = ..., images_blended: _Optional[int] = ...) -> None: ...

class SupervoxelOptions(_message.Message):
    __slots__ = ("voxel_size_m", "seed_resolution_m", "normal_neighbors", "density_radius_m", "weight_spatial", "weight_normal", "weight_density", "weight_response", "similarity_threshold", "weight_color")
    VOXEL_SIZE_M_FIELD_NUMBER: _ClassVar[int]
    SEED_RESOLUTION_M_FIELD_NUMBER: _ClassVar[int]
    NORMAL_NEIGHBORS_FIELD_NUMBER: _ClassVar[int]
    DENSITY_RADIUS_M_FIELD_NUMBER: _ClassVar[int]
    WEIGHT_SPATIAL_FIELD_NUMBER: _ClassVar[int]
    WEIGHT_NORMAL_FIELD_NUMBER: _ClassVar[int]
    WEIGHT_DENSITY_FIELD_NUMBER: _ClassVar[int]
    WEIGHT_RESPONSE_FIELD_NUMBER: _ClassVar[int]
    SIMILARITY_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    WEIGHT_COLOR_FIELD_NUMBER: _ClassVar[int]
    voxel_size_m: float
    seed_resolution_m: float
    normal_neighbors: int
    density_radius_m: float
    weight_spatial: float
    weight_normal: float
    weight_density: float
    weight_response: float
    similarity_threshold: float
    weight_color: float
    def __init__(self, voxel_size_m: _Optional[float] = ..., seed_resolution_m: _Optional[float] = ..., normal_neighbors: _Optional[int] = ..., density_radius_m: _Optional[float] = ..., weight_spatial: _Optional[float] = ..., weight_normal: _Optional[float] = ..., weight_density: _Optional[float] = ..., weight_response: _Optional[float] = ..., similarity_threshold: _Optional[float] = ..., weight_color: _Optional[float] = ...) -> None: ...

class SegmentComponentsOptions(_message.Message):
    __slots__ = ("method", "supervoxels", "graph_radius_m", "confidence_threshold", "nms_iou_threshold", "min_instance_points", "types", "downsample_voxel_m")
    METHOD_FIELD_NUMBER: _ClassVar[int]
    SUPERVOXELS_FIELD_NUMBER: _ClassVar[int]
    GRAPH_RADIUS_M_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    NMS_IOU_THRESHOLD_FIELD_NUMBER: _ClassVar[int]
    MIN_INSTANCE_POINTS_FIELD_NUMBER: _ClassVar[int]
    TYPES_FIELD_NUMBER: _ClassVar[int]
    DOWNSAMPLE_VOXEL_M_FIELD_NUMBER: _ClassVar[int]
    method: SegmentationMethod
    supervoxels: SupervoxelOptions
    graph_radius_m: float
    confidence_threshold: float
    nms_iou_threshold: float
    min_instance_points: int
    types: _containers.RepeatedScalarFieldContainer[_domain_pb2.ComponentType]
    downsample_voxel_m: float
    def __init__(self, method: _Optional[_Union[SegmentationMethod, str]] = ..., supervoxels: _Optional[_Union[SupervoxelOptions, _Mapping]] = ..., graph_radius_m: _Optional[float] = ..., confidence_threshold: _Optional[float] = ..., nms_iou_threshold: _Optional[float] = ..., min_instance_points: _Optional[int] = ..., types: _Optional[_Iterable[_Union[_domain_pb2.ComponentType, str]]] = ..., downsample_voxel_m: _Optional[float] = ...) -> None: ...

class SegmentComponentsRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "point_cloud", "structural_response", "model_weights", "ground_truth", "options", "ground_truth_labels")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    POINT_CLOUD_FIELD_NUMBER: _ClassVar[int]
    STRUCTURAL_RESPONSE_FIELD_NUMBER: _ClassVar[int]
    MODEL_WEIGHTS_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_LABELS_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    point_cloud: _common_pb2.ArtifactRef
    structural_response: _common_pb2.ArtifactRef
    model_weights: _common_pb2.ArtifactRef
    ground_truth: _common_pb2.ArtifactRef
    options: SegmentComponentsOptions
    ground_truth_labels: _common_pb2.ArtifactRef
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., point_cloud: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., structural_response: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., model_weights: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., ground_truth: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., options: _Optional[_Union[SegmentComponentsOptions, _Mapping]] = ..., ground_truth_labels: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class ComponentInstance(_message.Message):
    __slots__ = ("instance_id", "type", "confidence", "box", "centre_wgs84", "point_count", "supervoxel_count", "matched_element_id")
    INSTANCE_ID_FIELD_NUMBER: _ClassVar[int]
    TYPE_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    BOX_FIELD_NUMBER: _ClassVar[int]
    CENTRE_WGS84_FIELD_NUMBER: _ClassVar[int]
    POINT_COUNT_FIELD_NUMBER: _ClassVar[int]
    SUPERVOXEL_COUNT_FIELD_NUMBER: _ClassVar[int]
    MATCHED_ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    instance_id: str
    type: _domain_pb2.ComponentType
    confidence: float
    box: _common_pb2.BoundingBox3D
    centre_wgs84: _common_pb2.GeoPoint
    point_count: int
    supervoxel_count: int
    matched_element_id: str
    def __init__(self, instance_id: _Optional[str] = ..., type: _Optional[_Union[_domain_pb2.ComponentType, str]] = ..., confidence: _Optional[float] = ..., box: _Optional[_Union[_common_pb2.BoundingBox3D, _Mapping]] = ..., centre_wgs84: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., point_count: _Optional[int] = ..., supervoxel_count: _Optional[int] = ..., matched_element_id: _Optional[str] = ...) -> None: ...

class SegmentationEvaluation(_message.Message):
    __slots__ = ("miou", "instance_accuracy", "position_rmse_m", "mean_rotation_error_deg", "class_iou", "instance_precision", "instance_recall", "predicted_instances", "ground_truth_instances")
    MIOU_FIELD_NUMBER: _ClassVar[int]
    INSTANCE_ACCURACY_FIELD_NUMBER: _ClassVar[int]
    POSITION_RMSE_M_FIELD_NUMBER: _ClassVar[int]
    MEAN_ROTATION_ERROR_DEG_FIELD_NUMBER: _ClassVar[int]
    CLASS_IOU_FIELD_NUMBER: _ClassVar[int]
    INSTANCE_PRECISION_FIELD_NUMBER: _ClassVar[int]
    INSTANCE_RECALL_FIELD_NUMBER: _ClassVar[int]
    PREDICTED_INSTANCES_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_INSTANCES_FIELD_NUMBER: _ClassVar[int]
    miou: float
    instance_accuracy: float
    position_rmse_m: float
    mean_rotation_error_deg: float
    class_iou: _containers.RepeatedCompositeFieldContainer[ComponentIoU]
    instance_precision: float
    instance_recall: float
    predicted_instances: int
    ground_truth_instances: int
    def __init__(self, miou: _Optional[float] = ..., instance_accuracy: _Optional[float] = ..., position_rmse_m: _Optional[float] = ..., mean_rotation_error_deg: _Optional[float] = ..., class_iou: _Optional[_Iterable[_Union[ComponentIoU, _Mapping]]] = ..., instance_precision: _Optional[float] = ..., instance_recall: _Optional[float] = ..., predicted_instances: _Optional[int] = ..., ground_truth_instances: _Optional[int] = ...) -> None: ...

class ComponentIoU(_message.Message):
    __slots__ = ("type", "iou", "ground_truth_points")
    TYPE_FIELD_NUMBER: _ClassVar[int]
    IOU_FIELD_NUMBER: _ClassVar[int]
    GROUND_TRUTH_POINTS_FIELD_NUMBER: _ClassVar[int]
    type: _domain_pb2.ComponentType
    iou: float
    ground_truth_points: int
    def __init__(self, type: _Optional[_Union[_domain_pb2.ComponentType, str]] = ..., iou: _Optional[float] = ..., ground_truth_points: _Optional[int] = ...) -> None: ...

class SegmentComponentsResponse(_message.Message):
    __slots__ = ("instances", "supervoxel_count", "labelled_cloud", "supervoxels", "instances_json", "evaluation", "method", "evaluation_json")
    INSTANCES_FIELD_NUMBER: _ClassVar[int]
    SUPERVOXEL_COUNT_FIELD_NUMBER: _ClassVar[int]
    LABELLED_CLOUD_FIELD_NUMBER: _ClassVar[int]
    SUPERVOXELS_FIELD_NUMBER: _ClassVar[int]
    INSTANCES_JSON_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_FIELD_NUMBER: _ClassVar[int]
    METHOD_FIELD_NUMBER: _ClassVar[int]
    EVALUATION_JSON_FIELD_NUMBER: _ClassVar[int]
    instances: _containers.RepeatedCompositeFieldContainer[ComponentInstance]
    supervoxel_count: int
    labelled_cloud: _common_pb2.ArtifactRef
    supervoxels: _common_pb2.ArtifactRef
    instances_json: _common_pb2.ArtifactRef
    evaluation: SegmentationEvaluation
    method: SegmentationMethod
    evaluation_json: _common_pb2.ArtifactRef
    def __init__(self, instances: _Optional[_Iterable[_Union[ComponentInstance, _Mapping]]] = ..., supervoxel_count: _Optional[int] = ..., labelled_cloud: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., supervoxels: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., instances_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., evaluation: _Optional[_Union[SegmentationEvaluation, _Mapping]] = ..., method: _Optional[_Union[SegmentationMethod, str]] = ..., evaluation_json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class SegmentComponentsMetadata(_message.Message):
    __slots__ = ("info", "points_done", "supervoxels")
    INFO_FIELD_NUMBER: _ClassVar[int]
    POINTS_DONE_FIELD_NUMBER: _ClassVar[int]
    SUPERVOXELS_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    points_done: int
    supervoxels: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., points_done: _Optional[int] = ..., supervoxels: _Optional[int] = ...) -> None: ...
