"""Plain references for the frontier and viewpoint searches (tests/explore/test_frontiers.py and
test_viewpoints.py compare the numba code with them), written from the papers' descriptions with
sets and deques, and the random grids they are compared on."""

from collections import deque

import numpy as np

from l2e.explore.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid


def reference_frontiers(data, navigable, reachable, robot, min_cells, min_d, max_r):
    """Clusters in the order the robot's 4-connected BFS over free cells first meets them, each the
    8-connected frontier cells not closed yet, in their own BFS order; the wavefront does not pass
    through a clustered cell (WFD's map-close list). The midpoint is the first cell nearest the
    centroid, the viewpoint as `reference_viewpoint` finds it."""
    rows, cols = data.shape

    def inside(i, j):
        return 0 <= i < rows and 0 <= j < cols

    def is_frontier(i, j):
        steps = ((1, 0), (-1, 0), (0, 1), (0, -1))
        near = [(i + di, j + dj) for di, dj in steps if inside(i + di, j + dj)]
        return data[i, j] == FREE and any(data[a, b] == UNKNOWN for a, b in near)

    if not inside(*robot) or data[robot] != FREE:
        return []
    clustered, closed, order, queue, met = set(), set(), [], deque([robot]), {robot}
    while queue:
        i, j = queue.popleft()
        if (i, j) in closed:  # a frontier cell clustered while it waited: WFD's map-close list
            continue
        if is_frontier(i, j) and (i, j) not in clustered:
            cluster, inner = [], deque([(i, j)])
            clustered.add((i, j))
            while inner:
                q = inner.popleft()
                cluster.append(q)
                for a in range(q[0] - 1, q[0] + 2):
                    for b in range(q[1] - 1, q[1] + 2):
                        if (a, b) in clustered or (a, b) in closed or not inside(a, b):
                            continue
                        if is_frontier(a, b):
                            clustered.add((a, b))
                            inner.append((a, b))
            closed.update(cluster)
            if len(cluster) >= min_cells:
                ci = sum(c[0] for c in cluster) / len(cluster)
                cj = sum(c[1] for c in cluster) / len(cluster)
                mid = min(cluster, key=lambda c: (c[0] - ci) ** 2 + (c[1] - cj) ** 2)
                view = reference_viewpoint(data, navigable, reachable, mid, min_d, max_r)
                order.append((cluster, mid, view))
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if inside(a, b) and (a, b) not in met | closed and data[a, b] == FREE:
                met.add((a, b))
                queue.append((a, b))
        closed.add((i, j))
    return order


def line_cells(start, end):
    """The textbook all-octant integer Bresenham line, both ends included."""
    (i, j), (i1, j1) = start, end
    di, dj = abs(i1 - i), abs(j1 - j)
    si, sj = (1 if i1 > i else -1), (1 if j1 > j else -1)
    error = dj - di
    yield i, j
    while (i, j) != (i1, j1):
        e2 = 2 * error
        if e2 > -di:
            error, j = error - di, j + sj
        if e2 < dj:
            error, i = error + dj, i + si
        yield i, j


def sight(data, start, end):
    return all(data[cell] != OCCUPIED for cell in line_cells(start, end))


def reference_viewpoint(data, navigable, reachable, mid, min_d, max_r, diagonal_fallback=False):
    """BFS over known non-occupied cells within max_r of the midpoint; the first cell at least
    min_d away that is navigable, reachable and sees the midpoint. 4-connected, and with
    `diagonal_fallback` 8-connected where that finds none."""
    found = _reference_search(data, navigable, reachable, mid, min_d, max_r, FOUR)
    if found is not None or not diagonal_fallback:
        return found
    return _reference_search(data, navigable, reachable, mid, min_d, max_r, FOUR + DIAGONALS)


FOUR = ((1, 0), (-1, 0), (0, 1), (0, -1))
DIAGONALS = ((1, 1), (1, -1), (-1, 1), (-1, -1))


def _reference_search(data, navigable, reachable, mid, min_d, max_r, steps):
    rows, cols = data.shape
    queue, seen = deque([mid]), {mid}
    while queue:
        i, j = queue.popleft()
        d2 = (i - mid[0]) ** 2 + (j - mid[1]) ** 2
        if d2 >= min_d**2 and navigable[i, j] and reachable[i, j] and sight(data, (i, j), mid):
            return (i, j)
        for a, b in ((i + di, j + dj) for di, dj in steps):
            if not (0 <= a < rows and 0 <= b < cols) or (a, b) in seen:
                continue
            if (
                data[a, b] in (UNKNOWN, OCCUPIED)
                or (a - mid[0]) ** 2 + (b - mid[1]) ** 2 > max_r**2
            ):
                continue
            seen.add((a, b))
            queue.append((a, b))
    return None


def random_grid(rng, rows, cols):
    """Known rooms (free rectangles) in unknown space, with walls and clutter; a border row or
    column is often known so that frontiers reach the grid's edge."""
    data = np.full((rows, cols), UNKNOWN, np.int8)
    for _ in range(rng.integers(2, 7)):
        i, j = rng.integers(0, rows), rng.integers(0, cols)
        h, w = rng.integers(3, rows), rng.integers(3, cols)
        data[i : i + h, j : j + w] = FREE
    clutter = rng.random((rows, cols))
    data[(clutter < 0.08) & (data == FREE)] = OCCUPIED
    data[(clutter > 0.97)] = UNKNOWN  # unknown holes inside the rooms: small clusters
    grid = OccupancyGrid((0, 0, cols * 0.05, rows * 0.05), 0.05, float(rng.choice([0.0, 0.05])))
    grid.set_cells(data)
    free = np.argwhere(data == FREE)
    return grid, tuple(int(v) for v in free[rng.integers(len(free))])
