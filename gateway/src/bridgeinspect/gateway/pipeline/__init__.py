"""The pipeline of a run: the stage table and policies (stages), request builders (builders), the runner."""

from bridgeinspect.gateway.pipeline.inputs import Fail, Outputs, Skip, StageInputs
from bridgeinspect.gateway.pipeline.runner import PipelineRunner
from bridgeinspect.gateway.pipeline.stages import (
           BY_STAGE,
           ORDER,
           STAGES,
           StageDef,
           StagePolicy,
           default_stages,
           stage_name,
)

__all__ = ["BY_STAGE", "ORDER", "STAGES", "Fail", "Outputs", "PipelineRunner", "Skip", "StageDef", "StageInputs", "StagePolicy",
           "default_stages", "stage_name"]
