import datetime

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2 as _bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2 as _common_pb2
from bridgeinspect.common.v1 import domain_pb2 as _domain_pb2
from bridgeinspect.mapper.v1 import mapper_pb2 as _mapper_pb2
from google.api import field_behavior_pb2 as _field_behavior_pb2
from google.api import resource_pb2 as _resource_pb2
from google.longrunning import operations_pb2 as _operations_pb2
from google.protobuf import timestamp_pb2 as _timestamp_pb2
from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class ReportFormat(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    REPORT_FORMAT_UNSPECIFIED: _ClassVar[ReportFormat]
    REPORT_FORMAT_PDF: _ClassVar[ReportFormat]
    REPORT_FORMAT_XLSX: _ClassVar[ReportFormat]
    REPORT_FORMAT_HTML: _ClassVar[ReportFormat]
    REPORT_FORMAT_JSON: _ClassVar[ReportFormat]
    REPORT_FORMAT_FHWA_ELEMENT_XML: _ClassVar[ReportFormat]

class UnitSystem(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    UNIT_SYSTEM_UNSPECIFIED: _ClassVar[UnitSystem]
    UNIT_SYSTEM_METRIC: _ClassVar[UnitSystem]
    UNIT_SYSTEM_US_CUSTOMARY: _ClassVar[UnitSystem]

class InspectionType(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    INSPECTION_TYPE_UNSPECIFIED: _ClassVar[InspectionType]
    INSPECTION_TYPE_ROUTINE: _ClassVar[InspectionType]
    INSPECTION_TYPE_IN_DEPTH: _ClassVar[InspectionType]
    INSPECTION_TYPE_DAMAGE: _ClassVar[InspectionType]
    INSPECTION_TYPE_SPECIAL: _ClassVar[InspectionType]

class PinAction(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    PIN_ACTION_UNSPECIFIED: _ClassVar[PinAction]
    PIN_ACTION_CONFIRM: _ClassVar[PinAction]
    PIN_ACTION_CORRECT: _ClassVar[PinAction]
    PIN_ACTION_ADD: _ClassVar[PinAction]
    PIN_ACTION_REJECT: _ClassVar[PinAction]

class FindingChange(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    FINDING_CHANGE_UNSPECIFIED: _ClassVar[FindingChange]
    FINDING_CHANGE_NEW: _ClassVar[FindingChange]
    FINDING_CHANGE_UNCHANGED: _ClassVar[FindingChange]
    FINDING_CHANGE_GROWN: _ClassVar[FindingChange]

class SoundnessLevel(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    SOUNDNESS_LEVEL_UNSPECIFIED: _ClassVar[SoundnessLevel]
    SOUNDNESS_LEVEL_I: _ClassVar[SoundnessLevel]
    SOUNDNESS_LEVEL_II: _ClassVar[SoundnessLevel]
    SOUNDNESS_LEVEL_III: _ClassVar[SoundnessLevel]
    SOUNDNESS_LEVEL_IV: _ClassVar[SoundnessLevel]
REPORT_FORMAT_UNSPECIFIED: ReportFormat
REPORT_FORMAT_PDF: ReportFormat
REPORT_FORMAT_XLSX: ReportFormat
REPORT_FORMAT_HTML: ReportFormat
REPORT_FORMAT_JSON: ReportFormat
REPORT_FORMAT_FHWA_ELEMENT_XML: ReportFormat
UNIT_SYSTEM_UNSPECIFIED: UnitSystem
UNIT_SYSTEM_METRIC: UnitSystem
UNIT_SYSTEM_US_CUSTOMARY: UnitSystem
INSPECTION_TYPE_UNSPECIFIED: InspectionType
INSPECTION_TYPE_ROUTINE: InspectionType
INSPECTION_TYPE_IN_DEPTH: InspectionType
INSPECTION_TYPE_DAMAGE: InspectionType
INSPECTION_TYPE_SPECIAL: InspectionType
PIN_ACTION_UNSPECIFIED: PinAction
PIN_ACTION_CONFIRM: PinAction
PIN_ACTION_CORRECT: PinAction
PIN_ACTION_ADD: PinAction
PIN_ACTION_REJECT: PinAction
FINDING_CHANGE_UNSPECIFIED: FindingChange
FINDING_CHANGE_NEW: FindingChange
FINDING_CHANGE_UNCHANGED: FindingChange
FINDING_CHANGE_GROWN: FindingChange
SOUNDNESS_LEVEL_UNSPECIFIED: SoundnessLevel
SOUNDNESS_LEVEL_I: SoundnessLevel
SOUNDNESS_LEVEL_II: SoundnessLevel
SOUNDNESS_LEVEL_III: SoundnessLevel
SOUNDNESS_LEVEL_IV: SoundnessLevel

class BridgeInfo(_message.Message):
    __slots__ = ("bridge_id", "name", "road_name", "jurisdiction", "bridge_code", "start_point", "end_point", "span_count", "year_built", "state_code")
    BRIDGE_ID_FIELD_NUMBER: _ClassVar[int]
    NAME_FIELD_NUMBER: _ClassVar[int]
    ROAD_NAME_FIELD_NUMBER: _ClassVar[int]
    JURISDICTION_FIELD_NUMBER: _ClassVar[int]
    BRIDGE_CODE_FIELD_NUMBER: _ClassVar[int]
    START_POINT_FIELD_NUMBER: _ClassVar[int]
    END_POINT_FIELD_NUMBER: _ClassVar[int]
    SPAN_COUNT_FIELD_NUMBER: _ClassVar[int]
    YEAR_BUILT_FIELD_NUMBER: _ClassVar[int]
    STATE_CODE_FIELD_NUMBER: _ClassVar[int]
    bridge_id: str
    name: str
    road_name: str
    jurisdiction: str
    bridge_code: str
    start_point: _common_pb2.GeoPoint
    end_point: _common_pb2.GeoPoint
    span_count: int
    year_built: int
    state_code: str
    def __init__(self, bridge_id: _Optional[str] = ..., name: _Optional[str] = ..., road_name: _Optional[str] = ..., jurisdiction: _Optional[str] = ..., bridge_code: _Optional[str] = ..., start_point: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., end_point: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., span_count: _Optional[int] = ..., year_built: _Optional[int] = ..., state_code: _Optional[str] = ...) -> None: ...

class InspectionInfo(_message.Message):
    __slots__ = ("type", "inspection_time", "inspectors", "conditions", "remarks")
    TYPE_FIELD_NUMBER: _ClassVar[int]
    INSPECTION_TIME_FIELD_NUMBER: _ClassVar[int]
    INSPECTORS_FIELD_NUMBER: _ClassVar[int]
    CONDITIONS_FIELD_NUMBER: _ClassVar[int]
    REMARKS_FIELD_NUMBER: _ClassVar[int]
    type: InspectionType
    inspection_time: _timestamp_pb2.Timestamp
    inspectors: _containers.RepeatedScalarFieldContainer[str]
    conditions: str
    remarks: str
    def __init__(self, type: _Optional[_Union[InspectionType, str]] = ..., inspection_time: _Optional[_Union[datetime.datetime, _timestamp_pb2.Timestamp, _Mapping]] = ..., inspectors: _Optional[_Iterable[str]] = ..., conditions: _Optional[str] = ..., remarks: _Optional[str] = ...) -> None: ...

class PinMeasurement(_message.Message):
    __slots__ = ("length_m", "width_mm", "area_m2", "depth_mm")
    LENGTH_M_FIELD_NUMBER: _ClassVar[int]
    WIDTH_MM_FIELD_NUMBER: _ClassVar[int]
    AREA_M2_FIELD_NUMBER: _ClassVar[int]
    DEPTH_MM_FIELD_NUMBER: _ClassVar[int]
    length_m: float
    width_mm: float
    area_m2: float
    depth_mm: float
    def __init__(self, length_m: _Optional[float] = ..., width_mm: _Optional[float] = ..., area_m2: _Optional[float] = ..., depth_mm: _Optional[float] = ...) -> None: ...

class Pin(_message.Message):
    __slots__ = ("pin_id", "position_enu", "position_wgs84", "image_id", "object_class", "condition_state", "note", "inspector", "properties", "finding_ref", "action", "element_id", "measurement")
    class PropertiesEntry(_message.Message):
        __slots__ = ("key", "value")
        KEY_FIELD_NUMBER: _ClassVar[int]
        VALUE_FIELD_NUMBER: _ClassVar[int]
        key: str
        value: str
        def __init__(self, key: _Optional[str] = ..., value: _Optional[str] = ...) -> None: ...
    PIN_ID_FIELD_NUMBER: _ClassVar[int]
    POSITION_ENU_FIELD_NUMBER: _ClassVar[int]
    POSITION_WGS84_FIELD_NUMBER: _ClassVar[int]
    IMAGE_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    CONDITION_STATE_FIELD_NUMBER: _ClassVar[int]
    NOTE_FIELD_NUMBER: _ClassVar[int]
    INSPECTOR_FIELD_NUMBER: _ClassVar[int]
    PROPERTIES_FIELD_NUMBER: _ClassVar[int]
    FINDING_REF_FIELD_NUMBER: _ClassVar[int]
    ACTION_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    MEASUREMENT_FIELD_NUMBER: _ClassVar[int]
    pin_id: str
    position_enu: _common_pb2.Vector3
    position_wgs84: _common_pb2.GeoPoint
    image_id: str
    object_class: _common_pb2.ObjectClass
    condition_state: int
    note: str
    inspector: str
    properties: _containers.ScalarMap[str, str]
    finding_ref: str
    action: PinAction
    element_id: str
    measurement: PinMeasurement
    def __init__(self, pin_id: _Optional[str] = ..., position_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., position_wgs84: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., image_id: _Optional[str] = ..., object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., condition_state: _Optional[int] = ..., note: _Optional[str] = ..., inspector: _Optional[str] = ..., properties: _Optional[_Mapping[str, str]] = ..., finding_ref: _Optional[str] = ..., action: _Optional[_Union[PinAction, str]] = ..., element_id: _Optional[str] = ..., measurement: _Optional[_Union[PinMeasurement, _Mapping]] = ...) -> None: ...

class CrackWidthLimits(_message.Message):
    __slots__ = ("cs2_min_mm", "cs3_min_mm")
    CS2_MIN_MM_FIELD_NUMBER: _ClassVar[int]
    CS3_MIN_MM_FIELD_NUMBER: _ClassVar[int]
    cs2_min_mm: float
    cs3_min_mm: float
    def __init__(self, cs2_min_mm: _Optional[float] = ..., cs3_min_mm: _Optional[float] = ...) -> None: ...

class BuildReportOptions(_message.Message):
    __slots__ = ("formats", "template", "units", "locale", "viewer_base_url", "photos_per_finding", "photo_crop_margin", "crack_width_limits", "min_confidence", "omit_orthoviews", "comparison")
    FORMATS_FIELD_NUMBER: _ClassVar[int]
    TEMPLATE_FIELD_NUMBER: _ClassVar[int]
    UNITS_FIELD_NUMBER: _ClassVar[int]
    LOCALE_FIELD_NUMBER: _ClassVar[int]
    VIEWER_BASE_URL_FIELD_NUMBER: _ClassVar[int]
    PHOTOS_PER_FINDING_FIELD_NUMBER: _ClassVar[int]
    PHOTO_CROP_MARGIN_FIELD_NUMBER: _ClassVar[int]
    CRACK_WIDTH_LIMITS_FIELD_NUMBER: _ClassVar[int]
    MIN_CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    OMIT_ORTHOVIEWS_FIELD_NUMBER: _ClassVar[int]
    COMPARISON_FIELD_NUMBER: _ClassVar[int]
    formats: _containers.RepeatedScalarFieldContainer[ReportFormat]
    template: str
    units: UnitSystem
    locale: str
    viewer_base_url: str
    photos_per_finding: int
    photo_crop_margin: float
    crack_width_limits: CrackWidthLimits
    min_confidence: float
    omit_orthoviews: bool
    comparison: ComparisonOptions
    def __init__(self, formats: _Optional[_Iterable[_Union[ReportFormat, str]]] = ..., template: _Optional[str] = ..., units: _Optional[_Union[UnitSystem, str]] = ..., locale: _Optional[str] = ..., viewer_base_url: _Optional[str] = ..., photos_per_finding: _Optional[int] = ..., photo_crop_margin: _Optional[float] = ..., crack_width_limits: _Optional[_Union[CrackWidthLimits, _Mapping]] = ..., min_confidence: _Optional[float] = ..., omit_orthoviews: _Optional[bool] = ..., comparison: _Optional[_Union[ComparisonOptions, _Mapping]] = ...) -> None: ...

class ComparisonOptions(_message.Message):
    __slots__ = ("match_distance_m", "growth_fraction")
    MATCH_DISTANCE_M_FIELD_NUMBER: _ClassVar[int]
    GROWTH_FRACTION_FIELD_NUMBER: _ClassVar[int]
    match_distance_m: float
    growth_fraction: float
    def __init__(self, match_distance_m: _Optional[float] = ..., growth_fraction: _Optional[float] = ...) -> None: ...

class BuildReportRequest(_message.Message):
    __slots__ = ("inspection", "request_id", "bridge", "inspection_info", "elements", "defects", "missing_bolts", "orthoviews", "pins", "cameras", "result_files", "previous_inspection", "options", "surface")
    INSPECTION_FIELD_NUMBER: _ClassVar[int]
    REQUEST_ID_FIELD_NUMBER: _ClassVar[int]
    BRIDGE_FIELD_NUMBER: _ClassVar[int]
    INSPECTION_INFO_FIELD_NUMBER: _ClassVar[int]
    ELEMENTS_FIELD_NUMBER: _ClassVar[int]
    DEFECTS_FIELD_NUMBER: _ClassVar[int]
    MISSING_BOLTS_FIELD_NUMBER: _ClassVar[int]
    ORTHOVIEWS_FIELD_NUMBER: _ClassVar[int]
    PINS_FIELD_NUMBER: _ClassVar[int]
    CAMERAS_FIELD_NUMBER: _ClassVar[int]
    RESULT_FILES_FIELD_NUMBER: _ClassVar[int]
    PREVIOUS_INSPECTION_FIELD_NUMBER: _ClassVar[int]
    OPTIONS_FIELD_NUMBER: _ClassVar[int]
    SURFACE_FIELD_NUMBER: _ClassVar[int]
    inspection: str
    request_id: str
    bridge: BridgeInfo
    inspection_info: InspectionInfo
    elements: _containers.RepeatedCompositeFieldContainer[_domain_pb2.BridgeElement]
    defects: _containers.RepeatedCompositeFieldContainer[_domain_pb2.Defect3D]
    missing_bolts: _containers.RepeatedCompositeFieldContainer[_bolt_tda_pb2.MissingBolt]
    orthoviews: _containers.RepeatedCompositeFieldContainer[_mapper_pb2.RenderedOrthoview]
    pins: _containers.RepeatedCompositeFieldContainer[Pin]
    cameras: _mapper_pb2.CameraSet
    result_files: _containers.RepeatedCompositeFieldContainer[_common_pb2.ArtifactRef]
    previous_inspection: str
    options: BuildReportOptions
    surface: _common_pb2.ArtifactRef
    def __init__(self, inspection: _Optional[str] = ..., request_id: _Optional[str] = ..., bridge: _Optional[_Union[BridgeInfo, _Mapping]] = ..., inspection_info: _Optional[_Union[InspectionInfo, _Mapping]] = ..., elements: _Optional[_Iterable[_Union[_domain_pb2.BridgeElement, _Mapping]]] = ..., defects: _Optional[_Iterable[_Union[_domain_pb2.Defect3D, _Mapping]]] = ..., missing_bolts: _Optional[_Iterable[_Union[_bolt_tda_pb2.MissingBolt, _Mapping]]] = ..., orthoviews: _Optional[_Iterable[_Union[_mapper_pb2.RenderedOrthoview, _Mapping]]] = ..., pins: _Optional[_Iterable[_Union[Pin, _Mapping]]] = ..., cameras: _Optional[_Union[_mapper_pb2.CameraSet, _Mapping]] = ..., result_files: _Optional[_Iterable[_Union[_common_pb2.ArtifactRef, _Mapping]]] = ..., previous_inspection: _Optional[str] = ..., options: _Optional[_Union[BuildReportOptions, _Mapping]] = ..., surface: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ...) -> None: ...

class ReportFinding(_message.Message):
    __slots__ = ("finding_id", "source_id", "object_class", "element_id", "span_number", "position", "size_text", "condition_state", "photos", "photo_image_ids", "viewer_url", "change", "note", "previous_finding_id", "growth_text", "defect_element_number", "confidence", "position_enu", "reviewed_by")
    FINDING_ID_FIELD_NUMBER: _ClassVar[int]
    SOURCE_ID_FIELD_NUMBER: _ClassVar[int]
    OBJECT_CLASS_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    SPAN_NUMBER_FIELD_NUMBER: _ClassVar[int]
    POSITION_FIELD_NUMBER: _ClassVar[int]
    SIZE_TEXT_FIELD_NUMBER: _ClassVar[int]
    CONDITION_STATE_FIELD_NUMBER: _ClassVar[int]
    PHOTOS_FIELD_NUMBER: _ClassVar[int]
    PHOTO_IMAGE_IDS_FIELD_NUMBER: _ClassVar[int]
    VIEWER_URL_FIELD_NUMBER: _ClassVar[int]
    CHANGE_FIELD_NUMBER: _ClassVar[int]
    NOTE_FIELD_NUMBER: _ClassVar[int]
    PREVIOUS_FINDING_ID_FIELD_NUMBER: _ClassVar[int]
    GROWTH_TEXT_FIELD_NUMBER: _ClassVar[int]
    DEFECT_ELEMENT_NUMBER_FIELD_NUMBER: _ClassVar[int]
    CONFIDENCE_FIELD_NUMBER: _ClassVar[int]
    POSITION_ENU_FIELD_NUMBER: _ClassVar[int]
    REVIEWED_BY_FIELD_NUMBER: _ClassVar[int]
    finding_id: str
    source_id: str
    object_class: _common_pb2.ObjectClass
    element_id: str
    span_number: int
    position: _common_pb2.GeoPoint
    size_text: str
    condition_state: int
    photos: _containers.RepeatedCompositeFieldContainer[_common_pb2.ArtifactRef]
    photo_image_ids: _containers.RepeatedScalarFieldContainer[str]
    viewer_url: str
    change: FindingChange
    note: str
    previous_finding_id: str
    growth_text: str
    defect_element_number: int
    confidence: float
    position_enu: _common_pb2.Vector3
    reviewed_by: str
    def __init__(self, finding_id: _Optional[str] = ..., source_id: _Optional[str] = ..., object_class: _Optional[_Union[_common_pb2.ObjectClass, str]] = ..., element_id: _Optional[str] = ..., span_number: _Optional[int] = ..., position: _Optional[_Union[_common_pb2.GeoPoint, _Mapping]] = ..., size_text: _Optional[str] = ..., condition_state: _Optional[int] = ..., photos: _Optional[_Iterable[_Union[_common_pb2.ArtifactRef, _Mapping]]] = ..., photo_image_ids: _Optional[_Iterable[str]] = ..., viewer_url: _Optional[str] = ..., change: _Optional[_Union[FindingChange, str]] = ..., note: _Optional[str] = ..., previous_finding_id: _Optional[str] = ..., growth_text: _Optional[str] = ..., defect_element_number: _Optional[int] = ..., confidence: _Optional[float] = ..., position_enu: _Optional[_Union[_common_pb2.Vector3, _Mapping]] = ..., reviewed_by: _Optional[str] = ...) -> None: ...

class DefectCondition(_message.Message):
    __slots__ = ("defect_element_number", "display_name", "quantity_per_state", "finding_ids")
    DEFECT_ELEMENT_NUMBER_FIELD_NUMBER: _ClassVar[int]
    DISPLAY_NAME_FIELD_NUMBER: _ClassVar[int]
    QUANTITY_PER_STATE_FIELD_NUMBER: _ClassVar[int]
    FINDING_IDS_FIELD_NUMBER: _ClassVar[int]
    defect_element_number: int
    display_name: str
    quantity_per_state: _containers.RepeatedScalarFieldContainer[float]
    finding_ids: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, defect_element_number: _Optional[int] = ..., display_name: _Optional[str] = ..., quantity_per_state: _Optional[_Iterable[float]] = ..., finding_ids: _Optional[_Iterable[str]] = ...) -> None: ...

class ElementCondition(_message.Message):
    __slots__ = ("element_id", "aashto_element_number", "display_name", "unit", "total_quantity", "quantity_per_state", "defects", "span_number", "soundness", "parent_element_number")
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    AASHTO_ELEMENT_NUMBER_FIELD_NUMBER: _ClassVar[int]
    DISPLAY_NAME_FIELD_NUMBER: _ClassVar[int]
    UNIT_FIELD_NUMBER: _ClassVar[int]
    TOTAL_QUANTITY_FIELD_NUMBER: _ClassVar[int]
    QUANTITY_PER_STATE_FIELD_NUMBER: _ClassVar[int]
    DEFECTS_FIELD_NUMBER: _ClassVar[int]
    SPAN_NUMBER_FIELD_NUMBER: _ClassVar[int]
    SOUNDNESS_FIELD_NUMBER: _ClassVar[int]
    PARENT_ELEMENT_NUMBER_FIELD_NUMBER: _ClassVar[int]
    element_id: str
    aashto_element_number: int
    display_name: str
    unit: str
    total_quantity: float
    quantity_per_state: _containers.RepeatedScalarFieldContainer[float]
    defects: _containers.RepeatedCompositeFieldContainer[DefectCondition]
    span_number: int
    soundness: SoundnessLevel
    parent_element_number: int
    def __init__(self, element_id: _Optional[str] = ..., aashto_element_number: _Optional[int] = ..., display_name: _Optional[str] = ..., unit: _Optional[str] = ..., total_quantity: _Optional[float] = ..., quantity_per_state: _Optional[_Iterable[float]] = ..., defects: _Optional[_Iterable[_Union[DefectCondition, _Mapping]]] = ..., span_number: _Optional[int] = ..., soundness: _Optional[_Union[SoundnessLevel, str]] = ..., parent_element_number: _Optional[int] = ...) -> None: ...

class ElementConditionChange(_message.Message):
    __slots__ = ("element_id", "aashto_element_number", "previous_quantity_per_state", "quantity_per_state", "previous_soundness", "soundness", "worsened")
    ELEMENT_ID_FIELD_NUMBER: _ClassVar[int]
    AASHTO_ELEMENT_NUMBER_FIELD_NUMBER: _ClassVar[int]
    PREVIOUS_QUANTITY_PER_STATE_FIELD_NUMBER: _ClassVar[int]
    QUANTITY_PER_STATE_FIELD_NUMBER: _ClassVar[int]
    PREVIOUS_SOUNDNESS_FIELD_NUMBER: _ClassVar[int]
    SOUNDNESS_FIELD_NUMBER: _ClassVar[int]
    WORSENED_FIELD_NUMBER: _ClassVar[int]
    element_id: str
    aashto_element_number: int
    previous_quantity_per_state: _containers.RepeatedScalarFieldContainer[float]
    quantity_per_state: _containers.RepeatedScalarFieldContainer[float]
    previous_soundness: SoundnessLevel
    soundness: SoundnessLevel
    worsened: bool
    def __init__(self, element_id: _Optional[str] = ..., aashto_element_number: _Optional[int] = ..., previous_quantity_per_state: _Optional[_Iterable[float]] = ..., quantity_per_state: _Optional[_Iterable[float]] = ..., previous_soundness: _Optional[_Union[SoundnessLevel, str]] = ..., soundness: _Optional[_Union[SoundnessLevel, str]] = ..., worsened: _Optional[bool] = ...) -> None: ...

class InspectionComparison(_message.Message):
    __slots__ = ("previous_inspection", "previous_record", "new_count", "unchanged_count", "grown_count", "not_found_previous_ids", "elements")
    PREVIOUS_INSPECTION_FIELD_NUMBER: _ClassVar[int]
    PREVIOUS_RECORD_FIELD_NUMBER: _ClassVar[int]
    NEW_COUNT_FIELD_NUMBER: _ClassVar[int]
    UNCHANGED_COUNT_FIELD_NUMBER: _ClassVar[int]
    GROWN_COUNT_FIELD_NUMBER: _ClassVar[int]
    NOT_FOUND_PREVIOUS_IDS_FIELD_NUMBER: _ClassVar[int]
    ELEMENTS_FIELD_NUMBER: _ClassVar[int]
    previous_inspection: str
    previous_record: _common_pb2.ArtifactRef
    new_count: int
    unchanged_count: int
    grown_count: int
    not_found_previous_ids: _containers.RepeatedScalarFieldContainer[str]
    elements: _containers.RepeatedCompositeFieldContainer[ElementConditionChange]
    def __init__(self, previous_inspection: _Optional[str] = ..., previous_record: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., new_count: _Optional[int] = ..., unchanged_count: _Optional[int] = ..., grown_count: _Optional[int] = ..., not_found_previous_ids: _Optional[_Iterable[str]] = ..., elements: _Optional[_Iterable[_Union[ElementConditionChange, _Mapping]]] = ...) -> None: ...

class BuildReportResponse(_message.Message):
    __slots__ = ("pdf", "xlsx", "html", "json", "findings", "elements", "finding_counts", "page_count", "warnings", "fhwa_xml", "element_totals", "comparison", "record", "photo_count")
    PDF_FIELD_NUMBER: _ClassVar[int]
    XLSX_FIELD_NUMBER: _ClassVar[int]
    HTML_FIELD_NUMBER: _ClassVar[int]
    JSON_FIELD_NUMBER: _ClassVar[int]
    FINDINGS_FIELD_NUMBER: _ClassVar[int]
    ELEMENTS_FIELD_NUMBER: _ClassVar[int]
    FINDING_COUNTS_FIELD_NUMBER: _ClassVar[int]
    PAGE_COUNT_FIELD_NUMBER: _ClassVar[int]
    WARNINGS_FIELD_NUMBER: _ClassVar[int]
    FHWA_XML_FIELD_NUMBER: _ClassVar[int]
    ELEMENT_TOTALS_FIELD_NUMBER: _ClassVar[int]
    COMPARISON_FIELD_NUMBER: _ClassVar[int]
    RECORD_FIELD_NUMBER: _ClassVar[int]
    PHOTO_COUNT_FIELD_NUMBER: _ClassVar[int]
    pdf: _common_pb2.ArtifactRef
    xlsx: _common_pb2.ArtifactRef
    html: _common_pb2.ArtifactRef
    json: _common_pb2.ArtifactRef
    findings: _containers.RepeatedCompositeFieldContainer[ReportFinding]
    elements: _containers.RepeatedCompositeFieldContainer[ElementCondition]
    finding_counts: _containers.RepeatedCompositeFieldContainer[_domain_pb2.ObjectClassCount]
    page_count: int
    warnings: _containers.RepeatedScalarFieldContainer[str]
    fhwa_xml: _common_pb2.ArtifactRef
    element_totals: _containers.RepeatedCompositeFieldContainer[ElementCondition]
    comparison: InspectionComparison
    record: _common_pb2.ArtifactRef
    photo_count: int
    def __init__(self, pdf: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., xlsx: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., html: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., json: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., findings: _Optional[_Iterable[_Union[ReportFinding, _Mapping]]] = ..., elements: _Optional[_Iterable[_Union[ElementCondition, _Mapping]]] = ..., finding_counts: _Optional[_Iterable[_Union[_domain_pb2.ObjectClassCount, _Mapping]]] = ..., page_count: _Optional[int] = ..., warnings: _Optional[_Iterable[str]] = ..., fhwa_xml: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., element_totals: _Optional[_Iterable[_Union[ElementCondition, _Mapping]]] = ..., comparison: _Optional[_Union[InspectionComparison, _Mapping]] = ..., record: _Optional[_Union[_common_pb2.ArtifactRef, _Mapping]] = ..., photo_count: _Optional[int] = ...) -> None: ...

class BuildReportMetadata(_message.Message):
    __slots__ = ("info", "findings_done", "findings_total", "pages_rendered")
    INFO_FIELD_NUMBER: _ClassVar[int]
    FINDINGS_DONE_FIELD_NUMBER: _ClassVar[int]
    FINDINGS_TOTAL_FIELD_NUMBER: _ClassVar[int]
    PAGES_RENDERED_FIELD_NUMBER: _ClassVar[int]
    info: _common_pb2.OperationInfo
    findings_done: int
    findings_total: int
    pages_rendered: int
    def __init__(self, info: _Optional[_Union[_common_pb2.OperationInfo, _Mapping]] = ..., findings_done: _Optional[int] = ..., findings_total: _Optional[int] = ..., pages_rendered: _Optional[int] = ...) -> None: ...
