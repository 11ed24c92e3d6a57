"""The tour planner (FUEL's global tour): the shortest open tour from the robot through every
candidate viewpoint, by path length, and the next goal chosen with it.

    planner = TourPlanner(TourConfig())
    index = planner.select(decision.viewpoints, None, decision)

A greedy rule goes to the best viewpoint now and pays for it later with trips back across the home;
a tour orders all of them at once. Travel costs are path lengths: from the robot, the decision's
own distance field; between viewpoints, Dijkstra on the navigable cells coarsened to
`coarse_cell_m`.

A viewpoint's gain cannot enter the tour's order (a tour visits every viewpoint once, so a reward
per viewpoint adds the same to every tour), yet what matters for coverage over time is how soon
the area comes, not how short the whole tour is. So the goal is the viewpoint with the best

    gain_weight_m * I(v) - D(v) - detour_weight * (tour with v first - shortest tour)

NF+IG's score less what going there first adds to the tour: 0 is NF+IG, infinity the plain tour's
first viewpoint (docs/baselines.md sweeps it). With a `switch_margin_m` the kept goal changes only
for a score that much better.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import elkai
import numba
import numpy as np

from l2e.explore.decision import DecisionState
from l2e.explore.planners import BASELINES, NFIG_LAMBDA_M, Planner, nfig_scores
from l2e.explore.state import current_goal_index
from l2e.explore.viewpoints import Viewpoint

ROBOT = 0
"""the robot's row and column in a tour's cost matrix; viewpoint k is k + 1"""


@dataclass(frozen=True)
class TourConfig:
    """What the tour weighs (swept in docs/baselines.md)."""

    detour_weight: float = 0.25
    """metres of score one metre of extra tour costs (0: NF+IG; inf: the plain tour's first
    viewpoint). On training homes (`make tour-sweep`: 12 homes, 2 seeds) 0.25 had the best AUC
    against NF+IG, +4.7 +- 4.8 % (area +7.0 +- 8.0 %); the plain tour -11.3 +- 8.6 % (area
    -5.2 +- 10.7 %): inside the noise but for the plain tour's AUC (docs/baselines.md)"""
    gain_weight_m: float = NFIG_LAMBDA_M
    """metres of travel one metre of frontier is worth: NF+IG's lambda, as tuned for it"""
    switch_margin_m: float = 0.0
    """metres of score a new goal must gain over the kept one; 0, no hysteresis. A first sweep,
    of the plain tour before the detour weight (with fast-tsp, 6 large training homes, 2 seeds),
    found every margin of 0.25, 0.5, 1 and 3 m explored less than none; not measured again since"""
    coarse_cell_m: float = 0.2
    """cell size of the grid the viewpoint-to-viewpoint paths are measured on (4 map cells)"""
    solver_runs: int = 1
    """LKH-3 runs per tour (elkai): at K = 32 in the large homes one run found the best tour of
    every solver tried (bench/tour_solvers.py)"""

    def __post_init__(self) -> None:
        if not self.detour_weight >= 0:
            raise ValueError(f"tour detour_weight must be a number >= 0, got {self.detour_weight}")
        if not (math.isfinite(self.gain_weight_m) and self.gain_weight_m >= 0):
            raise ValueError(f"tour gain_weight_m must be a number >= 0, got {self.gain_weight_m}")
        if not (math.isfinite(self.switch_margin_m) and self.switch_margin_m >= 0):
            raise ValueError(
                f"tour switch_margin_m must be a number >= 0, got {self.switch_margin_m}"
            )
        if not self.coarse_cell_m > 0:
            raise ValueError(f"tour coarse_cell_m must be positive, got {self.coarse_cell_m}")
        if self.solver_runs < 1:
            raise ValueError(f"tour solver_runs must be >= 1, got {self.solver_runs}")


class TourPlanner(Planner):
    """Goes to the viewpoint with the best NF+IG score less the detour it adds to the shortest
    tour (at detour weight inf, the tour's first); keeps its goal unless another scores
    `switch_margin_m` better."""

    name = "tour"

    def __init__(self, config: TourConfig | None = None) -> None:
        self.config = config or TourConfig()
        self._goal_xy_m: tuple[float, float] | None = None
        self.order: list[int] = []
        """the last decision's tour, the chosen goal first: viewpoint indices in visiting order"""
        self.cost_m: np.ndarray = np.zeros((1, 1))
        """the last decision's travel costs, robot first (`ROBOT`)"""

    def reset(self, seed: int | None = None) -> None:
        self._goal_xy_m = None
        self.order = []

    def select(self, viewpoints, observation=None, decision=None) -> int:
        if decision is None or decision.field is None:
            raise ValueError("the tour planner needs the decision state (map and distance field)")
        if len(viewpoints) == 1:
            self.order, self._goal_xy_m = [0], viewpoints[0].xy_m
            return 0
        c = self.config
        self.cost_m, fresh, extra_m = shortest_tour(decision, viewpoints, c)
        if math.isinf(c.detour_weight):
            score = -extra_m
            score[fresh[1] - 1] = 0.0  # the tour's own first wins ties
        else:
            score = nfig_scores(viewpoints, c.gain_weight_m) - c.detour_weight * extra_m
        choice = int(np.argmax(score))
        kept = current_goal_index(viewpoints, self._goal_xy_m)
        if kept >= 0 and score[choice] - score[kept] < c.switch_margin_m:
            choice = kept
        self.order = [node - 1 for node in first_moved(fresh, choice + 1)[1:]]
        self._goal_xy_m = viewpoints[choice].xy_m
        return choice


def detours_m(cost_m: np.ndarray, order: list[int]) -> np.ndarray:
    """Per viewpoint (node k + 1): how much longer the tour `order` gets with it moved to the front
    (0 for the first; at most, as a fresh solve from it could do better)."""
    best_m = tour_length_m(cost_m, order)
    extra = [
        tour_length_m(cost_m, first_moved(order, k + 1)) - best_m for k in range(len(cost_m) - 1)
    ]
    return np.maximum(np.array(extra), 0.0)


def tour_features(
    decision: DecisionState, viewpoints: list[Viewpoint], config: TourConfig | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Per viewpoint: its position on the shortest open tour (0 is the tour's first) and how many
    metres longer the tour gets with it visited first (0 for the first): what the tour planner
    decides by, as state features a policy can read."""
    config = config or TourConfig()
    n = len(viewpoints)
    if n == 0 or decision.field is None:
        return np.zeros(n), np.zeros(n)
    if n == 1:
        return np.zeros(1), np.zeros(1)
    _, order, extra_m = shortest_tour(decision, viewpoints, config)
    position = np.empty(n)
    position[[node - 1 for node in order[1:]]] = np.arange(n)
    return position, extra_m


def shortest_tour(
    decision: DecisionState, viewpoints: list[Viewpoint], config: TourConfig
) -> tuple[np.ndarray, list[int], np.ndarray]:
    """The travel costs, the shortest open tour and each viewpoint's detour (`detours_m`), solved
    once per decision and viewpoint set: the state's tour columns and the tour planner (as an
    expert, both run each decision) read the same solve."""
    key = ("tour", config.coarse_cell_m, config.solver_runs, tuple(v.ij for v in viewpoints))
    if key not in decision.derived:
        cost = tour_costs_m(decision, viewpoints, config.coarse_cell_m)
        order = solve_open_tour(cost, config.solver_runs)
        decision.derived[key] = (cost, order, detours_m(cost, order))
    return decision.derived[key]


def first_moved(order: list[int], node: int) -> list[int]:
    """The tour `order` with `node` moved to right after the robot: what going there first costs
    (at most; a fresh solve from it could be shorter, for one more solve's time)."""
    return [ROBOT, node, *[n for n in order[1:] if n != node]]


def tour_costs_m(decision: DecisionState, viewpoints: list[Viewpoint], coarse_cell_m: float):
    """(K + 1, K + 1) path lengths in metres, robot first: the robot's row is the decision's distance
    field (exact), the rest coarse Dijkstra between viewpoints; symmetric."""
    field = decision.field
    factor = max(1, round(coarse_cell_m / field.cell_size_m))
    coarse = _coarsen(field.navigable, factor)
    cells = np.array([v.ij for v in viewpoints], dtype=np.int64) // factor
    between = _pairwise_lengths(coarse, cells) * factor * field.cell_size_m
    cost = np.zeros((len(viewpoints) + 1,) * 2)
    cost[1:, 1:] = np.triu(between) + np.triu(between, 1).T
    cost[0, 1:] = cost[1:, 0] = [v.distance_m for v in viewpoints]
    # two viewpoints the coarse grid cannot join (a gap narrower than a coarse cell) are joined
    # through the robot, which reaches both
    through_robot = cost[0, 1:, None] + cost[None, 0, 1:]
    cost[1:, 1:] = np.where(np.isfinite(cost[1:, 1:]), cost[1:, 1:], through_robot)
    return cost


def tour_length_m(cost_m: np.ndarray, order: list[int]) -> float:
    """The length of the open tour visiting `order` (no return)."""
    return float(sum(cost_m[a, b] for a, b in zip(order[:-1], order[1:], strict=True)))


def solve_open_tour(cost_m: np.ndarray, runs: int = 1) -> list[int]:
    """The shortest open path from the robot (node `ROBOT`) through every node of the symmetric
    `cost_m`: LKH-3 (elkai) on a symmetric TSP with one more node, joined to the robot for nothing
    and to every viewpoint for more than any open path, so that its best closed tour is the best
    open path with that node between its two ends. (The asymmetric form, every return to the robot
    free, is the same optimum, but LKH doubles an asymmetric problem's nodes: it took twice the
    time, 8.7 against 4.1 ms at K = 32, and 20 ms on the hardest instance; bench/tour_solvers.py.)
    LKH is seeded, so the same map gives the same tour on any machine and under any load (a solver
    with a time budget would not); lengths go in as whole millimetres, as LKH wants integers
    (elkai's float path rounds coarser and found tours 1.5 % longer)."""
    n = len(cost_m)
    if n <= 2:
        return list(range(n))
    millimetres = np.round(cost_m * 1000.0).astype(np.int64)
    if n == 3:  # two orders: compare them, no solver needed
        a, b = (1, 2) if millimetres[0, 1] <= millimetres[0, 2] else (2, 1)
        return [ROBOT, a, b]
    end = n  # the extra node
    # longer than the path through the nodes in index order, so longer than the shortest path
    beyond_any_path = int(np.trace(millimetres, offset=1)) + 1
    closed = np.full((n + 1, n + 1), beyond_any_path, dtype=np.int64)
    closed[:n, :n] = millimetres
    closed[end, end] = 0
    closed[end, ROBOT] = closed[ROBOT, end] = 0
    tour = elkai.DistanceMatrix(closed.tolist()).solve_tsp(runs)[:-1]
    k = tour.index(end)
    path = tour[k + 1 :] + tour[:k]
    if path[0] != ROBOT:
        path.reverse()
    if path[0] != ROBOT:  # never seen: LKH left the robot off the extra node; start there anyway
        k = path.index(ROBOT)
        path = path[k:] + path[:k]
    return path


def _coarsen(navigable: np.ndarray, factor: int) -> np.ndarray:
    """A coarse cell is navigable when any of its factor x factor cells is (navigable cells on the
    two sides of a wall lie two inflation radii apart, far more than a coarse cell)."""
    rows, cols = navigable.shape
    padded = np.zeros((-(-rows // factor) * factor, -(-cols // factor) * factor), dtype=bool)
    padded[:rows, :cols] = navigable
    return padded.reshape(padded.shape[0] // factor, factor, -1, factor).any(axis=(1, 3))


@numba.njit(cache=True)
def _pairwise_lengths(navigable, cells):
    """8-connected shortest path lengths (in cells) between every two of `cells`, upper triangle
    (k > s) and diagonal: one Dijkstra from each, stopped once it has settled the cells after its
    own (the lower triangle is the same paths backwards). inf where none joins them.

    Every step costs 1 or sqrt(2), so the Dijkstra needs no heap: a FIFO queue per step length
    receives its costs in order (they are a settled cost plus a constant, and settled costs only
    grow), and the smaller of the two heads is the next to settle. That is O(1) per cell instead
    of a heap's O(log n), and gives the heap's distances to the bit (3.6x faster at K = 32 in the
    large homes, 13.6 -> 3.8 ms). The grid is padded with a closed border so that neighbours need
    no bounds checks, and only the cells a pass touched are reset for the next."""
    rows, cols = navigable.shape
    padded_cols = cols + 2
    size = (rows + 2) * padded_cols
    open_cell = np.zeros(size, dtype=np.bool_)
    for i in range(rows):
        for j in range(cols):
            open_cell[(i + 1) * padded_cols + j + 1] = navigable[i, j]
    n = len(cells)
    out = np.full((n, n), np.inf)
    flat = np.empty(n, dtype=np.int64)
    for k in range(n):
        flat[k] = (cells[k, 0] + 1) * padded_cols + cells[k, 1] + 1
    straight = (-padded_cols, -1, 1, padded_cols)
    diagonal = (-padded_cols - 1, -padded_cols + 1, padded_cols - 1, padded_cols + 1)
    wanted = np.zeros(size, dtype=np.int64)  # how many of the cells still to settle are here
    cost = np.full(size, np.inf)
    settled = np.zeros(size, dtype=np.bool_)
    touched = np.empty(size, dtype=np.int64)
    # each cell enters a queue at most once per improvement: at most 4 times per queue
    straight_cell = np.empty(4 * size + 1, dtype=np.int64)
    straight_cost = np.empty(4 * size + 1)
    diagonal_cell = np.empty(4 * size + 1, dtype=np.int64)
    diagonal_cost = np.empty(4 * size + 1)
    for s in range(n):
        left = 0
        for k in range(s + 1, n):
            wanted[flat[k]] += 1
            left += 1
        source = flat[s]
        cost[source] = 0.0
        touched[0] = source
        n_touched = 1
        straight_cell[0], straight_cost[0] = source, 0.0
        s_head, s_tail, d_head, d_tail = 0, 1, 0, 0
        while left > 0:
            if s_head < s_tail and (
                d_head >= d_tail or straight_cost[s_head] <= diagonal_cost[d_head]
            ):
                index, here = straight_cell[s_head], straight_cost[s_head]
                s_head += 1
            elif d_head < d_tail:
                index, here = diagonal_cell[d_head], diagonal_cost[d_head]
                d_head += 1
            else:
                break
            if settled[index] or here > cost[index]:
                continue  # an entry an improvement outdated
            settled[index] = True
            left -= wanted[index]
            n_touched, s_tail = _relax(
                index,
                straight,
                here + 1.0,
                open_cell,
                settled,
                cost,
                touched,
                n_touched,
                straight_cell,
                straight_cost,
                s_tail,
            )
            n_touched, d_tail = _relax(index, diagonal, here + 1.4142135623730951, open_cell,
                                       settled, cost, touched, n_touched, diagonal_cell,
                                       diagonal_cost, d_tail)  # fmt: skip
        for k in range(s, n):
            out[s, k] = cost[flat[k]]
        for k in range(s + 1, n):
            wanted[flat[k]] = 0
        for t in range(n_touched):
            cost[touched[t]] = np.inf
            settled[touched[t]] = False
    return out


@numba.njit(cache=True, inline="always")
def _relax(index, offsets, step_cost, open_cell, settled, cost, touched, n_touched, queue_cell,
           queue_cost, tail):  # fmt: skip
    """`_pairwise_lengths`' step to the neighbours at `offsets`, all of one step cost: the cheaper
    ones get it and join the queue of that cost. Returns the new touched count and queue tail."""
    for offset in offsets:
        neighbour = index + offset
        if open_cell[neighbour] and not settled[neighbour] and step_cost < cost[neighbour]:
            if cost[neighbour] == np.inf:
                touched[n_touched] = neighbour
                n_touched += 1
            cost[neighbour] = step_cost
            queue_cell[tail], queue_cost[tail] = neighbour, step_cost
            tail += 1
    return n_touched, tail


RULES = {**BASELINES, "tour": TourPlanner}
"""every rule-based planner by name: the paper's four baselines and the tour planner"""
