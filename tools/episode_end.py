"""Why one episode stopped short: what it left unmapped, where the robot stood, and the way in.

Plays one episode as `l2e explore` does, then reports at its end: the coverage and how it ended
(no viewpoint left, or the budget); the cells the robot could reach on its own map with the usual
inflation margin and with the recovery margin; each frontier left and whether it has a viewpoint
at either margin; and the explorable area it never mapped, with the narrowest clearance on the
ground-truth plan between the start and the largest unmapped part. A passage whose clearance is at
or below the recovery radius (robot radius + `navigation.recovery_margin_m`) is closed to the
planner at its usual margin, and open at the recovery margin only where the map's cells happen to
allow, however the policy chooses (docs/results.md, large home 15). The clearance is a lower bound
to `CLEARANCE_STEP_M`.

  .venv/bin/python tools/episode_end.py large:15 --planner nfig --seed 0 --budget 1800
  .venv/bin/python tools/episode_end.py large:5 --planner l2e:runs/hold4x_seed2/best.pt \
      --budget 1800 --set sim.progress_along_path=true

The head line also says when the coverage came within a point of its end: an episode that ends by
its budget long after that spent the rest driving between goals that mapped almost nothing
(large_5's loop of goals blacklisted on the way, docs/results.md).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from scipy import ndimage

from l2e.cli.options import add_config_args, sim_config
from l2e.evaluation.episode import evaluation_env, run_episode
from l2e.evaluation.planners import make_planner
from l2e.explore.decision import make_decision_state
from l2e.explore.grid import FREE
from l2e.sim.env import SimConfig

CLEARANCE_STEP_M = 0.005
"""the resolution of the bottleneck search (a tenth of a cell)"""


def bottleneck_clearance_m(clearance_m: np.ndarray, a_ij, b_ij, floor_m: float) -> float | None:
    """The largest t such that cells a and b are 8-connected through cells of clearance > t (the
    widest way between them, as a half-width); None when no way clears `floor_m`."""
    best = None
    for t in np.arange(floor_m, float(clearance_m.max()), CLEARANCE_STEP_M):
        labels, _ = ndimage.label(clearance_m > t, structure=np.ones((3, 3)))
        if labels[a_ij] == 0 or labels[a_ij] != labels[b_ij]:
            break
        best = float(t)
    return best


WITHIN_OF_END = 0.01
"""a point of coverage: what a loop of goals that map a cell here and there still adds"""


def time_within_of_end_s(coverage_curve: list[tuple[float, float]]) -> float:
    """The sim time of the first decision whose coverage came within `WITHIN_OF_END` of the
    episode's last (a loop maps a cell now and then: the last growth itself says little)."""
    final = coverage_curve[-1][1]
    return next(t for t, coverage in coverage_curve if coverage >= final - WITHIN_OF_END)


def report(
    home: str, planner_spec: str, seed: int, budget_s: float | None, sim: SimConfig | None = None
) -> list[str]:
    """Play the episode; the report's lines: how it ended, then the robot's reach, then the area.
    `sim` sets the rest of the episode (default SimConfig's defaults)."""
    from dataclasses import replace

    planner = make_planner(planner_spec)
    env = evaluation_env(home, replace(sim or SimConfig(), time_budget_s=budget_s), planner)
    result = run_episode(env, planner, seed)
    x, y, _ = env.trajectory[-1]
    ended = "no reachable viewpoint left" if result.terminated else "the time budget"
    head = (
        f"{home} {planner_spec} seed {seed}: {result.coverage * 100:.1f} % of "
        f"{result.explorable_m2:.1f} m2 at {result.sim_time_s:.0f} s of {env.budget_s:.0f} "
        f"(ended by {ended}); the robot at ({x:.2f}, {y:.2f}) m; {result.collisions} collisions; "
        f"within a point of its end at {time_within_of_end_s(result.coverage_curve):.0f} s"
    )
    return [head, *reach_lines(env, (x, y)), *unmapped_lines(env)]


def reach_lines(env, robot_xy_m: tuple[float, float]) -> list[str]:
    """The robot's reach and the frontiers left, decided again at the usual and at the recovery
    margin (no blacklist); the map's own inflation is put back."""
    grid, config = env.grid, env.config
    radius = config.robot.radius_m
    inflation_before = grid.inflation_radius_m
    lines, states = [], {}
    for name, margin in (("usual", config.navigation.inflation_margin_m),
                         ("recovery", config.navigation.recovery_margin_m)):  # fmt: skip
        grid.inflation_radius_m = radius + margin
        state = make_decision_state(
            grid, robot_xy_m, config.viewpoints, [], config.navigation.proximity_weight
        )
        states[name] = state
        reachable = int(np.isfinite(state.field.distance_m).sum()) if state.field is not None else 0
        lines.append(
            f"  {name} margin ({radius + margin:.2f} m): {reachable} reachable cells, "
            f"{len(state.frontiers)} frontiers, {len(state.viewpoints)} viewpoints"
        )
    grid.inflation_radius_m = inflation_before
    usual = {f.midpoint_ij: f.viewpoint_ij is not None for f in states["usual"].frontiers}
    for frontier in states["recovery"].frontiers:
        fx, fy = grid.ij_to_xy(*frontier.midpoint_ij)
        lines.append(
            f"  frontier at ({fx:.2f}, {fy:.2f}) m, {len(frontier.cells)} cells: viewpoint "
            f"{'yes' if usual.get(frontier.midpoint_ij) else 'no'} at the usual margin, "
            f"{'yes' if frontier.viewpoint_ij is not None else 'no'} at the recovery margin"
        )
    return lines


def unmapped_lines(env) -> list[str]:
    """The explorable area the map does not know as free, and the widest way on the plan from the
    start to its largest part."""
    config, raster = env.config, env.raster
    missed = env.explorable() & (env.grid.data != FREE)
    labels, count = ndimage.label(missed, structure=np.ones((3, 3)))
    cell_m2 = config.cell_size_m**2
    lines = [f"  unmapped explorable area: {missed.sum() * cell_m2:.1f} m2 in {count} parts"]
    if not count:
        return lines
    sizes = ndimage.sum(missed, labels, range(1, count + 1))
    largest = int(np.argmax(sizes)) + 1
    part = np.argwhere(labels == largest)
    # the part's most open cell: where a robot in it would stand (its corners touch walls)
    cell = tuple(int(v) for v in part[np.argmax(raster.clearance_m[tuple(part.T)])])
    start = raster.xy_to_ij(*env.trajectory[0][:2])
    radius = config.robot.radius_m
    width = bottleneck_clearance_m(raster.clearance_m, start, cell, radius)
    where = env.grid.ij_to_xy(*cell)
    way = "none clears the robot's radius" if width is None else f"clearance {width:.3f} m"
    lines.append(
        f"  largest unmapped part: {sizes[largest - 1] * cell_m2:.1f} m2 (its most open cell at "
        f"({where[0]:.2f}, {where[1]:.2f}) m); the widest way from the start there: {way} (the "
        f"recovery radius is {radius + config.navigation.recovery_margin_m:.2f} m)"
    )
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("home", help="a home spec as l2e explore takes it, e.g. large:15")
    parser.add_argument("--planner", default="nf", help="as l2e explore's --planner (default: nf)")
    parser.add_argument("--seed", type=int, default=0, help="start-pose seed (default: 0)")
    parser.add_argument("--budget", type=float, help="time budget in s (default: the home's)")
    add_config_args(parser, positional=False,
                    help="run config YAML whose sim section sets the episode (as l2e bench)")  # fmt: skip
    args = parser.parse_args(argv)
    try:
        if args.budget is not None and args.budget <= 0:
            raise ValueError(f"--budget must be positive, got {args.budget}")
        lines = report(args.home, args.planner, args.seed, args.budget, sim_config(args))
    except (ValueError, KeyError, FileNotFoundError) as error:
        print(error, file=sys.stderr)
        return 2
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
