"""canav — cellular-automata robot navigation with odometry calibration.

Public API::

    canav.load_scenario(name_or_path) -> Scenario
    canav.load_map(path, cell_size=None) -> GridMap
    canav.plan(scenario_or_grid, model="behring", start=None, heading=None) -> Plan
    canav.run(scenario, model="behring", robot=None, calibration=None, seed=0, **overrides) -> RunResult
    canav.ca.enlarge / goal_distance / distance_to_free / obstacle_proximity (+ *_reference)
"""
__version__ = "0.1.0"

from canav import ca
from canav.experiment.scenario import Scenario, load_scenario
from canav.grid import Cell, GridMap
from canav.maps import load_map
from canav.planning import Plan, PlannerConfig, plan


def __getattr__(name):  # the simulator is imported on first use (keeps `canav plan` light)
    if name in ("run", "RunResult"):
        from canav.experiment import run as _run
        return getattr(_run, name)
    raise AttributeError(f"module 'canav' has no attribute {name!r}")


__all__ = ["Cell", "GridMap", "Plan", "PlannerConfig", "Scenario", "ca", "load_map", "load_scenario", "plan", "run"]
