"""Planner settings: the shared ones plus where quality-sim's EvaluatePlan is served (for options.optimize)."""

from __future__ import annotations

from pydantic import Field

from bridgeinspect.core.config import ServiceSettings


class PlannerSettings(ServiceSettings):
    """Planner settings: the shared ones plus where quality-sim's EvaluatePlan is served."""

    quality_sim_target: str = Field(default="", description="host:port of quality-sim for optimize; empty: off.")
