"""Which TSP solver the tour planner uses, and what a tour decision costs: tour length and time per
solve on K = 32 viewpoints, and the planner's time per decision in real episodes.

    python bench/tour_solvers.py [--instances 40] [--episodes 4] [--out bench/results]

Instances: in the large homes (`--homes large`) fully mapped, the robot and 32 viewpoints at random
drivable cells, path lengths as the tour planner measures them (its cost matrix, robot first): the
worst case, since a real decision's map is partly known and its paths shorter. Each solver finds the
shortest open path from the robot through all 32; quality is its length over the best any solver
found on that instance (1.000 = the best). Then the tour planner's `select` (cost matrix, solve,
the kept-goal check) timed at every decision of tour episodes in large homes. One core, one thread.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import elkai
import numpy as np
from common import add_out, machine, report

from l2e.evaluation.episode import evaluation_env, run_episode
from l2e.explore.decision import DecisionState
from l2e.explore.grid import FREE, OCCUPIED, OccupancyGrid
from l2e.explore.navigation import compute_distance_field
from l2e.explore.tour import ROBOT, TourPlanner, solve_open_tour, tour_costs_m, tour_length_m
from l2e.explore.viewpoints import Viewpoint
from l2e.sim.home_source import LARGE_SUITE, resolve_home
from l2e.sim.raster import drivable_component, rasterize

K = 32


def instances(count: int, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    for n in range(count):
        plan = resolve_home(LARGE_SUITE[n % len(LARGE_SUITE)])
        raster = rasterize(plan)
        grid = OccupancyGrid(raster.bounds_m(), raster.cell_size_m, inflation_radius_m=0.3)
        grid.set_cells(np.where(raster.obstacle, OCCUPIED, np.where(raster.free, FREE, OCCUPIED)))
        cells = np.argwhere(drivable_component(raster, 0.3))
        picks = cells[rng.choice(len(cells), K + 1, replace=False)]
        robot_xy = grid.ij_to_xy(*picks[0])
        field = compute_distance_field(grid, robot_xy)
        viewpoints = [
            Viewpoint(
                ij=(int(i), int(j)),
                xy_m=grid.ij_to_xy(i, j),
                frontier_size=10,
                distance_m=field.distance_to(i, j),
                midpoint_ij=(int(i), int(j)),
                midpoint_xy_m=grid.ij_to_xy(i, j),
                frontier_cells=np.zeros((0, 2), int),
                cell_size_m=grid.cell_size_m,
            )  # fmt: skip
            for i, j in picks[1:]
            if np.isfinite(field.distance_to(i, j))
        ]
        if n == 0:  # the first call loads numba's compiled code: not a decision's cost
            tour_costs_m(DecisionState(field, [], viewpoints), viewpoints, 0.2)
        start = time.perf_counter()
        cost = tour_costs_m(DecisionState(field, [], viewpoints), viewpoints, 0.2)
        out.append((cost, time.perf_counter() - start))
    return out


def elkai_float_solver(runs: int):
    """LKH-3 on the metres as floats (elkai rounds them itself)."""

    def solve(cost):
        sub = cost.copy()
        sub[:, ROBOT] = 0.0
        return elkai.DistanceMatrix(sub.tolist()).solve_tsp(runs)[:-1]

    return solve


def elkai_solver(runs: int):
    """The tour planner's own `solve_open_tour`: LKH-3 on whole millimetres."""
    return lambda cost: solve_open_tour(cost, runs)


def elkai_atsp_solver(runs: int):
    """The planner's earlier form: LKH-3 on whole millimetres as an asymmetric problem, every
    return to the robot free (LKH doubles an asymmetric problem's nodes)."""

    def solve(cost):
        millimetres = np.round(cost * 1000.0).astype(np.int64)
        millimetres[:, ROBOT] = 0
        tour = elkai.DistanceMatrix(millimetres.tolist()).solve_tsp(runs)[:-1]
        k = tour.index(ROBOT)
        return tour[k:] + tour[:k]

    return solve


def fast_tsp_solver(budget_s: float):
    """fast-tsp wants a symmetric integer matrix (at most 65535): one extra node, joined to the
    robot at 0 and to every other node at the largest cost, makes its best closed tour the best
    open path from the robot. Its search runs for a wall-clock budget, so its tours change with the
    machine's load once there are more than 20 nodes."""
    import fast_tsp

    def solve(cost):
        n = len(cost)
        m = np.full((n + 1, n + 1), 65535, dtype=np.int64)
        m[:n, :n] = np.round(cost * (4000.0 / cost.max()))
        m[n, n] = 0
        m[n, ROBOT] = m[ROBOT, n] = 0
        tour = fast_tsp.find_tour(m.tolist(), budget_s, max_threads=1)
        k = tour.index(ROBOT)
        tour = tour[k:] + tour[:k]
        if tour[1] == n:
            tour = [ROBOT, *tour[1:][::-1]]
        return [t for t in tour if t != n]

    return solve


def ortools_solver(budget_ms: int):
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    def solve(cost):
        n = len(cost)
        m = np.zeros((n + 1, n + 1), dtype=np.int64)  # node n: the free end
        m[:n, :n] = np.round(cost * 100)
        manager = pywrapcp.RoutingIndexManager(n + 1, 1, [ROBOT], [n])
        routing = pywrapcp.RoutingModel(manager)
        callback = routing.RegisterTransitCallback(
            lambda a, b: int(m[manager.IndexToNode(a), manager.IndexToNode(b)])
        )
        routing.SetArcCostEvaluatorOfAllVehicles(callback)
        parameters = pywrapcp.DefaultRoutingSearchParameters()
        parameters.first_solution_strategy = (
            routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
        )
        if budget_ms:
            parameters.local_search_metaheuristic = (
                routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
            )
            parameters.time_limit.FromMilliseconds(budget_ms)
        solution = routing.SolveWithParameters(parameters)
        index, order = routing.Start(0), []
        while not routing.IsEnd(index):
            order.append(manager.IndexToNode(index))
            index = solution.Value(routing.NextVar(index))
        return order

    return solve


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--instances", type=int, default=40)
    parser.add_argument("--episodes", type=int, default=4, help="tour episodes in large homes")
    args = add_out(parser).parse_args()
    cases = instances(args.instances)
    solvers = {
        "elkai (LKH-3) on float metres, 1 run": elkai_float_solver(1),
        "elkai (LKH-3) on integer mm, asymmetric form, 1 run": elkai_atsp_solver(1),
        "elkai (LKH-3) on integer mm, 1 run (picked)": elkai_solver(1),
        "elkai (LKH-3) on integer mm, 10 runs": elkai_solver(10),
        "fast-tsp, 1 ms": fast_tsp_solver(0.001),
        "fast-tsp, 2 ms": fast_tsp_solver(0.002),
        "fast-tsp, 5 ms": fast_tsp_solver(0.005),
        "fast-tsp, 20 ms": fast_tsp_solver(0.02),
    }
    try:
        import ortools  # noqa: F401  (it pins protobuf < 7, which the logs' packages outgrow)

        solvers["OR-Tools, cheapest arc"] = ortools_solver(0)
        solvers["OR-Tools, guided local search 20 ms"] = ortools_solver(20)
    except ImportError:
        print("OR-Tools is not installed: its rows are left out (pip install ortools)")
    lengths = {name: [] for name in solvers}
    times = {name: [] for name in solvers}
    for cost, _ in cases:
        for name, solve in solvers.items():
            start = time.perf_counter()
            order = solve(cost)
            times[name].append(time.perf_counter() - start)
            assert sorted(order) == list(range(len(cost))) and order[0] == ROBOT, name
            lengths[name].append(tour_length_m(cost, order))
    best = np.min([lengths[n] for n in solvers], axis=0)
    rows = []
    for name in solvers:
        ratio = np.array(lengths[name]) / best
        rows.append([name, float(ratio.mean()), float(ratio.max()), float(np.mean(ratio <= 1 + 1e-9)),
                     float(np.median(times[name]) * 1e3), float(np.max(times[name]) * 1e3)])  # fmt: skip
    costs_ms = [t * 1e3 for _, t in cases]
    # a worst-case decision per instance: its cost matrix plus the picked solver's solve
    picked = times["elkai (LKH-3) on integer mm, 1 run (picked)"]
    k32_ms = np.array(costs_ms) + np.array(picked) * 1e3
    select_ms, counts = episode_decisions(args.episodes)
    select_ms, counts = np.array(select_ms), np.array(counts)
    many = select_ms[counts >= 24]
    decision = {
        "decisions": len(select_ms),
        "select_ms_median": float(np.median(select_ms)),
        "select_ms_p95": float(np.percentile(select_ms, 95)),
        "select_ms_max": float(select_ms.max()),
        "viewpoints_median": float(np.median(counts)),
        "viewpoints_max": int(counts.max()),
        "select_ms_median_k_ge_24": float(np.median(many)) if len(many) else None,
        "k32_worst_case_ms_median": float(np.median(k32_ms)),
        "k32_worst_case_ms_p95": float(np.percentile(k32_ms, 95)),
        "k32_worst_case_ms_max": float(np.max(k32_ms)),
    }  # fmt: skip
    report(
        "tour_solvers",
        ["solver", "length / best (mean)", "worst", "share best", "ms per solve (median)", "ms (max)"],
        rows,
        {"instances": len(cases), "viewpoints": K,
         "cost_matrix_ms_median": float(np.median(costs_ms)), "cost_matrix_ms_max": float(np.max(costs_ms)),
         "tour_decisions": decision},
        out_dir=args.out,
    )  # fmt: skip
    print(f"cost matrix (coarse Dijkstra between 32 viewpoints): median {np.median(costs_ms):.2f} ms, "
          f"max {np.max(costs_ms):.2f} ms; machine {machine()}")  # fmt: skip
    print(f"tour decisions in {args.episodes} large-home episodes: {decision}")


def episode_decisions(episodes: int) -> tuple[list[float], list[int]]:
    """The tour planner's select time (ms) and viewpoint count at every decision of `episodes`
    tour episodes in the large suite (seed 0)."""
    select_ms, counts = [], []

    class Timed(TourPlanner):
        def select(self, viewpoints, observation=None, decision=None):
            start = time.perf_counter()
            index = super().select(viewpoints, observation, decision)
            select_ms.append((time.perf_counter() - start) * 1e3)
            counts.append(len(viewpoints))
            return index

    run_episode(evaluation_env("empty_home_1"), Timed(), 0)  # compile
    select_ms.clear(), counts.clear()
    for k in range(episodes):
        run_episode(evaluation_env(LARGE_SUITE[k]), Timed(), 0)
    return select_ms, counts


if __name__ == "__main__":
    main()
