"""CA planners: Behring et al. (2000) and Oliveira et al. (2015). See :mod:`canav.planning.planner`."""
from canav.planning.config import MODELS, PlannerConfig
from canav.planning.path import cells_of, count_turns, descend
from canav.planning.planner import Plan, Planner, route_length
from canav.planning.api import plan

__all__ = ["MODELS", "plan", "Plan", "Planner", "PlannerConfig", "cells_of", "count_turns", "descend", "route_length"]
