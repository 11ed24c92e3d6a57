import hashlib
import math
from dataclasses import asdict

import numpy as np
import pytest
import torch
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from l2e.explore.navigation import (
    NO_PARENT,
    DistanceField,
    NavigationConfig,
    PathFollower,
    _dijkstra,
    _nearest_navigable,
    _wrap,
    compute_distance_field,
    extract_path,
)
from l2e.sim.homes import BUILTIN_HOMES, make_home
from l2e.sim.robot import RobotConfig
from l2e.sim.world import HomeWorld
from tests.conftest import known_grid


def _farthest_room_goal(plan, grid, field):
    reachable = np.argwhere(np.isfinite(field.distance_m))
    best = None
    for xmin, ymin, xmax, ymax in plan.rooms:
        i, j = grid.xy_to_ij((xmin + xmax) / 2, (ymin + ymax) / 2)
        k = int(np.argmin(((reachable - (i, j)) ** 2).sum(axis=1)))
        gi, gj = reachable[k]
        if best is None or field.distance_m[gi, gj] > best[0]:
            best = (field.distance_m[gi, gj], (int(gi), int(gj)))
    return best[1]


@pytest.mark.parametrize("name", list(BUILTIN_HOMES))
def test_robot_drives_to_another_room_without_collisions(name):
    plan = make_home(name)
    grid = known_grid(plan)
    start = plan.start_poses[0]
    field = compute_distance_field(grid, start[:2])
    goal = _farthest_room_goal(plan, grid, field)
    path = extract_path(field, goal)
    assert path is not None and path[0] == field.source_ij and path[-1] == goal
    world = HomeWorld(plan, RobotConfig(), start)
    follower = PathFollower(NavigationConfig())
    follower.set_path(np.array([grid.ij_to_xy(i, j) for i, j in path]))
    while not follower.done and world.time_s < 120:
        world.robot.drive(*follower.command(world.robot.pose, 0.5, 1.5))
        world.step(0.1)
    goal_xy = grid.ij_to_xy(*goal)
    assert np.hypot(world.robot.pose[0] - goal_xy[0], world.robot.pose[1] - goal_xy[1]) < 0.15
    assert world.collisions == 0
    # the goal is in a different room than the start: the path went through a doorway
    assert field.distance_m[goal] > 5.0


def test_unreachable_goal_returns_none(two_rooms):
    grid = known_grid(two_rooms)
    field = compute_distance_field(grid, (1.0, 1.5))
    outside = grid.xy_to_ij(-0.3, -0.3)
    assert extract_path(field, outside) is None
    assert extract_path(field, (10_000, 10_000)) is None


def test_distance_is_the_path_length(two_rooms):
    grid = known_grid(two_rooms)
    field = compute_distance_field(grid, (1.0, 1.5))
    # straight along the row through the door: about 4 m from x = 1 to x = 5
    assert field.distance_to(*grid.xy_to_ij(5.0, 1.5)) == pytest.approx(4.0, abs=0.15)


def _drive_kinematic(follower, pose, seconds=10.0, dt=0.05):
    """Unicycle kinematics: the poses the follower's commands lead to."""
    x, y, heading = pose
    poses = [pose]
    for _ in range(int(seconds / dt)):
        v, w = follower.command((x, y, heading), 0.25, 1.0)
        heading += w * dt
        x, y = x + v * np.cos(heading) * dt, y + v * np.sin(heading) * dt
        poses.append((x, y, heading))
    return np.array(poses)


@pytest.mark.parametrize("approach_first", [False, True])
def test_robot_inside_the_margin_reaches_the_first_path_point_before_cutting_ahead(approach_first):
    # the robot stands 10 cm below a path along y = 0.1 (as when it is closer to an obstacle than
    # a path may go, and the path starts at the nearest clear cell): looking ahead at once would
    # drive a chord that stays low for a while, toward whatever made the margin
    path = np.array([(0.05 * k, 0.1) for k in range(21)])
    follower = PathFollower(NavigationConfig())
    follower.set_path(path, None, approach_first=approach_first)
    poses = _drive_kinematic(follower, (0.0, 0.0, 0.0))
    low = poses[poses[:, 1] < 0.07]
    if approach_first:
        assert low[:, 0].max() < 0.03  # it climbed to the first point before moving along
    else:
        assert low[:, 0].max() > 0.05  # the chord: forward while still low
    assert np.hypot(*(poses[-1, :2] - path[-1])) < 0.15  # both reach the goal


def _deviation_m(poses, path):
    dense = np.concatenate(
        [np.linspace(a, b, 10) for a, b in zip(path[:-1], path[1:], strict=True)]
    )
    return max(np.hypot(*(dense - p[:2]).T).min() for p in poses)


@pytest.mark.parametrize("careful", [False, True])
def test_careful_following_keeps_to_the_inside_of_a_bend(careful):
    # the path goes north, then bends east; the robot faces east (as after turning toward a
    # lookahead point): a pure-pursuit arc cuts the bend, where a wall corner would be
    path = np.array([(0.0, 0.05 * k) for k in range(5)] + [(0.05 * k, 0.2) for k in range(1, 13)])
    follower = PathFollower(NavigationConfig())
    follower.set_path(path)
    poses, pose = [], (0.0, 0.0, 0.3)
    for _ in range(200):
        v, w = follower.command(pose, 0.25, 1.0, careful=careful)
        x, y, heading = pose
        heading += w * 0.05
        pose = (x + v * np.cos(heading) * 0.05, y + v * np.sin(heading) * 0.05, heading)
        poses.append(pose)
    deviation = _deviation_m(poses, path)
    if careful:
        assert deviation < 0.03
    else:
        assert deviation > 0.05
    assert np.hypot(*(np.array(poses[-1][:2]) - path[-1])) < 0.15


# --- the Dijkstra against scipy's, on random costmaps ----------------------------------------


def _scipy_costs(navigable, penalty, source):
    """Shortest costs over the same graph: 8-connected navigable cells, a step into a cell costing
    its length (1 or sqrt 2) times 1 + the cell's penalty."""
    rows, cols = navigable.shape
    heads, tails, weights = [], [], []
    cells = np.argwhere(navigable).tolist()
    if not navigable[source]:
        cells.append(list(source))  # edges leave the source even off navigable cells
    for i, j in cells:  # each edge once: csr_matrix would add up duplicates
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                a, b = i + di, j + dj
                if (di or dj) and 0 <= a < rows and 0 <= b < cols and navigable[a, b]:
                    heads.append(i * cols + j)
                    tails.append(a * cols + b)
                    weights.append(math.hypot(di, dj) * (1.0 + penalty[a, b]))
    graph = csr_matrix((weights, (heads, tails)), shape=(rows * cols, rows * cols))
    return dijkstra(graph, indices=source[0] * cols + source[1]).reshape(rows, cols)


def _along_parents(parent, penalty, source, cell):
    """The cost and length of the path the parents give from `cell` back to the source (each
    parent an 8-neighbour)."""
    cost = steps = 0.0
    a, b = cell
    while (a, b) != source:
        pa, pb = divmod(int(parent[a, b]), parent.shape[1])
        assert max(abs(pa - a), abs(pb - b)) == 1
        step = math.hypot(pa - a, pb - b)
        cost, steps = cost + step * (1.0 + penalty[a, b]), steps + step
        a, b = pa, pb
    return cost, steps


@pytest.mark.parametrize("seed", range(8))
def test_dijkstra_finds_scipys_shortest_costs_and_reports_the_chosen_paths_length(seed):
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(5, 40)), int(rng.integers(5, 40))
    navigable = rng.random((rows, cols)) < rng.uniform(0.55, 0.9)
    penalty = np.where(rng.random((rows, cols)) < 0.5, rng.uniform(0, 3, (rows, cols)), 0.0)
    source = tuple(int(v) for v in np.argwhere(navigable)[rng.integers(navigable.sum())])
    length, parent = _dijkstra(navigable, penalty, *source)
    want = _scipy_costs(navigable, penalty, source)
    assert np.array_equal(np.isfinite(length), np.isfinite(want))
    assert parent[source] == NO_PARENT and length[source] == 0.0
    for i, j in np.argwhere(np.isfinite(want) & (want > 0)).tolist():
        cost, steps = _along_parents(parent, penalty, source, (i, j))
        assert cost == pytest.approx(want[i, j], rel=1e-12)
        assert length[i, j] == pytest.approx(steps, rel=1e-12)
    assert np.all(parent[~np.isfinite(want)] == NO_PARENT)


def _digest(parent, length):
    return hashlib.sha256(parent.tobytes() + length.tobytes()).hexdigest()[:16]


def test_dijkstra_breaks_ties_as_recorded():
    """Which of two equal-cost paths a cell's parents give is the heap's order; the robot drives
    that path, so a change here changes episodes. These digests are the current order; change them
    only knowingly (and replay tests/evaluation/test_episode_replay.py)."""
    digests = []
    for seed in range(3):
        rng = np.random.default_rng(100 + seed)
        navigable = rng.random((30, 30)) < 0.8
        penalty = np.where(rng.random((30, 30)) < 0.3, 1.0, 0.0)  # few values: many ties
        source = tuple(int(v) for v in np.argwhere(navigable)[0])
        length, parent = _dijkstra(navigable, penalty, *source)
        digests.append(_digest(parent, length))
    assert digests == RECORDED_TIE_DIGESTS


RECORDED_TIE_DIGESTS = ["0a71a98b1311b24a", "ba3e2b6216002423", "e264868758528209"]


@pytest.mark.parametrize("seed", range(4))
def test_nearest_navigable_is_the_closest_cell_in_the_square_first_in_scan_order(seed):
    rng = np.random.default_rng(seed)
    navigable = rng.random((25, 25)) < 0.03
    for _ in range(60):
        ij = tuple(int(v) for v in rng.integers(-3, 28, size=2))
        radius = int(rng.integers(0, 9))
        candidates = [
            (di * di + dj * dj, (ij[0] + di, ij[1] + dj))
            for di in range(-radius, radius + 1)
            for dj in range(-radius, radius + 1)
            if 0 <= ij[0] + di < 25 and 0 <= ij[1] + dj < 25 and navigable[ij[0] + di, ij[1] + dj]
        ]  # in scan order: min keeps the first of equals
        want = min(candidates, key=lambda c: c[0])[1] if candidates else None
        if 0 <= ij[0] < 25 and 0 <= ij[1] < 25 and navigable[ij]:
            want = ij
        assert _nearest_navigable(navigable, ij, radius) == want


# --- the configuration and the follower's control law ----------------------------------------


def test_the_defaults_are_the_shipped_policys():
    """The shipped policy was trained with these (the two margins came later, at 0.05 m, and the
    retrace, 20 m: with them its episodes replay as recorded,
    tests/evaluation/test_episode_replay.py)."""
    shipped = torch.load("l2e/checkpoints/l2e_default.pt", weights_only=True)["extra"]["config"]
    defaults = asdict(NavigationConfig())
    later = ("recovery_margin_m", "traversed_margin_m", "retrace_m")
    assert {k: defaults.pop(k) for k in later} == {
        "recovery_margin_m": 0.05, "traversed_margin_m": 0.05, "retrace_m": 20.0,
    }  # fmt: skip
    assert defaults == shipped["sim"]["navigation"]


@pytest.mark.parametrize("field", ["recovery_margin_m", "traversed_margin_m"])
def test_a_margin_must_lie_between_zero_and_the_inflation_margin(field):
    for ok in (0.0, 0.08):
        assert getattr(NavigationConfig(**{field: ok}), field) == ok
    for bad in (-0.01, 0.0801):
        with pytest.raises(ValueError, match=f"{field} must lie in .* got {bad}"):
            NavigationConfig(**{field: bad})


def test_the_retrace_limit_must_be_a_distance_of_zero_or_more():
    assert NavigationConfig(retrace_m=20.0).retrace_m == 20.0
    for bad in (-1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match=f"retrace_m must lie in .* got {bad}"):
            NavigationConfig(retrace_m=bad)


def _follower(points, heading=None, **config):
    follower = PathFollower(NavigationConfig(**config))
    follower.set_path(np.array(points, float), heading)
    return follower


def test_no_path_means_standing_still():
    follower = PathFollower(NavigationConfig())
    assert follower.done and follower.command((0.0, 0.0, 0.0), 0.5, 1.0) == (0.0, 0.0)
    follower.set_path(np.zeros((0, 2)))
    assert follower.done and len(follower.upcoming()) == 0


def test_within_the_goal_tolerance_the_path_ends_or_the_robot_turns_to_the_final_heading():
    at = (1.0 - 0.1, 0.0, 0.0)  # exactly the tolerance (0.1 m) short of the goal
    follower = _follower([(0.0, 0.0), (1.0, 0.0)])
    assert follower.command(at, 0.5, 1.0) == (0.0, 0.0) and follower.done
    follower = _follower([(0.0, 0.0), (1.0, 0.0)], heading=0.3)
    v, w = follower.command(at, 0.5, 1.0)
    assert (v, w) == (0.0, pytest.approx(2.5 * 0.3)) and not follower.done  # heading_gain x error
    assert follower.command(at, 0.5, 0.5) == (0.0, 0.5)  # clipped to the turn rate
    assert follower.command((0.9, 0.0, 0.6), 0.5, 1.0) == (0.0, pytest.approx(-0.75))
    assert follower.command((0.9, 0.0, 0.3 - 0.149), 0.5, 1.0) == (0.0, 0.0) and follower.done
    follower = _follower([(0.0, 0.0), (1.0, 0.0)], heading=0.3)
    assert follower.command((0.9, 0.0, 0.3 - 0.151), 0.5, 1.0)[1] > 0  # 0.151 rad off: not yet
    assert _follower([(0.0, 0.0), (1.0, 0.0)]).command((0.8999, 0.0, 0.0), 0.5, 1.0)[0] > 0


def test_a_target_off_by_more_than_the_turn_threshold_is_turned_to_on_the_spot():
    follower = _follower([(0.0, 0.0), (0.0, 1.0)])  # north, the robot faces east
    v, w = follower.command((0.0, 0.0, 0.0), 0.5, 10.0)
    assert v == 0.0 and w == pytest.approx(2.5 * math.pi / 2)
    v, w = _follower([(0.0, 0.0), (0.0, -1.0)]).command((0.0, 0.0, 0.0), 0.5, 1.0)
    assert (v, w) == (0.0, -1.0)
    # 0.3 rad off (below the 0.35 threshold): drive an arc; 0.4 rad: turn first
    for alpha, turns in ((0.3, False), (0.4, True)):
        goal = (2.0 * math.cos(alpha), 2.0 * math.sin(alpha))
        v, _ = _follower([(0.0, 0.0), goal]).command((0.0, 0.0, 0.0), 0.5, 10.0)
        assert (v == 0.0) is turns
    # careful: the threshold is 0.15 rad
    v, _ = _follower([(0.0, 0.0), (0.05, 0.01), (2.0, 0.0)]).command(
        (0.0, 0.0, 0.0), 0.5, 10.0, careful=True
    )
    assert v == 0.0  # the next point is 0.197 rad off (the one after it is dead ahead)
    v, _ = _follower([(0.0, 0.0), (0.05, 0.005), (0.0, 2.0)]).command(
        (0.0, 0.0, 0.0), 0.5, 10.0, careful=True
    )
    assert v > 0.0  # 0.0997 rad off (the one after it is 90 degrees off)
    # nearest the last point, still outside the goal tolerance: the last point is the target
    v, w = _follower([(0.0, 0.0), (0.3, 0.0), (0.6, 0.3)]).command(
        (0.6, 0.15, 0.0), 0.5, 10.0, careful=True
    )
    assert (v, w) == (0.0, pytest.approx(2.5 * math.pi / 2))


def test_pure_pursuit_drives_the_arc_through_the_lookahead_point_and_brakes_to_the_goal():
    path = [(0.05 * k, 0.0) for k in range(41)]  # 2 m east
    pose = (0.0, -0.05, 0.0)  # 5 cm right of the path, facing along it
    v, w = _follower(path).command(pose, 0.3, 10.0)
    target = next(p for p in path if math.hypot(p[0] - pose[0], p[1] - pose[1]) >= 0.25)
    alpha = math.atan2(target[1] - pose[1], target[0] - pose[0])
    curvature = 2.0 * math.sin(alpha) / math.hypot(target[0] - pose[0], target[1] - pose[1])
    assert v == 0.3 and w == pytest.approx(0.3 * curvature)  # full speed far from the goal
    lookahead = _follower(path, lookahead_m=0.5).command(pose, 0.3, 10.0)[1]
    assert 0 < lookahead < w  # a farther lookahead point: a gentler arc
    near = (1.7, 0.0, 0.0)  # 0.3 m before the goal: v = sqrt(2 a d) + 3 cm/s with a = 0.5 m/s2
    follower = _follower(path)
    v, w = follower.command(near, 1.0, 10.0)
    assert v == pytest.approx(math.sqrt(2.0 * 0.5 * 0.3) + 0.03) and w == pytest.approx(0.0)


def test_an_arc_tighter_than_the_turn_rate_allows_is_driven_slower():
    path = [(0.0, 0.0), (0.3, 0.3 * math.tan(0.3)), (2.0, 2.0 * math.tan(0.3))]
    v, w = _follower(path).command((0.0, 0.0, 0.0), 0.5, 0.2)
    assert w == pytest.approx(0.2) and 0 < v < 0.5  # the turn rate binds
    v_free, w_free = _follower(path).command((0.0, 0.0, 0.0), 0.5, 10.0)
    assert v_free == 0.5 and w_free > 0.2


def test_upcoming_gives_the_points_within_the_distance_and_one_beyond():
    follower = _follower([(0.1 * k, 0.0) for k in range(20)])
    assert len(follower.upcoming(0.35)) == 5  # 0, 0.1, 0.2, 0.3 and the next, 0.4
    assert len(follower.upcoming(100.0)) == 20
    follower.command((0.5, 0.0, 0.0), 0.5, 1.0)  # the cursor moves to the closest point
    assert follower.upcoming(0.15)[0].tolist() == [0.5, 0.0]
    single = _follower([(1.0, 1.0)])
    assert single.upcoming(1.0).tolist() == [[1.0, 1.0]]


def test_approaching_ends_within_three_centimetres_of_the_first_point():
    path = [(0.0, 0.1)] + [(0.05 * k, 0.1) for k in range(1, 21)]
    follower = PathFollower(NavigationConfig())
    follower.set_path(np.array(path), None, approach_first=True)
    _, w = follower.command((0.0, 0.071, math.pi / 2), 0.5, 1.0)  # 2.9 cm below: done approaching
    assert not follower._approaching
    follower.set_path(np.array(path), None, approach_first=True)
    follower.command((0.0, 0.069, math.pi / 2), 0.5, 1.0)  # 3.1 cm: still approaching
    assert follower._approaching
    follower.set_path(np.array(path[:1]), None, approach_first=True)
    assert not follower._approaching  # a one-point path has nothing to approach first


def test_extract_path_walks_the_parents_from_the_source():
    navigable = np.ones((5, 7), bool)
    length, parent = _dijkstra(navigable, np.zeros((5, 7)), 2, 1)
    field = DistanceField(length * 0.05, parent, (2, 1), 0.05, navigable)
    path = extract_path(field, (4, 6))
    assert path[0] == (2, 1) and path[-1] == (4, 6) and len(path) == 6
    assert all(
        max(abs(a[0] - b[0]), abs(a[1] - b[1])) == 1 for a, b in zip(path, path[1:], strict=False)
    )
    assert extract_path(field, (2, 1)) == [(2, 1)]
    for outside in ((-1, 0), (0, -1), (5, 0), (0, 7), (5 + 300, 0), (0, 7 + 300)):
        assert extract_path(field, outside) is None
    assert field.distance_to(4, 6) == pytest.approx(0.05 * (3 + 2 * math.sqrt(2)))


def test_the_distance_fields_default_proximity_weight_is_the_configs(two_rooms):
    grid = known_grid(two_rooms)
    default = compute_distance_field(grid, (1.0, 1.5))
    weighted = compute_distance_field(grid, (1.0, 1.5), NavigationConfig().proximity_weight)
    other = compute_distance_field(grid, (1.0, 1.5), NavigationConfig().proximity_weight + 1.0)
    assert np.array_equal(default.parent, weighted.parent)
    assert not np.array_equal(default.parent, other.parent)  # the weight changes the paths here


def test_the_costmaps_distance_fields_are_as_recorded(two_rooms):
    """The step penalty (the proximity weight times how far into the soft radius a cell lies,
    capped where the inflation radius begins, which only traversed cells pass) decides which path
    the robot drives. Digests of two fields, without and with a traversed strip along the bottom
    wall; change them only knowingly (and replay tests/evaluation/test_episode_replay.py)."""
    grid = known_grid(two_rooms)
    plain = compute_distance_field(grid, (1.0, 1.5))
    grid.traversed_radius_m = 0.1
    for x_m in np.arange(0.3, 2.8, 0.05):
        for y_m in (0.2, 0.3):
            grid.mark_traversed(x_m, y_m)
    strip = compute_distance_field(grid, (1.0, 1.5))
    assert np.isfinite(strip.distance_m[grid.xy_to_ij(2.0, 0.2)])  # the strip is reachable
    assert not np.isfinite(plain.distance_m[grid.xy_to_ij(2.0, 0.2)])
    assert [
        _digest(plain.parent, plain.distance_m),
        _digest(strip.parent, strip.distance_m),
    ] == RECORDED_FIELD_DIGESTS


RECORDED_FIELD_DIGESTS = ["9e15c79bac71c08e", "25ad29381e1830c5"]


def test_a_target_exactly_at_the_turn_threshold_is_driven_to():
    alpha = _wrap(math.atan2(1.0, 1.0))  # the heading error the follower computes for (1, 1)
    v, _ = _follower([(0.0, 0.0), (1.0, 1.0)], turn_in_place_rad=alpha).command(
        (0.0, 0.0, 0.0), 0.5, 10.0
    )
    assert v > 0.0
    v, _ = _follower([(0.0, 0.0), (1.0, 1.0)], turn_in_place_rad=alpha - 1e-9).command(
        (0.0, 0.0, 0.0), 0.5, 10.0
    )
    assert v == 0.0


@pytest.mark.parametrize("seed", [5044, 6141])
def test_dijkstra_on_small_costmaps_with_steep_penalties(seed):
    """Small grids where a few cells cost 5-100 times more: a wrong heap position settles a cell
    before a cheaper way to it is found. These two (found by searching 20,000 such grids) show
    the one heap-bookkeeping mutant that the larger random costmaps above do not."""
    rng = np.random.default_rng(seed)
    rows, cols = int(rng.integers(3, 7)), int(rng.integers(3, 7))
    navigable = rng.random((rows, cols)) < 0.85
    penalty = np.where(
        rng.random((rows, cols)) < 0.4, rng.choice([5.0, 20.0, 100.0], (rows, cols)), 0.0
    )
    source = tuple(int(v) for v in np.argwhere(navigable)[0])
    _, parent = _dijkstra(navigable, penalty, *source)
    want = _scipy_costs(navigable, penalty, source)
    for i, j in np.argwhere(np.isfinite(want) & (want > 0)).tolist():
        assert _along_parents(parent, penalty, source, (i, j))[0] == pytest.approx(
            want[i, j], rel=1e-12
        )


def test_remaining_is_the_way_along_the_path_from_the_point_last_come_closest_to():
    follower = PathFollower(NavigationConfig())
    assert follower.remaining_m((0.0, 0.0)) is None  # no path
    follower.set_path(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]))
    assert math.isclose(follower.remaining_m((0.0, 0.1)), 0.1 + 2.0)
    follower.command((0.9, 0.05, 0.0), 0.25, 1.0)  # the cursor moves to (1, 0)
    assert math.isclose(follower.remaining_m((0.9, 0.05)), math.hypot(0.1, 0.05) + 1.0)
