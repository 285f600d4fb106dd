"""Planner settings (a frozen dataclass) and their validation."""
from __future__ import annotations

from dataclasses import asdict, dataclass, replace

from canav.errors import InputError

MODELS = ("behring", "oliveira", "heading")
NEIGHBOURHOODS = ("moore", "von_neumann")
PROXIMITY_METRICS = ("chebyshev", "manhattan")


@dataclass(frozen=True)
class PlannerConfig:
    """How to plan (SPEC §3–4).

    Parameters
    ----------
    model : {"behring", "oliveira", "heading"}
        Behring et al. (2000): plan once. Oliveira et al. (2015): three diffusions, re-plan.
        ``"heading"`` (extension, SPEC §4.5): Behring with the heading-augmented goal distance,
        which charges ``turn_cost`` per 45° of rotation and so minimises moves plus turns; plans once.
    enlarge : int
        Safety-area growth steps k (obstacle value of a real obstacle is k + 1).
    neighbourhood : {"moore", "von_neumann"}
        Neighbourhood of the goal-distance diffusion and of the path's moves.
    proximity : {"chebyshev", "manhattan"}
        Obstacle-proximity measure used by the Oliveira tie-break inside safety areas.
    replan_every : int
        Oliveira: re-plan from the odometry estimate every this many moves (0 = never).
    keep_heading : bool
        Oliveira: among equal-cost cells prefer the move that keeps the current heading before
        the Euclidean tie-break (SPEC §4.5 **[choice]**; False: the Euclidean rule alone, as Behring).
    turn_cost : int
        ``"heading"`` model: cost of one 45° rotation, in moves.
    enlarge_border : bool
        Treat the map border as a real obstacle for the enlargement and the obstacle proximity, so
        the safety area also lines the walls (an extension; the papers enlarge real obstacles
        only, and SPEC §9's map needs its border rows, so the default is False).
    """

    model: str = "behring"
    enlarge: int = 1
    neighbourhood: str = "moore"
    proximity: str = "chebyshev"
    replan_every: int = 5
    keep_heading: bool = True
    turn_cost: int = 1
    enlarge_border: bool = False

    def __post_init__(self):
        check_choice(self.model, MODELS, "model")
        check_choice(self.neighbourhood, NEIGHBOURHOODS, "neighbourhood")
        check_choice(self.proximity, PROXIMITY_METRICS, "proximity")
        check_count(self.enlarge, "enlarge")
        check_count(self.replan_every, "replan_every")
        check_count(self.turn_cost, "turn_cost")
        for name in ("keep_heading", "enlarge_border"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(f"{name}: expected true or false, got {getattr(self, name)!r}")

    def with_(self, **changes) -> "PlannerConfig":
        """A copy with some fields changed (``None`` values are ignored)."""
        return replace(self, **{k: v for k, v in changes.items() if v is not None})

    def to_dict(self) -> dict:
        return asdict(self)


def check_choice(value, choices, name: str) -> str:
    if value not in choices:
        raise InputError(f"{name}: unknown value {value!r} (choose from {', '.join(choices)})")
    return value


def check_count(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise InputError(f"{name}: expected a whole number >= 0, got {value!r}")
    return value
