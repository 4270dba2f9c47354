"""The pipeline's stages: which service RPC each runs, how its request is built, and its retry and timeout policy.

Adding a stage is one row in STAGES, its builder in builders.py and its enum value in gateway.proto; the
runner reads everything else from here. Each stage declares its own policy beside its definition, as
Temporal declares activity options, instead of constants inside the runner.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from google.protobuf import message as pb_message

from bridgeinspect.core import registry
from bridgeinspect.gateway.pipeline import builders
from bridgeinspect.gateway.pipeline.inputs import Fail, Skip, StageInputs
from bridgeinspect.gateway.v1 import gateway_pb2 as gw

Stage = gw.PipelineStage


@dataclass(frozen=True)
class StagePolicy:
    """How the runner treats a stage's call and operation (the stage's activity options)."""

    call_attempts: int = 5  # starting the operation, tries while the service answers UNAVAILABLE
    backoff_s: float = 1.0  # wait before try n+1 is n * backoff_s (cancel is checked every 0.5 s)
    call_timeout_s: float = 60.0  # deadline of the call that starts the operation
    reruns: int = 3  # times an operation failed OPERATION_INTERRUPTED (its service restarted) runs again
    poll_s: float = 1.0  # WaitOperation interval while following it


Builder = Callable[[StageInputs], "pb_message.Message | Skip | Fail"]


@dataclass(frozen=True)
class StageDef:
    """One stage: the service (a registry name), its RPC, the request builder and the policy."""

    stage: int
    service: str
    method: str
    build: Builder
    policy: StagePolicy = StagePolicy()

    @property
    def grpc_method(self) -> str:
        return f"/{registry.entry(self.service).grpc_service}/{self.method}"


STAGES: tuple[StageDef, ...] = (
    StageDef(Stage.PIPELINE_STAGE_GENERATE_TWIN, "quality-sim", "GenerateTwin", builders.generate_twin),
    StageDef(Stage.PIPELINE_STAGE_PLAN_FLIGHT, "planner", "PlanFlight", builders.plan_flight),
    StageDef(Stage.PIPELINE_STAGE_EVALUATE_PLAN, "quality-sim", "EvaluatePlan", builders.evaluate_plan),
    StageDef(Stage.PIPELINE_STAGE_SIMULATE_CAPTURE, "quality-sim", "SimulateCapture", builders.simulate_capture),
    StageDef(Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD, "quality-sim", "SamplePointCloud",
             builders.sample_point_cloud),
    StageDef(Stage.PIPELINE_STAGE_RECONSTRUCT, "sfm", "Reconstruct", builders.reconstruct),
    StageDef(Stage.PIPELINE_STAGE_DETECT, "detector", "Detect", builders.detect),
    StageDef(Stage.PIPELINE_STAGE_LOCATE_OBJECTS, "mapper", "LocateObjects", builders.locate_objects),
    # Components before mapping the detections, so that each mapped defect names the component it lies on.
    StageDef(Stage.PIPELINE_STAGE_SEGMENT_COMPONENTS, "mapper", "SegmentComponents", builders.segment_components),
    StageDef(Stage.PIPELINE_STAGE_MAP_DETECTIONS, "mapper", "MapDetections", builders.map_detections),
    StageDef(Stage.PIPELINE_STAGE_FIND_MISSING_BOLTS, "bolt-tda", "FindMissingBolts", builders.find_missing_bolts),
    StageDef(Stage.PIPELINE_STAGE_RENDER_ORTHOVIEW, "mapper", "RenderOrthoview", builders.render_orthoview),
    StageDef(Stage.PIPELINE_STAGE_BUILD_REPORT, "reporter", "BuildReport", builders.build_report),
)
BY_STAGE = {s.stage: s for s in STAGES}
ORDER = {s.stage: k for k, s in enumerate(STAGES)}  # the order stages run in, whatever order a spec lists them
TWIN_STAGES = (Stage.PIPELINE_STAGE_GENERATE_TWIN, Stage.PIPELINE_STAGE_SIMULATE_CAPTURE,
               Stage.PIPELINE_STAGE_SAMPLE_POINT_CLOUD)
PLAN_STAGES = (Stage.PIPELINE_STAGE_PLAN_FLIGHT, Stage.PIPELINE_STAGE_EVALUATE_PLAN)


def stage_name(stage: int) -> str:
    return Stage.Name(stage).removeprefix("PIPELINE_STAGE_").lower()


def default_stages(bridge: gw.Bridge, has_images: bool) -> list[int]:
    """Stages a run performs when its spec names none."""
    stages = [s.stage for s in STAGES]
    if not bridge.HasField("synthetic_twin"):
        stages = [s for s in stages if s not in TWIN_STAGES]
    if not len(bridge.geometry.region.vertices) and not bridge.HasField("synthetic_twin") and has_images:
        stages = [s for s in stages if s not in PLAN_STAGES]
    return stages
