"""The robot's Dijkstra before and after its heap kept each entry's cost beside it.

    python bench/distance_field_speed.py [--out bench/results]

`l2e.explore.navigation._dijkstra` runs once per decision over the whole known map and was the
largest single cost of an NF episode (35 % of furnished_home_1's, cProfile). Its indexed binary
heap compared `cost[heap[p]]`, a read scattered over the map per comparison; it now keeps the
costs in a parallel array, `key[p]`, for the same comparisons in the same order. `before` below is
the earlier code, kept here as the reference.

Table 1: NF plays each built-in home (seed 0) and every decision's Dijkstra inputs are kept; each
variant then runs on all of them, alternating, best of three; the outputs (lengths and parents)
must be identical. Table 2: NF episodes in furnished_home_1 (seeds 0-2, 300 s of sim) in process
with the earlier Dijkstra patched back in and as it is, alternating, best of three, with the explored
area of each (equal, or the bench fails). One core.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numba  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from common import parse_out, report  # noqa: E402

from l2e.evaluation.episode import evaluation_env, run_episode  # noqa: E402
from l2e.explore import navigation  # noqa: E402
from l2e.explore.navigation import NO_PARENT  # noqa: E402
from l2e.sim.homes import BUILTIN_HOMES  # noqa: E402

REPEATS = 3
EPISODE_SEEDS = range(3)


@numba.njit(cache=True)
def dijkstra_before(navigable, penalty, si, sj):
    """The Dijkstra as it was until 2026-12-24: the heap compares costs through its cell indices."""
    rows, cols = navigable.shape
    size = rows * cols
    cost = np.full(size, np.inf)
    length = np.full(size, np.inf)
    parent = np.full(size, NO_PARENT, dtype=np.int64)
    heap = np.empty(size, dtype=np.int64)
    where = np.full(size, -1, dtype=np.int64)
    source = si * cols + sj
    cost[source] = 0.0
    length[source] = 0.0
    heap[0] = source
    where[source] = 0
    count = 1
    di = (-1, -1, -1, 0, 0, 1, 1, 1)
    dj = (-1, 0, 1, -1, 1, -1, 0, 1)
    while count > 0:
        index = heap[0]
        where[index] = -2
        count -= 1
        if count > 0:
            heap[0] = heap[count]
            where[heap[0]] = 0
            _sift_down_before(heap, where, cost, 0, count)
        i, j = index // cols, index % cols
        for n in range(8):
            a, b = i + di[n], j + dj[n]
            if a < 0 or b < 0 or a >= rows or b >= cols or not navigable[a, b]:
                continue
            neighbour = a * cols + b
            if where[neighbour] == -2:
                continue
            step = 1.4142135623730951 if di[n] != 0 and dj[n] != 0 else 1.0
            new_cost = cost[index] + step * (1.0 + penalty[a, b])
            if new_cost < cost[neighbour]:
                cost[neighbour] = new_cost
                length[neighbour] = length[index] + step
                parent[neighbour] = index
                if where[neighbour] == -1:
                    heap[count] = neighbour
                    where[neighbour] = count
                    count += 1
                _sift_up_before(heap, where, cost, where[neighbour])
    return length.reshape(rows, cols), parent.reshape(rows, cols)


@numba.njit(cache=True)
def _sift_up_before(heap, where, cost, position):
    item = heap[position]
    while position > 0:
        up = (position - 1) >> 1
        if cost[heap[up]] <= cost[item]:
            break
        heap[position] = heap[up]
        where[heap[position]] = position
        position = up
    heap[position] = item
    where[item] = position


@numba.njit(cache=True)
def _sift_down_before(heap, where, cost, position, count):
    item = heap[position]
    while True:
        child = 2 * position + 1
        if child >= count:
            break
        if child + 1 < count and cost[heap[child + 1]] < cost[heap[child]]:
            child += 1
        if cost[heap[child]] >= cost[item]:
            break
        heap[position] = heap[child]
        where[heap[position]] = position
        position = child
    heap[position] = item
    where[item] = position


VARIANTS = {"before": dijkstra_before, "now": navigation._dijkstra}


def recorded_inputs(home: str) -> list[tuple]:
    """(navigable, penalty, source row, source column) of every decision of one NF episode."""
    kept: list[tuple] = []
    original = navigation._dijkstra

    def keep(navigable, penalty, si, sj):
        kept.append((navigable.copy(), penalty.copy(), si, sj))
        return original(navigable, penalty, si, sj)

    navigation._dijkstra = keep
    try:
        run_episode(evaluation_env(home), "nf", 0)
    finally:
        navigation._dijkstra = original
    return kept


def per_call_ms(inputs: list[tuple], dijkstra) -> float:
    start = time.perf_counter()
    for args in inputs:
        dijkstra(*args)
    return (time.perf_counter() - start) * 1e3 / len(inputs)


def identical(inputs: list[tuple]) -> int:
    """How many of the calls give the same lengths and parents both ways."""
    same = 0
    for args in inputs:
        (length_a, parent_a), (length_b, parent_b) = (
            dijkstra_before(*args),
            navigation._dijkstra(*args),
        )
        same += np.array_equal(length_a, length_b) and np.array_equal(parent_a, parent_b)
    return same


def call_table() -> list[list]:
    rows = []
    for home in BUILTIN_HOMES:
        inputs = recorded_inputs(home)
        best = dict.fromkeys(VARIANTS, np.inf)
        for repeat in range(REPEATS):  # alternating which goes first
            for name in list(VARIANTS)[:: 1 if repeat % 2 == 0 else -1]:
                best[name] = min(best[name], per_call_ms(inputs, VARIANTS[name]))
        cells = inputs[0][0].size
        rows.append([home, len(inputs), cells, best["before"], best["now"], best["before"] / best["now"],
                     f"{identical(inputs)} of {len(inputs)}"])  # fmt: skip
        print(rows[-1], flush=True)
    return rows


def episode_s(name: str, seed: int) -> tuple[float, float]:
    """Wall seconds and explored m2 of one NF episode in furnished_home_1 with one Dijkstra."""
    original = navigation._dijkstra
    navigation._dijkstra = VARIANTS[name]
    try:
        env = evaluation_env("furnished_home_1")
        env.reset(seed=seed)  # the explorable area, once per home, is not the episode's
        start = time.perf_counter()
        result = run_episode(env, "nf", seed)
        return time.perf_counter() - start, result.explored_m2
    finally:
        navigation._dijkstra = original


def episode_table() -> list[list]:
    rows = []
    for seed in EPISODE_SEEDS:
        wall, area = {}, {}
        for repeat in range(REPEATS):  # alternating which goes first
            for name in list(VARIANTS)[:: 1 if repeat % 2 == 0 else -1]:
                seconds, area[name] = episode_s(name, seed)
                wall[name] = min(wall.get(name, np.inf), seconds)
        if area["before"] != area["now"]:
            raise SystemExit(
                f"seed {seed}: {area['before']} m2 before, {area['now']} now: not the same episode"
            )
        rows.append([seed, area["now"], wall["before"], wall["now"], wall["before"] / wall["now"],
                     300.0 / wall["now"]])  # fmt: skip
        print(rows[-1], flush=True)
    return rows


def main() -> None:
    out = parse_out(__doc__)
    run_episode(evaluation_env("empty_home_1"), "nf", 0)  # numba's code loaded for both
    for f in VARIANTS.values():
        f(np.ones((4, 4), dtype=np.bool_), np.zeros((4, 4)), 0, 0)
    calls = call_table()
    episodes = episode_table()
    report(
        "distance_field_speed",
        [
            "home",
            "decisions",
            "cells",
            "ms per call, before",
            "ms per call, now",
            "x before",
            "identical",
        ],
        calls,
        out_dir=out,
    )
    report(
        "distance_field_episodes",
        [
            "seed",
            "explored m2",
            "NF episode s, before",
            "NF episode s, now",
            "x before",
            "real-time factor, now",
        ],
        episodes,
        out_dir=out,
    )


if __name__ == "__main__":
    main()
