"""What a stage's request is built from: the run's bridge, inspection, spec, images and earlier responses."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from google.protobuf import message as pb_message

from bridgeinspect.bolt_tda.v1 import bolt_tda_pb2
from bridgeinspect.common.v1 import common_pb2
from bridgeinspect.detector.v1 import detector_pb2
from bridgeinspect.gateway.v1 import gateway_pb2 as gw
from bridgeinspect.mapper.v1 import mapper_pb2
from bridgeinspect.planner.v1 import planner_pb2
from bridgeinspect.quality_sim.v1 import quality_sim_pb2 as qs
from bridgeinspect.reporter.v1 import reporter_pb2
from bridgeinspect.sfm.v1 import sfm_pb2

Stage = gw.PipelineStage
M = TypeVar("M", bound=pb_message.Message)


@dataclass
class Skip:
    """A stage that does not run, and why."""

    reason: str


@dataclass
class Fail:
    """A stage that cannot run although the run needs it (an input an earlier stage should have made is
    missing): the stage fails with the reason, and the run with it."""

    reason: str


class StageOutput(Generic[M]):
    """The typed accessor of one stage's response on `Outputs` (`outputs.twin()`; None when it did not answer)."""

    def __init__(self, stage: int, cls: type[M]) -> None:
        self.stage, self.cls = stage, cls

    def __get__(self, outputs: Outputs, owner: type | None = None) -> Callable[[], M | None]:
        return lambda: outputs.get(self.stage, self.cls)


@dataclass
class Outputs:
    """Earlier stages' responses, with one typed accessor per stage (None when the stage did not answer)."""

    by_stage: dict[int, pb_message.Message] = field(default_factory=dict)

    def get(self, stage: int, cls: type[M]) -> M | None:
        msg = self.by_stage.get(stage)
        return msg if isinstance(msg, cls) else None

    def __setitem__(self, stage: int, msg: pb_message.Message) -> None:
        self.by_stage[stage] = msg

    def __getitem__(self, stage: int) -> pb_message.Message:
        return self.by_stage[stage]

    twin = StageOutput(Stage.PIPELINE_STAGE_GENERATE_TWIN, qs.GenerateTwinResponse)
    plan = StageOutput(Stage.PIPELINE_STAGE_PLAN_FLIGHT, planner_pb2.PlanFlightResponse)
    evaluation = StageOutput(Stage.PIPELINE_STAGE_EVALUATE_PLAN, qs.EvaluatePlanResponse)
    capture = StageOutput(Stage.PIPELINE_STAGE_SIMULATE_CAPTURE, qs.SimulateCaptureResponse)
    sampled_cloud = StageOutput(Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD, qs.SamplePointCloudResponse)
    reconstruction = StageOutput(Stage.PIPELINE_STAGE_RECONSTRUCT, sfm_pb2.ReconstructResponse)
    detections = StageOutput(Stage.PIPELINE_STAGE_DETECT, detector_pb2.DetectResponse)
    located = StageOutput(Stage.PIPELINE_STAGE_LOCATE_OBJECTS, mapper_pb2.LocateObjectsResponse)
    mapped = StageOutput(Stage.PIPELINE_STAGE_MAP_DETECTIONS, mapper_pb2.MapDetectionsResponse)
    components = StageOutput(Stage.PIPELINE_STAGE_SEGMENT_COMPONENTS, mapper_pb2.SegmentComponentsResponse)
    missing_bolts = StageOutput(Stage.PIPELINE_STAGE_FIND_MISSING_BOLTS, bolt_tda_pb2.FindMissingBoltsResponse)
    orthoviews = StageOutput(Stage.PIPELINE_STAGE_RENDER_ORTHOVIEW, mapper_pb2.RenderOrthoviewResponse)
    report = StageOutput(Stage.PIPELINE_STAGE_BUILD_REPORT, reporter_pb2.BuildReportResponse)


@dataclass
class StageInputs:
    """What a stage's request is built from."""

    inspection: gw.Inspection
    bridge: gw.Bridge
    spec: gw.RunSpec
    images: list[common_pb2.ImageView]
    outputs: Outputs = field(default_factory=Outputs)
    request_id: str = ""
    stages: tuple[int, ...] = ()  # every stage of the run, so a stage can prepare what a later one needs
    # The inspection's pins (viewer) that confirm, correct, reject or add findings, as the reporter takes them.
    pins: list[reporter_pb2.Pin] = field(default_factory=list)
