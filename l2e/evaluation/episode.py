"""Run one exploration episode with a planner and record what happened, second by second."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

from l2e.evaluation.coverage import coverage_auc, time_to_coverage_s
from l2e.evaluation.planners import make_planner
from l2e.explore.planners import Planner
from l2e.sim.env import ExplorationEnv, SimConfig


@dataclass
class EpisodeResult:
    home: str
    planner: str
    seed: int
    explored_m2: float
    coverage: float
    collisions: int
    sim_time_s: float
    decisions: int
    terminated: bool
    wall_s: float
    goal_switches: int = 0
    """decisions that left a goal that was still a viewpoint (dithering shows here)"""
    budget_s: float = float("nan")
    explorable_m2: float = float("nan")
    """what the sensor can see from where the robot can drive (coverage's denominator)"""
    t90_s: float | None = None
    """sim time to 90 % coverage of the explorable area; None (empty in the CSV) if never"""
    t99_s: float | None = None
    auc: float = float("nan")
    """mean coverage over the budget (0..1): higher when the area comes sooner"""
    path_length_m: float = float("nan")
    area_curve: list[tuple[float, float]] = field(default_factory=list)
    """(sim time s, explored m2) after every decision"""
    coverage_curve: list[tuple[float, float]] = field(default_factory=list)
    """(sim time s, coverage 0..1) after every decision"""

    def summary(self) -> dict:
        out = asdict(self)
        out.pop("area_curve")
        out.pop("coverage_curve")
        return out

    @classmethod
    def from_dict(cls, fields: dict) -> EpisodeResult:
        """An episode as `asdict` or episodes.json wrote it (JSON turns the curves' points into
        lists; they come back as tuples)."""
        return cls(
            **{
                **fields,
                "area_curve": [tuple(p) for p in fields["area_curve"]],
                "coverage_curve": [tuple(p) for p in fields.get("coverage_curve", [])],
            }
        )


def run_episode(
    env: ExplorationEnv,
    planner: Planner | str,
    seed: int,
    home: str | None = None,
    on_step=None,
) -> EpisodeResult:
    """Reset `env` with `seed` (and `home`), let `planner` choose until the episode ends."""
    planner_name = planner if isinstance(planner, str) else planner.name
    planner = make_planner(planner) if isinstance(planner, str) else planner
    start = time.perf_counter()
    observation, info = env.reset(seed=seed, options={"home": home} if home else None)
    planner.reset(seed)
    curve = [(info["sim_time_s"], info["explored_m2"])]
    coverage_curve = [(info["sim_time_s"], env.coverage())]
    decisions, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        action = planner.select(env.decision.viewpoints, observation, env.decision)
        observation, _, terminated, truncated, info = env.step(action)
        decisions += 1
        curve.append((info["sim_time_s"], info["explored_m2"]))
        coverage_curve.append((info["sim_time_s"], info.get("coverage", float("nan"))))
        if on_step is not None:
            on_step(env, action, info)
    return EpisodeResult(
        home=info["home"],
        planner=planner_name,
        seed=seed,
        explored_m2=info["explored_m2"],
        coverage=env.coverage(),
        collisions=info["collisions"],
        sim_time_s=info["sim_time_s"],
        decisions=decisions,
        terminated=terminated,
        wall_s=time.perf_counter() - start,
        goal_switches=info["goal_switches"],
        budget_s=env.budget_s,
        explorable_m2=env.explorable_m2,
        t90_s=time_to_coverage_s(coverage_curve, 0.9),
        t99_s=time_to_coverage_s(coverage_curve, 0.99),
        auc=coverage_auc(coverage_curve, env.budget_s),
        path_length_m=env.path_length_m,
        area_curve=curve,
        coverage_curve=coverage_curve,
    )


def evaluation_env(home: str, config: SimConfig | None = None, planner=None) -> ExplorationEnv:
    """An env for evaluation: the home's own budget, random start per seed, and the image size a
    learned planner was trained on (and its path marks, tour columns and clock horizon); for a
    planner that reads no observation (the rules), none is computed."""
    from dataclasses import replace

    config = replace(config or SimConfig(), home=home)
    trained = {  # what the planner's state was in training, where it says (None or False: not)
        "image_size_px": getattr(planner, "image_size_px", None),
        "path_in_image": getattr(planner, "path_in_image", False),
        "tour_features": getattr(planner, "tour_in_state", False),
        "time_horizon_s": getattr(planner, "time_horizon_s", None),
    }
    overrides = {field: value for field, value in trained.items() if value}
    if overrides:
        config = replace(config, state=replace(config.state, **overrides))
    if planner is not None and not getattr(planner, "reads_observation", True):
        config = replace(config, observe=False)
    return ExplorationEnv(config)
