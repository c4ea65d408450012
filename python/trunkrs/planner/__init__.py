"""The planner: the genetic algorithm over a torque and start angle or over obstacle layouts
(:mod:`~trunkrs.planner.api`), its run-time forecast (:mod:`~trunkrs.planner.estimate`) and its
plots (:mod:`~trunkrs.planner.plots`, which need matplotlib). ``trunkrs.plan``,
``trunkrs.plan_obstacles``, ``trunkrs.cost_map``, ``trunkrs.PlanResult`` and
``trunkrs.PlanProblem`` are the same objects as here."""

from __future__ import annotations

from trunkrs.planner import api
from trunkrs.planner.api import *  # noqa: F403  (the API's names, listed once in api.__all__)
from trunkrs.planner.api import DEFAULT_MAX_EVALUATIONS

__all__ = [*api.__all__, "DEFAULT_MAX_EVALUATIONS"]
